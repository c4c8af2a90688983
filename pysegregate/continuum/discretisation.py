"""Conservative, bounded finite-volume discretisation of the segregation-diffusion equation.

    df/dt = -d/dy [ f v_seg(f) - D(f) df/dy ],   v_seg = (1 - f) w,   zero flux at y = 0 and H.

Unknowns are cell averages f_j. The total flux F_i is evaluated only at the interior faces (the
base and surface fluxes are exactly zero, so v_seg is never needed where it diverges):

    F_i = w_i f_i^- (1 - f_i^+)  -  D_i (f_{i+1} - f_i) / dy,

* f_i^- (f_i^+) is the value of cell i (i + 1) reconstructed at face i with the van Leer slope
  s_j = 2 a b / (a + b) if a b > 0 else 0 (a, b the backward and forward differences; zero slope
  in the two boundary cells). The reconstruction stays between the neighbouring cell values.
* Large grains rise from the cell below, small grains sink from the cell above: the segregation
  flux is increasing in f^- and decreasing in f^+ (monotone, Gray-Thornton splitting), and it
  vanishes when the cell below has no large or the cell above no small grains. With the limiter
  this keeps 0 <= f <= 1 (a cell at 1 has zero slope, so nothing enters it), without clipping;
  the time integrator rejects any step that leaves [-BOUND_TOL, 1 + BOUND_TOL] (round-off).
* w_i and D_i are the closures at the face composition (f_i + f_{i+1}) / 2 and the flow state.
* Second order on smooth solutions (first order only at extrema, where the limiter acts).
* Conservative: dy * sum_j df_j/dt = 0 to round-off; the Jacobian's columns sum to zero, so each
  Newton update conserves mass too.

:meth:`SegregationOperator.rhs` and :meth:`SegregationOperator.jacobian` are pure functions of
``(f, state)``; see :mod:`pysegregate.continuum.flow` for the flow-state interface. The Jacobian
is exact (penta-diagonal) in the layout of :func:`scipy.linalg.solve_banded` with (l, u) = (2, 2).
"""

from __future__ import annotations

import numpy as np

from pysegregate.continuum.flow import FlowState
from pysegregate.continuum.grid import Grid

__all__ = ["SegregationOperator", "SegregationSystem", "BANDS", "BOUND_TOL"]

BANDS = (2, 2)
"""Lower and upper bandwidths of :meth:`SegregationOperator.jacobian`."""

BOUND_TOL = 1e-12
"""Round-off allowance of the bounds 0 <= f <= 1 (see :meth:`SegregationSystem.check`)."""


def _van_leer(f: np.ndarray, derivatives: bool):
    """Limited slopes of the inner cells (and, if asked, their derivatives).

    s = 2 a b / (a + b) if a b > 0 else 0, a = f_j - f_{j-1}, b = f_{j+1} - f_j;
    ds/da = 2 b^2 / (a + b)^2, ds/db = 2 a^2 / (a + b)^2 where a b > 0 (written with the ratios
    a / (a + b), b / (a + b) <= 1, so tiny differences neither overflow nor divide by zero).
    Returns s, or (s, ds/da, ds/db), each of shape (cells - 2,).
    """
    diff = f[1:] - f[:-1]
    a, b = diff[:-1], diff[1:]
    ab = a * b
    same = ab > 0.0
    total = np.where(same, a + b, 1.0)
    s = same * (2.0 * ab / total)
    if not derivatives:
        return s
    ra, rb = a / total, b / total
    return s, same * (2.0 * rb * rb), same * (2.0 * ra * ra)


