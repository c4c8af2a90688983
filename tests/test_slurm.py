"""The workflow through a real SLURM: the tiny config (config/test.yaml) with ``--profile
profiles/slurm`` and the real snakemake-executor-plugin-slurm, on a single-node cluster the test
starts (tests/_slurm.py), against a local run of the same config.

The SLURM run is cancelled once (``scancel --signal=TERM --full`` on a DEM job after its first
checkpoint: SLURM records it FAILED; a plain ``scancel`` is recorded "CANCELLED by <uid>", a state
that snakemake-executor-plugin-slurm 2.8.0 does not recognise, so that it waits for the job
forever; docs/workflow.md); Snakemake retries the job (the profile's ``retries``) and the DEM
resumes from the checkpoint. The tests
check sacct's record of every job, the DEM's two MPI ranks, and that the outputs equal the local
run's: the DEM dumps byte for byte (both runs use 2 ranks, so the domain decomposition and hence
the floating-point sums are the same), fields, fits, predictions and metrics value for value. The
resumed run equals the uninterrupted one up to its checkpoint only: on several ranks the
trajectory after a resume is not the uninterrupted one bit for bit (on one rank it is,
tests/test_dem_run.py; docs/dem.md, checkpoints).
"""

from __future__ import annotations

import filecmp
import json
import os
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest
import xarray as xr
import yaml

from _slurm import ACCOUNT, PARTITION, LocalSlurm, missing
from test_workflow import ROOT, job_counts

pytestmark = pytest.mark.skipif(missing() is not None, reason=missing() or "")

SCENES = ("r2_fL0.5_lnb_th25", "r2_fL0.5_mixed_th25")
CANCELLED = SCENES[0]
RANKS = 2
#: What the test's copy of the profile asks of SLURM, per rule (the others: the profile's defaults).
DEM_RUNTIME = 20  # minutes


def profile_copy(folder: Path) -> Path:
    """profiles/slurm with its account and partition set to the test cluster's, and the DEM's
    ranks, the reduction's threads and the DEM's time limit fitted to its one two-core node."""
    profile = yaml.safe_load((ROOT / "profiles" / "slurm" / "config.yaml").read_text())
    profile["default-resources"].update(slurm_account=ACCOUNT, slurm_partition=PARTITION)
    profile["set-threads"]["reduce"] = RANKS
    profile["set-resources"]["dem"].update(tasks=RANKS, runtime=DEM_RUNTIME)
    profile["slurm-init-seconds-before-status-checks"] = 2  # (a test of seconds, not of hours)
    folder.mkdir(parents=True)
    (folder / "config.yaml").write_text(yaml.safe_dump(profile))
    return folder


def snakemake_cmd(workdir: Path, *args: str) -> list[str]:
    return ["snakemake", "-s", str(ROOT / "Snakefile"), "--directory", str(workdir),
            "--configfile", str(ROOT / "config" / "test.yaml"), *args]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    slurm = LocalSlurm(tmp_path_factory.mktemp("slurm")).start()
    yield slurm
    slurm.stop()


def job_of(cluster: LocalSlurm, rule: str, scene: str) -> str | None:
    """The SLURM job id of a queued or running job of ``rule`` for ``scene`` (by its comment)."""
    listed = cluster.run("squeue", "-h", "-o", "%i|%k", check=False).stdout.splitlines()
    return next((line.split("|")[0] for line in listed if line.endswith(f"|rule_{rule}_wildcards_{scene}")), None)


