"""Closures of the segregation-diffusion model: small pluggable pieces chosen in the scene.

Every closure is evaluated at the interior cell faces, on the face composition ``f`` (the mean of
the two neighbouring cells) and a :class:`~pysegregate.continuum.flow.FlowState` (shear rate and
shear stress at the same faces). Each returns its value and its derivative with respect to ``f``
(through the composition *and* through the flow state's ``dgammadot_df``, when the flow model
provides it); the derivatives feed the Newton Jacobian.

Segregation closures return the *mobility* w >= 0 defined by v_seg = (1 - f) w, the upward
segregation velocity of the large species, so that the flux is f (1 - f) w(f). All models here
have that form, which is what keeps the discrete flux zero when either species is absent, and
all give w = 0 for equal sizes (r = 1), where the two species are the same grains:

* ``particle_force`` (Tripathi et al. 2021): w = m_L g cos(theta) alpha0 (1 + k f) / (c pi eta d_L)
  with eta = |tau| / gammadot, m_L = rho pi d_L^3 / 6 = r^3, d_L = r (units of the module
  :mod:`pysegregate.continuum`), so w = alpha0 r^2 cos(theta) (1 + k f) gammadot / (c pi |tau|).
  alpha0, the net upward force on a large grain over its weight, depends on r; by default it is
  :func:`size_ratio_alpha0`, which vanishes at r = 1.
* ``linear_shear`` (Fan et al. 2014; Schlick et al. 2015): w = S gammadot with the percolation
  length S = C_S d ln r.
* ``asymmetric`` (Trewhela, Ancey & Gray 2021): w = B gammadot dbar^2 / (C dbar + P / rho)
  (r - 1) (1 + E (r - 1) f), dbar = 1 + (r - 1) f, P the pressure.
* ``constant`` (Gray & Thornton 2005): w = q.

Diffusion closures return D:

* ``shear_rate`` (Sahu et al. 2023): D = b gammadot d_mix^2, d_mix = 1 + (r - 1) f.
* ``constant``: D.

Rheology: :class:`JopRheology`, mu(I) = mu_s + (mu_m - mu_s) / (1 + I0 / I) (Jop et al. 2006).

Registries map the scene's model names to the closure classes; each class declares
``needs_flow`` (whether it reads the flow state) and builds itself from its scene section with
``build(section, mixture, flow, grid)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pysegregate.continuum.grid import Grid
from pysegregate.scene import SceneError

__all__ = [
    "RHO",
    "JopRheology",
    "ParticleForceSegregation",
    "LinearShearSegregation",
    "AsymmetricSegregation",
    "ConstantSegregation",
    "size_ratio_alpha0",
    "particle_force_alpha0",
    "ShearRateDiffusion",
    "ConstantDiffusion",
    "SEGREGATION_MODELS",
    "DIFFUSION_MODELS",
    "segregation_closure",
    "diffusion_closure",
    "closure_class",
    "d_mix",
    "overburden",
]

RHO = 6.0 / math.pi
"""Grain density in m / d^3 (small-particle mass m = 1, equal densities)."""


def d_mix(f, size_ratio: float):
    """Volume-weighted mean diameter d [1 + (r - 1) f] of a binary mixture of large fraction ``f``.

    The paper's d_mix (after Tripathi & Khakhar 2011); scalars or arrays.
    """
    return 1.0 + (size_ratio - 1.0) * f

# Gravity-induced segregation force on an intruder of size ratio R (Jing, Ottino, Lueptow &
# Umbanhowar 2021, J. Fluid Mech.; used in the segregation-velocity closure of Duan et al. 2024,
# J. Fluid Mech.): F / (m g) = phi f_g(R), f_g(R) = (1 - c1 exp(-R / R1)) (1 + c2 exp(-R / R2)).
# The constants were read in a public implementation of Duan et al.'s closure, not in the papers.
_JING_FORCE = (1.43, 0.92, 3.55, 2.94)  # c1, R1, c2, R2
ALPHA0_SIZE_RATIOS = (1.0, 3.0)
"""Size ratios over which :func:`size_ratio_alpha0` is offered as the default alpha0."""


def _intruder_force(r: float) -> float:
    c1, r1, c2, r2 = _JING_FORCE
    return (1.0 - c1 * math.exp(-r / r1)) * (1.0 + c2 * math.exp(-r / r2))


def size_ratio_alpha0(r: float) -> float:
    """Net upward force on a large grain over its weight, alpha0(r) = f_g(r) / f_g(1) - 1.

    f_g is the gravity-induced segregation force on an intruder of size ratio r measured with DEM
    by Jing et al. (2021) (:data:`_JING_FORCE`). A grain among grains of its own size feels a
    force equal to its weight, so the force is normalised by its value at r = 1: alpha0(1) = 0
    exactly (phi f_g(1) = 1.004 at phi = 0.55: the fit itself meets the identity to 0.4 %).
    alpha0 = 0.150, 0.235, 0.283 at r = 1.25, 1.5, 2.
    """
    lo, hi = ALPHA0_SIZE_RATIOS
    if not lo <= r <= hi:
        raise SceneError(
            f"mixture.size_ratio = {r}: the size-ratio form of segregation.alpha0 is offered for "
            f"{lo} <= r <= {hi} only; give segregation.alpha0 explicitly"
        )
    return _intruder_force(r) / _intruder_force(1.0) - 1.0


def particle_force_alpha0(segregation, mixture) -> float:
    """The section's alpha0: ``segregation.alpha0``, or :func:`size_ratio_alpha0` when it is null.

    An explicit alpha0 > 0 at r = 1 is refused: equal grains feel no net segregation force.
    """
    r, alpha0 = mixture.size_ratio, segregation.alpha0
    if alpha0 is None:
        return size_ratio_alpha0(r)
    if r == 1.0 and alpha0 > 0:
        raise SceneError(
            f"segregation.alpha0 = {alpha0} at mixture.size_ratio = 1: grains of equal size feel no "
            "net segregation force, so alpha0 must be 0 (or null, its size-ratio form, which is 0 at r = 1)"
        )
    return alpha0


def overburden(flow, grid: Grid) -> np.ndarray:
    """Hydrostatic pressure P = phi rho g cos(theta) (H - y) at the interior faces of ``grid``."""
    return flow.phi * RHO * math.cos(flow.angle) * (grid.height - grid.faces)


@dataclass(frozen=True)
class JopRheology:
    """The mu(I) law of Jop, Forterre & Pouliquen (2006) for the mixture.

    Parameters
    ----------
    mu_s, mu_m : float
        Static and limiting friction coefficients, 0 < mu_s < mu_m.
    I0 : float
        Inertial-number scale.
    """

    mu_s: float
    mu_m: float
    I0: float

    def mu(self, inertial):
        """Friction coefficient mu(I)."""
        return self.mu_s + (self.mu_m - self.mu_s) * inertial / (inertial + self.I0)

    def inertial_number(self, mu: float) -> float:
        """Invert mu(I): I = I0 (mu - mu_s) / (mu_m - mu); requires mu_s < mu < mu_m."""
        if not self.mu_s < mu < self.mu_m:
            raise SceneError(
                f"friction tan(theta) = {mu:.6g} must lie strictly between rheology.mu_s = "
                f"{self.mu_s} and rheology.mu_m = {self.mu_m}: otherwise no steady flow exists "
                "(the layer stops or accelerates without bound)"
            )
        return self.I0 * (mu - self.mu_s) / (self.mu_m - mu)

    @classmethod
    def from_section(cls, rheology) -> "JopRheology":
        """Build from the scene's ``rheology`` section (its small-grain values)."""
        return cls(rheology.mu_s, rheology.mu_m, rheology.I0)


