"""Synthetic DEM output directories for the reduction tests (answers known exactly)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pysegregate.reduce import write_dump

BOX = 6.0  # lateral box size in d (x and y)
BASE_TOP = 2.0  # LAMMPS z of the base top
SCENE = {"mixture": {"size_ratio": 1.5, "f_large": 0.5}}
STRESS = [f"c_stress[{k}]" for k in range(1, 7)]


def layer(z, diameter, spacing, kind):
    """Columns of one square-lattice layer of equal spheres centred at height ``z`` (above the base)."""
    side = np.arange(0.5 * spacing, BOX, spacing)
    x, y = (a.ravel() for a in np.meshgrid(side, side))
    n = x.size
    return {"type": np.full(n, kind), "radius": np.full(n, 0.5 * diameter), "x": x, "y": y,
            "z": np.full(n, BASE_TOP + z)}


def frame(layers, vx=None, vz=0.0, stress=None):
    """One frame from layer column dicts; ``vx`` may be a function of the height above the base."""
    cols = {key: np.concatenate([lay[key] for lay in layers]) for key in layers[0]}
    n = cols["z"].size
    height = cols["z"] - BASE_TOP
    out = {"id": np.arange(1, n + 1), "type": cols["type"], "radius": cols["radius"], "x": cols["x"],
           "y": cols["y"], "z": cols["z"], "vx": vx(height) if callable(vx) else np.full(n, vx or 0.0),
           "vy": np.zeros(n), "vz": np.full(n, vz)}
    if stress is not None:
        out.update({name: np.broadcast_to(stress(height)[k], (n,)) for k, name in enumerate(STRESS)})
    return out


def write_run(folder, frames, steps=None, dt=0.01, tilt_step=0, files=1, layer_height=10.0, zlo=None, **meta):
    """Write frames (column dicts) as ``files`` dump files plus ``metadata.json``; return the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    steps = list(range(tilt_step, tilt_step + 100 * len(frames), 100)) if steps is None else steps
    chunks = np.array_split(np.arange(len(frames)), files)
    names = []
    for k, chunk in enumerate(chunks):
        name = f"flow.{k}.dump"
        # a shrink-wrapped z: the box's lower bound moves from frame to frame
        write_dump(folder / name, ((steps[i], [[0, BOX], [0, BOX], [zlo if zlo is not None else -0.37 * i, 50.0]], frames[i]) for i in chunk))
        names.append(name)
    types = frames[0]["type"]
    metadata = {"scene": SCENE, "dump_files": names, "dump_columns": list(frames[0]), "base_top": BASE_TOP,
                "tilt_step": tilt_step, "dt": dt, "diameters": {"1": 1.0, "2": 1.5},
                "counts": {"1": int(np.sum(types == 1)), "2": int(np.sum(types == 2))},
                "layer_height": layer_height, "lammps_version": "synthetic", **meta}
    (folder / "metadata.json").write_text(json.dumps(metadata))
    return folder
