"""Transient momentum with the mixture rheology: limits, steady states, Jacobian, conservation, checks."""

import math

import numpy as np
import pytest

from _continuum_cases import assert_exact_conservative_jacobian
from pysegregate.continuum.closures import JopRheology
from pysegregate.continuum.coupled import build_coupled
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.mixture_rheology import MixtureQuasiSteadyFlow, MixtureRheology
from pysegregate.continuum.model import Model
from _momentum import integrate
from pysegregate.continuum.exact import bagnold_velocity
from pysegregate.continuum.momentum import LayerMomentum
from pysegregate.continuum.solve import solve
from pysegregate.scene import SceneError, load_scene, validate_scene

THETA, H, PHI, R = math.radians(25.0), 10.0, 0.58, 2.0
SMALL = JopRheology(mu_s=0.342, mu_m=0.557, I0=0.069)  # placeholder mu(I), the schema defaults
LARGE = JopRheology(mu_s=0.30, mu_m=0.557, I0=0.03)
MIXTURE = MixtureRheology(SMALL, LARGE, slip_small=0.4, slip_large=2.5)
MIXTURE_KEYS = {"mu_s_large": 0.30, "I0_large": 0.03, "slip_small": 0.4, "slip_large": 2.5}  # the same, as scene keys


def scene(rheology=None, cells=20, t_end=300.0, momentum="transient", **mixture):
    return validate_scene({
        "mixture": {"size_ratio": R, "f_large": 0.5, "initial": "lnb", **mixture},
        "flow": {"angle_deg": 25.0, "height": H},
        "segregation": {"alpha0": 0.5},
        "rheology": rheology or {},
        "momentum": {"model": momentum} if isinstance(momentum, str) else momentum,
        "continuum": {"cells": cells, "t_end": t_end, "n_out": 11},
    })


def test_large_values_equal_to_the_small_ones_give_exactly_the_composition_independent_run():
    plain = solve(scene())
    same = solve(scene({"mu_s_large": 0.342, "I0_large": 0.069, "slip_small": 0.0, "slip_large": 0.0}))
    assert same.attrs["momentum_model"] == "transient"
    for name in ("f_L", "u_x", "shear_rate"):
        np.testing.assert_array_equal(same[name], plain[name])


def test_uniform_large_layer_relaxes_to_the_large_grains_bagnold_profile_plus_slip():
    errors = []
    for cells in (25, 50, 100):
        # a small floor: the regularisation's relative error of the base shear rate, about
        # 7 eps^2 / (2 gammadot_b^2) here, times the slip 2.5 would be 2e-5 with the default 1e-4
        m = LayerMomentum(THETA, H, PHI, SMALL, cells, mixture=MIXTURE, floor=1e-6)
        run = integrate(m, [0.0, 3000.0], d_mix=np.full(cells, R), f=np.ones(cells), rtol=1e-9, atol=1e-11)
        assert run.outcome == "flowing"
        exact = bagnold_velocity(m.y, THETA, H, PHI, LARGE, d=R) + MIXTURE.slip_large
        errors.append(np.abs(run.u[-1] - exact).max() / exact.max())
    # measured 6.2e-5, 2.1e-5, 6.9e-6: the order 3/2 of the (H - y)^(1/2) surface shear rate
    assert errors[0] < 1e-4 and errors[-1] < 1e-5
    np.testing.assert_allclose(np.log2(np.array(errors[:-1]) / errors[1:]), 1.5, atol=0.15)
    # the small grains' law would shear the layer 1.7 times faster: the composition enters
    sheared = exact - MIXTURE.slip_large
    assert bagnold_velocity(H, THETA, H, PHI, SMALL, d=R) > 1.5 * sheared.max()