class SegregationOperator:
    """The finite-volume right-hand side df/dt = R(f; flow state) and its Jacobian.

    Parameters
    ----------
    grid : Grid
    segregation : callable
        ``segregation(f_face, state) -> (w, dw/df)``, see :mod:`~.closures` (scalars allowed).
    diffusion : callable
        ``diffusion(f_face, state) -> (D, dD/df)``.
    """

    def __init__(self, grid: Grid, segregation, diffusion):
        self.grid = grid
        self.segregation = segregation
        self.diffusion = diffusion

    @staticmethod
    def _reconstruct(f: np.ndarray, slope: np.ndarray):
        """Face states f^- (from below) and f^+ (from above) for the inner-cell slopes."""
        half = 0.5 * slope
        lower = f[:-1].copy()
        upper = f[1:].copy()
        lower[1:] += half
        upper[:-1] -= half
        return lower, upper

    def face_flux(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """Total upward flux of the large species at the interior faces, shape (cells - 1,)."""
        lower, upper = self._reconstruct(f, _van_leer(f, False))
        mean = 0.5 * (f[:-1] + f[1:])
        w = self.segregation(mean, state)[0]
        d = self.diffusion(mean, state)[0]
        return w * lower * (1.0 - upper) - (d / self.grid.dy) * (f[1:] - f[:-1])

    def rhs(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """df/dt per cell, shape (cells,)."""
        flux = self.face_flux(f, state)
        out = np.empty_like(f)
        out[0] = -flux[0]
        np.subtract(flux[:-1], flux[1:], out=out[1:-1])
        out[-1] = flux[-1]
        out *= 1.0 / self.grid.dy
        return out

    def jacobian(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """d rhs / d f as a (5, cells) banded array for ``solve_banded((2, 2), ...)``."""
        dy = self.grid.dy
        n = f.size
        slope, ds_da, ds_db = _van_leer(f, True)
        lower, upper = self._reconstruct(f, slope)
        mean = 0.5 * (f[:-1] + f[1:])
        w, dw = self.segregation(mean, state)
        d, dd = self.diffusion(mean, state)
        grad = (f[1:] - f[:-1]) / dy
        # dF_i/df through the reconstructed states, the face-mean composition and the gradient
        d_lower = w * (1.0 - upper) / dy
        d_upper = -w * lower / dy
        d_mean = 0.5 * (dw * lower * (1.0 - upper) - dd * grad) / dy
        central = d_mean + d / dy**2
        # c[m][i] = dF_i / df_{i+m}; the slope of cell j (1 <= j <= n-2) is ds_da/ds_db[j - 1]
        c_m1 = np.zeros(n - 1)
        c_0 = d_lower + central
        c_1 = d_upper + d_mean - d / dy**2
        c_2 = np.zeros(n - 1)
        # slope of the lower cell i (faces 1 .. n-2) enters f^- = f_i + s_i / 2
        lo = d_lower[1:]
        c_m1[1:] -= 0.5 * lo * ds_da
        c_0[1:] += 0.5 * lo * (ds_da - ds_db)
        c_1[1:] += 0.5 * lo * ds_db
        # slope of the upper cell i + 1 (faces 0 .. n-3) enters f^+ = f_{i+1} - s_{i+1} / 2
        up = d_upper[:-1]
        c_0[:-1] += 0.5 * up * ds_da
        c_1[:-1] -= 0.5 * up * (ds_da - ds_db)
        c_2[:-1] -= 0.5 * up * ds_db
        # face i adds +dF_i/dy to row i + 1 and -dF_i/dy to row i (band row = 2 + row - col)
        ab = np.zeros((5, n))
        ab[4, : n - 2] = c_m1[1:]
        ab[3, : n - 2] -= c_m1[1:]
        ab[3, : n - 1] += c_0
        ab[2, : n - 1] -= c_0
        ab[2, 1:] += c_1
        ab[1, 1:] -= c_1
        ab[1, 2:] += c_2[:-1]
        ab[0, 2:] -= c_2[:-1]
        return ab


class SegregationSystem:
    """The semi-discrete system df/dt = R(f; flow.state(f)) for :func:`~.timestep.integrate`.

    Parameters
    ----------
    operator : SegregationOperator
    flow : flow model or None
        Anything with ``state(f) -> FlowState``; None when no closure reads the flow.
    """

    bands = BANDS

    def __init__(self, operator: SegregationOperator, flow=None):
        self.operator, self.flow = operator, flow

    def flow_state(self, f: np.ndarray) -> FlowState | None:
        """The flow state for the composition ``f`` (None without a flow model)."""
        return None if self.flow is None else self.flow.state(f)

    def rhs(self, f: np.ndarray) -> np.ndarray:
        """df/dt."""
        return self.operator.rhs(f, self.flow_state(f))

    def jacobian(self, f: np.ndarray) -> np.ndarray:
        """Banded d(df/dt)/df."""
        return self.operator.jacobian(f, self.flow_state(f))

    @staticmethod
    def check(f: np.ndarray) -> bool:
        """True if -BOUND_TOL <= f <= 1 + BOUND_TOL everywhere.

        The time integrator rejects (and shortens) a step that breaks this; nothing is clipped.
        The allowance admits only the round-off of the banded solves: where the exact solution is
        0 to within 1e-20 or so (the far side of a step profile), a solve returns +-1e-20.
        """
        return bool(f.min() >= -BOUND_TOL and f.max() <= 1.0 + BOUND_TOL)
