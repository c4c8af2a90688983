"""Conservative, bounded finite-volume discretisation of the segregation-diffusion equation.

    df/dt = -d/dy [ f v_seg(f) - D(f) df/dy ],   v_seg = (1 - f) w,   zero flux at y = 0 and H.

Unknowns are cell averages f_j. The total flux F_i is evaluated only at the interior faces (the
base and surface fluxes are exactly zero, so v_seg is never needed where it diverges):

    F_i = w_i f_i^- (1 - f_i^+)  -  D_i (f_{i+1} - f_i) / dy,

* f_i^- (f_i^+) is the value of cell i (i + 1) reconstructed at face i, upwind-biased for the
  species it carries (large grains rise from below, small grains sink from above): the kappa =
  1/3 face value with a smooth limiter (:func:`smooth_limiter`), third order where the limiter
  is inactive, zero offset at an extremum (less numerical diffusion at the fronts than van
  Leer's slopes: docs/numerics.md). The two wall cells have one neighbour only: their slope is
  :func:`wall_slope` (the one-sided difference, limited by the room left before the bound on
  the wall side) times :func:`wall_damping` (which switches it off where the wall face's cell
  Peclet number is large); a zero wall slope would make the wall cells first order.
  The reconstruction stays between the neighbouring cell values.
* Large grains rise from the cell below, small grains sink from the cell above: the segregation
  flux is increasing in f^- and decreasing in f^+ (monotone, Gray-Thornton splitting), and it
  vanishes when the cell below has no large or the cell above no small grains. With the limiter
  this keeps 0 <= f <= 1 (a cell at 1 has zero offsets, so nothing enters it), without clipping;
  the time integrator rejects any step that leaves [-BOUND_TOL, 1 + BOUND_TOL] (round-off).
* w_i and D_i are the closures at the face composition (f_i + f_{i+1}) / 2 and the flow state.
* Second order on smooth solutions, wall cells included (first order only at extrema, where
  the limiter acts).
* Conservative: dy * sum_j df_j/dt = 0 to round-off; the Jacobian's columns sum to zero, so each
  Newton update conserves mass too.

:meth:`SegregationOperator.rhs` and :meth:`SegregationOperator.jacobian` are pure functions of
``(f, state)``; see :mod:`pysegregate.continuum.flow` for the flow-state interface. The Jacobian
is exact (penta-diagonal) in the layout of :func:`scipy.linalg.solve_banded` with (l, u) = (2, 2).
"""

from __future__ import annotations

import math

import numpy as np

from pysegregate.continuum.flow import FlowState
from pysegregate.continuum.grid import Grid

__all__ = ["SegregationOperator", "SegregationSystem", "BANDS", "BOUND_TOL"]

BANDS = (2, 2)
"""Lower and upper bandwidths of :meth:`SegregationOperator.jacobian`."""

WALL_ROOM = 1e-6
"""Scale below which a wall cell's distance to a bound is squeezed (see :func:`wall_slope`)."""

BOUND_TOL = 1e-12
"""Round-off allowance of the bounds 0 <= f <= 1 (see :meth:`SegregationSystem.check`)."""


def wall_slope(wall: float, inner: float):
    """Limited slope of a wall cell towards the interior, and its derivatives (d/d wall, d/d inner).

    sigma = b d / sqrt(b^2 + d^2), b = f_inner - f_wall, d = room^2 / (room + WALL_ROOM) with room
    the distance of f_wall to the bound on the wall side (f_wall if b > 0, the profile falling
    towards the wall; 1 - f_wall otherwise): a smooth minimum of the one-sided difference and the
    room left before the bound (the squeeze by WALL_ROOM takes the slope to zero faster within
    round-off-and-tolerance noise of a bound).
    sigma = b (1 - b^2 / (2 d^2) + ...) is the one-sided difference to O(dy^2), so the wall cells
    are second order like the inner ones; |sigma| <= min(|b|, d), so the wall cell's face values
    stay between its neighbour and the bound, and a wall cell at 0 or 1 has zero slope. sigma is
    C^1 (also at b = 0, where d switches) with d sigma / db = (d / T)^3 and d sigma / dd =
    (b / T)^3, T = sqrt(b^2 + d^2), both of magnitude <= 1, so it stays Newton-friendly where
    round-off noise sits next to a bound (a clipped extrapolation does not). A sharper squeeze
    (b d / (|b| + d)) cut the slope too early in the base boundary layer of a mixed start
    (docs/numerics.md, wall cells).
    Plain scalar arithmetic (the compiled path jit-compiles this very function).
    """
    b = inner - wall
    falling = b > 0.0 or (b == 0.0 and wall < 0.5)  # on a flat stretch: towards the nearer bound
    room = wall if falling else 1.0 - wall
    if room <= 0.0:
        return 0.0, 0.0, 0.0
    d = room * room / (room + WALL_ROOM)
    dd_dwall = (1.0 if falling else -1.0) * room * (room + 2.0 * WALL_ROOM) / (room + WALL_ROOM) ** 2
    total = math.hypot(b, d)  # no under- or overflow of b^2 + d^2
    if total == 0.0:
        return 0.0, 0.0, 0.0
    ds_db = (d / total) ** 3
    ds_dd = (b / total) ** 3
    return b * (d / total), ds_dd * dd_dwall - ds_db, ds_db


