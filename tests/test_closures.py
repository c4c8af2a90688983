"""Segregation closures: no segregation for equal sizes, exact derivatives, the published limits,
the zero-flux steady states of the empirical closures, refusals, and the numpy fall-back."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import expit

from pysegregate.continuum.closures import (
    RHO,
    AsymmetricSegregation,
    LinearShearSegregation,
    particle_force_alpha0,
    segregation_closure,
    size_ratio_alpha0,
)
from pysegregate.continuum.flow import FlowState, QuasiSteadyFlow
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.solve import solve
from pysegregate.scene import SceneError, load_scene

MODELS = {
    "particle_force": {"model": "particle_force"},
    "linear_shear": {"model": "linear_shear"},
    "asymmetric": {"model": "asymmetric"},
    "constant": {"model": "constant", "q": 0.0},
}


@dataclass(frozen=True)
class MeasuredFlowState(FlowState):
    """A flow state that also carries the pressure at the faces (as the DEM kinematics give it)."""

    pressure: np.ndarray | None = None


def scene(size_ratio, segregation, initial="mixed", momentum="quasi_steady", cells=40, t_end=5000.0, **flow):
    return load_scene({
        "mixture": {"size_ratio": size_ratio, "f_large": 0.4, "initial": initial},
        "flow": {"height": 10.0, **flow},
        "segregation": segregation,
        "momentum": {"model": momentum},
        "continuum": {"cells": cells, "t_end": t_end, "n_out": 6},
    }, stages=("continuum",))


@pytest.mark.parametrize("momentum", ["quasi_steady", "transient"])
@pytest.mark.parametrize("model", MODELS)
def test_equal_sizes_do_not_segregate(model, momentum):
    """r = 1: a mixed layer stays mixed to round-off; an lnb layer only diffuses to the mixed state
    (y_com_L rises to H/2 and never beyond, as it would with segregation)."""
    mixed = solve(scene(1.0, MODELS[model], momentum=momentum))
    f = mixed.f_L.values
    assert np.ptp(f, axis=1).max() < 1e-14 and np.abs(f - 0.4).max() < 1e-13  # uniform to round-off
    closure = segregation_closure(scene(1.0, MODELS[model]), Grid(10.0, 40))
    faces = Grid(10.0, 40).faces
    state = FlowState(np.full(faces.size, 0.3), np.linspace(3.0, 0.1, faces.size))
    w, dw = closure(np.linspace(0.0, 1.0, faces.size), state)
    assert np.all(np.asarray(w) == 0.0) and np.all(np.asarray(dw) == 0.0)
    if momentum == "quasi_steady":
        lnb = solve(scene(1.0, MODELS[model], initial="lnb", t_end=2e5))
        assert lnb.y_com_L.values.max() < 5.0 + 1e-4
        assert lnb.y_com_L.values[-1] == pytest.approx(5.0, abs=1e-4)


def test_alpha0_follows_the_intruder_force_and_vanishes_at_equal_sizes():
    """Jing et al. (2021): phi f_g(1) = 1 (a grain among its own kind floats at its weight) to 0.5 %."""
    f_g = lambda r: (1 - 1.43 * math.exp(-r / 0.92)) * (1 + 3.55 * math.exp(-r / 2.94))  # noqa: E731
    assert 0.55 * f_g(1.0) == pytest.approx(1.0, abs=5e-3)
    assert size_ratio_alpha0(1.0) == 0.0
    for r in (1.25, 1.5, 2.0, 3.0):
        assert size_ratio_alpha0(r) == pytest.approx(f_g(r) / f_g(1.0) - 1.0, rel=1e-14)
    assert 0 < size_ratio_alpha0(1.25) < size_ratio_alpha0(1.5) < size_ratio_alpha0(2.0)
    # null alpha0 is the size-ratio form; an explicit value is kept
    default, explicit = scene(2.0, {"model": "particle_force"}), scene(2.0, {"alpha0": 0.4})
    assert particle_force_alpha0(default.segregation, default.mixture) == size_ratio_alpha0(2.0)
    assert particle_force_alpha0(explicit.segregation, explicit.mixture) == 0.4


def test_segregation_at_equal_sizes_is_refused_with_the_reason():
    with pytest.raises(SceneError, match=r"segregation.alpha0 = 0.261 at mixture.size_ratio = 1: .*no net segregation force"):
        solve(scene(1.0, {"alpha0": 0.261}))
    with pytest.raises(SceneError, match=r"segregation.q = 0.01 at mixture.size_ratio = 1"):
        solve(scene(1.0, {"model": "constant", "q": 0.01}))
    with pytest.raises(SceneError, match=r"mixture.size_ratio = 4.*1.0 <= r <= 3.0.*give segregation.alpha0"):
        solve(scene(4.0, {"model": "particle_force"}))
    assert solve(scene(4.0, {"alpha0": 0.3})).y_com_L.values[-1] > 5.0  # an explicit value runs


@pytest.mark.parametrize("model", ["linear_shear", "asymmetric"])
@pytest.mark.parametrize("size_ratio", [1.5, 3.0])
def test_mobility_derivative_is_exact(model, size_ratio, rng):
    """dw/df through the composition and the quasi-steady shear rate, against central differences."""
    sc = scene(size_ratio, {"model": model})
    grid = Grid(10.0, 40)
    flow = QuasiSteadyFlow.from_sections(grid, sc.flow, sc.rheology, sc.mixture)
    closure = segregation_closure(sc, grid)
    f = rng.uniform(0.05, 0.95, grid.cells)
    face = 0.5 * (f[1:] + f[:-1])
    w, dw = closure(face, flow.state(f))
    h = 1e-6
    # the flow model's gammadot depends on the face mean, so a uniform shift moves every face by h
    w_plus, _ = closure(face + h, flow.state(f + h))
    w_minus, _ = closure(face - h, flow.state(f - h))
    np.testing.assert_allclose(dw, (w_plus - w_minus) / (2 * h), rtol=1e-7, atol=1e-12)
    assert np.all(w > 0)


def test_asymmetric_law_limits():
    """Trewhela et al. (2021): a small grain among large ones sinks faster than a large one rises
    among small ones, by (1 + E (r - 1)) dbar(1)^2 / dbar(0)^2 when the pressure term dominates."""
    r, B, E = 2.0, 0.3744, 2.0957
    law = AsymmetricSegregation(B, 0.0, E, r, np.array([5.0]))
    state = FlowState(np.array([0.2]), np.array([1.0]))
    (w0,), _ = law(np.array([0.0]), state)
    (w1,), _ = law(np.array([1.0]), state)
    assert w0 == pytest.approx(B * 0.2 * (r - 1) * RHO / 5.0, rel=1e-14)  # large intruder: B gammadot (r - 1) rho / P
    assert w1 / w0 == pytest.approx((1 + E * (r - 1)) * r**2, rel=1e-14)
    # a pressure carried by the flow state (e.g. measured by the DEM) replaces the overburden
    measured = MeasuredFlowState(np.array([0.2]), np.array([1.0]), None, np.array([10.0]))
    (w_measured,), _ = law(np.array([0.0]), measured)
    assert w_measured == pytest.approx(w0 / 2, rel=1e-14)


def _zero_flux_profile(slope, f_mean, height):
    """Steady profile of f (1 - f) w = D df/dy: ds/dy = slope(y, f) for the logit s, mean f_mean."""
    def profile(s0):
        with np.errstate(under="ignore"):  # scipy's first-step search takes nextafter(0): a harmless subnormal
            sol = solve_ivp(lambda y, s: [slope(y, expit(s[0]))], (0.0, height), [s0], rtol=1e-11, atol=1e-12,
                            dense_output=True)
        return sol.sol

    def mean_error(s0):
        y = np.linspace(0.0, height, 4001)
        return np.trapezoid(expit(profile(s0)(y)[0]), y) / height - f_mean

    s0 = brentq(mean_error, -40.0, 10.0, xtol=1e-12)
    return lambda y: expit(profile(s0)(y)[0])


@pytest.mark.parametrize("model", ["linear_shear", "asymmetric"])
def test_steady_state_is_the_zero_flux_profile(model):
    """Quasi-steady flow: gammadot cancels, leaving an ODE for the steady profile, met to grid accuracy."""
    r, b, height, theta, phi = 1.5, 0.04, 10.0, math.radians(25.0), 0.58
    sc = scene(r, {"model": model}, cells=200, t_end=2e5)
    ds = solve(sc)
    seg = sc.segregation

    def slope(y, f):
        dmix = 1 + (r - 1) * f
        if model == "linear_shear":
            return seg.C_S * math.log(r) / (b * dmix**2)
        pressure = phi * RHO * math.cos(theta) * (height - y)
        return seg.B * (r - 1) * (1 + seg.E * (r - 1) * f) / (b * (seg.C * dmix + pressure / RHO))

    exact = _zero_flux_profile(slope, 0.4, height)(ds.y.values)
    final = ds.f_L.isel(time=-1).values
    assert np.abs(final - ds.f_L.isel(time=-2).values).max() < 1e-6  # steady
    assert np.abs(final - exact).max() < 2e-3
    assert final[-1] > 0.9 and final[0] < 0.1


@pytest.mark.parametrize("model", ["linear_shear", "asymmetric"])
def test_new_closures_run_on_the_numpy_path(model):
    sc = scene(2.0, {"model": model})
    assert solve(sc).attrs["backend"] == "numpy"  # backend auto: the numba kernels know only the built-ins
    sc = sc.replace(continuum=dataclasses.replace(sc.continuum, backend="numba"))
    with pytest.raises(SceneError, match="numba supports only the built-in closures"):
        solve(sc)


def test_linear_shear_mobility_is_the_percolation_length_times_the_shear_rate():
    closure = segregation_closure(scene(2.0, {"model": "linear_shear", "C_S": 0.26}), Grid(10.0, 40))
    assert isinstance(closure, LinearShearSegregation)
    assert closure.length == pytest.approx(0.26 * math.log(2.0), rel=1e-15)
    w, dw = closure(np.array([0.3]), FlowState(np.array([0.5]), np.array([1.0])))
    assert w == pytest.approx(0.5 * 0.26 * math.log(2.0), rel=1e-15) and dw == 0.0