def test_long_time_limit_for_a_frozen_composition_is_the_quasi_steady_mixture_velocity():
    errors = []
    for cells in (25, 50, 100):
        m = LayerMomentum(THETA, H, PHI, SMALL, cells, mixture=MIXTURE)
        f = 0.5 * (1.0 + np.tanh((m.y - 0.5 * H) / 1.5))
        run = integrate(m, [0.0, 3000.0], d_mix=1.0 + (R - 1.0) * f, f=f, rtol=1e-9, atol=1e-11)
        quasi = MixtureQuasiSteadyFlow(Grid(H, cells), THETA, PHI, MIXTURE, R).kinematics(f)[0]
        errors.append(np.abs(run.u[-1] - quasi).max() / quasi.max())
        # the base slips at u_b(f_0) in the steady flow (Navier slip length u_b / gammadot_b)
        slip = run.u[-1][0] - m.shear_rate(run.u[-1], 1.0 + (R - 1.0) * f, f)[0] * 0.5 * m.dy
        assert slip == pytest.approx(float(MIXTURE.slip(f[0])), rel=1e-6)
    # measured 1.9e-4, 4.6e-5, 1.0e-5: the two discretisations converge to the same flow
    assert errors[-1] < 2e-5 and np.all(np.diff(errors) < 0)
    assert np.log2(errors[0] / errors[-1]) / 2 > 1.5


def test_the_slip_starts_from_rest_with_the_shear():
    m = LayerMomentum(THETA, H, PHI, SMALL, 20, mixture=MIXTURE)
    f = np.ones(20)
    run = integrate(m, [0.0, 5.0, 3000.0], d_mix=np.full(20, R), f=f, rtol=1e-8, atol=1e-10)
    base = [u[0] - m.shear_rate(u, np.full(20, R), f)[0] * 0.5 * m.dy for u in run.u]
    assert base[0] == 0.0 and 0.0 < base[1] < 0.5 * MIXTURE.slip_large
    # steady: u_b to within the regularisation's 9e-6 relative change of the base shear rate
    assert base[2] == pytest.approx(MIXTURE.slip_large, rel=2e-5)


def test_coupled_jacobian_with_the_mixture_rheology_is_exact_and_conserves(rng):
    sc = scene(MIXTURE_KEYS, cells=10)
    system, _ = build_coupled(Model.from_scene(load_scene(sc)))
    f = 0.1 + 0.8 * rng.random(10)
    u = np.cumsum(rng.random(10))
    y = system.join(f, u)
    dense = assert_exact_conservative_jacobian(system, y)
    # the new terms are there: d(du_0/dt)/df_0 differs from the composition-independent law's
    plain, _ = build_coupled(Model.from_scene(load_scene(scene(cells=10))))
    assert abs(dense[1, 0] - plain.jacobian(y)[4 + 1, 0]) > 0.1 * abs(dense[1, 0])


def test_transient_mixture_conserves_keeps_bounds_and_ends_on_its_steady_flow():
    sc = scene(MIXTURE_KEYS, cells=30, t_end=3000.0)
    ds = solve(sc)
    f = ds.f_L.values
    assert np.all(f >= 0.0) and np.all(f <= 1.0)
    np.testing.assert_allclose(f.mean(axis=1), f[0].mean(), rtol=1e-10)
    assert ds.attrs["momentum_outcome"] == "flowing"
    system, _ = build_coupled(Model.from_scene(load_scene(sc)))
    steady = system.momentum.steady_velocity(system.d_mix(f[-1]), f[-1])
    np.testing.assert_allclose(ds.u_x.isel(time=-1), steady, rtol=1e-3)
    # LNB start: the large grains at the base slip fast, and the slip falls as small grains reach it
    m, u = system.momentum, ds.u_x.values
    base = np.array([v[0] - 0.5 * m.dy * m.shear_rate(v, system.d_mix(c), c)[0] for v, c in zip(u, f)])
    assert float(f[0, 0]) == 1.0 and float(f[-1, 0]) < 0.1
    assert base.max() > 1.5 > base[-1]
    assert base[-1] == pytest.approx(float(MIXTURE.slip(f[-1, 0])), rel=1e-3)


def test_auto_and_a_double_slip_are_refused_with_the_mixture_rheology():
    with pytest.raises(SceneError, match=r"quasi_steady or transient, not 'auto'"):
        scene({"I0_large": 0.05}, momentum="auto")
    with pytest.raises(SceneError, match=r"momentum\.slip_velocity' = 0\.5: must be 0"):
        scene({"slip_large": 1.0}, momentum={"model": "transient", "slip_velocity": 0.5})
    # a fixed slip with a composition-dependent mu(I) is allowed
    assert scene({"I0_large": 0.05}, momentum={"model": "transient", "slip_velocity": 0.5})
    with pytest.raises(SceneError, match=r"rheology\.mu_s_large = 0\.5"):
        Model.from_scene(load_scene(scene({"mu_s_large": 0.5}))).layer_momentum
