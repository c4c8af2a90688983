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

Scene level: :func:`solve_coupled` runs ``momentum: transient`` (and ``auto``, see
:func:`choose_model`) and returns the netCDF-contract dataset of :func:`~.solve.solve` plus
``u_x(time, y)`` and ``shear_rate(time, y)``. Outside the steady flowing range of mu(I) it warns
(:class:`~.momentum.FlowRegimeWarning`), runs to ``t_end`` and records in the attribute
``momentum_outcome`` whether the layer stopped, reached its steady flow or kept accelerating
(:func:`~.momentum.classify`).

Model choice (``momentum: auto``): R = t_u / t_seg with t_u = 1 / lambda_1 the velocity relaxation
time (:meth:`~.momentum.LayerMomentum.relaxation_rate` at the mean composition, which includes
the basal slip) and t_seg = 1 / max(v_seg / H,
D / H^2) the segregation (or mixing) time at mid-depth for the mean composition and the
quasi-steady flow. The largest difference of y_com_L between the two models, as a fraction of H,
was measured to stay below ``AUTO_SLOPE * R`` (benchmarks/momentum_auto.py); ``auto`` takes the
quasi-steady model when that bound is within ``momentum.tolerance``.
"""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np
import xarray as xr

from pysegregate.continuum.closures import RHO
from pysegregate.continuum.discretisation import SegregationOperator, SegregationSystem
from pysegregate.continuum.flow import FlowState, QuasiSteadyFlow
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.momentum import (
    LayerMomentum,
    classify,
    flow_regime,
    warn_if_not_flowing,
)
from pysegregate.continuum.timestep import integrate
from pysegregate.continuum.model import Model

__all__ = [
    "AUTO_SLOPE",
    "CoupledSystem",
    "build_coupled",
    "time_scales",
    "choose_model",
    "solve_coupled",
]

log = logging.getLogger(__name__)

AUTO_SLOPE = 1.5
"""Bound max_t |y_com_L(transient) - y_com_L(quasi-steady)| / H <= AUTO_SLOPE * R.

Measured with benchmarks/momentum_auto.py (50 cells, 3 t_seg): E / R is largest at small R, where
E grows linearly with R, and reached 1.14 (r = 1.25, f_L = 0.75, LNB) over 57 scenes; 1.5 leaves
a margin for scenes outside it."""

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
        """Mean diameter 1 + (r - 1) f per cell."""
        return 1.0 + (self.size_ratio - 1.0) * f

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


def build_coupled(model: Model) -> tuple[CoupledSystem, np.ndarray]:
    """Coupled system and interleaved initial state of a transient model."""
    grid, initial_velocity = model.grid, model.momentum_settings["initial_velocity"]
    if initial_velocity == "rest":
        u0 = np.zeros(grid.cells)
    else:
        nodes = np.linspace(0.0, grid.height, len(initial_velocity))
        u0 = np.interp(grid.centres, nodes, initial_velocity)
    operator = SegregationOperator(grid, model.segregation, model.diffusion)
    system = CoupledSystem(operator, model.momentum, model.size_ratio)
    return system, system.join(model.initial_profile(), u0)


def time_scales(model: Model) -> dict:
    """Velocity relaxation time, segregation time and their ratio R for a model.

    Returns
    -------
    dict
        ``t_u`` (1 / lambda_1 of the model's grid and slip at the mean d_mix; the closed form
        :func:`~.momentum.relaxation_rate` without slip), ``t_seg`` (1 / max(v_seg / H, D / H^2) at
        mid-depth, mean composition, quasi-steady flow) and ``ratio`` = t_u / t_seg, all in
        sqrt(d/g). Requires a steady flowing angle (:class:`~pysegregate.scene.SceneError` else).
    """
    height, f_mean = model.grid.height, model.f_large
    d_mix = 1.0 + (model.size_ratio - 1.0) * f_mean
    t_u = 1.0 / model.momentum.relaxation_rate(d_mix, np.full(model.grid.cells, f_mean))
    mid = Grid(height, 2)  # its only interior face is at H / 2
    operator = SegregationOperator(mid, model.segregation, model.diffusion)
    state = QuasiSteadyFlow(mid, model.angle, model.phi, model.rheology, model.size_ratio).state(np.full(2, f_mean))
    face = np.array([f_mean])
    v_seg = (1.0 - f_mean) * float(operator.segregation(face, state)[0][0])
    diff = float(operator.diffusion(face, state)[0][0])
    t_seg = 1.0 / max(v_seg / height, diff / height**2)
    return {"t_u": t_u, "t_seg": t_seg, "ratio": t_u / t_seg}


def choose_model(model: Model) -> tuple[str, dict]:
    """The momentum model ``auto`` uses for a model, and why.

    Returns
    -------
    model : {"quasi_steady", "transient"}
    info : dict
        :func:`time_scales` plus ``bound`` = AUTO_SLOPE * R (``inf`` outside the flowing range,
        where only the transient model runs; 0 when no closure reads the flow) and ``tolerance``.
    """
    tolerance = model.momentum_settings["tolerance"]
    if not model.needs_flow:
        # no closure reads the flow: both models give the same f_L
        info = {"t_u": math.nan, "t_seg": math.nan, "ratio": 0.0, "bound": 0.0}
    elif flow_regime(model.rheology, model.angle) != "flowing":
        info = {"t_u": math.nan, "t_seg": math.nan, "ratio": math.inf, "bound": math.inf}
    else:
        info = time_scales(model)
        info["bound"] = AUTO_SLOPE * info["ratio"]
    info["tolerance"] = tolerance
    choice = "quasi_steady" if info["bound"] <= tolerance else "transient"
    log.info(
        "momentum auto: R = t_u / t_seg = %.3g (t_u = %.3g, t_seg = %.3g), y_com error bound "
        "%.3g H vs tolerance %.3g H -> %s", info["ratio"], info["t_u"], info["t_seg"],
        info["bound"], tolerance, choice,
    )
    return choice, info


def _cell_shear_rate(momentum: LayerMomentum, u: np.ndarray, d_mix=1.0, f=None) -> np.ndarray:
    """du/dy at the cell centres: mean of the cell's two faces (zero at the free surface)."""
    faces = np.append(momentum.shear_rate(u, d_mix, f), 0.0)
    return 0.5 * (faces[1:] + faces[:-1])


