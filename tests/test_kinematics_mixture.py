"""Composition-dependent mu(I) and basal slip: limits, derivatives, slip invariance, DEM fit recovery."""

import math

import numpy as np
import pytest
import xarray as xr

from pysegregate import solve
from pysegregate.continuum.flow import QuasiSteadyFlow
from pysegregate.continuum.grid import Grid
from pysegregate.analysis.rheology import fit_mixture_rheology
from pysegregate.continuum.mixture_rheology import MixtureQuasiSteadyFlow
from pysegregate.scene import SceneError, dump_scene, load_scene, validate_scene

SCENE = {
    "mixture": {"size_ratio": 2.0, "f_large": 0.5, "initial": "lnb"},
    "flow": {"angle_deg": 25.0, "height": 10.0},
    "segregation": {"model": "particle_force", "alpha0": 0.5},
    "continuum": {"cells": 30, "t_end": 300.0, "n_out": 7, "backend": "numpy"},
}


def scene(**rheology):
    return validate_scene({**SCENE, "rheology": rheology}, stages=("continuum",))


def _sections(raw):
    scene = load_scene(raw)
    return scene.flow, scene.rheology, scene.mixture


def test_equal_monodisperse_laws_give_the_paper_flow_and_solution():
    grid = Grid(10.0, 30)
    f = np.linspace(0.0, 1.0, 30) ** 2
    same = scene(mu_s_large=0.342, I0_large=0.069)
    mixture = MixtureQuasiSteadyFlow.from_sections(grid, *_sections(same)).state(f)
    paper = QuasiSteadyFlow.from_sections(grid, *_sections(same)).state(f)
    for a, b in ((mixture.gammadot, paper.gammadot), (mixture.tau, paper.tau), (mixture.dgammadot_df, paper.dgammadot_df)):
        np.testing.assert_allclose(a, b, rtol=1e-13)
    np.testing.assert_allclose(solve(same)["f_L"], solve(scene())["f_L"], atol=1e-12)


def test_shear_rate_derivative_with_composition_matches_a_difference_quotient():
    grid = Grid(10.0, 30)
    flow = MixtureQuasiSteadyFlow.from_sections(grid, *_sections(scene(mu_s_large=0.30, I0_large=0.05)))
    f = np.full(30, 0.4)
    h = 1e-7
    numeric = (flow.state(f + h).gammadot - flow.state(f - h).gammadot) / (2 * h)
    np.testing.assert_allclose(flow.state(f).dgammadot_df, numeric, rtol=1e-6)
    # lower friction of the large grains: a large-rich layer shears faster than with the paper's law
    paper = QuasiSteadyFlow.from_sections(grid, *_sections(scene()))
    slippery = MixtureQuasiSteadyFlow.from_sections(grid, *_sections(scene(mu_s_large=0.30)))
    assert np.all(slippery.state(np.ones(30)).gammadot > paper.state(np.ones(30)).gammadot)
    np.testing.assert_allclose(slippery.state(np.zeros(30)).gammadot, paper.state(np.zeros(30)).gammadot, rtol=1e-13)


def test_basal_slip_moves_the_layer_without_changing_segregation():
    plain = solve(scene(I0_large=0.05))
    slipping = solve(scene(I0_large=0.05, slip_small=0.5, slip_large=3.0))
    np.testing.assert_allclose(slipping["f_L"], plain["f_L"], atol=1e-12)
    shift = 0.5 + 2.5 * slipping["f_L"].isel(y=0)
    np.testing.assert_allclose((slipping["u_x"] - plain["u_x"]).values, np.repeat(shift.values[:, None], 30, 1), rtol=1e-12)
    np.testing.assert_allclose(slipping["shear_rate"], plain["shear_rate"], rtol=1e-12)


def test_mixture_rheology_is_refused_where_it_is_not_used_and_outside_the_flowing_range():
    with pytest.raises(SceneError, match=r"rheology\.mu_s_large.*quasi_steady or transient, not 'auto'"):
        solve({**SCENE, "rheology": {"I0_large": 0.05}, "momentum": {"model": "auto"}})
    with pytest.raises(SceneError, match=r"rheology\.mu_s_large = 0\.5"):
        solve({**SCENE, "rheology": {"mu_s_large": 0.5}})


def test_fit_recovers_known_inertial_number_and_slip_lines_from_noisy_fields():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 600.0, 5.0)
    y = np.arange(0.5, 12.0, 1.0)
    f = np.clip(0.5 + 0.5 * np.sin(0.01 * t[:, None] + 0.4 * y[None, :]), 0, 1)
    inertial = 0.35 - 0.10 * f + 0.05 * rng.normal(size=f.shape)
    slip = 0.3 + 3.0 * f[:, 0]
    rate = np.full(f.shape, 0.4)
    u = slip[:, None] + rate * y[None, :] + 0.1 * rng.normal(size=f.shape)
    a = {"units": "1", "long_name": "test"}
    ds = xr.Dataset(
        {"inertial_number": (("time", "y"), inertial, a), "f_L": (("time", "y"), f, a), "u_x": (("time", "y"), u, a),
         "shear_rate": (("time", "y"), rate, a), "free_surface": ("time", np.full(t.size, 10.0), a)},
        coords={"time": ("time", t, a), "y": ("y", y, a)},
        attrs={"scene": dump_scene(SCENE)},
    )
    out = fit_mixture_rheology([ds], load_scene(SCENE).rheology, time_window=0.0)
    m = out["measured"]
    assert m["I_small"] == pytest.approx(0.35, abs=0.01) and m["I_large"] == pytest.approx(0.25, abs=0.01)
    assert m["slip_small"] == pytest.approx(0.3, abs=0.05) and m["slip_large"] == pytest.approx(3.3, abs=0.1)
    tan = math.tan(math.radians(25.0))
    assert out["rheology"]["I0"] == pytest.approx(m["I_small"] * (0.557 - tan) / (tan - 0.342), rel=1e-12)
