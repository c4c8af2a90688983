"""Transient 1-D momentum balance of a granular layer on a chute.

The down-slope velocity u(y, t) of a layer of height H on a chute inclined at theta obeys

    du/dt = g sin(theta) + (1 / (phi rho)) d tau / dy,
    tau   = mu(I) P sign(gammadot),   gammadot = du/dy,
    I     = |gammadot| d_mix / sqrt(P / rho),
    P     = phi rho g cos(theta) (H - y)            (hydrostatic),

with the Jop et al. (2006) law mu(I) = mu_s + (mu_m - mu_s) I / (I + I0), g = 1 and the grain
density rho = 6/pi (units of d, sqrt(d/g), m g / d^2). Boundary conditions: a Navier slip law
u(0) = l_slip gammadot(0) at the base (l_slip = 0, the default, is no slip) and tau(H) = 0 at the
free surface (automatic, P(H) = 0). With a composition-dependent (mixture) rheology,
mu_s and I0 vary with the local large fraction and the slip length with the lowest cell's
composition (``LayerMomentum.mixture``).

Regularisation. At gammadot = 0 (the start from rest, and the free surface) the effective
viscosity mu P / |gammadot| is infinite. We replace |gammadot| by the smooth floor
|gammadot|_eps = sqrt(gammadot^2 + eps^2) in both I and the sign:

    tau = mu(I_eps) P gammadot / |gammadot|_eps,   I_eps = |gammadot|_eps d_mix / sqrt(P / rho).

This is the regularisation of docs/physics.md, Transient momentum. tau is smooth and strictly increasing in gammadot (so the
1-D problem is well posed and Newton-type solvers converge); below eps the material creeps as a
Newtonian fluid of viscosity mu(I_eps) P / eps, which is how a stopped layer looks here. Where
gammadot >> eps the relative change of tau is eps^2 / (2 gammadot^2): with the default
eps = 1e-4 sqrt(g/d), 200 cells on H = 30 d and the placeholder mu(I) at 25 degrees, below 1e-5
at every face of the steady flow (largest at the top face, where gammadot ~ I sqrt(dy); it grows
as I -> 0 near the angle atan(mu_s), e.g. about 1 % at 19.2 degrees on 60 cells).

Discretisation: finite volumes on ``cells`` equal cells with faces at y = 0 and y = H, u at the
cell centres, tau at the faces (base face from the slip law over half a cell). The source
g sin(theta) and the stress divergence are exact per cell, so the steady discrete stress is the
exact tau = phi rho g sin(theta) (H - y) at every face and the steady face shear rate is exactly
the continuous one (Bagnold's, up to the regularisation); the velocity error comes only from
summing the face shear rates, and is O(dy^(3/2)), set by the (H - y)^(1/2) singularity of the
shear rate at the surface.

Time stepping: the viscous term is stiff (rates up to mu P / (eps phi rho dy^2)), so it is
always treated implicitly with the analytic tridiagonal Jacobian (the tangent d tau / d gammadot,
never the secant viscosity), coupled to segregation (:mod:`.coupled`) with the continuum solver's
TR-BDF2.

Linear relaxation (used to check the solver and to estimate the relaxation time in auto mode):
around the steady state of a uniform d_mix, perturbations obey dv/dt = d/dy(nu dv/dy) with
nu = mu'(I) d_mix sqrt(phi g cos(theta) (H - y)) / phi. With s = H - y the eigenfunctions are
s^(1/4) J_{-1/3}((4/3) sqrt(lambda / A) s^(3/4)), A = mu'(I) d_mix sqrt(phi g cos(theta)) / phi
(the J_{-1/3} branch has zero flux at the surface), and v = 0 at the base gives the slowest
decay rate

    lambda_1 = A (3 j / 4)^2 / H^(3/2),   j = first zero of J_{-1/3} (about 1.8663).

See :func:`~.exact.relaxation_rate`; :meth:`LayerMomentum.relaxation_rate` is its discrete value.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.linalg import eigvals_banded

from pysegregate.continuum.closures import RHO, JopRheology

__all__ = [
    "dmu_dI",
    "flow_regime",
    "steady_inertial_number",
    "FaceFlow",
    "LayerMomentum",
    "FlowRegimeWarning",
    "classify",
    "warn_if_not_flowing",
]


def dmu_dI(rheology: JopRheology, inertial):
    """Derivative d mu / d I of the Jop et al. law."""
    return (rheology.mu_m - rheology.mu_s) * rheology.I0 / (inertial + rheology.I0) ** 2


def flow_regime(rheology: JopRheology, angle: float) -> str:
    """Steady-flow regime at chute angle ``angle`` (radians).

    Returns
    -------
    str
        ``"stopped"`` if tan(angle) <= mu_s (no steady flow; a layer at rest stays at rest),
        ``"accelerating"`` if tan(angle) >= mu_m (friction cannot balance gravity), else
        ``"flowing"``.
    """
    t = math.tan(angle)
    if t <= rheology.mu_s:
        return "stopped"
    if t >= rheology.mu_m:
        return "accelerating"
    return "flowing"


def steady_inertial_number(rheology: JopRheology, angle: float) -> float:
    """I with mu(I) = tan(angle); :class:`~pysegregate.scene.SceneError` outside the flowing range."""
    return rheology.inertial_number(math.tan(angle))


@dataclass(frozen=True)
class FaceFlow:
    """The regularised rheology at the stress-carrying faces of a :class:`LayerMomentum`.

    Attributes
    ----------
    gammadot : ndarray
        du/dy.
    magnitude : ndarray
        |gammadot|_eps = sqrt(gammadot^2 + eps^2).
    mu, dmu : ndarray
        mu and mu'(I) at I_eps = magnitude * rate_scale.
    pressure : ndarray
        P.
    rate_scale : ndarray
        d_mix sqrt(rho / P), so that I_eps = magnitude * rate_scale.
    root_density_over_pressure : ndarray
        sqrt(rho / P).
    floor : float
        eps.
    dmu_df : ndarray or None
        d mu / d f_face at fixed I (mixture rheology), None for a composition-independent law.
    """

    gammadot: np.ndarray
    magnitude: np.ndarray
    mu: np.ndarray
    dmu: np.ndarray
    pressure: np.ndarray
    rate_scale: np.ndarray
    root_density_over_pressure: np.ndarray
    floor: float
    dmu_df: Any = None

    @property
    def stress(self) -> np.ndarray:
        """tau = mu(I_eps) P gammadot / |gammadot|_eps."""
        return self.mu * self.pressure * self.gammadot / self.magnitude

    @property
    def tangent(self) -> np.ndarray:
        """d tau / d gammadot (> 0)."""
        g, m = self.gammadot, self.magnitude
        return self.pressure * (self.dmu * self.rate_scale * g**2 / m**2 + self.mu * self.floor**2 / m**3)

    @property
    def stress_per_diameter(self) -> np.ndarray:
        """d tau / d d_mix at fixed gammadot."""
        return self.pressure * self.dmu * self.gammadot * self.root_density_over_pressure

    @property
    def friction_stress(self) -> np.ndarray:
        """mu(I_eps) P: the stress magnitude that goes with the shear rate ``magnitude``.

        The pair (magnitude, friction_stress) is what the segregation closures receive: both are
        > 0, and their ratio is the regularised viscosity, finite even at rest.
        """
        return self.mu * self.pressure

    @property
    def friction_stress_per_rate(self) -> np.ndarray:
        """d (mu P) / d gammadot."""
        return self.pressure * self.dmu * self.rate_scale * self.gammadot / self.magnitude

    @property
    def friction_stress_per_diameter(self) -> np.ndarray:
        """d (mu P) / d d_mix."""
        return self.pressure * self.dmu * self.magnitude * self.root_density_over_pressure

    @property
    def stress_per_composition(self) -> np.ndarray:
        """d tau / d f_face at fixed gammadot and d_mix (mixture rheology: mu_s(f), I0(f))."""
        return self.pressure * self.dmu_df * self.gammadot / self.magnitude

    @property
    def friction_stress_per_composition(self) -> np.ndarray:
        """d (mu P) / d f_face at fixed gammadot and d_mix."""
        return self.pressure * self.dmu_df


@dataclass(frozen=True)
class LayerMomentum:
    """Finite-volume operator of the 1-D momentum balance (see the module docstring).

    Parameters
    ----------
    angle : float
        Chute angle theta in radians.
    height : float
        Layer height H in d.
    phi : float
        Solids volume fraction.
    rheology : JopRheology
        Friction law.
    cells : int
        Number of cells (faces at y = 0 and y = H).
    floor : float
        Regularisation eps of the shear rate, sqrt(g/d).
    slip_length : float
        Navier slip length at the base in d (0: no slip).
    mixture : MixtureRheology, optional
        Composition-dependent rheology (:mod:`.mixture_rheology`): mu_s(f_face) and I0(f_face) at
        every stress face (f_face interpolated as d_mix, :meth:`face_diameter`), and the basal slip
        u_b(f_0) of the lowest cell as a Navier slip length l(f_0) = u_b(f_0) / gammadot_b(f_0)
        added to ``slip_length`` (:meth:`mixture_slip`): the base slips only as it shears, from 0
        at rest to u_b(f_0) in the steady flow. The methods then need the cell composition ``f``
        besides ``d_mix``. Requires a steady flowing angle for both monodisperse laws.
    """

    angle: float
    height: float
    phi: float
    rheology: JopRheology
    cells: int
    floor: float = 1e-4
    slip_length: float = 0.0
    mixture: Any = None

    def __post_init__(self):
        for name, low in (("height", 0.0), ("phi", 0.0), ("floor", 0.0)):
            if not getattr(self, name) > low:
                raise ValueError(f"momentum: {name} must be > {low}, got {getattr(self, name)}")
        if self.cells < 2:
            raise ValueError(f"momentum: cells must be >= 2, got {self.cells}")
        if self.slip_length < 0:
            raise ValueError(f"momentum: slip_length must be >= 0, got {self.slip_length}")
        if self.mixture is not None:
            self.mixture.inertial_number(math.tan(self.angle), 0.0)  # refuse a non-flowing angle now

    @property
    def dy(self) -> float:
        """Cell width."""
        return self.height / self.cells

    @functools.cached_property
    def y(self) -> np.ndarray:
        """Cell centres."""
        return (np.arange(self.cells) + 0.5) * self.dy

    @functools.cached_property
    def y_faces(self) -> np.ndarray:
        """Faces 0 .. cells - 1 (the base and the interior faces; the surface carries no stress)."""
        return np.arange(self.cells) * self.dy

    @functools.cached_property
    def pressure(self) -> np.ndarray:
        """Hydrostatic pressure at :attr:`y_faces`."""
        return self.phi * RHO * math.cos(self.angle) * (self.height - self.y_faces)

    @functools.cached_property
    def face_spacing(self) -> np.ndarray:
        """Length over which each face's shear rate is taken: gammadot_k = (u_k - u_{k-1}) / l_k.

        u_{-1} = 0 is the wall; the base length is half a cell plus the slip length.
        """
        return np.concatenate(([0.5 * self.dy + self.slip_length], np.full(self.cells - 1, self.dy)))

    def face_diameter(self, d_mix) -> np.ndarray:
        """Mean diameter at :attr:`y_faces` from cell values (or a scalar)."""
        d = np.broadcast_to(np.asarray(d_mix, dtype=float), (self.cells,))
        return np.concatenate(([d[0]], 0.5 * (d[1:] + d[:-1])))

    def mixture_slip(self, d_mix, f) -> tuple[float, float, float]:
        """Slip length of the mixture's basal slip: (l(f_0), dl / df_0, dl / dd_mix_0); zeros without it."""
        if self.mixture is None:
            return 0.0, 0.0, 0.0
        return self.mixture.slip_length(math.tan(self.angle), self._face_composition(f)[0],
                                        float(np.sqrt(self.pressure[0] / RHO)), self.face_diameter(d_mix)[0])

    def spacing(self, d_mix=1.0, f=None) -> np.ndarray:
        """:attr:`face_spacing` with the mixture's slip length added at the base."""
        if self.mixture is None:
            return self.face_spacing
        spacing = self.face_spacing.copy()
        spacing[0] += self.mixture_slip(d_mix, f)[0]
        return spacing

    def _face_composition(self, f) -> np.ndarray:
        if f is None:
            raise ValueError("momentum: the mixture rheology needs the cell composition f")
        return self.face_diameter(f)  # the same face interpolation as d_mix

    def shear_rate(self, u: np.ndarray, d_mix=1.0, f=None) -> np.ndarray:
        """Shear rate du/dy at :attr:`y_faces` (base from the slip law)."""
        return np.diff(u, prepend=0.0) / self.spacing(d_mix, f)

    def faces(self, u: np.ndarray, d_mix=1.0, f=None) -> "FaceFlow":
        """The regularised rheology at :attr:`y_faces` for velocities ``u``, diameters ``d_mix``
        (and compositions ``f``, used only by the mixture rheology)."""
        return self._faces_at(self.shear_rate(u, d_mix, f), d_mix, f)

    def _faces_at(self, gd: np.ndarray, d_mix, f=None) -> "FaceFlow":
        mag = np.sqrt(gd**2 + self.floor**2)
        root = self._root_density_over_pressure
        scale = self.face_diameter(d_mix) * root
        inertial = mag * scale
        rheology, dmu_df = self.rheology, None
        if self.mixture is not None:
            f_face = self._face_composition(f)
            rheology, dmu_df = self.mixture.at(f_face), self.mixture.friction_per_composition(inertial, f_face)
        return FaceFlow(
            gd, mag, rheology.mu(inertial), dmu_dI(rheology, inertial),
            self.pressure, scale, root, self.floor, dmu_df,
        )

    @functools.cached_property
    def _root_density_over_pressure(self) -> np.ndarray:
        return np.sqrt(RHO / self.pressure)

    def stress(self, u: np.ndarray, d_mix=1.0, f=None) -> np.ndarray:
        """Shear stress tau at :attr:`y_faces`, m g / d^2."""
        return self.faces(u, d_mix, f).stress

    def acceleration(self, u: np.ndarray, d_mix=1.0, f=None) -> np.ndarray:
        """du/dt in every cell for velocities ``u`` and mean diameters ``d_mix`` (cells or scalar)."""
        tau = np.append(self.stress(u, d_mix, f), 0.0)
        return math.sin(self.angle) + np.diff(tau) / (self.phi * RHO * self.dy)

    def jacobian(self, u: np.ndarray, d_mix=1.0, f=None) -> sp.csc_matrix:
        """d acceleration / d u, a tridiagonal sparse matrix."""
        g = self.faces(u, d_mix, f).tangent / (self.phi * RHO * self.dy * self.spacing(d_mix, f))
        upper = np.append(g[1:], 0.0)  # face k + 1 of cell k
        return sp.diags([g[1:], -upper - g, g[1:]], [-1, 0, 1], format="csc")

    def steady_velocity(self, d_mix=1.0, f=None) -> np.ndarray:
        """The discrete steady solution for cell diameters ``d_mix`` (and compositions ``f``).

        The steady stress at every face is exactly phi rho g sin(theta) (H - y), so the face
        shear rates solve tau(gammadot) = tan(theta) P face by face: Newton's method (tau is
        increasing) from the unregularised Bagnold rate I sqrt(P / rho) / d_mix. Requires a steady
        flowing angle.
        """
        if self.mixture is None:
            inertial = steady_inertial_number(self.rheology, self.angle)
        else:
            inertial = self.mixture.inertial_number(math.tan(self.angle), self._face_composition(f))[0]
        gd = inertial * np.sqrt(self.pressure / RHO) / self.face_diameter(d_mix)
        target = math.tan(self.angle) * self.pressure
        for _ in range(50):
            faces = self._faces_at(gd, d_mix, f)
            miss = faces.stress - target
            gd = gd - miss / faces.tangent
            if np.max(np.abs(miss) / target) < 1e-13:
                break
        return np.cumsum(gd * self.spacing(d_mix, f))

    def relaxation_rate(self, d_mix=1.0, f=None) -> float:
        """Slowest decay rate of small perturbations of the steady flow, on this grid.

        The smallest eigenvalue of -J (J = :meth:`jacobian` at :meth:`steady_velocity`, symmetric
        tridiagonal); it includes the slip length and a varying d_mix, and converges to
        :func:`~.exact.relaxation_rate` for no slip and uniform d_mix.
        """
        jac = self.jacobian(self.steady_velocity(d_mix, f), d_mix, f)
        bands = np.vstack([np.append(0.0, jac.diagonal(1)), jac.diagonal()])
        top = self.cells - 1
        return float(-eigvals_banded(bands, select="i", select_range=(top, top))[0])


