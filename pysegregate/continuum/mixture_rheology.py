"""Composition-dependent mu(I) and basal slip of the mixture, for the quasi-steady and transient flows.

Form (this package's own, fitted to its DEM; not a published law): the Jop et al. (2006) mu(I)
on the local mean diameter d_mix = 1 + (r - 1) f, with the static friction and the
inertial-number scale interpolated linearly in the local large fraction f between the two
monodisperse values,

    mu(I; f) = mu_s(f) + (mu_m - mu_s(f)) / (1 + I0(f) / I),
    mu_s(f) = mu_s + (mu_s_large - mu_s) f,   I0(f) = I0 + (I0_large - I0) f,

(``rheology.mu_s``, ``I0``: small grains; ``mu_s_large``, ``I0_large``: large grains; null = the
small value, i.e. the composition-independent law), and a basal slip velocity interpolated
linearly in the composition of the lowest cell,

    u_b = slip_small + (slip_large - slip_small) f_0.

In the steady chute flow mu = tan(theta) everywhere, so I(f) = I0(f) (tan(theta) - mu_s(f)) /
(mu_m - tan(theta)) and gammadot = I(f) sqrt(P / rho) / d_mix(f) with hydrostatic P: the shear rate
now depends on the composition through I(f) as well as d_mix. The slip moves the whole layer and
does not change gammadot or |tau|, so it changes u_x and the bulk velocity U but not the
segregation closures.

In the transient momentum balance (:class:`~.momentum.LayerMomentum` with ``mixture``) mu_s and I0
are taken at the face composition of every stress face, and the slip enters as a Navier slip
length l(f_0) = u_b(f_0) / gammadot_b(f_0) (:meth:`MixtureRheology.slip_length`), gammadot_b the
steady base shear rate of the lowest cell's composition: the base slips only as it shears (none at
rest), and at u_b(f_0) in the steady flow, as here. There the slip does change the shear history.

:func:`fit_mixture_rheology` measures I(f) and u_b(f_0) in reduced DEM fields with stresses
(local, time-smoothed values in the bulk bins, least-squares lines in f) and returns the
``rheology`` section; mu_s and mu_m stay fixed (at a single angle only I(tan(theta)) is
measured, as in the calibration's I0 matching).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import xarray as xr

from pysegregate.continuum.closures import RHO, JopRheology
from pysegregate.continuum.flow import FlowState
from pysegregate.continuum.grid import Grid
from pysegregate.scene import SceneError

__all__ = ["MixtureRheology", "MixtureQuasiSteadyFlow", "fit_mixture_rheology"]


class MixtureRheology:
    """mu_s(f), I0(f) linear in the large fraction f; common mu_m; linear basal slip.

    Parameters
    ----------
    small, large : JopRheology
        The monodisperse laws of the small (f = 0) and large (f = 1) grains (same mu_m).
    slip_small, slip_large : float
        Basal slip velocity in sqrt(g d) with only small or only large grains at the base.
    """

    def __init__(self, small: JopRheology, large: JopRheology, slip_small: float = 0.0, slip_large: float = 0.0):
        self.small, self.large = small, large
        self.slip_small, self.slip_large = slip_small, slip_large

    def inertial_number(self, mu: float, f):
        """Steady I(f) at friction ``mu`` and its derivative dI/df; mu_s(f) < mu < mu_m required."""
        for law, which in ((self.small, "mu_s"), (self.large, "mu_s_large")):
            if not law.mu_s < mu < law.mu_m:
                raise SceneError(
                    f"friction tan(theta) = {mu:.6g} must lie strictly between rheology.{which} = {law.mu_s} "
                    f"and rheology.mu_m = {law.mu_m}: no steady flow of that composition")
        f = np.asarray(f, dtype=float)
        mu_s = self.small.mu_s + (self.large.mu_s - self.small.mu_s) * f
        i0 = self.small.I0 + (self.large.I0 - self.small.I0) * f
        scale = 1.0 / (self.small.mu_m - mu)
        inertial = i0 * (mu - mu_s) * scale
        slope = ((self.large.I0 - self.small.I0) * (mu - mu_s) - i0 * (self.large.mu_s - self.small.mu_s)) * scale
        return inertial, slope

    def slip(self, f_base):
        """Basal slip velocity for the large fraction ``f_base`` of the lowest cell."""
        return self.slip_small + (self.slip_large - self.slip_small) * np.asarray(f_base, dtype=float)

    def at(self, f) -> JopRheology:
        """The Jop law with mu_s(f) and I0(f) (arrays for an array ``f``; mu_m common)."""
        f = np.asarray(f, dtype=float)
        return JopRheology(self.small.mu_s + (self.large.mu_s - self.small.mu_s) * f, self.small.mu_m,
                           self.small.I0 + (self.large.I0 - self.small.I0) * f)

    def friction_per_composition(self, inertial, f):
        """d mu / d f at fixed I: (mu_s' I0(f) - (mu_m - mu_s(f)) I I0' / (I + I0(f))) / (I + I0(f))."""
        law = self.at(f)
        mu_s_slope, i0_slope = self.large.mu_s - self.small.mu_s, self.large.I0 - self.small.I0
        return (mu_s_slope * law.I0 - (law.mu_m - law.mu_s) * inertial * i0_slope / (inertial + law.I0)) / (
            inertial + law.I0)

    def slip_length(self, mu: float, f_base: float, root_pressure: float, d_base: float):
        """Navier slip length that gives the slip u_b(f_base) in the steady flow, and its derivatives.

        l = u_b(f_0) / gammadot_b with the steady base shear rate gammadot_b = I(f_0) sqrt(P_0 / rho)
        / d_0 (``root_pressure`` = sqrt(P_0 / rho), ``d_base`` = d_mix of the base, ``mu`` =
        tan(theta)). Returns (l, dl / df_0 at fixed d_0, dl / dd_0 at fixed f_0).
        """
        inertial, slope = self.inertial_number(mu, f_base)
        rate = inertial * root_pressure / d_base
        length = self.slip(f_base) / rate
        return float(length), float((self.slip_large - self.slip_small) / rate - length * slope / inertial), float(
            length / d_base)

    @classmethod
    def from_scene(cls, scene: dict) -> "MixtureRheology":
        """Build from the ``rheology`` section (null large values: the small ones)."""
        r = scene["rheology"]
        small = JopRheology.from_scene(scene)
        large = JopRheology(_or(r.get("mu_s_large"), small.mu_s), small.mu_m, _or(r.get("I0_large"), small.I0))
        return cls(small, large, r.get("slip_small", 0.0), r.get("slip_large", 0.0))


def _or(value, default):
    return default if value is None else value


class MixtureQuasiSteadyFlow:
    """The steady chute flow of the mixture rheology (see the module docstring).

    Parameters
    ----------
    grid : Grid
    angle : float
        Chute angle in radians.
    phi : float
        Solids volume fraction.
    rheology : MixtureRheology
    size_ratio : float
    """

    def __init__(self, grid: Grid, angle: float, phi: float, rheology: MixtureRheology, size_ratio: float):
        self.grid, self.rheology, self.size_ratio = grid, rheology, size_ratio
        self.mu = math.tan(angle)
        rheology.inertial_number(self.mu, 0.0)  # refuse a non-flowing angle now
        depth = grid.height - grid.faces
        self.tau = phi * RHO * math.sin(angle) * depth
        self.root = np.sqrt(phi * math.cos(angle) * depth)  # sqrt(P / rho) at the faces
        self.root_scale = math.sqrt(phi * math.cos(angle))

    def state(self, f: np.ndarray) -> FlowState:
        """Flow at the faces for the cell composition ``f`` (d gammadot / d f_face included)."""
        face = 0.5 * (f[1:] + f[:-1])
        inertial, slope = self.rheology.inertial_number(self.mu, face)
        dmix = 1.0 + (self.size_ratio - 1.0) * face
        gammadot = inertial * self.root / dmix
        return FlowState(gammadot, self.tau, self.root * (slope / dmix - inertial * (self.size_ratio - 1.0) / dmix**2))

    def velocity(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u_x and du/dy at the cell centres for compositions ``f`` (..., cells)."""
        g = self.grid
        inertial = self.rheology.inertial_number(self.mu, f)[0]
        dmix = 1.0 + (self.size_ratio - 1.0) * f
        lower = g.height - np.arange(g.cells) * g.dy
        centre = g.height - g.centres
        coeff = self.root_scale * inertial / dmix
        increments = coeff * (2.0 / 3.0) * (lower**1.5 - np.maximum(lower - g.dy, 0.0) ** 1.5)
        half = coeff * (2.0 / 3.0) * (lower**1.5 - centre**1.5)
        u = self.rheology.slip(f[..., :1]) + np.cumsum(increments, axis=-1) - increments + half
        return u, coeff * np.sqrt(centre)

    @classmethod
    def from_scene(cls, scene: dict, grid: Grid) -> "MixtureQuasiSteadyFlow":
        """Build from the ``flow``, ``rheology`` and ``mixture`` sections."""
        flow = scene["flow"]
        return cls(grid, math.radians(flow["angle_deg"]), flow["phi"], MixtureRheology.from_scene(scene),
                   scene["mixture"]["size_ratio"])


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, int]:
    """Least-squares line y = a + b x: values at x = 0 and 1, RMS residual, points."""
    ok = np.isfinite(x) & np.isfinite(y)
    b, a = np.polyfit(x[ok], y[ok], 1)
    return float(a), float(a + b), float(np.sqrt(np.mean((y[ok] - a - b * x[ok]) ** 2))), int(ok.sum())


