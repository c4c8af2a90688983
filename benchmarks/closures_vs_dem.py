"""Which segregation closure predicts the DEM? Own-scene and held-out fits, closure x kinematics x target.

For every reduced DEM fields file, each closure (``CLOSURES``: particle_force, linear_shear,
asymmetric; with ``shear_rate`` diffusion, b free) is calibrated on that file alone with each
kinematics (``KINEMATICS``) and each calibration target (``--targets``). The fit is compared
with the same file (``own``) and then predicts every other file of the same size ratio and angle
(held out: the parameters of one start predict another start, with the predicted scene's own
mixture, height and, for kinematics that read the DEM, its own fields). Each row holds the
metrics of ``pysegregate compare``: RMS of y_com_L and y_com_S over time, RMS of the bulk f_L
profile, and the t90 of the DEM and the model and their ratio (model / DEM). A fit the data
cannot determine is a row with its error message.

The kinematics (``KINEMATICS``): ``quasi_steady`` (the paper's), ``transient`` (the momentum
balance from rest), ``transient+mixture`` (the same with the composition-dependent mu(I) and basal
slip measured in the given files of each size ratio, all starts pooled, by
``kinematics_vs_dem.mixture_rheologies``) and ``dem`` (the DEM's own shear rate and stresses of
the scene predicted). One more option is one more entry: a label and a function of the fields path
and the measured mixture rheology returning the sections it fixes (``momentum``, ``rheology``).

Usage::

    nice -n 5 python benchmarks/closures_vs_dem.py results/*/fields.nc --cells 40 -o closures.csv
    nice -n 5 python benchmarks/closures_vs_dem.py results/*/fields.nc --kinematics quasi_steady \\
        --targets f_L y_com both -o targets.csv                  # the calibration-target study
    python benchmarks/closures_vs_dem.py --summarise closures.csv targets.csv
    python benchmarks/closures_vs_dem.py --summarise closures.csv --by-closure   # docs/verdict.md's layout
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import time
from pathlib import Path
from typing import Callable

from pysegregate import solve
from pysegregate.analysis import compare, model_scene
from pysegregate.analysis.calibration import DEFAULT_TARGET, IdentifiabilityError, calibrate
from pysegregate.analysis.fields import scene_of
from pysegregate.io import read_netcdf
from pysegregate.scene import section_schema

from kinematics_vs_dem import mixture_rheologies  # the same measurement as the kinematics study

CLOSURES: dict[str, dict] = {
    "particle_force": {"model": "particle_force"},
    "linear_shear": {"model": "linear_shear"},
    "asymmetric": {"model": "asymmetric"},
}
"""Segregation sections compared (start values: the schema defaults)."""

KINEMATICS: dict[str, Callable[[Path, dict | None], dict]] = {
    "quasi_steady": lambda path, mixture: {"momentum": {"model": "quasi_steady"}},
    "transient": lambda path, mixture: {"momentum": {"model": "transient"}},
    "transient+mixture": lambda path, mixture: {"momentum": {"model": "transient"}, "rheology": mixture},
}
"""Label -> sections (``momentum``, and ``rheology`` where the kinematics fixes it) for a fields
file and the mixture rheology measured at its size ratio."""
if "dem" in section_schema("momentum")["x-models"]:  # the DEM's own kinematics, where the package has them
    KINEMATICS["dem"] = lambda path, mixture: {"momentum": {"model": "dem", "fields": str(path)}}

TARGETS = ("f_L", "y_com", "both")
COLUMNS = ("size_ratio", "fit_on", "predicts", "closure", "kinematics", "target", "parameters", "rms_y_com_L",
           "rms_y_com_S", "rms_f_L", "t90_dem", "t90_model", "t90_ratio", "seconds", "error")


def _key(fields) -> tuple:
    scene = scene_of(fields)
    return scene["mixture"]["size_ratio"], scene["flow"]["angle_deg"]


def _start(fields) -> str:
    """The scene's composition and start, e.g. ``fL0.5_lnb``."""
    mixture = scene_of(fields)["mixture"]
    return f"fL{mixture['f_large']:g}_{mixture['initial']}"


