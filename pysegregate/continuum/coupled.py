"""Segregation coupled both ways with the transient momentum balance (``momentum: transient``).

Unknowns on one :class:`~.grid.Grid`: the large fraction f_j and the velocity u_j of every cell,
interleaved as ``y = [f_0, u_0, f_1, u_1, ...]`` so that the Jacobian is banded with (4, 4)
bands and the (f, u) system runs through the same :func:`~.timestep.integrate` as the
quasi-steady model:

    df/dt = R(f; gammadot(u), |tau|(u, f))     (:class:`~.discretisation.SegregationOperator`)
    du/dt = g sin(theta) + (1/(phi rho)) d tau(u, d_mix(f)) / dy   (:class:`~.momentum.LayerMomentum`)

Coupling, both ways:

* momentum -> segregation: at the interior faces the closures receive the regularised shear rate
  |gammadot|_eps and the matching stress magnitude mu(I_eps) P (their ratio is the regularised
  viscosity, finite at rest, so v_seg ~ gammadot / |tau| never meets 0 / 0). At the tilt
  (u = 0) the shear rate is eps: segregation and diffusion start only as the layer shears.
* segregation -> momentum: d_mix = d [1 + (r - 1) f] (face mean of the two cells) sets I.

The Jacobian is exact: the f-f block is the operator's own Jacobian plus the dependence of |tau|
on d_mix; the f-u block goes through gammadot and |tau| at each face (the flux derivatives with
respect to these two face values are taken by a face-local difference quotient, so any closure
works); the u-u and u-f blocks are analytic. Every f-row contribution is added in divergence form,
so the f part of every Jacobian column sums to zero and each Newton update conserves the large
species exactly, as in the quasi-steady solver.

The transient runner (:func:`~.runners.run_transient`) advances this system.
"""

from __future__ import annotations

import math

import numpy as np

from pysegregate.continuum.closures import RHO, d_mix
from pysegregate.continuum.discretisation import SegregationOperator
from pysegregate.continuum.flow import FlowState
from pysegregate.continuum.momentum import LayerMomentum

__all__ = ["CoupledSystem", "build_coupled"]

_FD_STEP = 1e-7


