"""What the benchmark scripts share: timing, the base scene, metrics rows, fit-then-predict.

Every script in this folder runs as ``python benchmarks/<script>.py [options]`` and has a
``--quick`` mode (tiny inputs, seconds) that ``tests/test_benchmarks.py`` runs, so that no script
rots. Scripts import this module, never each other.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Callable, Mapping, Sequence

__all__ = ["timed", "cpu_median", "tiny_lnb_results", "base_scene", "flatten", "fit_and_predict", "add_quick", "BASE_MIXTURE"]

#: The scene most benchmarks start from: the paper's r = 1.5, f_L = 0.5, large near base.
BASE_MIXTURE = {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"}


def timed(func: Callable, repeats: int):
    """Run ``func`` ``repeats`` times; return (median wall time, median CPU time, last result), in s."""
    walls, cpus, result = [], [], None
    for _ in range(max(1, repeats)):
        wall, cpu = time.perf_counter(), time.process_time()
        result = func()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus), result


def cpu_median(funcs: dict, repeats: int) -> dict:
    """Median CPU seconds of each function, repeats interleaved (in alternating order)."""
    samples = {name: [] for name in funcs}
    for repeat in range(repeats):
        for name in list(funcs)[:: 1 if repeat % 2 == 0 else -1]:
            start = time.process_time()
            funcs[name]()
            samples[name].append(time.process_time() - start)
    return {name: statistics.median(values) for name, values in samples.items()}


def tiny_lnb_results(prefix: str):
    """A results folder with one tiny DEM run from LNB (``dem_seed1/``: config/test.yaml's box,
    r = 2, 40 sqrt(d/g)), in a new temporary folder: the input of the scripts' ``--quick`` modes."""
    import tempfile
    from pathlib import Path

    from pysegregate.dem import run_dem

    scene = {"mixture": {"size_ratio": 2.0, "f_large": 0.5, "initial": "lnb"}, "flow": {"angle_deg": 25.0, "height": 6.0},
             "dem": {"box": {"x": 6.0, "y": 6.0}, "contact": {"kn": 5000.0}, "dt": 1.5e-3, "run_time": 40.0,
                     "dump_interval": 2.0, "progress_interval": 2.0, "settle": {"max_time": 50.0, "ke_threshold": 1e-4}}}
    folder = Path(tempfile.mkdtemp(prefix=prefix)) / "quick"
    run_dem(scene, folder / "dem_seed1")
    return folder


def finished_runs(folder) -> list:
    """The finished DEM runs of a results folder (its ``dem_seed*/`` or ``dem/``), or the folder itself."""
    from pathlib import Path

    folder = Path(folder)
    runs = sorted(p.parent for p in folder.glob("dem*/metadata.json"))
    return runs or ([folder] if (folder / "metadata.json").is_file() else [])


def base_scene(**sections: Mapping) -> dict:
    """The dict form of the base scene (:data:`BASE_MIXTURE`, 25 deg, H = 30 d) with sections set.

    Each keyword is a section merged key by key over the base (``mixture={"size_ratio": 2.0}``).
    """
    from pysegregate.scene import merge

    return merge({"mixture": dict(BASE_MIXTURE), "flow": {"angle_deg": 25.0, "height": 30.0}}, sections)


def flatten(mapping: Mapping, prefix: str = "") -> dict:
    """``{'a': {'b': 1}}`` -> ``{'a.b': 1}``: numbers, strings and None, as one metrics row."""
    out = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        elif value is None or isinstance(value, (int, float, str)) and not isinstance(value, bool):
            out[name] = value
    return out


def fit_and_predict(train: Sequence, held, template, **calibrate_options):
    """Calibrate on the fields ``train``, predict the fields ``held`` with the fit, compare.

    Returns (fit, prediction, metrics). ``template`` is the model choice (a scene or its dict form).
    """
    from pysegregate import solve
    from pysegregate.analysis import calibrate, compare, model_scene

    fit = calibrate(list(train), template, **calibrate_options)
    prediction = solve(model_scene(held, fit.template))
    window = calibrate_options.get("window")
    metrics = compare(held, prediction) if window is None else compare(held, prediction, window)
    return fit, prediction, metrics


def add_quick(parser: argparse.ArgumentParser, what: str) -> None:
    """The ``--quick`` option of every script: ``what`` says what it shrinks to."""
    parser.add_argument("--quick", action="store_true", help=f"seconds, for the test suite: {what}")
