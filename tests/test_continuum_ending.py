"""Every continuum solve ends: at a steady state it detects, at max_steps, or with a named error."""

import logging

import numpy as np
import pytest

from _continuum_cases import H, assert_physical, constant_scene
from pysegregate import solve
from pysegregate.continuum import timestep
from pysegregate.continuum.exact import steady_logistic
from pysegregate.continuum.timestep import SolverError


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("t_end", [1e20, 1e50, 1e300])
def test_huge_end_time_ends_at_the_detected_steady_state(t_end, backend):
    # before: steps of 1e9-1e10 with a Newton failure every other step, for ever
    ds = solve(constant_scene(10.0, 50, "lnb", rtol=1e-4, atol=1e-6, t_end=t_end, n_out=5, backend=backend))
    assert ds.attrs["backend"] == backend
    assert ds.attrs["steps"] < 1000
    np.testing.assert_array_equal(ds.time.values, np.linspace(0.0, t_end, 5))
    assert_physical(ds, 0.5)
    # the held state is the exact steady profile (to the space error of 50 cells, Pe = 10)
    exact = steady_logistic(ds.y.values / H, 10.0, 0.5)
    assert np.abs(ds.f_L.values[-1] - exact).max() < 2e-3
    np.testing.assert_array_equal(ds.f_L.values[1:], np.broadcast_to(ds.f_L.values[-1], (4, 50)))
    assert 0 < ds.attrs["steady_time"] < 1e12


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_step_limit_names_the_setting(backend):
    scene = constant_scene(10.0, 50, "lnb", t_end=3000.0, n_out=3, max_steps=7, backend=backend)
    with pytest.raises(SolverError, match=r"'continuum.max_steps' = 7: .* at t = .* of t_end = 3000"):
        solve(scene)


def test_settled_run_is_not_cut_short_while_the_layer_still_segregates():
    # the default t_end (no steady state yet) runs to the end: every output is a distinct state
    ds = solve(constant_scene(10.0, 50, "lnb", t_end=600.0, n_out=4, backend="numpy"))
    assert "steady_time" not in ds.attrs
    assert np.all(np.abs(np.diff(ds.f_L.values, axis=0)).max(axis=1) > 1e-3)


def test_long_solves_log_their_progress(monkeypatch, caplog):
    monkeypatch.setattr(timestep, "LOG_INTERVAL", 0.0)
    with caplog.at_level(logging.INFO, logger="pysegregate.continuum.timestep"):
        ds = solve(constant_scene(10.0, 30, "lnb", t_end=3000.0, n_out=3, backend="numpy"))
    progress = [r.getMessage() for r in caplog.records if "steps (h =" in r.getMessage()]
    assert len(progress) == ds.attrs["steps"]
    assert progress[-1].startswith("t = 3000 of 3000 after")


CLOSURES = {
    "particle_force": ({"model": "particle_force"}, {"model": "shear_rate"}),
    "linear_shear": ({"model": "linear_shear"}, {"model": "shear_rate"}),
    "asymmetric": ({"model": "asymmetric"}, {"model": "shear_rate"}),
    "constant": ({"model": "constant", "q": 0.01}, {"model": "constant", "D": 0.01}),
}


def closure_scene(closure, momentum, **continuum):
    segregation, diffusion = CLOSURES[closure]
    return {
        "mixture": {"size_ratio": 1.5, "f_large": 0.4, "initial": "lnb"},
        "flow": {"height": 10.0},
        "segregation": segregation,
        "diffusion": diffusion,
        "momentum": {"model": momentum},
        "continuum": {"cells": 60, "t_end": 2e5, "n_out": 21, **continuum},
    }


@pytest.mark.parametrize("momentum", ["quasi_steady", "transient"])
@pytest.mark.parametrize("closure", CLOSURES)
def test_steady_state_is_a_fixed_point_whatever_the_tolerance(closure, momentum):
    """At the default tolerance the run settles long before t_end and holds the discrete steady
    state, R(f) = 0 to round-off, which no tolerance changes. Before the steady polish and the
    check of the interpolated outputs, the linear_shear scene of test_closures moved by 7e-4
    between outputs at t = 8e4-2e5, by amounts that round-off decided from machine to machine."""
    runs = {rtol: solve(closure_scene(closure, momentum, rtol=rtol, atol=1e-2 * rtol)) for rtol in (1e-3, 1e-4, 1e-5)}
    default = runs[1e-4]
    assert default.attrs["steady_time"] < 0.2 * 2e5
    late = default.f_L.values[default.time.values > default.attrs["steady_time"]]
    assert len(late) >= 2 and np.ptp(late, axis=0).max() == 0.0
    for rtol, ds in runs.items():
        assert_physical(ds, 0.4, height=10.0)
        # the steady states of all tolerances are one state: far below any tolerance's error
        assert np.abs(ds.f_L.values[-1] - default.f_L.values[-1]).max() < 1e-9, rtol


@pytest.mark.parametrize("momentum", ["quasi_steady", "transient"])
@pytest.mark.parametrize("closure", CLOSURES)
def test_stop_at_steady_ends_the_run_before_t_end(closure, momentum):
    ds = solve(closure_scene(closure, momentum, stop_at_steady=True))
    steady = ds.attrs["steady_time"]
    assert ds.time.values[-1] < 0.2 * 2e5
    # the output ends at the first output time at or after the steady state
    assert ds.time.values[-2] < steady <= ds.time.values[-1]