def solve_coupled(model: Model) -> xr.Dataset:
    """Solve a model with ``momentum: transient`` or ``auto``.

    Returns
    -------
    xarray.Dataset
        As :func:`~.solve.solve`, plus (transient) ``u_x(time, y)``, ``shear_rate(time, y)`` and
        the attributes ``momentum_model`` (the model run), ``momentum_outcome``; for ``auto`` also
        ``momentum_ratio``, ``momentum_t_u``, ``momentum_t_seg``, ``momentum_error_bound``,
        ``momentum_tolerance``.
    """
    from pysegregate.continuum.solve import (output_times, reference_time, solve_quasi_steady,
                                             step_limit, to_dataset)

    attrs = {}
    if model.momentum_model == "auto":
        choice, info = choose_model(model)
        attrs = {f"momentum_{k}" if k != "bound" else "momentum_error_bound": v for k, v in info.items()}
        if choice == "quasi_steady":
            ds = solve_quasi_steady(model)
            ds.attrs.update(attrs, momentum_model=choice)
            return ds
    settings, grid = model.settings, model.grid
    system, y0 = build_coupled(model)
    regime = warn_if_not_flowing(system.momentum.rheology, system.momentum.angle)
    steady_rate = None
    if settings["stop_at_steady"] and regime == "flowing":
        quasi = SegregationSystem(system.operator, model.flow)
        steady_rate = settings["steady_tol"] / reference_time(grid, quasi, system.split(y0)[0])
    times = output_times(settings)
    with step_limit(settings):
        run = integrate(system, y0, times, settings["rtol"], settings["atol"], steady_rate,
                        max_steps=settings["max_steps"])
    f, u = system.split(run.states)
    ds = to_dataset(model, dataclasses.replace(run, states=f))
    ds["u_x"] = (("time", "y"), u, {"units": "sqrt(g*d)", "long_name": "down-slope velocity (cell centre)"})
    ds["shear_rate"] = (
        ("time", "y"),
        np.array([_cell_shear_rate(system.momentum, v, system.d_mix(c), c) for v, c in zip(u, f)]),
        {"units": "sqrt(g/d)", "long_name": "shear rate du/dy (cell centre, mean of the two faces)"},
    )
    outcome = classify(system.momentum, u[-1], system.d_mix(f[-1]), f=f[-1])
    ds.attrs.update(attrs, momentum_model="transient", momentum_outcome=outcome)
    log.info("momentum transient: the layer is %s at t = %.6g", outcome, run.times[-1])
    return ds