@pytest.fixture(scope="module")
def slurm_run(cluster, tmp_path_factory):
    """The SLURM run, with the DEM job of CANCELLED cancelled after its first checkpoint."""
    work = tmp_path_factory.mktemp("slurm-run")
    profile = profile_copy(tmp_path_factory.mktemp("profile") / "slurm")
    started = time.strftime("%Y-%m-%dT%H:%M:%S")
    proc = subprocess.Popen(snakemake_cmd(work, "--profile", str(profile)), env=cluster.env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    checkpoints = work / "results" / CANCELLED / "dem" / "checkpoints"
    cancelled = None
    try:
        deadline = time.monotonic() + 600
        while cancelled is None and proc.poll() is None and time.monotonic() < deadline:
            if checkpoints.is_dir() and any(checkpoints.glob("restart.*")):
                cancelled = job_of(cluster, "dem", CANCELLED)
                if cancelled:
                    cluster.run("scancel", "--signal=TERM", "--full", cancelled)
            time.sleep(0.2)
        out = proc.communicate(timeout=900)[0]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
    assert proc.returncode == 0, out
    assert cancelled is not None, f"no DEM job of {CANCELLED} was cancelled mid-run:\n{out}"
    fields = "JobIDRaw,JobName,Comment%200,State,Timelimit,ReqMem,ReqCPUS,ReqNodes,Account,Partition"
    records = cluster.run("sacct", "-X", "-P", "--noheader", f"--starttime={started}", f"--format={fields}").stdout
    jobs = [dict(zip(fields.replace("%200", "").split(","), line.split("|"))) for line in records.splitlines()]
    return {"dir": work, "jobs": jobs, "cancelled": cancelled, "output": out}


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The same config run locally, its DEM on the same number of ranks."""
    work = tmp_path_factory.mktemp("local-run")
    ranks = work / "ranks.yaml"
    ranks.write_text(yaml.safe_dump({"resources": {"dem_ranks": RANKS}}))
    done = subprocess.run(snakemake_cmd(work, "--cores", "2", "--configfile", str(ROOT / "config" / "test.yaml"), str(ranks)),
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    dry = subprocess.run(snakemake_cmd(work, "-n", "--forceall", "--cores", "1"), capture_output=True, text=True)
    return {"dir": work, "counts": job_counts(dry.stdout)}


def rule_of(job: dict) -> str:
    return job["Comment"].removeprefix("rule_").split("_wildcards_")[0]


def test_every_job_ran_as_a_slurm_job_with_what_its_rule_asked(slurm_run, local_run):
    jobs = slurm_run["jobs"]
    done = [j for j in jobs if j["State"] == "COMPLETED"]
    expected = {rule: n for rule, n in local_run["counts"].items() if rule != "all"}
    assert Counter(rule_of(j) for j in done) == expected
    profile = yaml.safe_load((ROOT / "profiles" / "slurm" / "config.yaml").read_text())
    default_minutes, mem_per_cpu = profile["default-resources"]["runtime"], profile["default-resources"]["mem_mb_per_cpu"]
    for job in done:
        rule = rule_of(job)
        cpus = {"dem": RANKS, "reduce": RANKS}.get(rule, 1)
        minutes = {"dem": DEM_RUNTIME, "reduce": profile["set-resources"]["reduce"]["runtime"]}.get(rule, default_minutes)
        assert job["ReqCPUS"] == str(cpus), job
        assert job["ReqMem"] == f"{mem_per_cpu * cpus}M", job
        assert job["Timelimit"] == f"{minutes // 60:02d}:{minutes % 60:02d}:00", job
        assert (job["Account"], job["Partition"], job["ReqNodes"]) == (ACCOUNT, PARTITION, "1"), job


def test_the_dem_ran_on_two_mpi_ranks_and_resumed_after_scancel(slurm_run):
    jobs = slurm_run["jobs"]
    cancelled = next(j for j in jobs if j["JobIDRaw"] == slurm_run["cancelled"])
    assert cancelled["State"] == "FAILED"
    retried = [j for j in jobs if j["Comment"] == cancelled["Comment"] and j["State"] == "COMPLETED"]
    assert len(retried) == 1 and int(retried[0]["JobIDRaw"]) > int(cancelled["JobIDRaw"])
    for scene in SCENES:
        run = slurm_run["dir"] / "results" / scene / "dem"
        assert f"on {RANKS} procs" in (run / "log.chute.lammps").read_text()
        sessions = json.loads((run / "sessions.json").read_text())
        assert all(s["ranks"] == RANKS for s in sessions)
        if scene == CANCELLED:  # the retry continued from a checkpoint of the cancelled job
            assert [s["script"] for s in sessions][-1] == "in.resume" and sessions[-1]["start_step"] > 0


def test_the_outputs_equal_a_local_run(slurm_run, local_run):
    # the scene whose DEM was not cancelled, and what is made from it alone (its held-out
    # prediction takes the parameters fitted to the other scene)
    scene = SCENES[1]
    a, b = slurm_run["dir"] / "results" / scene, local_run["dir"] / "results" / scene
    dumps = sorted(p.name for p in (b / "dem" / "dumps").iterdir())
    assert dumps and sorted(p.name for p in (a / "dem" / "dumps").iterdir()) == dumps
    match, mismatch, errors = filecmp.cmpfiles(a / "dem" / "dumps", b / "dem" / "dumps", dumps, shallow=False)
    assert not mismatch and not errors
    for name in ("fields.nc", "prediction.nc"):
        with xr.open_dataset(a / name) as x, xr.open_dataset(b / name) as y:
            xr.testing.assert_equal(x.load(), y.load())
    x, y = (yaml.safe_load((root / "fit.yaml").read_text()) for root in (a, b))
    assert x["parameters"] == y["parameters"] and x["fit"]["values"] == y["fit"]["values"]
    assert json.loads((a / "metrics.json").read_text()) == json.loads((b / "metrics.json").read_text())


def test_the_resumed_dem_repeats_the_uninterrupted_one_up_to_its_checkpoint(slurm_run, local_run):
    a, b = (run["dir"] / "results" / CANCELLED / "dem" for run in (slurm_run, local_run))
    resumed_at = json.loads((a / "sessions.json").read_text())[-1]["start_step"]
    dumps = sorted(p.name for p in (b / "dumps").iterdir())
    assert sorted(p.name for p in (a / "dumps").iterdir()) == dumps  # every frame, none twice
    before = [name for name in dumps if int(name.split(".")[1]) <= resumed_at]
    assert len(before) >= 2
    match, mismatch, errors = filecmp.cmpfiles(a / "dumps", b / "dumps", before, shallow=False)
    assert not mismatch and not errors
