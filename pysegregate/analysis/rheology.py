"""The mixture rheology measured in DEM fields: I(f) in the bulk and the basal slip u_b(f_0).

:func:`fit_mixture_rheology` pools local, time-smoothed values of reduced DEM fields with
stresses (the bulk bins for I, the lowest bin for the slip), fits least-squares lines in the
large fraction and returns the ``rheology`` section of the form
:mod:`pysegregate.continuum.mixture_rheology` uses; mu_s and mu_m stay fixed (at a single angle
only I(tan(theta)) is measured, as in the calibration's I0 matching).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import xarray as xr

from pysegregate.analysis.fields import dataset_scene
from pysegregate.continuum.kinematics import smooth_fields
from pysegregate.scene import Rheology

__all__ = ["fit_mixture_rheology"]


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, int]:
    """Least-squares line y = a + b x: values at x = 0 and 1, RMS residual, points."""
    ok = np.isfinite(x) & np.isfinite(y)
    b, a = np.polyfit(x[ok], y[ok], 1)
    return float(a), float(a + b), float(np.sqrt(np.mean((y[ok] - a - b * x[ok]) ** 2))), int(ok.sum())


def fit_mixture_rheology(fields: Sequence[xr.Dataset], rheology: Rheology, time_window: float = 50.0,
                         exclude_base: float = 1.0, exclude_surface: float = 2.5, t_min: float = 50.0) -> dict:
    """Measure I(f) in the bulk and the basal slip u_b(f_0) in DEM fields; return the rheology.

    Parameters
    ----------
    fields : sequence of xarray.Dataset
        Reduced DEM fields with ``inertial_number``, ``u_x``, ``shear_rate``, ``f_L`` (one angle
        and size ratio).
    rheology : Rheology
        The scene's ``rheology`` (mu_s, mu_m kept; they set I0(f) from the measured I(f)).
    time_window : float
        Running mean in time before the local values are pooled (see
        :func:`~.kinematics.smooth_fields`).
    exclude_base, exclude_surface : float
        Bulk bins: centres above ``exclude_base`` and below the median free surface minus
        ``exclude_surface``.
    t_min : float
        Frames before this time (the start-up from rest) are left out.

    Returns
    -------
    dict
        ``rheology`` (mu_s, mu_m, I0, I0_large, slip_small, slip_large) and ``measured``
        (I and u_b at f = 0 and 1, RMS scatter about the lines, number of points).
    """
    pooled = {"I": ([], []), "slip": ([], [])}
    angles = set()
    for ds in fields:
        angles.add(float(dataset_scene(ds).flow.angle_deg))
        t, y = ds["time"].values, ds["y"].values
        later = t >= t_min
        smooth = {k: smooth_fields(ds[k].values, t, y, time_window, 0.0)[later]
                  for k in ("inertial_number", "f_L", "u_x", "shear_rate")}
        bulk = (y > exclude_base) & (y < np.median(ds["free_surface"].values) - exclude_surface)
        pooled["I"][0].append(smooth["f_L"][:, bulk].ravel())
        pooled["I"][1].append(smooth["inertial_number"][:, bulk].ravel())
        # slip: the lowest bin's velocity extrapolated to the base top with its shear rate
        pooled["slip"][0].append(smooth["f_L"][:, 0])
        pooled["slip"][1].append(smooth["u_x"][:, 0] - y[0] * smooth["shear_rate"][:, 0])
    if len(angles) != 1:
        raise ValueError(f"fit_mixture_rheology: the fields have several angles {sorted(angles)}; fit one at a time")
    measured = {k: _line(np.concatenate(x), np.concatenate(v)) for k, (x, v) in pooled.items()}
    tan = math.tan(math.radians(angles.pop()))
    factor = (rheology.mu_m - tan) / (tan - rheology.mu_s)
    (i_s, i_l, i_rms, i_n), (s_s, s_l, s_rms, s_n) = measured["I"], measured["slip"]
    return {
        "rheology": {"mu_s": rheology.mu_s, "mu_m": rheology.mu_m, "I0": i_s * factor,
                     "I0_large": i_l * factor, "slip_small": max(s_s, 0.0), "slip_large": max(s_l, 0.0)},
        "measured": {"I_small": i_s, "I_large": i_l, "I_rms": i_rms, "I_points": i_n,
                     "slip_small": s_s, "slip_large": s_l, "slip_rms": s_rms, "slip_points": s_n},
    }
