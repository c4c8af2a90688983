"""The segregation-diffusion equations of N species, discretised as the binary ones are.

    df_i/dt = -d/dy [ sum_j f_i f_j (w_i - w_j) - D df_i/dy ],  i = 1 .. N,  zero flux at y = 0, H,

with the drift velocities w_i and D from :mod:`.species_closures`. The unknowns are the cell
averages of the first N - 1 species; the last is their complement, so sum_i f_i = 1 to round-off.

* Each species is reconstructed at the faces as f_L is in :mod:`.discretisation` (kappa = 1/3
  face values with the smooth limiter, the limited wall slopes; the wall slopes weighted by
  :func:`~.discretisation.wall_damping` of the wall face's largest pairwise cell Peclet number).
* The segregation flux is a sum of pairwise exchanges, each upwinded as in the Gray-Thornton
  splitting: for w_i > w_j species i rises from the cell below and j sinks from the cell above,
      F_ij = (w_i - w_j)^+ f_i^- f_j^+ + (w_i - w_j)^- f_i^+ f_j^-,   F_ji = -F_ij,
  so the species fluxes sum to zero in every face (zero net volume flux), a species absent on
  its upwind side is not carried, and the scheme is conservative for every species.
* The Jacobian is a finite-difference one, coloured: one column of each group of 6 (N - 1) - 1
  is perturbed together, as the flux at a face depends on the two cells on either side; the
  hydrostatic pressure (a column sum, non-local) is held at its value for the unperturbed state,
  a small part of the Jacobian that Newton's iteration does without.

For two species of equal density this is the binary scheme (to round-off); the binary solver is
used for those (its Jacobian is exact and it has a compiled path).
"""

from __future__ import annotations

import numpy as np

from pysegregate.continuum.discretisation import BOUND_TOL, _offsets, wall_damping
from pysegregate.continuum.grid import Grid

__all__ = ["SpeciesOperator", "SpeciesSystem"]

#: Relative step of the finite-difference Jacobian (about the square root of the machine epsilon).
FD_STEP = 1.5e-8


class SpeciesOperator:
    """df/dt of all N species for a cell composition F (cells, N) and a flow state.

    Parameters
    ----------
    grid : Grid
    segregation : callable
        ``segregation(f_face, state) -> w`` (faces, N).
    diffusion : callable
        ``diffusion(f_face, state) -> D`` (faces,).
    """

    def __init__(self, grid: Grid, segregation, diffusion):
        self.grid, self.segregation, self.diffusion = grid, segregation, diffusion

    def _faces(self, F: np.ndarray, w: np.ndarray, D: np.ndarray):
        """Face values of every species from below and from above, (faces, N) each."""
        dy = self.grid.dy
        spread = w.max(axis=1) - w.min(axis=1)  # largest pairwise drift difference per face
        chi_base = wall_damping(spread[0], 0.0, D[0], 0.0, dy)[0]
        chi_top = wall_damping(spread[-1], 0.0, D[-1], 0.0, dy)[0]
        below, above = np.empty((F.shape[0] - 1, F.shape[1])), np.empty((F.shape[0] - 1, F.shape[1]))
        for i in range(F.shape[1]):
            s_up, s_dn = _offsets(F[:, i], False)
            s_up[0] *= chi_base
            s_dn[-1] *= chi_top
            below[:, i] = F[:-1, i] + 0.5 * s_up[:-1]
            above[:, i] = F[1:, i] - 0.5 * s_dn[1:]
        return below, above

    def face_fluxes(self, F: np.ndarray, state) -> np.ndarray:
        """Upward flux of every species at the interior faces, (faces, N); rows sum to zero."""
        face = 0.5 * (F[1:] + F[:-1])
        w = self.segregation(face, state)
        D = np.broadcast_to(self.diffusion(face, state), (face.shape[0],))
        below, above = self._faces(F, w, D)
        flux = -(D / self.grid.dy)[:, None] * np.diff(F, axis=0)
        flux[:, -1] = -flux[:, :-1].sum(axis=1)  # the complement's: the same to round-off
        n = F.shape[1]
        for i in range(n):
            for j in range(i + 1, n):
                dw = w[:, i] - w[:, j]
                exchange = (np.maximum(dw, 0.0) * below[:, i] * above[:, j]
                            + np.minimum(dw, 0.0) * above[:, i] * below[:, j])
                flux[:, i] += exchange
                flux[:, j] -= exchange
        return flux

    def rhs(self, F: np.ndarray, state) -> np.ndarray:
        """dF/dt per cell, (cells, N)."""
        flux = self.face_fluxes(F, state)
        out = np.empty_like(F)
        out[0] = -flux[0]
        out[1:-1] = flux[:-1] - flux[1:]
        out[-1] = flux[-1]
        return out / self.grid.dy


