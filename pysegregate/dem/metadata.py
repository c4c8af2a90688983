"""``metadata.json`` of a finished run: the contract the reduction reads, and the run's record.

Besides the contract keys (``scene``, ``dump_files``, ``base_top``, ``tilt_step``, ``dt``,
``layer_height``) it holds ``flow_outcome``: whether the layer was ``flowing``, ``stopped`` or
``accelerating`` (criteria and thresholds in :mod:`pysegregate.dem.outcome`, settings
``dem.outcome``), the mean bulk velocity over each quarter of the run, and whether the run ended
early because the layer stopped (``dem.outcome.end_when_stopped``); the species of each atom type, their diameters, densities and actual volume fractions; the
contact of every pair;
the LAMMPS version and the timings of its sessions.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from pysegregate.dem import inputs
from pysegregate.dem.bed import base_type
from pysegregate.dem.contact import pair_damping
from pysegregate.dem.engine import open_lammps
from pysegregate.dem.outcome import read_history, summary
from pysegregate.dem.rundir import METADATA, SESSIONS, SETTLE, dump_step
from pysegregate.scene import Scene

__all__ = ["metadata", "read_metadata", "report_outcome"]

log = logging.getLogger("pysegregate.dem")


def _contact_record(scene: Scene) -> dict:
    """The scene's contact settings with the effective mass, gamma_n and restitution of every pair."""
    pairs = pair_damping(scene.dem.contact, scene.mixture)
    return {
        **scene.dem.contact.to_dict(),
        "restitution_per_pair": {pair: p["restitution"] for pair, p in pairs.items()},
        "gamma_n_per_pair": {pair: p["gamma_n"] for pair, p in pairs.items()},
        "m_eff_per_pair": {pair: p["m_eff"] for pair, p in pairs.items()},
    }


def metadata(scene: Scene, outdir: Path) -> dict:
    """The metadata of the finished run of ``scene`` in ``outdir``."""
    dem = scene.dem
    settle = json.loads((outdir / SETTLE).read_text())
    flow_steps = dem.steps(dem.run_time)
    outcome = summary(read_history(outdir), dem.outcome, dem.run_time)
    dumps = sorted(
        (p for p in (outdir / inputs.DUMP_DIR).glob("dump.*.lammpstrj") if dump_step(p) <= flow_steps),
        key=dump_step,
    )
    sessions = json.loads((outdir / SESSIONS).read_text())
    lmp = open_lammps(None)
    version = lmp.version()
    lmp.close()
    mixture = scene.mixture
    counts = [settle["counts"][str(k)] for k in range(1, len(mixture.species) + 1)]
    n_flowing = sum(counts)
    volumes = [n * s.diameter**3 for n, s in zip(counts, mixture.species)]
    wall = sum(s["wall_seconds"] for s in sessions)
    settled_here = any(s["script"] == "in.chute" for s in sessions)
    total_steps = settle["settle_steps"] * settled_here + sum(s["end_step"] - s["start_step"] for s in sessions)
    return {
        "scene": scene.to_dict(),
        "dump_files": [str(p.relative_to(outdir)) for p in dumps],
        "dump_columns": inputs.BASE_COLUMNS + (inputs.STRESS_COLUMNS if dem.stress else []),
        "base_top": settle["base_top"],
        "tilt_step": 0,
        "dt": dem.dt,
        "species": {str(k): s.name for k, s in enumerate(mixture.species, start=1)},
        "diameters": {**{str(k): s.diameter for k, s in enumerate(mixture.species, start=1)},
                      str(base_type(len(counts))): dem.base_diameter},
        "densities": {str(k): s.density for k, s in enumerate(mixture.species, start=1)},
        "counts": settle["counts"],
        "fractions_actual": {s.name: v / sum(volumes) for s, v in zip(mixture.species, volumes)},
        **({"f_large_actual": volumes[mixture.index(mixture.large.name)] / sum(volumes)} if mixture.is_binary else {}),
        "layer_height": settle["layer_height"],
        "layer_height_target": inputs.dem_layer_height(scene),
        "settle": settle,
        "flow_start": dem.start.to_dict(),
        "contact": _contact_record(scene),
        "flow_outcome": outcome,
        "lammps_version": version,
        "timings": {
            "sessions": sessions,
            "wall_seconds": wall,
            "settle_steps": settle["settle_steps"],
            "atom_steps_per_second": n_flowing * total_steps / wall,
        },
    }


def report_outcome(outcome: dict) -> None:
    """Log the flow outcome of a finished run: INFO when flowing, WARNING otherwise."""
    state = outcome["state"]
    quarters = ", ".join(f"{q['u_x']:.3g}" if q["u_x"] is not None else "-" for q in outcome.get("u_x_quarters", []))
    text = f"flow outcome: {state} (mean bulk u_x per quarter of the run: {quarters} sqrt(g d))"
    if state == "flowing":
        log.info(text)
    elif state == "undetermined":
        log.warning("%s: the run is too short to classify (pysegregate.dem.outcome)", text)
    else:
        early = f", run ended early at t = {outcome['end_time']:.6g}" if outcome.get("ended_early") else ""
        log.warning("%s%s: the layer is not in steady flow at this angle", text, early)


def read_metadata(outdir: str | Path) -> dict:
    """The ``metadata.json`` of a finished run folder."""
    path = Path(outdir) / METADATA
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist (the DEM run is not complete)")
    return json.loads(path.read_text())
