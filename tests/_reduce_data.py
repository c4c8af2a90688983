"""Synthetic DEM output directories for the reduction tests (answers known exactly).

Grains sit on square lattices in horizontal layers of a BOX x BOX cell; heights are given above
the base top, which lies at LAMMPS z = BASE_TOP. The dump's box lower bound in z moves from frame
to frame, as a shrink-wrapped LAMMPS box does.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pysegregate.reduce import write_dump

BOX = 6.0  # lateral box size in d (x and y)
BASE_TOP = 2.0  # LAMMPS z of the base top
RATIO = 1.5  # large diameter in d
SCENE = {"mixture": {"size_ratio": RATIO, "f_large": 0.5}}
STRESS = [f"c_stress[{k}]" for k in range(1, 7)]


def layer(height, kinds, spacing=1.5, diameters=None):
    """One square-lattice layer centred at ``height``; ``kinds`` (atom types, 1 small, 2 large) per
    site or scalar; ``diameters`` maps the types to diameters (default 1 and RATIO)."""
    side = np.arange(0.5 * spacing, BOX, spacing)
    x, y = (a.ravel() for a in np.meshgrid(side, side))
    kinds = np.broadcast_to(np.asarray(kinds), x.shape).astype(int)
    diameters = diameters or {1: 1.0, 2: RATIO}
    return {"type": kinds, "radius": 0.5 * np.vectorize(diameters.get)(kinds).astype(float), "x": x, "y": y,
            "z": np.full(x.size, BASE_TOP + height)}


def frame(layers, vx=0.0, stress=None):
    """Dump columns of one frame.

    ``vx`` is a number or a function of the height above the base; ``stress(height, volume,
    mass, vx)`` returns the six LAMMPS stress/atom columns (stress times volume).
    """
    cols = {key: np.concatenate([np.asarray(lay[key]) for lay in layers]) for key in layers[0]}
    n = cols["z"].size
    height = cols["z"] - BASE_TOP
    velocity = vx(height) if callable(vx) else np.full(n, float(vx))
    out = {"id": np.arange(1, n + 1), "type": cols["type"], "radius": cols["radius"], "x": cols["x"],
           "y": cols["y"], "z": cols["z"], "vx": velocity, "vy": np.zeros(n), "vz": np.zeros(n)}
    if stress is not None:
        volume = 4.0 / 3.0 * np.pi * cols["radius"] ** 3
        parts = stress(height, volume, 6.0 / np.pi * volume, velocity)
        out.update({name: np.broadcast_to(part, (n,)) for name, part in zip(STRESS, parts)})
    return out


def write_run(folder, frames, steps=None, dt=0.01, tilt_step=0, files=1, layer_height=10.0, **meta):
    """Write ``frames`` (column dicts) as ``files`` dump files plus ``metadata.json``; return the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    steps = list(range(tilt_step, tilt_step + 100 * len(frames), 100)) if steps is None else steps
    names = []
    for k, chunk in enumerate(np.array_split(np.arange(len(frames)), files)):
        names.append(f"flow.{k}.dump")
        bounds = lambda i: [[0.0, BOX], [0.0, BOX], [BASE_TOP - 1.0 - 0.37 * i, 60.0 + i]]  # noqa: E731
        write_dump(folder / names[-1], ((steps[i], bounds(i), frames[i]) for i in chunk))
    types = frames[0]["type"]
    metadata = {"scene": SCENE, "dump_files": names, "dump_columns": list(frames[0]), "base_top": BASE_TOP,
                "tilt_step": tilt_step, "dt": dt, "diameters": {"1": 1.0, "2": RATIO},
                "counts": {str(t): int(np.sum(types == t)) for t in np.unique(types)},
                "layer_height": layer_height, "lammps_version": "synthetic", **meta}
    (folder / "metadata.json").write_text(json.dumps(metadata))
    return folder