class SpeciesSystem:
    """The semi-discrete system of N species for :func:`~.timestep.integrate`.

    The state y holds the first N - 1 species, cell by cell (y[j (N - 1) + i] = f_i in cell j);
    the last species is 1 - sum of the others.

    Parameters
    ----------
    operator : SpeciesOperator
    species : int
        N >= 2.
    flow : SpeciesQuasiSteadyFlow or None
        None when no closure reads the flow.
    """

    #: Newton iterations of a step's two stages beyond which the next step refreshes the Jacobian.
    #: The coloured finite-difference Jacobian costs 6 (N - 1) - 1 right-hand sides, so it is
    #: kept while the stages converge in two iterations each: 2.1x (N = 3) and 1.7x (N = 4) less
    #: CPU than refreshing after any second iteration, with the same steady error
    #: (benchmarks/bench_species.py).
    refresh_iterations = 4

    def __init__(self, operator: SpeciesOperator, species: int, flow=None):
        self.operator, self.species, self.flow = operator, species, flow
        m = species - 1
        self.bands = (3 * m - 1, 3 * m - 1)

    def fractions(self, y: np.ndarray) -> np.ndarray:
        """All N fractions (..., cells, N) of states y (..., cells (N - 1))."""
        m = self.species - 1
        head = y.reshape(*y.shape[:-1], -1, m)
        return np.concatenate([head, 1.0 - head.sum(axis=-1, keepdims=True)], axis=-1)

    def state_vector(self, F: np.ndarray) -> np.ndarray:
        """The state y of the cell composition F (cells, N)."""
        return np.ascontiguousarray(F[:, :-1]).ravel()

    def flow_state(self, F: np.ndarray, pressure=None):
        """The flow state for the composition F (None without a flow model)."""
        return None if self.flow is None else self.flow.state(F, pressure)

    def rhs(self, y: np.ndarray) -> np.ndarray:
        """dy/dt."""
        F = self.fractions(y)
        return self.operator.rhs(F, self.flow_state(F))[:, :-1].ravel()

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        """Banded d(dy/dt)/dy by coloured finite differences (pressure held; module notes)."""
        lower, upper = self.bands
        n = y.size
        F = self.fractions(y)
        pressure = None if self.flow is None else self.flow.pressure(F)

        def rate(x):
            G = self.fractions(x)
            return self.operator.rhs(G, self.flow_state(G, pressure))[:, :-1].ravel()

        base = rate(y)
        step = FD_STEP * np.maximum(np.abs(y), 1.0)
        ab = np.zeros((lower + upper + 1, n))
        width = lower + upper + 1
        for colour in range(min(width, n)):
            cols = np.arange(colour, n, width)
            x = y.copy()
            x[cols] += step[cols]
            change = rate(x) - base
            for offset in range(-upper, lower + 1):
                rows = cols + offset
                keep = (rows >= 0) & (rows < n)
                ab[upper + offset, cols[keep]] = change[rows[keep]] / step[cols[keep]]
        return ab

    def check(self, y: np.ndarray) -> bool:
        """True if every species (the complement included) lies in [-BOUND_TOL, 1 + BOUND_TOL]."""
        F = self.fractions(y)
        return bool(F.min() >= -BOUND_TOL and F.max() <= 1.0 + BOUND_TOL)
