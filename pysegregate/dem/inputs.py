"""From a scene to the LAMMPS input files of a run folder.

The templates in ``lammps_inputs/`` (package ``pysegregate.lammps_inputs``) are plain LAMMPS input
with named placeholders ``{{ name }}``; :func:`render` fills them and refuses a missing or an unused
value. :func:`settings` turns a validated scene into those values (times become step counts), so
the numbers a run uses are visible in the rendered files ``in.chute``, ``in.model``, ``in.flow``
(and ``in.resume`` when a run is continued).
"""

from __future__ import annotations

import math
import re
from importlib import resources
from pathlib import Path

from pysegregate.dem.bed import Bed, base_type
from pysegregate.dem.contact import pair_commands, pair_style_after_restart
from pysegregate.dem.datafile import write_data
from pysegregate.io import atomic_path

__all__ = [
    "render",
    "settings",
    "model_values",
    "flow_values",
    "write_inputs",
    "write_resume_input",
    "dem_layer_height",
    "DUMP_DIR",
    "CHECKPOINT_DIR",
    "DATA_FILE",
    "BASE_COLUMNS",
    "STRESS_COLUMNS",
]

_PLACEHOLDER = re.compile(r"\{\{\s*(\w+)\s*\}\}")
DUMP_DIR = "dumps"
CHECKPOINT_DIR = "checkpoints"
DATA_FILE = "bed.data"
BASE_COLUMNS = ["id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"]
STRESS_COLUMNS = [f"c_stress[{i}]" for i in range(1, 7)]
#: Neighbour skin in d.
SKIN = 0.2


def render(template: str, values: dict) -> str:
    """Fill the placeholders of the template file ``template`` (a name in ``lammps_inputs/``).

    Raises
    ------
    KeyError
        If a placeholder has no value or a value has no placeholder.
    """
    text = resources.files("pysegregate.lammps_inputs").joinpath(template).read_text()
    names = set(_PLACEHOLDER.findall(text))
    missing, unused = names - set(values), set(values) - names
    if missing or unused:
        raise KeyError(f"template {template}: missing values {sorted(missing)}, unused values {sorted(unused)}")
    return _PLACEHOLDER.sub(lambda m: str(values[m.group(1)]), text)


def dem_layer_height(scene) -> float:
    """Target layer height of the DEM bed: ``dem.layer_height`` or, if null, ``flow.height``."""
    height = scene.dem.layer_height
    return float(scene.flow.height if height is None else height)


def _start(scene, base_top: float) -> tuple[str, str]:
    start = scene.dem.start
    if start.method == "rest":
        return "gravity tilted on the bed at rest", "# (no velocity added)"
    u, h = start.surface_velocity, dem_layer_height(scene)
    return (
        f"u_x += {u:g} (z - {base_top:g}) / {h:g}, capped at {u:g} above the nominal surface",
        f"velocity        flowing ramp vx 0.0 {u:.10g} z {base_top:.10g} {base_top + h:.10g} sum yes units box",
    )


def _common(scene) -> dict:
    return {"angle_deg": f"{scene.flow.angle_deg:.10g}", "model_file": "in.model", "flow_file": "in.flow"}


def _pair_commands(scene) -> tuple[str, str]:
    return pair_commands(scene.dem.contact, scene.mixture)


def _types(scene) -> dict:
    """The atom types of the species (``flowing_types``) and of the base, and their legend."""
    names = scene.mixture.names
    base = base_type(len(names))
    legend = ", ".join(f"{k} {name}" for k, name in enumerate(names, start=1))
    return {"flowing_types": " ".join(str(k) for k in range(1, len(names) + 1)), "base_type": base, "type_legend": f"{legend}, {base} base"}


def model_values(scene) -> dict:
    """Values of ``model.in``: the pair coefficients and the integration of ``scene``.

    The ``pair_style`` command precedes ``model.in`` in ``chute.in`` and ``resume.in``.
    """
    return {
        "contact_model": scene.dem.contact.model,
        "pair_coeff": _pair_commands(scene)[1],
        "base_type": _types(scene)["base_type"],
        "skin": SKIN,
        "dt": f"{scene.dem.dt:.10g}",
    }


def flow_values(scene) -> dict:
    """Values of ``flow.in``: dumps, checkpoints and the run length of ``scene``."""
    dem = scene.dem
    return {
        "stress_compute": "compute         stress flowing stress/atom NULL" if dem.stress else "# per-atom stress not requested",
        "dump_steps": dem.steps(dem.dump_interval),
        "dump_pattern": f"{DUMP_DIR}/dump.*.lammpstrj",
        "dump_columns": " ".join(BASE_COLUMNS + (STRESS_COLUMNS if dem.stress else [])),
        "checkpoint_steps": dem.steps(dem.checkpoint_interval),
        "checkpoint_pattern": f"{CHECKPOINT_DIR}/restart.*",
        "thermo_steps": dem.steps(dem.progress_interval),
        "flow_steps": dem.steps(dem.run_time),
    }


def settings(scene, bed: Bed) -> dict[str, dict]:
    """Template values for every input file of a run, keyed by template name.

    Parameters
    ----------
    scene : Scene
        A validated scene.
    bed : Bed
        The grains (for the base top and the height of the loose fill).
    """
    dem = scene.dem
    description, command = _start(scene, bed.base_top)
    # settling cannot be complete before the top of the loose fill has landed (twice the free fall)
    min_settle = 2 * math.sqrt(2 * (bed.box[5] - bed.base_top))
    return {
        "model.in": model_values(scene),
        "chute.in": {
            **_common(scene),
            **_types(scene),
            "pair_style": _pair_commands(scene)[0],
            "data_file": DATA_FILE,
            "settle_ke": f"{dem.settle.ke_threshold:.10g}",
            "settle_min_steps": dem.steps(min_settle),
            "settle_check_steps": dem.steps(dem.settle.check_interval),
            "settle_max_steps": dem.steps(dem.settle.max_time),
            "settled_restart": "settled.restart",
            "thermo_steps": dem.steps(dem.progress_interval),
            "start_method": dem.start.method,
            "start_description": description,
            "start_command": command,
        },
        "flow.in": flow_values(scene),
    }


def _write(text: str, path: Path) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_inputs(scene, bed: Bed, outdir: str | Path) -> dict[str, dict]:
    """Write ``in.chute``, ``in.model``, ``in.flow`` and the data file of ``bed`` into ``outdir``.

    Also creates the dump and checkpoint folders (LAMMPS does not). Returns the template values.
    """
    outdir = Path(outdir)
    values = settings(scene, bed)
    for sub in (DUMP_DIR, CHECKPOINT_DIR):
        (outdir / sub).mkdir(parents=True, exist_ok=True)
    write_data(bed, outdir / DATA_FILE)
    for template in ("chute.in", "model.in", "flow.in"):
        _write(render(template, values[template]), outdir / f"in.{template[:-3]}")
    return values


def write_resume_input(scene, outdir: str | Path, restart: str) -> Path:
    """Write ``in.resume`` continuing from the checkpoint ``restart`` (relative to ``outdir``).

    ``in.flow`` is written again too: its run length follows ``dem.run_time``, which a continued
    run may have changed.
    """
    values = dict(
        _common(scene), restart_file=restart,
        pair_style=pair_style_after_restart(scene.dem.contact, scene.mixture),
    )
    _write(render("flow.in", flow_values(scene)), Path(outdir) / "in.flow")
    path = Path(outdir) / "in.resume"
    _write(render("resume.in", values), path)
    return path