@dataclass(frozen=True)
class ParticleForceSegregation:
    """Particle-force segregation mobility, w = prefactor (1 + k f) gammadot / |tau|.

    Parameters
    ----------
    prefactor : float
        alpha0 r^2 cos(theta) / (c pi).
    k : float
        Concentration coefficient in (1 + k f).
    """

    prefactor: float
    k: float
    needs_flow = True

    def __call__(self, f, state):
        """Return (w, dw/df) at the faces."""
        shape = self.prefactor * (1.0 + self.k * f) / state.tau
        w = shape * state.gammadot
        dw = self.prefactor * self.k / state.tau * state.gammadot
        if state.dgammadot_df is not None:
            dw = dw + shape * state.dgammadot_df
        return w, dw

    @classmethod
    def build(cls, section, mixture, flow, grid) -> "ParticleForceSegregation":
        """Build from the ``segregation``, ``mixture`` and ``flow`` sections."""
        r = mixture.size_ratio
        k = r if section.k is None else section.k
        return cls(particle_force_alpha0(section, mixture) * r**2 * math.cos(flow.angle) / (section.c * math.pi), k)


@dataclass(frozen=True)
class LinearShearSegregation:
    """Empirical mobility w = S gammadot, S = C_S d ln r (Fan et al. 2014; Schlick et al. 2015).

    Parameters
    ----------
    length : float
        Percolation length S = C_S ln r, in d (the small diameter).
    """

    length: float
    needs_flow = True

    def __call__(self, f, state):
        """Return (w, dw/df) at the faces."""
        w = self.length * state.gammadot
        dw = 0.0 if state.dgammadot_df is None else self.length * state.dgammadot_df
        return w, dw

    @classmethod
    def build(cls, section, mixture, flow, grid) -> "LinearShearSegregation":
        """Build from the ``segregation`` and ``mixture`` sections."""
        return cls(section.C_S * math.log(mixture.size_ratio))


