"""Errors of a case against the reference: centres of mass y_com_L(t) and profiles f_L(y, t).

A case (and the reference) may have several seeds. The seed means are compared (the bias, with
the residual noise of the means in it); the seed-to-seed scatter of one run is reported as the
noise. Comparisons are made on the reference's times and heights that both cover, the case
interpolated linearly onto them, inside a height window (bins near the base and free surface
can be left out). Empty bins (f_L = NaN in reduced DEM fields) are left out of the f_L errors.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

__all__ = ["seed_mean", "case_errors", "ERROR_COLUMNS"]

#: Error columns: name -> (units, long_name).
ERROR_COLUMNS = {
    "err_y_com_L_max": ("d", "largest |y_com_L - reference| over the compared times"),
    "err_y_com_L_rms": ("d", "RMS of y_com_L - reference over the compared times"),
    "err_f_L_rms": ("1", "RMS of f_L - reference over the compared times and heights"),
    "err_f_L_max": ("1", "largest |f_L - reference| over the compared times and heights"),
    "noise_y_com_L": ("d", "seed-to-seed standard deviation of y_com_L of one run (RMS over time; 0 with one seed)"),
    "noise_f_L": ("1", "seed-to-seed standard deviation of f_L of one run (RMS over time and height; 0 with one seed)"),
}


def seed_mean(runs: Sequence[xr.Dataset]) -> tuple[xr.Dataset, xr.Dataset | None]:
    """Mean over seeds of ``f_L``, ``y_com_L`` (on the first run's grid) and their standard deviation."""
    names = ["f_L", "y_com_L"]
    first = runs[0][names]
    stack = xr.concat([first] + [r[names].interp_like(first) for r in runs[1:]], dim="seed")
    return stack.mean("seed"), (stack.std("seed", ddof=1) if len(runs) > 1 else None)


def _overlap(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    tol = 1e-9 * max(1.0, abs(hi))
    return values[(values >= lo - tol) & (values <= hi + tol)]


def _rms(values: np.ndarray) -> float:
    """Root mean square over the finite values (empty DEM bins hold NaN)."""
    values = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(values**2))) if values.size else 0.0


def _at(var: xr.DataArray, grid: dict) -> np.ndarray:
    """Values of ``var`` at the grid points: exact where they are grid points of ``var``, else interpolated."""
    if all(np.isin(points, var[dim].values).all() for dim, points in grid.items()):
        return var.sel(grid).values
    return var.interp(grid).values


def case_errors(case: Sequence[xr.Dataset], reference: Sequence[xr.Dataset], y_window: tuple[float, float] = (-np.inf, np.inf)) -> dict:
    """Errors of the seed mean of ``case`` against the seed mean of ``reference``.

    Parameters
    ----------
    case, reference : sequence of xarray.Dataset
        Runs (seeds) with ``f_L(time, y)`` and ``y_com_L(time)``.
    y_window : (float, float)
        Heights (d above the base) over which f_L is compared.

    Returns
    -------
    dict
        The :data:`ERROR_COLUMNS` and the number of compared times and heights.

    Raises
    ------
    ValueError
        If the case and the reference share no time or no height.
    """
    mean, spread = seed_mean(case)
    ref, _ = seed_mean(reference)
    times = _overlap(ref.time.values, float(mean.time[0]), float(mean.time[-1]))
    y = _overlap(ref.y.values, max(float(mean.y[0]), y_window[0]), min(float(mean.y[-1]), y_window[1]))
    if times.size == 0 or y.size == 0:
        raise ValueError(f"case and reference share no output time or height (case t = {float(mean.time[0]):g}..{float(mean.time[-1]):g}, "
                         f"y = {float(mean.y[0]):g}..{float(mean.y[-1]):g}; reference t = {float(ref.time[0]):g}..{float(ref.time[-1]):g})")
    grid = {"time": np.clip(times, float(mean.time[0]), float(mean.time[-1]))}
    d_com = _at(mean.y_com_L, grid) - ref.y_com_L.sel(time=times).values
    grid["y"] = np.clip(y, float(mean.y[0]), float(mean.y[-1]))
    d_f = _at(mean.f_L, grid) - ref.f_L.sel(time=times, y=y).values
    if not np.isfinite(d_f).any():
        raise ValueError(f"no height in y = {y[0]:g}..{y[-1]:g} d has f_L in both the case and the reference (empty bins?)")
    noise_com = noise_f = 0.0
    if spread is not None:
        noise_com = _rms(spread.y_com_L.values)
        inside = (spread.y >= y_window[0]) & (spread.y <= y_window[1])
        noise_f = _rms(spread.f_L.sel(y=inside).values)
    return {
        "err_y_com_L_max": float(np.max(np.abs(d_com))),
        "err_y_com_L_rms": _rms(d_com),
        "err_f_L_rms": _rms(d_f),
        "err_f_L_max": float(np.nanmax(np.abs(d_f))),
        "noise_y_com_L": noise_com,
        "noise_f_L": noise_f,
        "n_times": int(times.size),
        "n_heights": int(y.size),
    }
