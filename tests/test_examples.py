"""The files in examples/ run as their headers say: real CLI subprocesses, real solves and reductions.

* every example scene passes ``pysegregate validate`` and a broken copy is refused, naming the key;
* the continuum example solves in seconds to a physical answer (bounds, mass, the exact steady
  state of the particle-force model);
* the reduce settings drive ``pysegregate reduce`` on a synthetic DEM run drawn from that answer;
* the study config passes the study's own structure check (``validate`` takes scene files only).
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from pysegregate.continuum.exact import lambda_group, particle_force_steady
from pysegregate.scene import load_scene

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCENES = ["continuum_paper.yaml", "dem_quick.yaml"]
SPECIES_SCENES = ["continuum_ternary.yaml", "continuum_density.yaml"]


def pysegregate(*args: str | Path) -> subprocess.CompletedProcess:
    """Run the ``pysegregate`` command line in a subprocess, as a user would."""
    return subprocess.run([sys.executable, "-m", "pysegregate.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


@functools.cache
def _shows_filled_scene() -> tuple[str, ...]:
    """The validate option that prints the filled scene (``--show`` where the CLI has it)."""
    return ("--show",) if "--show" in pysegregate("validate", "--help").stdout else ()


@pytest.mark.parametrize("name", SCENES)
def test_validate_accepts_example_scene_and_prints_it_filled(name):
    path = EXAMPLES / name
    done = pysegregate("validate", path, *_shows_filled_scene())
    assert done.returncode == 0, done.stderr
    printed = yaml.safe_load(done.stdout)
    assert printed == load_scene(path).to_dict()
    written = yaml.safe_load(path.read_text())
    assert printed["mixture"] == {**printed["mixture"], **written["mixture"]}
    assert printed["continuum"]["rtol"] == 1e-4            # a default the file does not set


@pytest.mark.parametrize("name", SCENES)
def test_validate_refuses_broken_example_naming_the_key(name, tmp_path):
    scene = yaml.safe_load((EXAMPLES / name).read_text())
    scene["mixture"]["size_ratio"] = 0.5
    broken = tmp_path / name
    broken.write_text(yaml.safe_dump(scene))
    done = pysegregate("validate", broken)
    assert done.returncode == 2
    assert "size_ratio" in done.stderr and done.stdout == ""


@pytest.mark.parametrize("name", SPECIES_SCENES)
def test_species_examples_validate_and_a_broken_fraction_is_named(name, tmp_path):
    assert pysegregate("validate", EXAMPLES / name).returncode == 0
    scene = yaml.safe_load((EXAMPLES / name).read_text())
    scene["mixture"]["species"][0]["fraction"] += 1e-6
    broken = tmp_path / name
    broken.write_text(yaml.safe_dump(scene))
    done = pysegregate("validate", broken)
    assert done.returncode == 2 and "'mixture.species': the fractions sum to" in done.stderr


@pytest.mark.parametrize("name, rises, sinks", [("continuum_ternary.yaml", "large", "small"),
                                                ("continuum_density.yaml", "light", "heavy")])
def test_species_examples_solve_to_bounded_conserved_fractions(name, rises, sinks, tmp_path):
    out = tmp_path / "prediction.nc"
    done = pysegregate("solve", EXAMPLES / name, "-o", out)
    assert done.returncode == 0, done.stderr
    with xr.open_dataset(out) as ds:
        f, com = ds.f.load(), ds.y_com.load()
    scene = load_scene(EXAMPLES / name)
    assert f.min() >= -1e-12 and f.max() <= 1 + 1e-12
    np.testing.assert_allclose(f.sum("species"), 1.0, atol=1e-13)
    np.testing.assert_allclose(f.mean("y").values, np.tile(scene.mixture.fractions, (f.sizes["time"], 1)), atol=1e-12)
    # the start puts `rises` below `sinks`: they swap
    assert com.sel(species=rises)[0] < com.sel(species=sinks)[0]
    assert com.sel(species=rises)[-1] > com.sel(species=sinks)[-1]


def test_every_example_is_checked():
    assert sorted(p.name for p in EXAMPLES.glob("*.yaml")) == sorted(SCENES + SPECIES_SCENES + ["reduce.yaml", "study.yaml"])
    for path in EXAMPLES.glob("*.yaml"):
        assert path.read_text().startswith("#"), f"{path.name} lacks its comment header"
        assert "pysegregate " in path.read_text().split("\n\n")[0], f"{path.name}: header says how to run it"


@pytest.fixture(scope="module")
def prediction(tmp_path_factory):
    """The continuum example solved by the command its header gives."""
    out = tmp_path_factory.mktemp("solve") / "prediction.nc"
    done = pysegregate("solve", EXAMPLES / "continuum_paper.yaml", "-o", out)
    assert done.returncode == 0, done.stderr
    with xr.open_dataset(out) as ds:
        return ds.load()


def test_continuum_example_is_bounded_conserves_mass_and_segregates(prediction):
    scene = load_scene(EXAMPLES / "continuum_paper.yaml")
    f_mean, height = scene.mixture.f_large, scene.flow.height
    f = prediction.f_L.values
    assert f.min() >= -1e-12 and f.max() <= 1 + 1e-12
    np.testing.assert_allclose(f.mean(axis=1), f_mean, atol=1e-12)
    # the volume-weighted centres of mass of the two species average to H/2 at every time
    com = f_mean * prediction.y_com_L + (1 - f_mean) * prediction.y_com_S
    np.testing.assert_allclose(com, height / 2, atol=1e-9)
    # LNB start: the large grains begin in the lower half (centre of mass f_L H / 2) and rise
    y_com_l = prediction.y_com_L.values
    assert y_com_l[0] == pytest.approx(f_mean * height / 2, abs=1e-9)
    assert np.all(np.diff(y_com_l) > -1e-9)


def test_continuum_example_reaches_the_exact_steady_state(prediction):
    scene = load_scene(EXAMPLES / "continuum_paper.yaml")
    r, f_mean, height = scene.mixture.size_ratio, scene.mixture.f_large, scene.flow.height
    eta = prediction.y.values / height
    exact, (y_com_l, y_com_s) = particle_force_steady(eta, lambda_group(scene), r, f_mean)
    final = prediction.f_L.isel(time=-1).values
    assert np.max(np.abs(final - exact)) < 1e-3
    assert float(prediction.y_com_L[-1]) == pytest.approx(y_com_l * height, abs=2e-3)
    assert float(prediction.y_com_S[-1]) == pytest.approx(y_com_s * height, abs=2e-3)


def test_reduce_settings_example_drives_reduce(prediction, tmp_path):
    from pysegregate.study.synthetic import write_synthetic_run

    run = write_synthetic_run(prediction, tmp_path / "dem", box=8.0, frame_times=prediction.time.values[::8], seed=3)
    out = tmp_path / "fields.nc"
    done = pysegregate("reduce", run, "--settings", EXAMPLES / "reduce.yaml", "-o", out)
    assert done.returncode == 0, done.stderr
    settings = yaml.safe_load((EXAMPLES / "reduce.yaml").read_text())
    height = load_scene(EXAMPLES / "continuum_paper.yaml").flow.height
    with xr.open_dataset(out) as fields:
        edges = np.arange(settings["y_min"], height + settings["y_margin"] + 1e-9, settings["bin_width"])
        np.testing.assert_allclose(fields.y, 0.5 * (edges[1:] + edges[:-1]))
        assert fields.sizes["time"] == len(prediction.time.values[::8])       # time_window 0: every frame
        # grains drawn from the prediction: their centre of mass rises with its y_com_L(t), to within
        # the sampling noise of ~300 large grains (about 0.25 d) and the frame-to-frame correlation
        model = prediction.y_com_L.interp(time=fields.time)
        assert float(np.max(np.abs(fields.y_com_L - model))) < 1.5
        assert float(fields.y_com_L[-1] - fields.y_com_L[0]) > 10.0


def test_study_example_has_the_structure_the_study_accepts():
    from pysegregate.study.run import load_study, stage_cases

    config = load_study(EXAMPLES / "study.yaml")
    assert set(config["stages"]) == {"continuum", "reduction"}         # no DEM run: minutes, not hours
    cases = {stage: stage_cases(config, stage) for stage in config["stages"]}
    knobs = config["stages"]["continuum"]["knobs"]
    # the reference, one case per knob value, one per preset touching the stage
    assert len(cases["continuum"]) == 1 + sum(len(v) for v in knobs.values()) + 1
    for stage_cases_ in cases.values():
        for case in stage_cases_:
            load_scene(case.scene)                                       # every case is a valid scene
