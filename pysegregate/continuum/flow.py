"""Flow models: where the segregation solver gets the shear rate and the shear stress.

Interface (stable; the transient momentum balance of ``momentum.py`` codes against it)
-------------------------------------------------------------------------------------
The segregation-diffusion operator needs, at the interior faces of its :class:`~.grid.Grid`
(``grid.faces``, shape ``(cells - 1,)``), only two flow quantities:

* ``gammadot``: the shear rate |du/dy| in sqrt(g/d);
* ``tau``: the shear-stress magnitude |tau_yx| in m g / d^2 (used by ``particle_force`` through
  the viscosity eta = |tau| / gammadot).

They travel in a :class:`FlowState`. A flow model is any object with

``state(f) -> FlowState``
    the flow at the faces for the cell composition ``f`` (shape ``(cells,)``). ``FlowState.
    dgammadot_df`` may give d gammadot / d f_face (f_face = mean of the two cells of a face) when
    the shear rate is a closed-form function of the composition (the quasi-steady model: gammadot
    = I sqrt(P / rho) / d_mix); a model whose flow is frozen over a segregation step returns None.

``needs_flow`` on a closure says whether it reads the state at all (constant closures do not).

How to couple a transient momentum balance: keep u(y, t) on the same grid, compute gammadot and
|tau| at the interior faces, wrap them with :class:`FrozenFlow` (or any object with ``state``),
and call :meth:`~.discretisation.SegregationOperator.rhs` / ``.jacobian`` with ``(f, state)``:
those are plain functions of the composition and the flow state, independent of any time loop.
:func:`~.timestep.integrate` advances any ``system`` with ``rhs(y)``, ``jacobian(y)`` (banded,
``system.bands = (lower, upper)`` in the layout of :func:`scipy.linalg.solve_banded`) and
``check(y)`` (a bool, False rejects the step), so a coupled (f, u) system can reuse it. Use
:meth:`~.discretisation.SegregationSystem.check` for f (bounds up to ``BOUND_TOL``): a strict
``f >= 0`` rejects the +-1e-20 round-off of the banded solves where f is 0 or 1 to within that,
and the steps then shrink without end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pysegregate.continuum.closures import RHO, JopRheology, d_mix
from pysegregate.continuum.grid import Grid

__all__ = ["FlowState", "FrozenFlow", "QuasiSteadyFlow", "bagnold_kinematics"]


@dataclass(frozen=True)
class FlowState:
    """Shear rate and shear-stress magnitude at the interior faces.

    Attributes
    ----------
    gammadot : ndarray, shape (cells - 1,)
        Shear rate in sqrt(g/d), > 0.
    tau : ndarray, shape (cells - 1,)
        |tau_yx| in m g / d^2, > 0.
    dgammadot_df : ndarray or None
        d gammadot / d f_face, or None if the flow does not depend on the composition.
    """

    gammadot: np.ndarray
    tau: np.ndarray
    dgammadot_df: np.ndarray | None = None


@dataclass(frozen=True)
class FrozenFlow:
    """A flow model returning a fixed :class:`FlowState` (e.g. from a momentum solver)."""

    flow: FlowState

    def state(self, f: np.ndarray) -> FlowState:
        """The stored state, whatever ``f``."""
        return self.flow


def bagnold_kinematics(grid: Grid, root_scale: float, inertial, diameter, slip=0.0, depth=None):
    """u_x and du/dy at the cell centres of the steady chute flow gammadot = I sqrt(P / rho) / d_mix.

    P / rho = phi g cos(theta) e with e the depth H - y (equal densities), so gammadot =
    I root_scale sqrt(e) / d_mix with ``root_scale`` = sqrt(phi cos(theta)); u_x = u_b + int_0^y
    gammadot dy', integrated exactly within each cell at the cell's I and d_mix (the e^(1/2)
    profile). ``inertial``, ``diameter`` broadcast over (..., cells); ``slip`` is the basal velocity
    u_b (..., 1); ``depth`` gives e at each cell's lower face (..., cells) when the density varies
    (e falls by dy across every cell), by default H - y.
    """
    coeff = root_scale * inertial / diameter
    if depth is None:
        lower, centre = grid.height - np.arange(grid.cells) * grid.dy, grid.height - grid.centres
    else:
        lower, centre = depth, depth - 0.5 * grid.dy
    increments = coeff * (2.0 / 3.0) * (lower**1.5 - np.maximum(lower - grid.dy, 0.0) ** 1.5)
    half = coeff * (2.0 / 3.0) * (lower**1.5 - centre**1.5)  # from the lower face to the centre
    return slip + np.cumsum(increments, axis=-1) - increments + half, coeff * np.sqrt(centre)


class QuasiSteadyFlow:
    """Steady, fully developed flow at every instant (the paper's model).

    tau = phi rho g sin(theta) (H - y), P = phi rho g cos(theta) (H - y), so mu = tan(theta)
    everywhere, I = I0 (tan(theta) - mu_s) / (mu_m - tan(theta)) is uniform and
    gammadot = I sqrt(P / rho) / d_mix(f) (the paper's shear rate with its typo corrected: docs/physics.md).

    Parameters
    ----------
    grid : Grid
    angle : float
        Chute angle theta in radians.
    phi : float
        Solids volume fraction.
    rheology : JopRheology
    size_ratio : float
        r = d_L / d.
    """

    def __init__(self, grid: Grid, angle: float, phi: float, rheology: JopRheology, size_ratio: float):
        depth = grid.height - grid.faces
        self.grid = grid
        self.inertial_number = rheology.inertial_number(math.tan(angle))
        self.size_ratio = size_ratio
        self.root_scale = math.sqrt(phi * math.cos(angle))
        self.tau = phi * RHO * math.sin(angle) * depth
        self.gammadot_mono = self.inertial_number * np.sqrt(phi * math.cos(angle) * depth)

    @classmethod
    def from_sections(cls, grid: Grid, flow, rheology, mixture) -> "QuasiSteadyFlow":
        """Build from the scene's ``flow``, ``rheology`` (its small-grain law) and ``mixture`` sections."""
        return cls(grid, flow.angle, flow.phi, JopRheology.from_section(rheology), mixture.size_ratio)

    def state(self, f: np.ndarray) -> FlowState:
        """Flow for the cell composition ``f``."""
        dmix = d_mix(0.5 * (f[1:] + f[:-1]), self.size_ratio)
        gammadot = self.gammadot_mono / dmix
        return FlowState(gammadot, self.tau, -gammadot * (self.size_ratio - 1.0) / dmix)

    def kinematics(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u_x and du/dy at the cell centres for compositions ``f`` (..., cells); no slip."""
        return bagnold_kinematics(self.grid, self.root_scale, self.inertial_number, d_mix(f, self.size_ratio))