class CoupledSystem:
    """The (f, u) system for :func:`~pysegregate.continuum.timestep.integrate`.

    Parameters
    ----------
    operator : SegregationOperator
        Segregation-diffusion operator on the grid.
    momentum : LayerMomentum
        Momentum balance on the same cells.
    size_ratio : float
        r = d_L / d, for d_mix = 1 + (r - 1) f.
    """

    bands = (4, 4)
    # the velocity rows are stiff (h lambda ~ 1e4-1e5): R(y_1) would turn the stage's Newton error
    # into backward-sheared faces in the next predictor (timestep.integrate)
    reuse_stage_derivative = True

    def __init__(self, operator: SegregationOperator, momentum: LayerMomentum, size_ratio: float):
        if operator.grid.cells != momentum.cells or not math.isclose(operator.grid.height, momentum.height):
            raise ValueError("the segregation grid and the momentum grid must have the same cells")
        self.operator = operator
        self.momentum = momentum
        self.size_ratio = size_ratio

    @staticmethod
    def split(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f, u) from the interleaved state (last axis)."""
        return y[..., 0::2], y[..., 1::2]

    @staticmethod
    def join(f: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The interleaved state from f and u."""
        y = np.empty(2 * f.size)
        y[0::2], y[1::2] = f, u
        return y

    def d_mix(self, f: np.ndarray) -> np.ndarray:
        """Mean diameter per cell (:func:`~.closures.d_mix`)."""
        return d_mix(f, self.size_ratio)

    def cell_shear_rate(self, u: np.ndarray, f: np.ndarray) -> np.ndarray:
        """du/dy at the cell centres: mean of the cell's two faces (zero at the free surface)."""
        faces = np.append(self.momentum.shear_rate(u, self.d_mix(f), f), 0.0)
        return 0.5 * (faces[1:] + faces[:-1])

    def flow_state(self, f: np.ndarray, u: np.ndarray) -> FlowState:
        """Shear rate and stress magnitude at the interior faces, as the closures receive them."""
        faces = self.momentum.faces(u, self.d_mix(f), f)
        return FlowState(faces.magnitude[1:], faces.friction_stress[1:])

    def rhs(self, y: np.ndarray) -> np.ndarray:
        """d/dt of the interleaved state."""
        f, u = self.split(y)
        return self.join(
            self.operator.rhs(f, self.flow_state(f, u)),
            self.momentum.acceleration(u, self.d_mix(f), f),
        )

    def check(self, y: np.ndarray) -> bool:
        """0 <= f <= 1 and a finite velocity."""
        f, u = self.split(y)
        return bool(np.all(f >= 0.0) and np.all(f <= 1.0) and np.all(np.isfinite(u)))

    def _flux_sensitivities(self, f, state):
        """dF_i / d gammadot_i and dF_i / d tau_i (face-local difference quotients)."""
        flux = self.operator.face_flux(f, state)
        h_g = _FD_STEP * state.gammadot
        h_t = _FD_STEP * state.tau
        d_g = (self.operator.face_flux(f, FlowState(state.gammadot + h_g, state.tau)) - flux) / h_g
        d_t = (self.operator.face_flux(f, FlowState(state.gammadot, state.tau + h_t)) - flux) / h_t
        return d_g, d_t

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        """d rhs / d y in the (9, 2 cells) banded layout of ``solve_banded((4, 4), ...)``."""
        f, u = self.split(y)
        n, m = f.size, self.momentum
        dy, r1 = m.dy, self.size_ratio - 1.0
        d_mix = self.d_mix(f)
        faces = m.faces(u, d_mix, f)
        state = FlowState(faces.magnitude[1:], faces.friction_stress[1:])
        ab = np.zeros((9, 2 * n))

        def add(rows, cols, values):
            np.add.at(ab, (4 + rows - cols, cols), values)

        # f-f: the operator at fixed flow state, in the cell layout (5, n) with (2, 2) bands
        ff = self.operator.jacobian(f, state)
        for off in range(-2, 3):
            cols = np.arange(max(0, off), min(n, n + off))
            add(2 * (cols - off), 2 * cols, ff[2 - off, cols])

        # f-rows through the face values: face i (between cells i, i+1) adds -c/dy to row i and
        # +c/dy to row i+1 for a flux derivative c
        d_g, d_t = self._flux_sensitivities(f, state)
        i = np.arange(n - 1)

        def add_face(face, col, c):
            add(2 * face, col, -c / dy)
            add(2 * face + 2, col, c / dy)

        # |tau| = mu P depends on d_mix at the face, the mean of cells i and i+1
        c = d_t * faces.friction_stress_per_diameter[1:] * 0.5 * r1
        add_face(i, 2 * i, c)
        add_face(i, 2 * i + 2, c)
        # gammadot_eps and |tau| depend on u_{i+1} - u_i
        dmag = faces.gammadot[1:] / faces.magnitude[1:] / dy
        c = d_g * dmag + d_t * faces.friction_stress_per_rate[1:] / dy
        add_face(i, 2 * i + 3, c)
        add_face(i, 2 * i + 1, -c)

        # u-u: the momentum Jacobian (tridiagonal)
        uu = m.jacobian(u, d_mix, f)
        for off in (-1, 0, 1):
            diag = uu.diagonal(off)
            cols = np.arange(max(0, off), min(n, n + off))
            add(2 * (cols - off) + 1, 2 * cols + 1, diag)

        # u-f: du_j/dt = ... + (tau_{j+1} - tau_j) / (phi rho dy), tau_k depends on d_mix at face k
        # (face 0: cell 0; face k >= 1: mean of cells k-1 and k)
        s = faces.stress_per_diameter * r1 / (m.phi * RHO * dy)
        add(np.array([1]), np.array([0]), -s[:1])  # base face into cell 0
        k = np.arange(1, n)
        for col in (2 * (k - 1), 2 * k):
            add(2 * k + 1, col, -0.5 * s[1:])  # face k is the lower face of cell k
            add(2 * (k - 1) + 1, col, 0.5 * s[1:])  # and the upper face of cell k - 1
        if m.mixture is not None:
            self._add_mixture_terms(add, add_face, faces, d_t, f, d_mix)
        return ab

    def _add_mixture_terms(self, add, add_face, faces, d_t, f, d_mix):
        """The Jacobian terms of the mixture rheology: mu_s(f), I0(f) at the faces, slip length l(f_0)."""
        m, n, r1 = self.momentum, f.size, self.size_ratio - 1.0
        i, k = np.arange(n - 1), np.arange(1, n)
        # f rows: |tau| = mu P at the interior face i depends on f_face = (f_i + f_{i+1}) / 2
        c = d_t * faces.friction_stress_per_composition[1:] * 0.5
        add_face(i, 2 * i, c)
        add_face(i, 2 * i + 2, c)
        # u rows: tau at face k (the base face: cell 0; face k >= 1: mean of cells k - 1 and k)
        s = faces.stress_per_composition / (m.phi * RHO * m.dy)
        add(np.array([1]), np.array([0]), -s[:1])
        for col in (2 * (k - 1), 2 * k):
            add(2 * k + 1, col, -0.5 * s[1:])
            add(2 * (k - 1) + 1, col, 0.5 * s[1:])
        # the base shear rate u_0 / (dy / 2 + l_slip + l(f_0)) through l(f_0), at fixed d_mix and via d_mix_0
        _, dl_df, dl_dd = m.mixture_slip(d_mix, f)
        base = m.spacing(d_mix, f)[0]
        dgd = -faces.gammadot[0] / base * (dl_df + dl_dd * r1)
        add(np.array([1]), np.array([0]), np.array([-faces.tangent[0] * dgd / (m.phi * RHO * m.dy)]))


def build_coupled(model) -> tuple[CoupledSystem, np.ndarray]:
    """Coupled system and interleaved initial state of a transient :class:`~.model.Model`."""
    grid, initial_velocity = model.grid, model.momentum.initial_velocity
    if initial_velocity == "rest":
        u0 = np.zeros(grid.cells)
    else:
        nodes = np.linspace(0.0, grid.height, len(initial_velocity))
        u0 = np.interp(grid.centres, nodes, initial_velocity)
    operator = SegregationOperator(grid, model.segregation, model.diffusion)
    system = CoupledSystem(operator, model.layer_momentum, model.size_ratio)
    return system, system.join(model.initial_profile(), u0)