def wall_damping(w: float, dw: float, d: float, dd: float, dy: float):
    """Weight chi of a wall cell's slope, and d chi / d f_face, from the wall face's cell Peclet.

    chi = 1 / (1 + (P / 2)^4), P = w dy / D at the interior face next to the wall. The wall cell's
    slope feeds back on its neighbour against the upwind direction (anti-diffusion of size
    ~ w / (2 dy)); diffusion (D / dy^2) outweighs it while P < 2, where chi = 1 - O(dy^4) keeps
    second order (chi = 0.9995 at P = 0.3). Where P is large (the particle-force mobility grows like depth^(-1/2) at the
    surface, so P is O(1) there at any resolution) chi -> 0 and the wall cell falls back to the
    zero slope, which keeps the implicit steps stable and within the bounds.
    Plain scalar arithmetic (the compiled path jit-compiles this very function).
    """
    half = 0.5 * w * dy / d
    chi = 1.0 / (1.0 + half**4)
    dhalf = 0.5 * dy * (dw * d - w * dd) / (d * d)
    return chi, -4.0 * half**3 * chi * chi * dhalf


def smooth_limiter(a, b):
    """L(a, b) = 2 p q / (q^2 - 2 p q + 4 p^2), p = a b, q = a^2 + b^2, for a b > 0.

    The face offsets of a cell with backward and forward differences a and b are
    (a + 2 b) / 6 * L (upper face) and (b + 2 a) / 6 * L (lower face): unlimited (L = 1), the
    third-order kappa = 1/3 face values of van Leer's MUSCL family. With r = b / a and
    u = r + 1/r, L = 1 - (u - 2)^2 / (u^2 - 2 u + 4), so phi(r) = (1 + 2 r) L / 3 equals the
    kappa = 1/3 value to O((r - 1)^4) (98.6 % of it at r = 1.65, the ratio on the logistic at cell
    Peclet 0.5); phi <= 0.661 (2 r) keeps the face value between the cell and its downwind
    neighbour, and phi <= 1.882 < 2. L is symmetric and homogeneous of degree 0: callers pass the
    differences scaled by max(|a|, |b|). Plain arithmetic on scalars or arrays (the compiled path
    jit-compiles this very function).
    """
    p, q = a * b, a * a + b * b
    return 2.0 * p * q / (q * q - 2.0 * p * q + 4.0 * p * p)


def smooth_limiter_gradient(a, b):
    """(L, dL/da, dL/db) of :func:`smooth_limiter` at the scaled differences a, b."""
    p, q = a * b, a * a + b * b
    num, den = 2.0 * p * q, q * q - 2.0 * p * q + 4.0 * p * p
    dnum_a, dnum_b = 2.0 * b * q + 4.0 * a * p, 2.0 * a * q + 4.0 * b * p
    dden_a = 4.0 * a * q - 2.0 * b * q - 4.0 * a * p + 8.0 * p * b
    dden_b = 4.0 * b * q - 2.0 * a * q - 4.0 * b * p + 8.0 * p * a
    den2 = den * den
    return num / den, (dnum_a * den - num * dden_a) / den2, (dnum_b * den - num * dden_b) / den2


