"""Run, resume or continue the DEM of one scene in its run folder (:func:`run_dem`).

The folder's layout and what a rerun continues are in :mod:`.rundir`; the LAMMPS sessions in
:mod:`.launch`; the record written last, ``metadata.json``, in :mod:`.metadata`.
"""

from __future__ import annotations

import copy
import json
import logging
import time
from pathlib import Path

from pysegregate.dem import inputs
from pysegregate.dem.bed import build_bed
from pysegregate.dem.launch import launch
from pysegregate.dem.metadata import metadata, read_metadata, report_outcome
from pysegregate.dem.outcome import read_history, truncate_history
from pysegregate.dem.rundir import (METADATA, SCENE, SESSIONS, SETTLE, clear_stale_output, continue_or_replace,
                                    first_frame_kept, latest_checkpoint)
from pysegregate.io import read_yaml, write_json, write_yaml
from pysegregate.scene import Scene, SceneError, load_scene, merge, section_schema

__all__ = ["run_dem", "dem_preset", "apply_preset", "latest_checkpoint", "read_metadata"]

log = logging.getLogger("pysegregate.dem")


def dem_preset(name: str) -> dict:
    """The ``dem`` settings of a named preset (``x-presets`` in ``dem.schema.yaml``)."""
    presets = section_schema("dem")["x-presets"]
    if name not in presets:
        raise SceneError(f"unknown DEM preset {name!r} (allowed: {sorted(presets)})")
    return copy.deepcopy(presets[name])


def apply_preset(scene: dict, name: str) -> dict:
    """The dict form ``scene`` with the preset's ``dem`` settings below its own (scene values win)."""
    scene = copy.deepcopy(dict(scene))
    scene["dem"] = merge(dem_preset(name), scene.get("dem", {}))
    return scene


def _prepare(scene: Scene, outdir: Path) -> tuple[str, int]:
    """Write the inputs of a fresh run or of a resume; return the script and its start step."""
    checkpoint = latest_checkpoint(outdir, scene) if (outdir / SETTLE).is_file() else None
    if checkpoint is not None:
        log.info("resuming from %s", checkpoint)
        inputs.write_resume_input(scene, outdir, str(checkpoint.relative_to(outdir)))
        truncate_history(outdir, int(checkpoint.suffix[1:]))
        return "in.resume", int(checkpoint.suffix[1:])
    clear_stale_output(outdir)
    dem, mixture = scene.dem, scene.mixture
    bed = build_bed(dem.box.x, dem.box.y, inputs.dem_layer_height(scene), dem.fill_phi, mixture, dem.base_diameter,
                    dem.seed)
    inputs.write_inputs(scene, bed, outdir)
    (outdir / SETTLE).unlink(missing_ok=True)
    truncate_history(outdir, None)
    write_json([], outdir / SESSIONS)
    return "in.chute", 0


def _run_session(scene: Scene, outdir: Path, ranks: int) -> None:
    """Prepare and launch one session, and add it to sessions.json."""
    script, start_step = _prepare(scene, outdir)
    started = time.perf_counter()
    with first_frame_kept(outdir, start_step):
        launch(outdir, script, ranks)
    sessions = json.loads((outdir / SESSIONS).read_text())
    sessions.append({
        "script": script,
        "start_step": start_step,
        "end_step": (read_history(outdir)["step"] or [scene.dem.steps(scene.dem.run_time)])[-1],
        "wall_seconds": time.perf_counter() - started,
        "ranks": ranks,
    })
    write_json(sessions, outdir / SESSIONS)


def run_dem(scene, outdir: str | Path, *, preset: str | None = None, ranks: int | None = None,
            replace: bool = False) -> dict:
    """Run (or resume, continue, or find complete) the DEM of one scene in ``outdir``.

    A folder holding the run of the same scene with another ``dem.run_time`` (finished or not) is
    continued from its newest checkpoint on the new run's checkpoint grid: the trajectory is the
    one a run of the new length made in one go follows.

    Parameters
    ----------
    scene : path, mapping or Scene
        Scene YAML file, its dict form, or a scene.
    outdir : path
        Run folder (created).
    preset : str, optional
        Name of a ``dem`` preset (``x-presets`` of the DEM schema) under the scene's own settings
        (a file or a dict form only).
    ranks : int, optional
        MPI ranks; overrides ``dem.ranks``.
    replace : bool
        Clear ``outdir`` if it holds the run of a different scene (else refused).

    Returns
    -------
    dict
        The metadata written to ``outdir/metadata.json``.

    Raises
    ------
    SceneError
        Invalid scene (before LAMMPS starts), or a different scene already in ``outdir`` (without
        ``replace``).
    LammpsError
        LAMMPS stopped with an error (message and log path).
    """
    if preset is not None:
        if isinstance(scene, Scene):
            raise ValueError("a preset applies to a scene file or its dict form, not to a parsed Scene")
        raw = read_yaml(scene) if not isinstance(scene, dict) else scene
        scene = apply_preset(raw or {}, preset)
    scene = load_scene(scene, stages=("dem",))
    outdir = Path(outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    if (outdir / SCENE).is_file():
        continue_or_replace(load_scene(outdir / SCENE, stages=("dem",)), scene, outdir, replace)
    if (outdir / METADATA).is_file():
        log.info("%s: DEM run already complete", outdir)
        return read_metadata(outdir)
    write_yaml(scene.to_dict(), outdir / SCENE)
    handler = logging.FileHandler(outdir / "dem.log")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(handler)
    try:
        _run_session(scene, outdir, ranks or scene.dem.ranks)
        record = metadata(scene, outdir)
        write_json(record, outdir / METADATA)
        report_outcome(record["flow_outcome"])
        log.info("%s: DEM run complete (%d dump frames)", outdir, len(record["dump_files"]))
        return record
    finally:
        log.removeHandler(handler)
        handler.close()
