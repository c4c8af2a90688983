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
  this keeps 0 <= f <= 1 (a cell at 1 has zero slope, so nothing enters it), without clipping.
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

__all__ = ["SegregationOperator", "SegregationSystem", "BANDS"]

BANDS = (2, 2)
"""Lower and upper bandwidths of :meth:`SegregationOperator.jacobian`."""


def _van_leer(f: np.ndarray):
    """Limited slopes s_j and their derivatives ds/da, ds/db (a = f_j - f_{j-1}, b = f_{j+1} - f_j)."""
    a, b = np.diff(f)[:-1], np.diff(f)[1:]
    ab = a * b
    same = ab > 0.0
    total = np.where(same, a + b, 1.0)
    s = np.zeros_like(f)
    ds_da = np.zeros_like(f)
    ds_db = np.zeros_like(f)
    s[1:-1] = np.where(same, 2.0 * ab / total, 0.0)
    ds_da[1:-1] = np.where(same, 2.0 * (b / total) ** 2, 0.0)
    ds_db[1:-1] = np.where(same, 2.0 * (a / total) ** 2, 0.0)
    return s, ds_da, ds_db


class SegregationOperator:
    """The finite-volume right-hand side df/dt = R(f; flow state) and its Jacobian.

    Parameters
    ----------
    grid : Grid
    segregation : callable
        ``segregation(f_face, state) -> (w, dw/df)``, see :mod:`~.closures`.
    diffusion : callable
        ``diffusion(f_face, state) -> (D, dD/df)``.
    """

    def __init__(self, grid: Grid, segregation, diffusion):
        self.grid = grid
        self.segregation = segregation
        self.diffusion = diffusion

    def _faces(self, f: np.ndarray, state: FlowState | None):
        slope, ds_da, ds_db = _van_leer(f)
        lower = f[:-1] + 0.5 * slope[:-1]
        upper = f[1:] - 0.5 * slope[1:]
        mean = 0.5 * (f[:-1] + f[1:])
        w, dw = self.segregation(mean, state)
        d, dd = self.diffusion(mean, state)
        return slope, ds_da, ds_db, lower, upper, w, dw, d, dd

    def face_flux(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """Total upward flux of the large species at the interior faces, shape (cells - 1,)."""
        _, _, _, lower, upper, w, _, d, _ = self._faces(f, state)
        return w * lower * (1.0 - upper) - d * np.diff(f) / self.grid.dy

    def rhs(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """df/dt per cell, shape (cells,)."""
        flux = self.face_flux(f, state)
        out = np.empty_like(f)
        out[0] = -flux[0]
        out[1:-1] = -np.diff(flux)
        out[-1] = flux[-1]
        return out / self.grid.dy

    def jacobian(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """d rhs / d f as a (5, cells) banded array for ``solve_banded((2, 2), ...)``."""
        dy = self.grid.dy
        _, ds_da, ds_db, lower, upper, w, dw, d, dd = self._faces(f, state)
        grad = np.diff(f) / dy
        # dF_i / d f_{i+m}, m = -1, 0, 1, 2, through the reconstructed states, the face-mean
        # composition (closures) and the central gradient.
        d_lower = w * (1.0 - upper)
        d_upper = -w * lower
        d_mean = 0.5 * (dw * lower * (1.0 - upper) - dd * grad)
        sa_lo, sb_lo = ds_da[:-1], ds_db[:-1]  # slope of cell i
        sa_up, sb_up = ds_da[1:], ds_db[1:]  # slope of cell i + 1
        c = {
            -1: d_lower * (-0.5 * sa_lo),
            0: d_lower * (1.0 + 0.5 * (sa_lo - sb_lo)) + d_upper * (0.5 * sa_up) + d_mean + d / dy,
            1: d_lower * (0.5 * sb_lo) + d_upper * (1.0 - 0.5 * (sa_up - sb_up)) + d_mean - d / dy,
            2: d_upper * (-0.5 * sb_up),
        }
        n = f.size
        ab = np.zeros((5, n))
        faces = np.arange(n - 1)
        for m, cm in c.items():
            cols = faces + m
            ok = (cols >= 0) & (cols < n)
            # face i adds +dF_i/dy to row i + 1 and -dF_i/dy to row i
            ab[3 - m, cols[ok]] += cm[ok] / dy
            ab[2 - m, cols[ok]] -= cm[ok] / dy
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

    def _state(self, f):
        return None if self.flow is None else self.flow.state(f)

    def rhs(self, f: np.ndarray) -> np.ndarray:
        """df/dt."""
        return self.operator.rhs(f, self._state(f))

    def jacobian(self, f: np.ndarray) -> np.ndarray:
        """Banded d(df/dt)/df."""
        return self.operator.jacobian(f, self._state(f))

    @staticmethod
    def check(f: np.ndarray) -> bool:
        """True if 0 <= f <= 1 everywhere (a step that breaks this is rejected, never clipped)."""
        return bool(f.min() >= 0.0 and f.max() <= 1.0)
