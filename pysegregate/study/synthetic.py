"""Synthetic DEM output directories drawn from a known f_L(y, t): data with an exact answer.

Grains of the two species are placed so that, in every frame, the probability density of a
large (small) grain's centre height is proportional to f_L(y, t) (1 - f_L(y, t)) of a given field,
with uniform lateral positions. Each grain keeps a quantile u in [0, 1] that performs a reflected
random walk of step ``persistence`` per frame (its stationary law is uniform, so every frame has
the exact marginal law); its height is the frame's inverse CDF at u. So successive frames are
correlated, as in a DEM run, with a correlation time of about 1 / persistence^2 frames.

The directory follows the DEM output contract (``metadata.json``, dump files) and is reduced by
:func:`pysegregate.reduce.reduce_run` like a LAMMPS run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from pysegregate.scene import scene_from_text
from pysegregate.io import atomic_path
from pysegregate.reduce import write_dump

__all__ = ["grain_counts", "write_synthetic_run"]

BASE_TOP = 1.0  # LAMMPS z of the base top


def grain_counts(area: float, height: float, phi: float, ratio: float, f_large: float) -> tuple[int, int]:
    """Numbers of small and large grains filling ``area x height`` at solids fraction ``phi``."""
    volume = phi * area * height
    v_small, v_large = np.pi / 6.0, np.pi / 6.0 * ratio**3
    return max(1, round((1 - f_large) * volume / v_small)), max(1, round(f_large * volume / v_large))


def _inverse_cdf(density: np.ndarray, edges: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Heights at quantiles ``u`` of the piecewise-constant ``density`` on cells ``edges``."""
    mass = np.clip(density, 0.0, None) * np.diff(edges)
    cdf = np.r_[0.0, np.cumsum(mass)]
    return np.interp(u * cdf[-1], cdf, edges)


def _reflect(u: np.ndarray) -> np.ndarray:
    """Fold values onto [0, 1] by reflection at both ends."""
    u = np.mod(u, 2.0)
    return np.where(u > 1.0, 2.0 - u, u)


def write_synthetic_run(field: xr.Dataset, folder: str | Path, box: float, frame_times: np.ndarray, seed: int,
                        persistence: float = 0.05, dt: float = 1e-3) -> Path:
    """Write a synthetic DEM output directory whose grains follow ``field``'s f_L(y, t).

    Parameters
    ----------
    field : xarray.Dataset
        ``f_L(time, y)`` on cells of equal width from 0 to H (a continuum prediction), with the
        ``scene`` attribute (size ratio, composition, height and phi are read from it).
    folder : path
        Output directory (created; ``metadata.json`` is written last, atomically).
    box : float
        Lateral size of the square periodic box in d.
    frame_times : array
        Times of the dump frames (within the field's times).
    seed : int
        Seed of the grain positions.
    persistence : float
        Random-walk step of the grain quantiles per frame (1 = nearly independent frames).
    dt : float
        Nominal time step (frame steps are ``time / dt``).
    """
    scene = scene_from_text(field.attrs["scene"])
    ratio, f_large = scene.mixture.size_ratio, scene.mixture.f_large
    height, phi = scene.flow.height, scene.flow.phi
    n_small, n_large = grain_counts(box * box, height, phi, ratio, f_large)
    rng = np.random.default_rng(seed)
    n = n_small + n_large
    kinds = np.r_[np.ones(n_small, int), np.full(n_large, 2)]
    large = kinds == 2
    dy = float(field.y[1] - field.y[0])
    edges = np.r_[field.y.values - 0.5 * dy, field.y.values[-1] + 0.5 * dy]
    u = rng.random(n)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)

    def frames():
        nonlocal u
        for t in frame_times:
            f = field.f_L.interp(time=t).values
            z = np.empty(n)
            z[large] = _inverse_cdf(f, edges, u[large])
            z[~large] = _inverse_cdf(1.0 - f, edges, u[~large])
            columns = {"id": np.arange(1, n + 1), "type": kinds, "radius": np.where(large, 0.5 * ratio, 0.5),
                       "x": rng.random(n) * box, "y": rng.random(n) * box, "z": BASE_TOP + z,
                       "vx": 0.2 * z, "vy": np.zeros(n), "vz": np.zeros(n)}
            yield round(t / dt), [[0.0, box], [0.0, box], [BASE_TOP - 1.0, BASE_TOP + height + ratio]], columns
            u = _reflect(u + persistence * rng.standard_normal(n))

    with atomic_path(folder / "flow.dump") as tmp:
        write_dump(tmp, frames(), fmt="%.6g")
    metadata = {"scene": scene.to_dict(), "dump_files": ["flow.dump"], "dump_columns": ["id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"],
                "base_top": BASE_TOP, "tilt_step": 0, "dt": dt, "diameters": {"1": 1.0, "2": ratio},
                "counts": {"1": n_small, "2": n_large}, "layer_height": height, "lammps_version": "synthetic (pysegregate.study)",
                "synthetic": {"seed": seed, "persistence": persistence, "box": box}}
    with atomic_path(folder / "metadata.json") as tmp:
        tmp.write_text(json.dumps(metadata, indent=1))
    return folder
