"""Real LAMMPS chute runs on tiny boxes: settling, flow, the lmp executable, interrupt and resume."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pysegregate.dem import run_dem
from pysegregate.dem.bed import species_counts
from pysegregate.dem.engine import lmp_executable, open_lammps
from pysegregate.io import write_yaml
from pysegregate.scene import load_scene

TINY = {
    "mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"},
    "flow": {"angle_deg": 25.0},
    "dem": {
        "box": {"x": 6.0, "y": 6.0},
        "layer_height": 6.0,
        "contact": {"kn": 1.0e4},
        "dt": 1.0e-3,
        "settle": {"max_time": 100.0, "ke_threshold": 1.0e-4},
        "run_time": 12.0,
        "dump_interval": 1.0,
        "checkpoint_interval": 4.0,
        "progress_interval": 4.0,
        "seed": 7,
    },
}


def tiny(**changes):
    """The tiny scene with some ``dem`` or ``mixture`` values changed."""
    scene = json.loads(json.dumps(TINY))
    for key, value in changes.items():
        section, name = key.split("__")
        scene[section][name] = value
    return scene


def read_dump(path):
    """Columns of one dump frame, and the atom count from its header."""
    lines = path.read_text().splitlines()
    n = int(lines[3])
    names = lines[8].split()[2:]
    data = np.loadtxt(lines[9:], ndmin=2)
    assert data.shape[0] == n
    return n, dict(zip(names, data.T))


#: The contact models whose runs must be reproducible by hand and across a resume.
MODELS = ["granular", "hooke_pairwise"]


def with_model(scene, model):
    """``scene`` with the contact model ``model``."""
    scene = json.loads(json.dumps(scene))
    scene["dem"]["contact"]["model"] = model
    return scene


@pytest.fixture(scope="module")
def model_runs(tmp_path_factory):
    """``get(model)``: the tiny scene run once per contact model (folder, metadata)."""
    runs = {}

    def get(model):
        if model not in runs:
            outdir = tmp_path_factory.mktemp("dem") / f"lnb-{model}"
            runs[model] = outdir, run_dem(with_model(TINY, model), outdir)
        return runs[model]

    return get


@pytest.fixture(scope="module")
def flow_run(tmp_path_factory):
    outdir = tmp_path_factory.mktemp("dem") / "lnb"
    return outdir, run_dem(TINY, outdir)


def test_metadata_follows_the_contract(flow_run):
    outdir, meta = flow_run
    assert meta == json.loads((outdir / "metadata.json").read_text())
    assert meta["dump_columns"] == ["id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"]
    assert meta["diameters"]["1"] == 1.0 and meta["diameters"]["2"] == 1.5
    assert meta["tilt_step"] == 0 and meta["dt"] == TINY["dem"]["dt"]
    steps = [int(name.split(".")[1]) for name in meta["dump_files"]]
    assert steps == list(range(0, 12001, 1000))
    assert meta["flow_start"]["method"] == "ramp"
    assert meta["lammps_version"] > 20240000
    n_flowing = meta["counts"]["1"] + meta["counts"]["2"]
    _, frame = read_dump(outdir / meta["dump_files"][0])
    assert len(frame["id"]) == n_flowing and (frame["type"] != 3).all()


def test_flow_outcome_is_the_recorded_velocity_history(flow_run):
    outdir, meta = flow_run
    outcome = meta["flow_outcome"]
    history = json.loads((outdir / outcome["history_file"]).read_text())
    assert history["step"] == [4000, 8000, 12000]  # one sample per progress report of the flow
    assert outcome["end_time"] == 12.0 and not outcome["ended_early"] and outcome["samples"] == 3
    # the sampled bulk velocity is the mass-weighted mean u_x of the dumped grains at that step
    _, frame = read_dump(outdir / "dumps" / "dump.0000012000.lammpstrj")
    mass = np.where(frame["type"] == 2, 1.5**3, 1.0)
    assert outcome["u_x_end"] == pytest.approx(np.sum(mass * frame["vx"]) / np.sum(mass), rel=1e-6)
    assert outcome["state"] in ("flowing", "accelerating")  # the 25 degree layer moves down the slope


def test_settled_lnb_bed_holds_the_requested_grains(flow_run):
    outdir, meta = flow_run
    n_small, n_large = species_counts(36.0, 6.0, 0.58, [1.0, 1.5], [0.5, 0.5])
    assert meta["counts"]["1"] == n_small and meta["counts"]["2"] == n_large
    assert meta["settle"]["ke_per_grain"] < TINY["dem"]["settle"]["ke_threshold"]
    # settled height close to the target (particle numbers assume phi = 0.58)
    assert meta["layer_height"] == pytest.approx(6.0, rel=0.15)


@pytest.mark.parametrize("initial", ["snb", "mixed"])
def test_settled_bed_has_the_requested_arrangement(tmp_path, initial):
    stress = initial == "snb"  # per-atom stress only where asked for
    scene = tiny(mixture__initial=initial, dem__run_time=0.01, dem__dump_interval=0.01, dem__stress=stress)
    meta = run_dem(scene, tmp_path)
    _, frame = read_dump(tmp_path / meta["dump_files"][0])
    stress_columns = [f"c_stress[{i}]" for i in range(1, 7)]
    assert meta["dump_columns"] == list(frame) == ["id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"] + (
        stress_columns if stress else []
    )
    if stress:
        # virial of a bed at rest: -sum(S_zz) over the grains = sum(m g (z - z_c)), z_c the mean height
        # of the grain-base contact mid-points (LAMMPS gives the base half of those), about base_top
        mass = frame["radius"] ** 3 * 8
        assert -frame["c_stress[3]"].sum() == pytest.approx((mass * (frame["z"] - meta["base_top"])).sum(), rel=0.1)
    z_large = frame["z"][frame["type"] == 2].mean()
    z_small = frame["z"][frame["type"] == 1].mean()
    if initial == "snb":
        assert z_large - z_small > 0.25 * meta["layer_height"]
    else:
        assert abs(z_large - z_small) < 0.1 * meta["layer_height"]
    assert meta["settle"]["ke_per_grain"] < TINY["dem"]["settle"]["ke_threshold"]


def test_lnb_has_large_grains_below_small_ones(flow_run):
    outdir, meta = flow_run
    _, frame = read_dump(outdir / meta["dump_files"][0])
    z_large = frame["z"][frame["type"] == 2]
    z_small = frame["z"][frame["type"] == 1]
    assert np.median(z_large) < np.quantile(z_small, 0.1)


def test_layer_flows_down_slope_and_base_stays_frozen(flow_run):
    outdir, meta = flow_run
    n0, first = read_dump(outdir / meta["dump_files"][0])
    n1, last = read_dump(outdir / meta["dump_files"][-1])
    assert n0 == n1  # no grain lost
    np.testing.assert_array_equal(last["id"], np.arange(1, n0 + 1))  # sorted by id
    # the start ramp gives a mean of about 0.6 sqrt(g d) (grains above the nominal surface get the
    # full 1.0); a jammed layer would stop within a few time units, a flowing one speeds up (by a
    # seed-dependent amount: over 12 seeds u_x at t = 2 is 0.42 +- 0.11 sqrt(g d), both models)
    assert first["vx"].mean() == pytest.approx(0.6, abs=0.15)
    speeds = [read_dump(outdir / name)[1]["vx"].mean() for name in meta["dump_files"][-5:]]
    assert min(speeds) > 1.3 * first["vx"].mean() and speeds[-1] > 1.6 * first["vx"].mean()
    assert abs(last["vy"].mean()) < 0.2 * last["vx"].mean()
    # base grains in the last checkpoint are where bed.data put them
    data = np.loadtxt((outdir / "bed.data").read_text().split("Atoms # sphere")[1].split("\n")[2:-1], ndmin=2)
    base = data[data[:, 1] == 3]
    lmp = open_lammps(None)
    try:
        lmp.command(f"read_restart {outdir / 'checkpoints' / 'restart.12000'}")
        ids = np.ctypeslib.as_array(lmp.gather_atoms("id", 0, 1))
        x = np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)
    finally:
        lmp.close()
    order = np.argsort(ids)
    np.testing.assert_array_equal(x[order][base[:, 0].astype(int) - 1], base[:, 4:7])


@pytest.mark.parametrize("model", MODELS)
def test_rendered_input_runs_identically_under_lmp(model_runs, model, tmp_path):
    outdir, meta = model_runs(model)
    for name in ("bed.data", "in.chute", "in.model", "in.flow"):
        shutil.copy(outdir / name, tmp_path / name)
    (tmp_path / "dumps").mkdir()
    (tmp_path / "checkpoints").mkdir()
    subprocess.run([lmp_executable(), "-in", "in.chute", "-log", "log.lmp"], cwd=tmp_path, check=True,
                   stdout=subprocess.DEVNULL)
    for name in (meta["dump_files"][1], meta["dump_files"][-1]):
        assert (tmp_path / name).read_text() == (outdir / name).read_text()


def run_until_first_checkpoint(scene, tmp_path):
    """Start ``pysegregate dem`` on ``scene`` in its own session; return once its first checkpoint
    (t = 4) is written: the scene file, the run folder and the running process."""
    scene_file, run_dir = tmp_path / "scene.json", tmp_path / "run"
    scene_file.write_text(json.dumps(scene))
    cmd = [sys.executable, "-m", "pysegregate.cli", "dem", str(scene_file), "-o", str(run_dir)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    checkpoint = run_dir / "checkpoints" / "restart.4000"
    deadline = time.monotonic() + 120
    while not checkpoint.is_file() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    return scene_file, run_dir, proc


@pytest.mark.parametrize("model", MODELS)
def test_interrupted_run_resumes_on_the_same_trajectory(model_runs, model, tmp_path):
    # on one MPI rank: on several, read_restart gives the ranks their atoms in another order than
    # the uninterrupted run holds them, and the round-off of the reordered force sums grows
    # (docs/dem.md, checkpoints; tests/test_slurm.py measures it on two ranks)
    outdir, meta = model_runs(model)
    scene_file, run_dir, proc = run_until_first_checkpoint(with_model(TINY, model), tmp_path)
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # (with the MPI ranks)
    proc.wait()
    assert not (run_dir / "metadata.json").exists(), "the run finished before it could be interrupted"
    resumed = run_dem(scene_file, run_dir)
    assert [s["script"] for s in resumed["timings"]["sessions"]] == ["in.resume"]
    assert resumed["dump_files"] == meta["dump_files"]
    assert resumed["flow_outcome"] == meta["flow_outcome"]  # the history continues across the resume
    # every checkpoint chunk starts with a full setup, in the uninterrupted run as after read_restart,
    # so the resumed trajectory is bit for bit the same (up to periodic images in x and y); granular
    # flow is chaotic, any inconsistency would have grown to O(1) d in 8000 steps
    box = TINY["dem"]["box"]
    for name in meta["dump_files"][5:]:
        _, a = read_dump(outdir / name)
        _, b = read_dump(run_dir / name)
        for axis, length in (("x", box["x"]), ("y", box["y"]), ("z", None)):
            delta = b[axis] - a[axis]
            if length is not None:
                delta -= length * np.round(delta / length)
            np.testing.assert_allclose(delta, 0.0, atol=1e-7)
        for axis in ("vx", "vy", "vz"):
            np.testing.assert_array_equal(b[axis], a[axis])


def _processes_naming(text: str) -> list[int]:
    """The pids whose command line contains ``text``."""
    pids = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # a process that has just ended
            continue
        if text in command:
            pids.append(int(entry.name))
    return pids


def test_a_terminated_run_stops_its_lammps_session_and_resumes(flow_run, tmp_path):
    _, meta = flow_run
    scene_file, run_dir, proc = run_until_first_checkpoint(TINY, tmp_path)
    worker = f"pysegregate.dem.worker {run_dir}"
    assert _processes_naming(worker), "no LAMMPS session process is running"
    proc.send_signal(signal.SIGTERM)  # to the command only, as kill or scancel of its job step would
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM
    deadline = time.monotonic() + 30
    while _processes_naming(worker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _processes_naming(worker), "the LAMMPS session outlived the terminated run"
    assert not (run_dir / "metadata.json").exists()
    resumed = run_dem(scene_file, run_dir)
    assert resumed["timings"]["sessions"][-1]["script"] == "in.resume"
    assert resumed["dump_files"] == meta["dump_files"]


def test_complete_run_is_not_repeated(flow_run):
    outdir, meta = flow_run
    started = time.perf_counter()
    assert run_dem(TINY, outdir) == meta
    assert time.perf_counter() - started < 5


def test_two_mpi_ranks_run_the_same_scene(tmp_path):
    meta = run_dem(tiny(dem__run_time=1.0, dem__dump_interval=1.0, dem__ranks=2), tmp_path)
    assert meta["timings"]["sessions"][0]["ranks"] == 2
    n_small, n_large = species_counts(36.0, 6.0, 0.58, [1.0, 1.5], [0.5, 0.5])
    assert meta["counts"]["1"] == n_small and meta["counts"]["2"] == n_large
    n, last = read_dump(tmp_path / meta["dump_files"][-1])
    assert n == n_small + n_large and last["vx"].mean() > 0
    assert "2 by 1 by 1" in (tmp_path / "log.chute.lammps").read_text() or "1 by 2 by 1" in (
        tmp_path / "log.chute.lammps"
    ).read_text()


def test_scene_of_another_run_in_the_folder_is_refused(flow_run):
    outdir, _ = flow_run
    with pytest.raises(Exception, match="different scene"):
        run_dem(tiny(dem__seed=8), outdir)


def test_unsettled_bed_is_an_error_naming_the_key(tmp_path):
    with pytest.raises(RuntimeError, match=r"dem\.settle\.max_time"):
        run_dem(tiny(dem__settle={"max_time": 2.0}), tmp_path)
    assert not (tmp_path / "metadata.json").exists()


def test_validated_scene_is_what_the_run_records(flow_run):
    _, meta = flow_run
    assert meta["scene"] == load_scene(TINY).to_dict()
    assert load_scene(meta["scene"]) == load_scene(TINY)


def test_raising_run_time_continues_the_same_trajectory(flow_run, tmp_path):
    outdir, meta = flow_run
    # a finished run of 10 sqrt(d/g): checkpoints at steps 4000, 8000 and its end, 10000
    short = run_dem(tiny(dem__run_time=10.0), tmp_path)
    assert short["dump_files"][-1] == "dumps/dump.0000010000.lammpstrj"
    longer = run_dem(TINY, tmp_path, replace=True)  # as the workflow runs it: run_time is no other scene
    # continued from 8000, where the 12 sqrt(d/g) run has a checkpoint too (it has none at 10000)
    assert [(s["script"], s["start_step"]) for s in longer["timings"]["sessions"]] == [("in.chute", 0), ("in.resume", 8000)]
    assert longer["dump_files"] == meta["dump_files"]
    for name in meta["dump_files"]:
        assert (tmp_path / name).read_bytes() == (outdir / name).read_bytes(), name
    assert longer["flow_outcome"] == meta["flow_outcome"]
    assert longer["scene"] == meta["scene"]


def test_replace_clears_the_run_of_another_scene(tmp_path):
    write_yaml(load_scene(tiny(dem__seed=8)).to_dict(), tmp_path / "scene.yaml")
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "restart.4000").write_text("of the other scene")
    meta = run_dem(tiny(dem__run_time=0.01, dem__dump_interval=0.01), tmp_path, replace=True)
    assert [s["script"] for s in meta["timings"]["sessions"]] == ["in.chute"]
    assert not (tmp_path / "checkpoints" / "restart.4000").exists()
    assert load_scene(tmp_path / "scene.yaml").dem.seed == 7
