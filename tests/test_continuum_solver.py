"""The continuum solver: Jacobian, error control, scene checks and stability at the extremes."""

import math

import numpy as np
import pytest

from _continuum_cases import H, assert_physical, constant_scene, paper_scene
from pysegregate import SceneError, load_scene, solve
from pysegregate.continuum.closures import JopRheology
from pysegregate.continuum.discretisation import SegregationOperator, smooth_limiter, smooth_limiter_gradient
from pysegregate.continuum.exact import lambda_group, particle_force_steady, steady_logistic
from pysegregate.continuum.flow import FlowState, FrozenFlow
from pysegregate.continuum.model import Model
from pysegregate.continuum.runners import build_system

MU_S, MU_M = 0.342, 0.557  # the schema's placeholder rheology


def dense(ab):
    n = ab.shape[1]
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - 2), min(n, i + 3)):
            out[i, j] = ab[2 + i - j, j]
    return out


def finite_difference(func, f, step=1e-7):
    return np.column_stack([(func(f + step * e) - func(f - step * e)) / (2 * step) for e in np.eye(f.size)])


def test_smooth_limiter_is_third_order_and_total_variation_diminishing():
    # phi(r) = (1 + 2 r) L / 3 with r = b / a: the kappa = 1/3 value (1 + 2 r) / 3 to O((r - 1)^4),
    # within the TVD region phi <= min(0.661 * 2 r, 1.882)
    r = np.concatenate((np.geomspace(1e-6, 1e6, 2001), [1.0]))
    scale = np.maximum(1.0, r)  # the scaled differences (1, r) / max(1, r)
    phi = (1.0 + 2.0 * r) / 3.0 * smooth_limiter(1.0 / scale, r / scale)
    assert phi[-1] == 1.0
    assert np.all(phi <= 0.661 * 2.0 * r) and phi.max() <= 1.882
    near = np.array([0.9, 0.95, 0.99, 1.01, 1.1])
    gap = np.abs((1.0 + 2.0 * near) / 3.0 * (1.0 - smooth_limiter(1.0, near)))
    assert np.all(gap <= 0.3 * (near - 1.0) ** 4)
    assert smooth_limiter(1.0 / 1.65, 1.0) == pytest.approx(0.986, abs=1e-3)  # phi / kappa = L
    # the gradient is the derivative of the value
    a, b, step = np.array([0.3, 1.0, 0.8]), np.array([1.0, 0.2, 0.8]), 1e-7
    value, d_a, d_b = smooth_limiter_gradient(a, b)
    np.testing.assert_array_equal(value, smooth_limiter(a, b))
    np.testing.assert_allclose(d_a, (smooth_limiter(a + step, b) - smooth_limiter(a - step, b)) / (2 * step), rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(d_b, (smooth_limiter(a, b + step) - smooth_limiter(a, b - step)) / (2 * step), rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(
    "scene",
    [paper_scene(2.0, cells=15), constant_scene(30.0, 15, "lnb")],
    ids=["particle_force+shear_rate", "constant+constant"],
)
def test_jacobian_is_the_derivative_of_the_rhs(scene, rng):
    system = build_system(Model.from_scene(load_scene(scene)))
    f = rng.random(15)  # many local extrema, where the limiter sets the slope to zero
    jac = dense(system.jacobian(f))
    fd = finite_difference(system.rhs, f)
    np.testing.assert_allclose(jac, fd, atol=1e-6 * np.abs(fd).max())
    np.testing.assert_allclose(jac.sum(axis=0), 0.0, atol=1e-12 * np.abs(fd).max())  # conservative


def test_operator_takes_any_flow_state(rng):
    # the coupling interface: a frozen (gammadot, tau) from elsewhere, no composition dependence
    system = build_system(Model.from_scene(load_scene(paper_scene(1.5, cells=12))))
    op: SegregationOperator = system.operator
    state = FlowState(gammadot=0.1 + rng.random(11), tau=1.0 + rng.random(11))
    frozen = FrozenFlow(state)
    f = rng.random(12)
    np.testing.assert_allclose(
        dense(op.jacobian(f, frozen.state(f))), finite_difference(lambda g: op.rhs(g, state), f), atol=1e-8
    )
    assert op.rhs(f, state).sum() == pytest.approx(0.0, abs=1e-15)


def test_requested_tolerance_controls_the_time_error():
    base = dict(t_end=3000.0, output_times=[300.0, 1000.0, 3000.0])
    reference = solve(constant_scene(20.0, 100, "lnb", rtol=1e-9, atol=1e-11, **base)).f_L.values
    errors = []
    for rtol in (1e-3, 1e-5):
        ds = solve(constant_scene(20.0, 100, "lnb", rtol=rtol, atol=rtol / 100, **base))
        assert_physical(ds, 0.5)
        errors.append(np.abs(ds.f_L.values - reference).max())
        assert errors[-1] < 5 * rtol
    assert errors[1] < errors[0] / 20


def test_output_times_and_steady_stop():
    ds = solve(paper_scene(initial="lnb", cells=60, output_times=[0.0, 10.0, 5e4, 1e5], t_end=1e5))
    np.testing.assert_array_equal(ds.time.values, [0.0, 10.0, 5e4, 1e5])
    assert ds.y_com_L.values[0] == pytest.approx(0.25 * H, rel=1e-12)
    stopped = solve(paper_scene(initial="lnb", cells=60, t_end=1e6, n_out=101, stop_at_steady=True))
    assert_physical(stopped, 0.5)
    assert stopped.attrs["steady_time"] <= stopped.time.values[-1] < stopped.attrs["steady_time"] + 1e4
    assert stopped.time.size < 101
    np.testing.assert_allclose(stopped.f_L.values[-1], ds.f_L.values[-1], atol=2e-5)


# --- extremes: bounded, conserving, never NaN ------------------------------------------------------

def test_equal_sizes_without_segregation_force_stay_mixed():
    # r = 1, alpha0 = 0: the species are identical; a mixed layer stays exactly mixed and an
    # lnb layer only diffuses towards the mixed state
    scene = paper_scene(1.0, 0.4, "mixed", cells=50, t_end=1e5, n_out=5)
    scene["segregation"] = {"alpha0": 0.0}
    ds = solve(scene)
    assert_physical(ds, 0.4)
    np.testing.assert_allclose(ds.f_L.values, 0.4, atol=1e-15)
    scene["mixture"]["initial"] = "lnb"
    ds = solve(scene)
    assert_physical(ds, 0.4)
    assert np.all(np.diff(ds.y_com_L.values) > 0) and ds.y_com_L.values[-1] == pytest.approx(H / 2, abs=1e-3)


@pytest.mark.parametrize("f_large", [0.01, 0.999])
@pytest.mark.parametrize("size_ratio", [1.25, 3.0])
def test_extreme_compositions_and_size_ratios_reach_the_exact_steady_state(f_large, size_ratio):
    # a dilute large species gathers in a surface layer thinner than a cell (f_large H = 0.3 d),
    # so the stated tolerance is on the centres of mass: 0.015 H at 100 cells
    # alpha0 = 0.261: the Lambda the tolerance was set for (with the size-ratio default, 0.150 at
    # r = 1.25, 100 cells place y_com_L 0.029 H below the exact value at f_large = 0.01)
    scene = load_scene({**paper_scene(size_ratio, f_large, "lnb", cells=100, t_end=3e6, n_out=4),
                        "segregation": {"alpha0": 0.261}})
    ds = solve(scene)
    assert_physical(ds, f_large)
    _, (y_l, y_s) = particle_force_steady([0.5], lambda_group(scene), size_ratio, f_large)
    assert ds.y_com_L.values[-1] / H == pytest.approx(y_l, abs=0.015)
    assert ds.y_com_S.values[-1] / H == pytest.approx(y_s, abs=0.015)
    assert ds.attrs["steps"] < 1000


@pytest.mark.parametrize("end", ["mu_s", "mu_m"])
def test_angles_at_both_ends_of_the_flowing_range(end):
    margin = 1e-3  # degrees inside the range
    lo, hi = (math.degrees(math.atan(m)) for m in (MU_S, MU_M))
    angle = lo + margin if end == "mu_s" else hi - margin
    scene = load_scene({**paper_scene(1.5, 0.5, "lnb", cells=50, t_end=2e4, n_out=3), "flow": {"angle_deg": angle}})
    inertial = JopRheology(MU_S, MU_M, 0.069).inertial_number(math.tan(math.radians(angle)))
    ds = solve(scene)
    assert_physical(ds, 0.5)
    if end == "mu_s":  # I ~ 1e-5: almost no shear, so almost no segregation by t_end
        assert inertial < 1e-4 and ds.y_com_L.values[-1] < 0.3 * H
    else:  # I ~ 1e2: segregation is over long before t_end
        exact, _ = particle_force_steady(ds.y.values / H, lambda_group(scene), 1.5, 0.5)
        assert inertial > 10 and np.abs(ds.f_L.values[-1] - exact).max() < 1e-3


@pytest.mark.parametrize("angle", [18.0, 29.5, 45.0])
def test_angles_without_steady_flow_are_refused(angle):
    with pytest.raises(SceneError, match=r"'flow.angle_deg' = .*no steady flow"):
        load_scene({**paper_scene(), "flow": {"angle_deg": angle}}, stages=("continuum",))
    # the constant closures never read the flow, so any angle is fine for them
    load_scene({**constant_scene(10.0, 20, "lnb"), "flow": {"angle_deg": angle}}, stages=("continuum",))


@pytest.mark.parametrize("cells", [4, 8])
def test_very_coarse_grids(cells):
    scene = load_scene(paper_scene(1.5, 0.5, "lnb", cells=cells, t_end=2e5, n_out=5))
    ds = solve(scene)
    assert_physical(ds, 0.5)
    _, (y_l, _) = particle_force_steady([0.5], lambda_group(scene), 1.5, 0.5)
    assert ds.y_com_L.values[-1] / H == pytest.approx(y_l, abs=0.05)


def test_fine_grid():
    ds = solve(paper_scene(2.0, 0.5, "snb", cells=2000, t_end=2000.0, n_out=3, rtol=1e-3, atol=1e-5))
    assert_physical(ds, 0.5)
    assert ds.y_com_L.values[-1] < ds.y_com_L.values[0]  # diffusion across the interface only


def test_huge_output_interval_lands_on_the_steady_state():
    # the tolerances are pinned: the step count scales as about rtol^(-1/3) (93, 204, 441 steps at
    # rtol 1e-3, 1e-4, 1e-5, numpy and numba alike), so the bound is 2x the count at rtol 1e-4
    scene = load_scene(paper_scene(1.5, 0.25, "lnb", cells=80, t_end=1e9, n_out=2, rtol=1e-4, atol=1e-6))
    ds = solve(scene)
    assert_physical(ds, 0.25)
    exact, _ = particle_force_steady(ds.y.values / H, lambda_group(scene), 1.5, 0.25)
    np.testing.assert_allclose(ds.f_L.values[-1], exact, atol=1e-3)
    assert ds.attrs["steps"] < 400


def test_step_profile_given_by_the_user():
    profile = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0]  # trapezoidal mean 0.5
    ds = solve(paper_scene(1.5, 0.5, profile, cells=70, t_end=5e4, n_out=6))
    assert_physical(ds, 0.5)


@pytest.mark.parametrize("pe", [200.0, 1000.0])
def test_high_peclet_constant_model(pe):
    ds = solve(constant_scene(pe, 100, "lnb", rtol=1e-4, atol=1e-6, t_end=3e4, n_out=4))
    assert_physical(ds, 0.5)
    z = (np.arange(20000) + 0.5) / 20000
    steady = steady_logistic(z, pe, 0.5)
    assert ds.y_com_L.values[-1] / H == pytest.approx((z * steady).sum() / steady.sum(), abs=3e-3)


# --- scene checks ----------------------------------------------------------------------------------

@pytest.mark.parametrize(
    "section, values, message",
    [
        ("mixture", {"initial": [0.0, 1.0, 1.0]}, r"'mixture.initial': the profile's mean 0.75 .* must equal mixture.f_large = 0.5"),
        ("continuum", {"output_times": [0.0, 5.0, 3.0]}, r"'continuum.output_times' = \[0.0, 5.0, 3.0\]: must be strictly increasing"),
        ("continuum", {"output_times": [1.0, 3e4], "t_end": 2e4}, r"last time 30000.0 must be <= continuum.t_end = 20000.0"),
        ("rheology", {"mu_s": 0.6, "mu_m": 0.5}, r"'rheology.mu_m' = 0.5: must be > rheology.mu_s = 0.6"),
        ("continuum", {"cells": 3}, r"'continuum.cells' = 3: must be >= 4"),
    ],
)
def test_scene_errors_name_the_key_and_the_rule(section, values, message):
    scene = paper_scene()
    scene.setdefault(section, {}).update(values)
    with pytest.raises(SceneError, match=message):
        load_scene(scene, stages=("continuum",))


def test_end_time_is_reached_exactly_after_many_steps():
    # regression: t accumulated over hundreds of steps once missed t_end by an ulp
    t_end = 233688541.60919437
    ds = solve(paper_scene(1.5, 0.61, "lnb", cells=10, t_end=t_end, n_out=10, rtol=2.4e-7, atol=4.2e-9))
    assert_physical(ds, 0.61)
    assert ds.time.values[-1] == t_end and ds.time.size == 10
