"""The run folder of one DEM scene: its files, checkpoints, and what a rerun continues.

Layout of a run folder (``pysegregate dem scene.yaml -o results/<scene-id>/dem/``):

=====================  ==========================================================================
``scene.yaml``         the complete scene of the run (another scene in the same folder is refused)
``bed.data``           the rough base and the loose fill (LAMMPS data file)
``in.chute``           rendered input: settle, tilt, flow (``lmp -in in.chute`` runs it by hand)
``in.model``           contact model and integration (re-issued after every ``read_restart``)
``in.flow``            dumps, checkpoints, the flow run
``in.resume``          rendered when a run is continued from a checkpoint
``settled.restart``    the bed at the end of settling
``settle.json``        settling result, particle numbers, base top, settled layer height
``sessions.json``      the LAMMPS sessions of the run (steps, wall time, ranks)
``checkpoints/``       ``restart.<step>`` every ``dem.checkpoint_interval``
``dumps/``             ``dump.<step>.lammpstrj``, one frame per file, flowing grains sorted by id
``log.*.lammps``       LAMMPS logs; ``dem.log`` the progress log
``flow_history.json``  bulk velocity and kinetic energy at every progress report of the flow
``metadata.json``      written last, when the run is complete (the reduction stage reads it)
=====================  ==========================================================================

Running the same command again resumes from the newest readable checkpoint; settling, which
precedes the first checkpoint, is redone from the start if it was interrupted. Raising (or
lowering) ``dem.run_time`` of a finished or interrupted run continues it the same way.
A run closed at an earlier time than its scene's (``closed_early``) is complete to a workflow that
only looks for ``metadata.json``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import os
import shutil
from pathlib import Path
from typing import Iterator

from pysegregate.dem import inputs
from pysegregate.dem.engine import open_lammps
from pysegregate.scene import Scene, SceneError

__all__ = ["METADATA", "SETTLE", "SESSIONS", "ERROR", "SCENE", "latest_checkpoint", "dump_step",
           "first_frame_kept", "continue_or_replace", "clear_stale_output", "closed_early"]

log = logging.getLogger("pysegregate.dem")

METADATA = "metadata.json"
SETTLE = "settle.json"
SESSIONS = "sessions.json"
ERROR = "error.json"
SCENE = "scene.yaml"


def _checkpoint_step(path: Path) -> int | None:
    """Time step stored in a restart file, or None if LAMMPS cannot read it."""
    lmp = open_lammps(None)
    try:
        lmp.command(f"read_restart {path}")
        return int(lmp.get_thermo("step"))
    except Exception:  # the lammps module raises plain Exception
        return None
    finally:
        lmp.close()


def latest_checkpoint(outdir: str | Path, scene: Scene | None = None) -> Path | None:
    """Newest readable checkpoint of a run folder (unreadable newer ones are deleted).

    With ``scene``, only a checkpoint the uninterrupted run of ``scene`` writes too: at a multiple
    of ``dem.checkpoint_interval`` up to ``dem.run_time``, or at its end. (The last checkpoint of a
    shorter run, between two multiples, is not one: the longer run has no setup there.)
    """
    found = sorted(
        Path(outdir, inputs.CHECKPOINT_DIR).glob("restart.*"), key=lambda p: int(p.suffix[1:]), reverse=True
    )
    if scene is not None:
        dem = scene.dem
        every, end = dem.steps(dem.checkpoint_interval), dem.steps(dem.run_time)
        found = [p for p in found if int(p.suffix[1:]) == end or (int(p.suffix[1:]) < end and int(p.suffix[1:]) % every == 0)]
    for path in found:
        if _checkpoint_step(path) == int(path.suffix[1:]):
            return path
        log.warning("checkpoint %s is unreadable (interrupted while written?); removing it", path)
        path.unlink()
    return None


def dump_step(path: Path) -> int:
    """The time step of a dump file ``dump.<step>.lammpstrj``."""
    return int(path.name.split(".")[1])


@contextlib.contextmanager
def first_frame_kept(outdir: Path, step: int) -> Iterator[None]:
    """Keep the dump frame of ``step``, where a resumed session starts, as it is.

    A resumed session writes that frame again at its setup, after wrapping the grains back into the
    periodic box; the frame written first (unwrapped, as in a run made in one go) is put back, so
    the folder of a resumed run holds byte for byte the frames of an uninterrupted one.
    """
    frame = outdir / inputs.DUMP_DIR / f"dump.{step:010d}.lammpstrj"
    kept = frame.with_name(frame.name + ".kept")
    if step > 0 and frame.is_file():
        os.replace(frame, kept)
    try:
        yield
    finally:
        if kept.is_file():
            os.replace(kept, frame)


def _without_run_time(scene: Scene) -> Scene:
    return scene.replace(dem=dataclasses.replace(scene.dem, run_time=0.0))


def continue_or_replace(previous: Scene, scene: Scene, outdir: Path, replace: bool) -> None:
    """Check the scene already in ``outdir`` against ``scene`` before running ``scene`` there.

    A different ``dem.run_time`` alone continues the run (its metadata.json is removed); any other
    difference is refused, or with ``replace`` clears the folder.
    """
    if _without_run_time(previous) != _without_run_time(scene):
        if not replace:
            raise SceneError(f"{outdir} holds the DEM run of a different scene ({outdir / SCENE}); use another folder")
        log.info("%s holds the DEM run of a different scene: clearing it", outdir)
        for path in outdir.iterdir():
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    elif previous.dem.run_time != scene.dem.run_time:
        log.info("dem.run_time changed from %g to %g: continuing from the newest checkpoint",
                 previous.dem.run_time, scene.dem.run_time)
        (outdir / METADATA).unlink(missing_ok=True)


def clear_stale_output(outdir: Path) -> None:
    """Remove the dumps and checkpoints of an earlier, abandoned start of the run."""
    for stale in [*(outdir / inputs.DUMP_DIR).glob("dump.*"), *(outdir / inputs.CHECKPOINT_DIR).glob("restart.*")]:
        stale.unlink()


def closed_early(outdir: str | Path, run_time: float) -> float | None:
    """The run time a finished run in ``outdir`` was closed at, when shorter than ``run_time``.

    ``None`` when the folder holds no finished run, one that records no scene, or one made for
    ``run_time`` or longer (a run its flow outcome ended early, such as a jammed bed, keeps its
    scene's run_time and is not one).
    """
    path = Path(outdir, METADATA)
    if not path.is_file():
        return None
    closed = json.loads(path.read_text()).get("scene", {}).get("dem", {}).get("run_time")
    return float(closed) if closed is not None and closed < run_time else None
