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

:func:`pysegregate.analysis.rheology.fit_mixture_rheology` measures I(f) and u_b(f_0) in
reduced DEM fields.
"""

from __future__ import annotations

import math

import numpy as np

from pysegregate.continuum.closures import RHO, JopRheology, d_mix
from pysegregate.continuum.flow import FlowState, bagnold_kinematics
from pysegregate.continuum.grid import Grid
from pysegregate.scene import SceneError

__all__ = ["MixtureRheology", "MixtureQuasiSteadyFlow"]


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
    def from_section(cls, rheology) -> "MixtureRheology":
        """Build from the ``rheology`` section (null large values: the small ones)."""
        small = JopRheology.from_section(rheology)
        large = JopRheology(small.mu_s if rheology.mu_s_large is None else rheology.mu_s_large, small.mu_m,
                            small.I0 if rheology.I0_large is None else rheology.I0_large)
        return cls(small, large, rheology.slip_small, rheology.slip_large)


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

    @classmethod
    def from_sections(cls, grid: Grid, flow, rheology, mixture) -> "MixtureQuasiSteadyFlow":
        """Build from the scene's ``flow``, ``rheology`` and ``mixture`` sections."""
        return cls(grid, flow.angle, flow.phi, MixtureRheology.from_section(rheology), mixture.size_ratio)

    def state(self, f: np.ndarray) -> FlowState:
        """Flow at the faces for the cell composition ``f`` (d gammadot / d f_face included)."""
        face = 0.5 * (f[1:] + f[:-1])
        inertial, slope = self.rheology.inertial_number(self.mu, face)
        dmix = d_mix(face, self.size_ratio)
        gammadot = inertial * self.root / dmix
        return FlowState(gammadot, self.tau, self.root * (slope / dmix - inertial * (self.size_ratio - 1.0) / dmix**2))

    def kinematics(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u_x and du/dy at the cell centres for compositions ``f`` (..., cells), with the basal slip."""
        inertial = self.rheology.inertial_number(self.mu, f)[0]
        return bagnold_kinematics(self.grid, self.root_scale, inertial, d_mix(f, self.size_ratio),
                                  self.rheology.slip(f[..., :1]))
