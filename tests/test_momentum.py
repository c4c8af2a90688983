"""Transient momentum balance: Bagnold steady state, relaxation rate, start from rest, regimes."""

import math

import numpy as np
import pytest

from pysegregate.continuum.closures import JopRheology
from _momentum import integrate
from pysegregate.continuum.exact import bagnold_velocity, relaxation_rate
from pysegregate.continuum.momentum import FlowRegimeWarning, LayerMomentum, classify
from pysegregate.scene import SceneError

RHEOLOGY = JopRheology(mu_s=0.342, mu_m=0.557, I0=0.069)  # placeholder mu(I), docs/physics.md
THETA = math.radians(25.0)
H, PHI = 30.0, 0.58


def layer(cells, angle=THETA, **kw):
    return LayerMomentum(angle, H, PHI, RHEOLOGY, cells, **kw)


def test_jacobian_is_the_derivative_of_the_acceleration(rng):
    m = layer(20, slip_length=0.7)
    u = rng.random(20) * 3.0
    u[5] = u[4]  # a face with zero shear rate, where the regularisation acts
    step = 1e-7
    fd = np.column_stack(
        [(m.acceleration(u + step * e) - m.acceleration(u - step * e)) / (2 * step) for e in np.eye(20)]
    )
    np.testing.assert_allclose(m.jacobian(u).toarray(), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_steady_state_from_rest_converges_to_bagnold_at_order_three_halves():
    # Time-march from rest well past the relaxation time (1 / lambda_1 ~ 120), then compare.
    errors = []
    cells = (25, 50, 100)
    for n in cells:
        m = layer(n)
        run = integrate(m, [0.0, 4000.0], rtol=1e-9, atol=1e-11)
        exact = bagnold_velocity(m.y, THETA, H, PHI, RHEOLOGY)
        errors.append(np.abs(run.u[-1] - exact).max() / exact.max())
        assert run.outcome == "flowing"
    # stated tolerance: 5e-4 of the surface speed at 25 cells, 1e-4 at 100
    assert errors[0] < 5e-4 and errors[-1] < 1e-4
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # the surface singularity of gammadot ~ (H - y)^(1/2) sets the order 3/2
    np.testing.assert_allclose(orders, 1.5, atol=0.15)


def test_late_relaxation_rate_matches_the_linearised_eigenvalue():
    lam_bessel = relaxation_rate(THETA, H, PHI, RHEOLOGY)
    # the closed form against the eigenvalue of the linearised (symmetric tridiagonal) operator
    np.testing.assert_allclose(layer(1600).relaxation_rate(), lam_bessel, rtol=1e-4)
    # a slipping base relaxes more slowly (the layer's deficit also leaves through the slip)
    assert layer(200, slip_length=10.0).relaxation_rate() < 0.7 * lam_bessel

    # the nonlinear run from rest on a coarse grid relaxes at the linearised rate: the surface
    # acceleration (no steady value needed) decays like exp(-lambda_1 t) at late times
    m = layer(50)
    lam_discrete = -max(np.linalg.eigvals(m.jacobian(m.steady_velocity()).toarray()).real)
    t = np.linspace(0.0, 1500.0, 31)
    run = integrate(m, t, rtol=1e-10, atol=1e-12)
    accel = np.array([m.acceleration(u)[-1] for u in run.u])
    late = t >= 800.0  # > 6 relaxation times: the next mode (rate 7 lambda_1) is gone
    rate = -np.polyfit(t[late], np.log(accel[late]), 1)[0]
    np.testing.assert_allclose(rate, lam_discrete, rtol=1e-3)
    np.testing.assert_allclose(rate, lam_bessel, rtol=1e-3)


def test_start_from_rest_yields_plastically_without_nan():
    m = layer(50)
    u0 = np.zeros(m.cells)
    assert np.all(m.shear_rate(u0) == 0.0)
    run = integrate(m, [0.0, 0.5, 2.0, 10.0], u0=u0)
    assert np.all(np.isfinite(run.u)) and np.all(run.u[1:] > 0)
    assert np.all(np.diff(run.u[:, -1]) > 0)
    # early on, friction sits at mu_s: the interior accelerates at g (sin - mu_s cos)
    mid = m.acceleration(run.u[1])[m.cells // 2]
    np.testing.assert_allclose(mid, math.sin(THETA) - RHEOLOGY.mu_s * math.cos(THETA), rtol=0.05)


def test_basal_slip_shifts_the_steady_profile():
    slip = 2.0
    m = layer(50, slip_length=slip)
    run = integrate(m, [0.0, 4000.0], rtol=1e-9, atol=1e-11)
    no_slip = bagnold_velocity(m.y, THETA, H, PHI, RHEOLOGY)
    base_rate = RHEOLOGY.inertial_number(math.tan(THETA)) * math.sqrt(PHI * math.cos(THETA) * H)
    np.testing.assert_allclose(run.u[-1] - no_slip, slip * base_rate, rtol=2e-3)


def test_angle_outside_the_flowing_range():
    with pytest.raises(SceneError, match=r"tan\(theta\) = 0.267949 must lie strictly between"):
        relaxation_rate(math.radians(15.0), H, PHI, RHEOLOGY)
    with pytest.raises(SceneError, match="the layer stops or accelerates without bound"):
        layer(20, angle=math.radians(35.0)).steady_velocity()

    with pytest.warns(FlowRegimeWarning, match="18.9 < angle < 29.1 deg: the layer will stop"):
        run = integrate(layer(30, angle=math.radians(15.0)), [0.0, 200.0])
    assert run.outcome == "stopped"
    assert np.abs(run.u[-1]).max() < 0.01  # creep at the regularisation floor

    steep = math.radians(35.0)
    m = layer(30, angle=steep)
    with pytest.warns(FlowRegimeWarning, match="accelerate"):
        run = integrate(m, [0.0, 500.0])
    assert run.outcome == "accelerating" and np.all(np.isfinite(run.u))
    # unbounded growth at the rate friction can no longer hold back: g (sin - mu_m cos)
    accel = np.mean(m.acceleration(run.u[-1]))
    np.testing.assert_allclose(accel, math.sin(steep) - RHEOLOGY.mu_m * math.cos(steep), rtol=0.03)


def test_steady_velocity_is_the_fixed_point_and_outcomes_are_classified():
    m = layer(40, floor=1e-3)  # a large floor, so that the regularisation shows
    d_mix = np.linspace(1.0, 2.0, 40)
    steady = m.steady_velocity(d_mix)
    np.testing.assert_allclose(m.acceleration(steady, d_mix), 0.0, atol=1e-12)
    assert classify(m, steady, d_mix) == "flowing"
    assert classify(m, 0.5 * steady, d_mix) == "accelerating"
    assert classify(m, 1.5 * steady, d_mix) == "decelerating"
    assert classify(m, 1e-4 * m.y, d_mix) == "stopped"  # creep at a tenth of the floor
