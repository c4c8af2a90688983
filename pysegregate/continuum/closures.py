"""Closures of the segregation-diffusion model: small pluggable pieces chosen in the scene.

Every closure is evaluated at the interior cell faces, on the face composition ``f`` (the mean of
the two neighbouring cells) and a :class:`~pysegregate.continuum.flow.FlowState` (shear rate and
shear stress at the same faces). Each returns its value and its derivative with respect to ``f``
(through the composition *and* through the flow state's ``dgammadot_df``, when the flow model
provides it); the derivatives feed the Newton Jacobian.

Segregation closures return the *mobility* w >= 0 defined by v_seg = (1 - f) w, the upward
segregation velocity of the large species. Both models here have that form, which is what keeps
the discrete flux f v_seg zero when either species is absent:

* ``particle_force`` (Tripathi et al. 2021): w = m_L g cos(theta) alpha0 (1 + k f) / (c pi eta d_L)
  with eta = |tau| / gammadot, m_L = rho pi d_L^3 / 6 = r^3, d_L = r (units of the module
  :mod:`pysegregate.continuum`), so w = alpha0 r^2 cos(theta) (1 + k f) gammadot / (c pi |tau|).
* ``constant`` (Gray & Thornton 2005): w = q.

Diffusion closures return D:

* ``shear_rate`` (Sahu et al. 2023): D = b gammadot d_mix^2, d_mix = 1 + (r - 1) f.
* ``constant``: D.

Rheology: :class:`JopRheology`, mu(I) = mu_s + (mu_m - mu_s) / (1 + I0 / I) (Jop et al. 2006).

Registries map the scene's model names to factories ``factory(scene) -> closure``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


from pysegregate.scene import SceneError

__all__ = [
    "RHO",
    "JopRheology",
    "ParticleForceSegregation",
    "ConstantSegregation",
    "ShearRateDiffusion",
    "ConstantDiffusion",
    "SEGREGATION_MODELS",
    "DIFFUSION_MODELS",
    "segregation_closure",
    "diffusion_closure",
]

RHO = 6.0 / math.pi
"""Grain density in m / d^3 (small-particle mass m = 1, equal densities)."""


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
    def from_scene(cls, scene: dict) -> "JopRheology":
        """Build from the scene's ``rheology`` section."""
        r = scene["rheology"]
        return cls(r["mu_s"], r["mu_m"], r["I0"])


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
    def from_scene(cls, scene: dict) -> "ParticleForceSegregation":
        """Build from the ``segregation``, ``mixture`` and ``flow`` sections."""
        seg, r = scene["segregation"], scene["mixture"]["size_ratio"]
        k = r if seg["k"] is None else seg["k"]
        theta = math.radians(scene["flow"]["angle_deg"])
        return cls(seg["alpha0"] * r**2 * math.cos(theta) / (seg["c"] * math.pi), k)


@dataclass(frozen=True)
class ConstantSegregation:
    """Gray-Thornton mobility w = q (v_seg = q (1 - f))."""

    q: float
    needs_flow = False

    def __call__(self, f, state):
        """Return (w, dw/df) (scalars, broadcast over the faces)."""
        return self.q, 0.0

    @classmethod
    def from_scene(cls, scene: dict) -> "ConstantSegregation":
        """Build from the ``segregation`` section."""
        return cls(scene["segregation"]["q"])


@dataclass(frozen=True)
class ShearRateDiffusion:
    """D = b gammadot d_mix^2 with d_mix = 1 + (r - 1) f."""

    b: float
    size_ratio: float
    needs_flow = True

    def __call__(self, f, state):
        """Return (D, dD/df) at the faces."""
        dmix = 1.0 + (self.size_ratio - 1.0) * f
        d = self.b * state.gammadot * dmix**2
        dd = 2.0 * self.b * state.gammadot * dmix * (self.size_ratio - 1.0)
        if state.dgammadot_df is not None:
            dd = dd + self.b * dmix**2 * state.dgammadot_df
        return d, dd

    @classmethod
    def from_scene(cls, scene: dict) -> "ShearRateDiffusion":
        """Build from the ``diffusion`` and ``mixture`` sections."""
        return cls(scene["diffusion"]["b"], scene["mixture"]["size_ratio"])


@dataclass(frozen=True)
class ConstantDiffusion:
    """Constant diffusivity D."""

    D: float
    needs_flow = False

    def __call__(self, f, state):
        """Return (D, dD/df) (scalars, broadcast over the faces)."""
        return self.D, 0.0

    @classmethod
    def from_scene(cls, scene: dict) -> "ConstantDiffusion":
        """Build from the ``diffusion`` section."""
        return cls(scene["diffusion"]["D"])


SEGREGATION_MODELS = {
    "particle_force": ParticleForceSegregation.from_scene,
    "constant": ConstantSegregation.from_scene,
}
DIFFUSION_MODELS = {
    "shear_rate": ShearRateDiffusion.from_scene,
    "constant": ConstantDiffusion.from_scene,
}


def segregation_closure(scene: dict):
    """The segregation closure the scene names."""
    return SEGREGATION_MODELS[scene["segregation"]["model"]](scene)


def diffusion_closure(scene: dict):
    """The diffusion closure the scene names."""
    return DIFFUSION_MODELS[scene["diffusion"]["model"]](scene)