def fit_mixture_rheology(fields: Sequence[xr.Dataset], rheology: dict, time_window: float = 50.0,
                         exclude_base: float = 1.0, exclude_surface: float = 2.5, t_min: float = 50.0) -> dict:
    """Measure I(f) in the bulk and the basal slip u_b(f_0) in DEM fields; return the rheology.

    Parameters
    ----------
    fields : sequence of xarray.Dataset
        Reduced DEM fields with ``inertial_number``, ``u_x``, ``shear_rate``, ``f_L`` (one angle
        and size ratio).
    rheology : dict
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
    from pysegregate.continuum.kinematics import smooth_fields
    from pysegregate.analysis.fields import scene_of

    pooled = {"I": ([], []), "slip": ([], [])}
    angles = set()
    for ds in fields:
        angles.add(float(scene_of(ds)["flow"]["angle_deg"]))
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
    factor = (rheology["mu_m"] - tan) / (tan - rheology["mu_s"])
    (i_s, i_l, i_rms, i_n), (s_s, s_l, s_rms, s_n) = measured["I"], measured["slip"]
    return {
        "rheology": {"mu_s": rheology["mu_s"], "mu_m": rheology["mu_m"], "I0": i_s * factor,
                     "I0_large": i_l * factor, "slip_small": max(s_s, 0.0), "slip_large": max(s_l, 0.0)},
        "measured": {"I_small": i_s, "I_large": i_l, "I_rms": i_rms, "I_points": i_n,
                     "slip_small": s_s, "slip_large": s_l, "slip_rms": s_rms, "slip_points": s_n},
    }