def _metrics(fields, prediction) -> dict:
    m = compare(fields, prediction)
    t90 = m["t90"]
    return {"rms_y_com_L": m["rms_y_com_L"], "rms_y_com_S": m["rms_y_com_S"], "rms_f_L": m["rms_f_L_bulk_overall"],
            "t90_dem": t90["dem"], "t90_model": t90["model"], "t90_ratio": t90["ratio"]}


def fit_and_predict(data: dict, train: Path, tests: list[Path], closure: str, kinematics: str, target: str,
                    cells: int, mixture: dict | None = None) -> list[dict]:
    """Calibrate on ``train`` and compare with it and with each of ``tests``: one row per comparison.

    ``data`` maps each path to its fields (read once); ``mixture`` is the rheology section measured
    at the files' size ratio (kinematics that use it).
    """
    fields = data[train]
    flow = KINEMATICS[kinematics]
    fixed = flow(train, mixture)
    sections = {"segregation": dict(CLOSURES[closure]), "diffusion": {"model": "shear_rate"},
                **fixed, "continuum": {"cells": cells}}
    base = {"size_ratio": _key(fields)[0], "fit_on": _start(fields), "closure": closure,
            "kinematics": kinematics, "target": target}
    start = time.perf_counter()
    try:
        fit = calibrate([fields], sections, target=target, rheology_from_dem="rheology" not in fixed)
    except (IdentifiabilityError, RuntimeError, ValueError) as err:
        return [{**base, "predicts": _start(fields), "error": str(err).splitlines()[0][:200],
                 "seconds": round(time.perf_counter() - start, 1)}]
    params = "; ".join(f"{n.split('.')[1]}={v:.4g}" for n, v in zip(fit.names, fit.values))
    rows = []
    for path in [train, *tests]:
        other = data[path]
        closures = {**fit.closures, **flow(path, mixture)}
        try:
            metrics = _metrics(other, solve(model_scene(other, closures)))
        except (RuntimeError, ValueError) as err:
            metrics = {"error": str(err).splitlines()[0][:200]}
        rows.append({**base, "predicts": _start(other), "parameters": params, **metrics,
                     "seconds": round(time.perf_counter() - start, 1)})
    return rows


def _fmt(value) -> str:
    if value is None or value == "":
        return "-"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.3g}"
    return str(value)


def _number(value):
    """A CSV cell as a float (None for empty)."""
    if value is None or value == "":
        return None
    return float(value)


