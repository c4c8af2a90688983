"""LAMMPS sessions of a run: one process per session, serial or under MPI, and the settling check.

:func:`launch` starts ``python -m pysegregate.dem.worker OUTDIR SCRIPT`` (under ``mpiexec -n ranks``
when ``ranks`` > 1) and logs its records here; each rank of it calls :func:`run_session`.
"""

from __future__ import annotations

import contextlib
import json
import logging
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from pysegregate.dem.bed import base_type
from pysegregate.dem.driver import execute, working_directory
from pysegregate.dem.engine import LammpsError, mpiexec, open_lammps, world_rank
from pysegregate.dem.outcome import FlowMonitor
from pysegregate.dem.rundir import ERROR, SCENE, SETTLE
from pysegregate.io import write_json
from pysegregate.scene import Scene, load_scene

__all__ = ["run_session", "launch"]

log = logging.getLogger("pysegregate.dem")


def _settle_hook(scene: Scene, outdir: Path):
    """``on_run`` callback: after the settling run, check it and record the bed in settle.json."""

    def hook(lmp, command: str) -> None:
        if "upto" in command:
            return
        step = int(lmp.get_thermo("step"))
        ke = float(lmp.extract_variable("ke_per"))
        types = np.ctypeslib.as_array(lmp.gather_atoms("type", 0, 1))
        z = np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)[:, 2]
        radius = np.ctypeslib.as_array(lmp.gather_atoms("radius", 1, 1))
        settle = scene.dem.settle
        if not lmp.extract_variable("settled"):
            raise RuntimeError(
                f"the bed did not settle within dem.settle.max_time = {settle.max_time} sqrt(d/g): "
                f"kinetic energy per grain {ke:.3g} > dem.settle.ke_threshold = {settle.ke_threshold} m g d"
            )
        base = base_type(len(scene.mixture.species))
        flowing = types != base
        base_top = float(np.max(z[~flowing] + radius[~flowing]))
        volume = radius[flowing] ** 3
        mean_height = float(np.sum(volume * z[flowing]) / np.sum(volume)) - base_top
        record = {
            "settled": True,
            "settle_steps": step,
            "settle_time": step * scene.dem.dt,
            "ke_per_grain": ke,
            "counts": {str(t): int(np.sum(types == t)) for t in range(1, base + 1)},
            "base_top": base_top,
            "layer_height": 2 * mean_height,
            "layer_height_definition": "twice the volume-weighted mean height of the grain centres above base_top",
        }
        if world_rank() == 0:
            write_json(record, outdir / SETTLE)

    return hook


def run_session(outdir: Path, script: str) -> None:
    """Execute ``script`` in ``outdir`` on this process (one rank of an MPI job, or serial)."""
    scene = load_scene(outdir / SCENE, stages=("dem",))
    dem, rank = scene.dem, world_rank()
    log_name = f"log.{Path(script).suffix[1:]}.lammps"
    with working_directory(outdir):
        lmp = open_lammps(log_name)
        try:
            execute(
                lmp,
                script,
                dem.steps(dem.progress_interval),
                dem.dt,
                log_path=outdir / log_name,
                on_run=_settle_hook(scene, outdir),
                report=rank == 0,
                on_progress=FlowMonitor(outdir, dem.dt, dem.outcome, write=rank == 0),
            )
        finally:
            lmp.close()


_RELAYED = re.compile(r"^(DEBUG|INFO|WARNING|ERROR|CRITICAL) ([\w.]+): (.*)$")


def _relay(line: str) -> None:
    """Log a log line of a session process here (``LEVEL logger: message``); print anything else."""
    match = _RELAYED.match(line.rstrip("\n"))
    if match is None:
        sys.stderr.write(line)
        return
    level, name, message = match.groups()
    logging.getLogger(name).log(logging.getLevelName(level), "%s", message)


@contextlib.contextmanager
def _passing_on_termination(proc: subprocess.Popen):
    """While the session runs, a SIGTERM to this process (``kill``, ``scancel``, snakemake stopping a
    job) terminates the session process too, then exits with status 143 as the signal would: no
    orphaned LAMMPS keeps writing into the run folder (the next run resumes from a checkpoint)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        proc.terminate()
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def launch(outdir: Path, script: str, ranks: int) -> None:
    """Run one session in a fresh process: ``python -m pysegregate.dem.worker``, under
    ``mpiexec -n ranks`` when ``ranks`` > 1; its log records are logged here.

    A fresh process, not this one, because ``gran/hooke/history`` keeps the contact history of
    each pair style instance in a fix named after the number of pair styles the process has
    created so far, and a restart file restores the history only into a fix of the same name: every
    session then counts from zero, as ``lmp -in`` does, and a resumed run finds its history.
    """
    (outdir / ERROR).unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "pysegregate.dem.worker", str(outdir), script]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
    with subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True) as proc, _passing_on_termination(proc):
        for line in proc.stderr:
            _relay(line)
    if proc.returncode != 0:
        error = outdir / ERROR
        if error.is_file():
            info = json.loads(error.read_text())
            raise (LammpsError(info["message"], info.get("log")) if info["kind"] == "lammps" else RuntimeError(info["message"]))
        raise RuntimeError(f"DEM session {' '.join(cmd)} failed with exit status {proc.returncode}")