class FlowRegimeWarning(UserWarning):
    """The chute angle lies outside the steady flowing range of the friction law."""


def warn_if_not_flowing(rheology: JopRheology, angle: float) -> str:
    """Warn (:class:`FlowRegimeWarning`) if no steady flow exists at ``angle``; return the regime."""
    regime = flow_regime(rheology, angle)
    lo, hi = (math.degrees(math.atan(m)) for m in (rheology.mu_s, rheology.mu_m))
    if regime != "flowing":
        what = "stop (or never start)" if regime == "stopped" else "accelerate without bound"
        warnings.warn(
            f"chute angle {math.degrees(angle):.3g} deg is outside the steady flowing range "
            f"{lo:.3g} < angle < {hi:.3g} deg: the layer will {what}; the transient run is bounded "
            "by its end time and reports what the layer did",
            FlowRegimeWarning,
            stacklevel=3,
        )
    return regime


def classify(model: LayerMomentum, u: np.ndarray, d_mix=1.0, rtol: float = 0.01, f=None) -> str:
    """Say what a layer with velocity ``u`` (cell diameters ``d_mix``, compositions ``f``) is doing.

    Returns
    -------
    str
        ``"stopped"`` if the largest shear rate is below ten times the regularisation floor
        (creep); ``"flowing"`` if a steady flow exists at this angle and ``u`` is within ``rtol``
        (relative to its largest value) of the steady flow for ``d_mix``; else ``"accelerating"``
        or ``"decelerating"`` by the sign of the layer-mean acceleration (still relaxing towards
        the steady flow, or, outside the flowing range, without bound).
    """
    if float(np.max(np.abs(model.shear_rate(u, d_mix, f)))) < 10 * model.floor:
        return "stopped"
    if flow_regime(model.rheology, model.angle) == "flowing":
        steady = model.steady_velocity(d_mix, f)
        if float(np.max(np.abs(u - steady))) <= rtol * float(np.max(np.abs(steady))):
            return "flowing"
    return "accelerating" if float(np.mean(model.acceleration(u, d_mix, f))) > 0 else "decelerating"