def _offsets(f: np.ndarray, derivatives: bool):
    """Face offsets of all cells, twice the distance of the face values from the cell average.

    f^- = f_j + s_up / 2 at cell j's upper face (large grains rise: upwind from below) and
    f^+ = f_j - s_dn / 2 at its lower face, with the :func:`smooth_limiter`; zero at extrema.
    Wall cells: :func:`wall_slope` (s_up of the base cell, s_dn of the top cell). Returns
    (s_up, s_dn), with derivatives also ``up`` and ``dn``, each the list of d/df_{j-1}, d/df_j,
    d/df_{j+1} arrays.
    """
    diff = np.diff(f)
    a, b = np.concatenate(([0.0], diff)), np.concatenate((diff, [0.0]))
    same = a * b > 0.0
    m = np.where(same, np.maximum(np.abs(a), np.abs(b)), 1.0)
    sa, sb = np.where(same, a / m, 1.0), np.where(same, b / m, 1.0)
    c_up, c_dn = (a + 2.0 * b) / 3.0, (b + 2.0 * a) / 3.0
    if derivatives:
        L, L_a, L_b = smooth_limiter_gradient(sa, sb)
        L_a, L_b = same * L_a / m, same * L_b / m
    else:
        L = smooth_limiter(sa, sb)
    L = same * L
    s_up, s_dn = c_up * L, c_dn * L
    base, base_wall, base_inner = wall_slope(f[0], f[1])
    top, top_wall, top_inner = wall_slope(f[-1], f[-2])
    s_up[0], s_dn[-1] = base, -top
    if not derivatives:
        return s_up, s_dn
    up_a, up_b = L / 3.0 + c_up * L_a, 2.0 * L / 3.0 + c_up * L_b
    dn_a, dn_b = 2.0 * L / 3.0 + c_dn * L_a, L / 3.0 + c_dn * L_b
    up = [-up_a, up_a - up_b, up_b]
    dn = [-dn_a, dn_a - dn_b, dn_b]
    up[1][0], up[2][0] = base_wall, base_inner
    dn[0][-1], dn[1][-1] = -top_inner, -top_wall
    return s_up, s_dn, up, dn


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
    def _reconstruct(f: np.ndarray, offsets):
        """Face states f^- (from below) and f^+ (from above) at the interior faces."""
        s_up, s_dn = offsets[0], offsets[1]
        return f[:-1] + 0.5 * s_up[:-1], f[1:] - 0.5 * s_dn[1:]

    def _closures(self, f: np.ndarray, state: FlowState | None):
        """(w, dw/df, D, dD/df) at the interior faces, on the face-mean composition."""
        mean = 0.5 * (f[:-1] + f[1:])
        w, dw = self.segregation(mean, state)
        d, dd = self.diffusion(mean, state)
        shape = mean.shape
        return tuple(np.broadcast_to(np.asarray(x, dtype=float), shape) for x in (w, dw, d, dd))

    def _damped_offsets(self, f, closures, derivatives: bool):
        """:func:`_offsets` with the wall cells weighted by :func:`wall_damping`."""
        out = _offsets(f, derivatives)
        s_up, s_dn = out[0], out[1]
        w, dw, d, dd = closures
        dy = self.grid.dy
        chi_b, dchi_b = wall_damping(w[0], dw[0], d[0], dd[0], dy)
        chi_t, dchi_t = wall_damping(w[-1], dw[-1], d[-1], dd[-1], dy)
        base, top = s_up[0], s_dn[-1]
        s_up[0], s_dn[-1] = chi_b * base, chi_t * top
        if not derivatives:
            return s_up, s_dn
        up, dn = out[2], out[3]
        up[1][0] = chi_b * up[1][0] + 0.5 * dchi_b * base
        up[2][0] = chi_b * up[2][0] + 0.5 * dchi_b * base
        dn[1][-1] = chi_t * dn[1][-1] + 0.5 * dchi_t * top
        dn[0][-1] = chi_t * dn[0][-1] + 0.5 * dchi_t * top
        return s_up, s_dn, up, dn

    def face_flux(self, f: np.ndarray, state: FlowState | None) -> np.ndarray:
        """Total upward flux of the large species at the interior faces, shape (cells - 1,)."""
        closures = self._closures(f, state)
        lower, upper = self._reconstruct(f, self._damped_offsets(f, closures, False))
        w, _, d, _ = closures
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
        closures = self._closures(f, state)
        w, dw, d, dd = closures
        s_up, s_dn, up, dn = self._damped_offsets(f, closures, True)
        lower, upper = self._reconstruct(f, (s_up, s_dn))
        grad = (f[1:] - f[:-1]) / dy
        # dF_i/df through the reconstructed states, the face-mean composition and the gradient
        d_lower = w * (1.0 - upper) / dy
        d_upper = -w * lower / dy
        d_mean = 0.5 * (dw * lower * (1.0 - upper) - dd * grad) / dy
        # c[m][i] = dF_i / df_{i+m}: f^- = f_i + s_i / 2 (s_i on f_{i-1..i+1}),
        # f^+ = f_{i+1} - s_{i+1} / 2 (s_{i+1} on f_{i..i+2})
        half_lo, half_up = 0.5 * d_lower, 0.5 * d_upper
        c_m1 = half_lo * up[0][:-1]
        c_0 = d_lower + d_mean + d / dy**2 + half_lo * up[1][:-1] - half_up * dn[0][1:]
        c_1 = d_upper + d_mean - d / dy**2 + half_lo * up[2][:-1] - half_up * dn[1][1:]
        c_2 = -half_up * dn[2][1:]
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
