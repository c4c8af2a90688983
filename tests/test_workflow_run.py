"""The whole workflow with the real ``snakemake`` on the tiny config (config/test.yaml).

One run is interrupted (Ctrl-C to the process group) during the DEM and restarted; the restarted
run must continue from the DEM checkpoint and finish the chain. The tests then check the files it
produced, which stages a changed setting reruns, and that a failing scene does not stop the
others under ``--keep-going``.
"""

import json
import math
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
import xarray as xr
import yaml

from test_workflow import HELDOUT, PER_SCENE, ROOT, job_counts, snakemake

SCENES = ("r2_fL0.5_lnb_th25", "r2_fL0.5_mixed_th25")
INTERRUPTED = SCENES[0]


def wait_for(predicate, timeout, proc):
    """Poll ``predicate`` while ``proc`` runs; True once it holds, False if ``proc`` ended first."""
    start = time.monotonic()
    while not predicate():
        if proc.poll() is not None:
            return False
        if time.monotonic() - start > timeout:
            raise AssertionError("no DEM checkpoint appeared in time")
        time.sleep(0.2)
    return True


def start(workdir, *args):
    cmd = ["snakemake", "-s", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(ROOT / "config" / "test.yaml"), "--cores", "2", *args]
    # own process group, with Ctrl-C handled even if this test runs in the background (where
    # the shell starts processes with SIGINT ignored)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A finished run of the tiny config that was interrupted once during its DEM."""
    work = tmp_path_factory.mktemp("workflow")
    rundir = work / "results" / INTERRUPTED / "dem"
    checkpoints = lambda: list((rundir / "checkpoints").glob("restart.*"))  # noqa: E731
    proc = start(work)
    try:
        running = wait_for(checkpoints, 240, proc)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in the terminal
        out = proc.communicate(timeout=120)[0]
    assert running, f"snakemake ended before the first DEM checkpoint:\n{out}"
    interrupted = {
        "status": proc.returncode,
        "checkpoints": sorted(p.name for p in checkpoints()),
        "complete": (rundir / "metadata.json").exists(),
        "output": out,
    }
    resumed = start(work)
    out = resumed.communicate(timeout=600)[0]
    assert resumed.returncode == 0, out
    return {"dir": work, "interrupted": interrupted, "output": out}


def test_an_interrupted_dem_resumes_from_its_checkpoint(run):
    before = run["interrupted"]
    assert before["status"] != 0 and not before["complete"], before["output"]
    assert before["checkpoints"], "the interruption removed the DEM checkpoint"
    rundir = run["dir"] / "results" / INTERRUPTED / "dem"
    sessions = json.loads((rundir / "metadata.json").read_text())["timings"]["sessions"]
    # the run that finished started from a checkpoint, not from the settling
    assert sessions[-1]["script"] == "in.resume" and sessions[-1]["start_step"] > 0
    log = (run["dir"] / "results" / INTERRUPTED / "logs" / "dem.log").read_text()
    assert "resuming from" in log and "checkpoints/restart." in log