def _groups(rows: list[dict]) -> dict[tuple, list[dict]]:
    """Rows by (size ratio, predicted scene, closure, kinematics, target)."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        key = (float(row["size_ratio"]), row["predicts"], row["closure"], row["kinematics"], row["target"])
        groups.setdefault(key, []).append(row)
    return groups


def _mean(key: str, part: list[dict]) -> float | None:
    values = [v for v in (_number(g.get(key)) for g in part) if v is not None]
    return statistics.fmean(values) if values else None


def _held_out(group: list[dict]) -> list[dict]:
    return [g for g in group if not g.get("error") and g["fit_on"] != g["predicts"]]


def summary(rows: list[dict]) -> str:
    """Markdown table, one line per predicted scene, closure, kinematics and target.

    ``own``: the fit on the scene itself; ``held-out``: the mean over the fits on the other starts
    of the same size ratio (``failed``: rows with an error; a fit the data cannot determine is one
    row, at the scene it was fitted on).
    """
    lines = ["| r | start | closure | kinematics | target | own RMS y_com_L | held-out RMS y_com_L "
             "| held-out RMS y_com_S | held-out RMS f_L | held-out t90 ratio | failed |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (r, start, closure, kin, target), group in sorted(_groups(rows).items()):
        own = [g for g in group if not g.get("error") and g["fit_on"] == g["predicts"]]
        held = _held_out(group)
        failed = sum(1 for g in group if g.get("error"))
        lines.append(f"| {r:g} | {start} | {closure} | {kin} | {target} | {_fmt(_mean('rms_y_com_L', own))} | "
                     f"{_fmt(_mean('rms_y_com_L', held))} | {_fmt(_mean('rms_y_com_S', held))} | "
                     f"{_fmt(_mean('rms_f_L', held))} | {_fmt(_mean('t90_ratio', held))} | {failed} |")
    return "\n".join(lines)


def closure_table(rows: list[dict]) -> str:
    """Held-out RMS of y_com_L (t90 ratio) with one column per closure, as in the docs.

    First one line per size ratio, scene, kinematics and target; then the mean over the scenes of
    each size ratio.
    """
    cells: dict[tuple, dict[str, list[dict]]] = {}
    for (r, scene, closure, kin, target), group in _groups(rows).items():
        cells.setdefault((r, scene, kin, target), {})[closure] = _held_out(group)
    closures = [c for c in CLOSURES if any(c in by for by in cells.values())]
    order = {k: i for i, k in enumerate(KINEMATICS)}

    def rank(kin: str) -> tuple:  # the order of KINEMATICS, then others by name
        return order.get(kin, len(order)), kin

    head = " | ".join(closures)
    lines = [f"| r | scene | kinematics | target | {head} |", "|---|---|---|---|" + "---|" * len(closures)]
    means: dict[tuple, dict[str, list[float]]] = {}
    for key in sorted(cells, key=lambda k: (k[0], k[1], rank(k[2]), k[3])):
        r, scene, kin, target = key
        row = []
        for closure in closures:
            rms, t90 = (_mean(name, cells[key].get(closure, [])) for name in ("rms_y_com_L", "t90_ratio"))
            row.append("-" if rms is None else f"{rms:.2f} ({'-' if t90 is None else f'{t90:.2f}'})")
            if rms is not None:
                means.setdefault((r, kin, target), {}).setdefault(closure, []).append(rms)
        lines.append(f"| {r:g} | {scene} | {kin} | {target} | " + " | ".join(row) + " |")
    lines += ["", f"| r | kinematics | target | {head} |", "|---|---|---|" + "---|" * len(closures)]
    for r, kin, target in sorted(means, key=lambda k: (k[0], rank(k[1]), k[2])):
        by = means[r, kin, target]
        lines.append(f"| {r:g} | {kin} | {target} | "
                     + " | ".join(f"{statistics.fmean(by[c]):.3f}" if c in by else "-" for c in closures) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="*", type=Path, help="reduced DEM fields files")
    parser.add_argument("--closures", nargs="+", choices=CLOSURES, default=list(CLOSURES))
    parser.add_argument("--kinematics", nargs="+", choices=KINEMATICS, default=list(KINEMATICS))
    parser.add_argument("--targets", nargs="+", choices=TARGETS, default=[DEFAULT_TARGET],
                        help=f"calibration targets (default: {DEFAULT_TARGET}, the calibrate default)")
    parser.add_argument("--cells", type=int, default=40, help="continuum cells (default 40)")
    parser.add_argument("-o", "--output", type=Path, help="CSV file of all rows (written as rows come)")
    parser.add_argument("--summarise", nargs="+", type=Path, metavar="CSV",
                        help="only print the summary table of earlier runs' CSV files (no fits)")
    parser.add_argument("--by-closure", action="store_true",
                        help="with --summarise: held-out RMS of y_com_L (t90 ratio), one column per closure")
    args = parser.parse_args()
    if args.summarise:
        rows = [row for path in args.summarise for row in csv.DictReader(path.open())]
        print(closure_table(rows) if args.by_closure else summary(rows))
        return
    data = {path: read_netcdf(path) for path in args.fields}
    by_key: dict[tuple, list[Path]] = {}
    for path, fields in data.items():
        by_key.setdefault(_key(fields), []).append(path)
    rows: list[dict] = []
    out = None
    if args.output:
        out = args.output.open("w", newline="")
        writer = csv.DictWriter(out, fieldnames=COLUMNS)
        writer.writeheader()
    mixtures = mixture_rheologies(data) if "transient+mixture" in args.kinematics else {}
    for (ratio, _), paths in by_key.items():
        for train in paths:
            tests = [p for p in paths if p != train]
            for target in args.targets:
                for kinematics in args.kinematics:
                    for closure in args.closures:
                        new = fit_and_predict(data, train, tests, closure, kinematics, target, args.cells,
                                              mixtures.get(ratio))
                        for row in new:
                            print(" ".join(f"{k}={_fmt(row.get(k))}" for k in COLUMNS if k in row), flush=True)
                            if out:
                                writer.writerow(row)
                                out.flush()
                        rows.extend(new)
    if out:
        out.close()
    print()
    print(summary(rows))


if __name__ == "__main__":
    main()