@dataclass(frozen=True, eq=False)
class AsymmetricSegregation:
    """Trewhela, Ancey & Gray (2021) mobility, asymmetric in the composition.

    w = B gammadot dbar^2 / (C dbar + P / rho) F(f), F = (r - 1)(1 + E (r - 1) f),
    dbar = 1 + (r - 1) f (lengths in d, g = 1). The flux f (1 - f) w is their flux
    phi_s phi_l f_sl. The asymmetry: a small grain among large ones (f -> 1) sinks
    (1 + E (r - 1)) dbar(1)^2 / dbar(0)^2 times faster than a large one rises among small ones
    (f -> 0) where the pressure term dominates.

    Parameters
    ----------
    B, C, E : float
        Scaling constant, pressure offset and asymmetry of the law.
    size_ratio : float
    overburden : ndarray
        Pressure at the faces, used when the flow state carries none (m g / d^2).
    """

    B: float
    C: float
    E: float
    size_ratio: float
    overburden: np.ndarray
    needs_flow = True

    def __call__(self, f, state):
        """Return (w, dw/df) at the faces."""
        rm1 = self.size_ratio - 1.0
        pressure = getattr(state, "pressure", None)
        p = self.overburden if pressure is None else pressure
        dbar = 1.0 + rm1 * f
        denominator = self.C * dbar + p / RHO
        shape = rm1 * (1.0 + self.E * rm1 * f)
        scale = self.B * dbar**2 / denominator  # w = scale * gammadot * shape
        w = scale * state.gammadot * shape
        dscale = self.B * rm1 * dbar * (2.0 * denominator - self.C * dbar) / denominator**2
        dw = state.gammadot * (dscale * shape + scale * self.E * rm1**2)
        if state.dgammadot_df is not None:
            dw = dw + scale * shape * state.dgammadot_df
        return w, dw

    @classmethod
    def build(cls, section, mixture, flow, grid) -> "AsymmetricSegregation":
        """Build from the ``segregation``, ``mixture`` and ``flow`` sections on ``grid``."""
        return cls(section.B, section.C, section.E, mixture.size_ratio, overburden(flow, grid))


@dataclass(frozen=True)
class ConstantSegregation:
    """Gray-Thornton mobility w = q (v_seg = q (1 - f))."""

    q: float
    needs_flow = False

    def __call__(self, f, state):
        """Return (w, dw/df) (scalars, broadcast over the faces)."""
        return self.q, 0.0

    @classmethod
    def build(cls, section, mixture, flow, grid) -> "ConstantSegregation":
        """Build from the ``segregation`` section; q > 0 at r = 1 is refused (equal grains)."""
        q = section.q
        if mixture.size_ratio == 1.0 and q > 0:
            raise SceneError(f"segregation.q = {q} at mixture.size_ratio = 1: grains of equal size do not "
                             "segregate, so q must be 0")
        return cls(q)


@dataclass(frozen=True)
class ShearRateDiffusion:
    """D = b gammadot d_mix^2 with d_mix = 1 + (r - 1) f."""

    b: float
    size_ratio: float
    needs_flow = True

    def __call__(self, f, state):
        """Return (D, dD/df) at the faces."""
        dmix = d_mix(f, self.size_ratio)
        d = self.b * state.gammadot * dmix**2
        dd = 2.0 * self.b * state.gammadot * dmix * (self.size_ratio - 1.0)
        if state.dgammadot_df is not None:
            dd = dd + self.b * dmix**2 * state.dgammadot_df
        return d, dd

    @classmethod
    def build(cls, section, mixture, flow, grid) -> "ShearRateDiffusion":
        """Build from the ``diffusion`` and ``mixture`` sections."""
        return cls(section.b, mixture.size_ratio)


@dataclass(frozen=True)
class ConstantDiffusion:
    """Constant diffusivity D."""

    D: float
    needs_flow = False

    def __call__(self, f, state):
        """Return (D, dD/df) (scalars, broadcast over the faces)."""
        return self.D, 0.0

    @classmethod
    def build(cls, section, mixture, flow, grid) -> "ConstantDiffusion":
        """Build from the ``diffusion`` section."""
        return cls(section.D)


SEGREGATION_MODELS = {
    "particle_force": ParticleForceSegregation,
    "linear_shear": LinearShearSegregation,
    "asymmetric": AsymmetricSegregation,
    "constant": ConstantSegregation,
}
DIFFUSION_MODELS = {
    "shear_rate": ShearRateDiffusion,
    "constant": ConstantDiffusion,
}
_REGISTRIES = {"segregation": SEGREGATION_MODELS, "diffusion": DIFFUSION_MODELS}


def closure_class(kind: str, model: str):
    """The class of the ``kind`` (segregation or diffusion) closure ``model``.

    Raises
    ------
    SceneError
        For a model the schema may name but no code implements (naming both).
    """
    registry = _REGISTRIES[kind]
    if model not in registry:
        raise SceneError(f"'{kind}.model' = {model!r}: no closure implements it (implemented: {sorted(registry)})")
    return registry[model]


def segregation_closure(scene, grid: Grid):
    """The segregation closure the scene names, on ``grid``."""
    return closure_class("segregation", scene.segregation.model).build(scene.segregation, scene.mixture, scene.flow, grid)


def diffusion_closure(scene, grid: Grid):
    """The diffusion closure the scene names, on ``grid``."""
    return closure_class("diffusion", scene.diffusion.model).build(scene.diffusion, scene.mixture, scene.flow, grid)