def test_the_chain_writes_fields_prediction_metrics_and_figures(run):
    results = run["dir"] / "results"
    for sid in SCENES:
        scene = results / sid
        fields = xr.open_dataset(scene / "fields.nc")
        prediction = xr.open_dataset(scene / "prediction.nc")
        for ds in (fields, prediction):
            assert ds["f_L"].dims == ("time", "y")
            assert ds["y_com_L"].dims == ds["y_com_S"].dims == ("time",)
            for name in ("f_L", "y_com_L", "y_com_S", "time", "y"):
                assert {"units", "long_name"} <= set(ds[name].attrs)
            for name in ("y_com_L", "y_com_S", "time", "y"):
                assert np.isfinite(ds[name].values).all()
            assert yaml.safe_load(ds.attrs["scene"])["name"] == sid
        # f_L is defined (finite, within [0, 1]) wherever there are grains, NaN in empty bins
        filled = fields["phi"].values > 0.05
        assert np.isfinite(fields["f_L"].values[filled]).all() and filled[:, :4].all()
        assert np.isfinite(prediction["f_L"].values).all()
        assert fields.sizes["time"] == 21 and "phi" in fields and "u_x" in fields
        # the model ran on the DEM's output times, with the fitted closures
        np.testing.assert_allclose(prediction["time"].values, fields["time"].values)
        f_L = prediction["f_L"].values
        assert (f_L >= 0).all() and (f_L <= 1).all()
        fit = yaml.safe_load((scene / "fit.yaml").read_text())["parameters"]
        model = yaml.safe_load((scene / "model.yaml").read_text())
        assert model["segregation"]["alpha0"] == fit["segregation"]["alpha0"] > 0
        metrics = json.loads((scene / "metrics.json").read_text())
        for key in ("rms_y_com_L", "rms_y_com_S", "rms_f_L_bulk_overall"):
            assert math.isfinite(metrics[key]) and metrics[key] >= 0
        assert math.isfinite(metrics["steady_y_com_L"]["dem"])
        for stem in ("profiles", "com"):
            for ext in (".png", ".pdf"):
                assert (scene / "figures" / f"{stem}{ext}").stat().st_size > 1000
        logs = {p.stem for p in (scene / "logs").glob("*.log")}
        assert logs == set(PER_SCENE + HELDOUT)
    table = (results / "summary" / "summary.csv").read_text().splitlines()
    header = table[0].split(",")
    assert len(table) == 1 + len(SCENES)
    rows = [dict(zip(header, line.split(","))) for line in table[1:]]
    assert [r["name"] for r in rows] == list(SCENES)
    for r in rows:
        for key in ("dem_y_com_L_start", "dem_y_com_L_end", "rms_y_com_L", "fit.segregation.alpha0"):
            assert math.isfinite(float(r[key]))
        assert math.isfinite(float(r["heldout_rms_y_com_L"])) and math.isfinite(float(r["heldout_rms_y_com_S"]))
    assert [r["heldout_fitted_on"] for r in rows] == list(SCENES[::-1])
    assert (results / "summary" / "summary.png").stat().st_size > 1000


def test_each_scene_is_predicted_with_parameters_fitted_to_the_other_scene(run):
    results = run["dir"] / "results"
    for sid, other in zip(SCENES, SCENES[::-1]):
        heldout = yaml.safe_load((results / sid / "heldout" / "fit.yaml").read_text())
        assert heldout["fit"]["fields"] == [f"results/{other}/fields.nc"]
        # a joint fit over one other scene is that scene's own fit
        own = yaml.safe_load((results / other / "fit.yaml").read_text())
        assert math.isclose(heldout["parameters"]["segregation"]["alpha0"],
                            own["parameters"]["segregation"]["alpha0"], rel_tol=1e-6)
        model = yaml.safe_load((results / sid / "heldout" / "model.yaml").read_text())
        assert model["segregation"] == heldout["parameters"]["segregation"]
        # ... on this scene's own layer and times, compared with this scene's DEM
        fields = xr.open_dataset(results / sid / "fields.nc")
        prediction = xr.open_dataset(results / sid / "heldout" / "prediction.nc")
        assert yaml.safe_load(prediction.attrs["scene"])["name"] == sid
        np.testing.assert_allclose(prediction["time"].values, fields["time"].values)
        assert model["flow"]["height"] == yaml.safe_load((results / sid / "model.yaml").read_text())["flow"]["height"]
        metrics = json.loads((results / sid / "heldout" / "metrics.json").read_text())
        assert metrics["files"]["fields"] == f"results/{sid}/fields.nc"
        assert metrics["scene"]["name"] == sid and math.isfinite(metrics["rms_y_com_L"])
        for ext in (".png", ".pdf"):
            assert (results / sid / "heldout" / f"com{ext}").stat().st_size > 1000


def edited(run, tmp_path, **changes):
    """Write the test config with some sections replaced; return its path."""
    config = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())
    for dotted, value in changes.items():
        node = config
        *parents, last = dotted.split("__")
        for key in parents:
            node = node.setdefault(key, {})
        node[last] = value
    path = tmp_path / "edited.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


MODEL = {"calibrate": 2, "model_scene": 2, "solve": 2, "compare": 2, "figures": 2, **{r: 2 for r in HELDOUT}}
SUMMARY = {"summary_table": 1, "summary_figure": 1, "all": 1}


@pytest.mark.parametrize(
    "changes, rerun",
    [
        ({}, {}),
        ({"analysis__compare": {"level": 0.8}}, {"compare": 2, "heldout_compare": 2, **SUMMARY}),
        ({"scene__continuum": {"cells": 20}}, {"scene_file": 2, **MODEL, **SUMMARY}),
        ({"scene__reduce": {"bin_width": 1.5}},
         {"scene_file": 2, "reduce_settings": 2, "reduce": 2, **MODEL, **SUMMARY}),
        ({"scene__dem__run_time": 90.0},
         {"scene_file": 2, "dem_scene": 2, "dem": 2, "reduce": 2, **MODEL, **SUMMARY}),
    ],
    ids=["nothing", "compare", "continuum", "reduce", "dem"],
)
def test_a_changed_setting_reruns_only_the_stages_that_read_it(run, tmp_path, changes, rerun):
    config = edited(run, tmp_path, **changes)
    proc = snakemake(run["dir"], "-n", "--configfile", str(config), configfile=None)
    if not changes:
        assert "Nothing to be done" in proc.stdout + proc.stderr
    else:
        assert job_counts(proc.stdout) == rerun


def test_a_new_sweep_point_runs_its_own_chain_and_refits_the_held_out_ones(run, tmp_path):
    sweep = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())["sweep"]
    sweep[0]["initial"].append("snb")
    proc = snakemake(run["dir"], "-n", "--configfile", str(edited(run, tmp_path, sweep=sweep)),
                     configfile=None)
    # the two old scenes' held-out fits now include the new scene
    assert job_counts(proc.stdout) == {**{r: 1 for r in PER_SCENE}, **{r: 3 for r in HELDOUT},
                                       "summary_table": 1, "summary_figure": 1, "all": 1}


def test_with_keep_going_a_failing_scene_does_not_stop_the_others(run, tmp_path):
    work = tmp_path / "copy"
    shutil.copytree(run["dir"], work)
    broken, healthy = (work / "results" / sid for sid in SCENES)
    (broken / "prediction.nc").write_text("not a netCDF file\n")
    started = time.time()
    proc = snakemake(work, "--cores", "2", "--keep-going", "--forcerun", "figures", configfile="test.yaml",
                     check=False)
    assert proc.returncode != 0
    assert (healthy / "figures" / "com.png").stat().st_mtime > started
    # the failed job's log names the file it could not read; Snakemake reports the failure
    log = (broken / "logs" / "figures.log").read_text()
    assert str(broken / "prediction.nc") in log or "r2_fL0.5_lnb_th25/prediction.nc" in log
    assert "Error in rule figures" in proc.stdout + proc.stderr


def test_a_run_closed_before_its_run_time_is_named_with_the_command_that_continues_it(run, tmp_path):
    work = tmp_path / "copy"
    shutil.copytree(run["dir"], work)
    rundir = work / "results" / INTERRUPTED / "dem"
    # close the finished run at its first checkpoint, as when a long run is shipped part way
    scene = yaml.safe_load((work / "results" / INTERRUPTED / "dem.yaml").read_text())
    scene["dem"]["run_time"] = 25.0
    short = tmp_path / "short.yaml"
    short.write_text(yaml.safe_dump(scene))
    subprocess.run(["pysegregate", "dem", str(short), "-o", str(rundir)], check=True, capture_output=True, timeout=120)
    proc = snakemake(work, "-n", configfile="test.yaml")
    said = proc.stdout + proc.stderr
    forcerun = f"--forcerun results/{INTERRUPTED}/dem/metadata.json"
    assert f"results/{INTERRUPTED}/dem was closed at t = 25 of the 100 sqrt(d/g)" in said and forcerun in said
    assert "dem" not in job_counts(proc.stdout)
    assert "results/r2_fL0.5_mixed_th25/dem was closed" not in said
    # the command it names continues the run
    assert job_counts(snakemake(work, "-n", *forcerun.split(), configfile="test.yaml").stdout)["dem"] == 1
