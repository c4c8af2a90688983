"""Segregation coupled with the transient momentum balance: limits, conservation, auto choice."""

import logging
import math

import numpy as np
import pytest

from _continuum_cases import assert_exact_conservative_jacobian
from pysegregate.continuum.closures import JopRheology
from pysegregate.continuum.auto import AUTO_SLOPE, choose_model
from pysegregate.continuum.auto import relaxation_and_segregation_times as time_scales
from pysegregate.continuum.coupled import build_coupled
from pysegregate.continuum.exact import bagnold_velocity
from pysegregate.continuum.model import Model
from pysegregate.continuum.momentum import FlowRegimeWarning
from pysegregate.continuum.solve import solve
from pysegregate.io import read_netcdf, write_netcdf
from pysegregate.scene import SceneError, load_scene, validate_scene


def scene(momentum="transient", factor=1.0, cells=40, t_end=None, n_out=101, **sections):
    """LNB r = 1.5 scene; ``factor`` multiplies alpha0 and b (same steady state, t_seg / factor)."""
    raw = {
        "mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"},
        "segregation": {"alpha0": 0.261 * factor},
        "diffusion": {"b": 0.04 * factor},
        "momentum": {"model": momentum} if isinstance(momentum, str) else momentum,
        "continuum": {"cells": cells, "t_end": 1.0, "n_out": n_out},
    }
    for name, values in sections.items():
        raw.setdefault(name, {}).update(values)
    sc = validate_scene(raw)
    sc["continuum"]["t_end"] = t_end or 2.0 * time_scales(Model.from_scene(load_scene(sc)))["t_seg"]
    return sc


def both(sc):
    quasi = solve({**sc, "momentum": {"model": "quasi_steady"}})
    return quasi, solve(sc)


def test_coupled_jacobian_is_exact_and_conserves(rng):
    sc = scene(cells=10, momentum={"model": "transient", "slip_velocity": 0.5})
    system, _ = build_coupled(Model.from_scene(load_scene(sc)))
    f = 0.1 + 0.8 * rng.random(10)
    u = np.cumsum(rng.random(10))
    y = system.join(f, u)
    assert_exact_conservative_jacobian(system, y)


def test_transient_tends_to_quasi_steady_as_relaxation_gets_faster():
    ratios, dy_com, df = [], [], []
    for factor in (16.0, 4.0, 1.0):
        sc = scene(factor=factor)
        quasi, trans = both(sc)
        ratios.append(time_scales(Model.from_scene(load_scene(sc)))["ratio"])
        dy_com.append(float(np.abs(trans.y_com_L - quasi.y_com_L).max()) / sc["flow"]["height"])
        df.append(float(np.abs(trans.f_L - quasi.f_L).max()))
    # R shrinks by 4 each time; both differences shrink, and E = max |dy_com| / H becomes linear in R
    assert np.all(np.diff(ratios) < 0)
    assert np.all(np.diff(dy_com) < 0) and np.all(np.diff(df) < 0)
    slopes = np.array(dy_com) / np.array(ratios)
    assert abs(slopes[-1] / slopes[-2] - 1.0) < 0.1
    assert np.all(slopes <= AUTO_SLOPE)
    assert df[-1] < 0.05 and dy_com[-1] < 0.005  # R = 0.005 (the placeholder defaults)


def test_start_from_rest_delays_segregation_and_ends_on_the_coupled_steady_flow():
    sc = scene(factor=16.0, n_out=201)
    quasi, trans = both(sc)
    assert np.all(trans.u_x.isel(time=0) == 0) and np.all(trans.shear_rate.isel(time=0) == 0)
    assert np.all(np.isfinite(trans.f_L)) and np.all(np.isfinite(trans.u_x))
    assert trans.attrs["momentum_model"] == "transient" and trans.attrs["momentum_outcome"] == "flowing"
    # the layer must shear before grains segregate: the transient lags behind the quasi-steady model
    early = trans.time < 2 * time_scales(Model.from_scene(load_scene(sc)))["t_u"]
    assert np.all(trans.y_com_L[early] <= quasi.y_com_L[early] + 1e-9)
    # late on, the velocity is the steady flow of the segregated layer, d_mix(f_L) in the rheology
    system, _ = build_coupled(Model.from_scene(load_scene(sc)))
    f_end = trans.f_L.isel(time=-1).values
    steady = system.momentum.steady_velocity(system.d_mix(f_end))
    np.testing.assert_allclose(trans.u_x.isel(time=-1), steady, rtol=1e-3)
    mono = system.momentum.steady_velocity(1.0)
    assert np.abs(steady - mono).max() > 0.05 * mono.max()  # the composition matters


@pytest.mark.parametrize(
    "extreme",
    [
        {"mixture": {"size_ratio": 3.0, "f_large": 0.1}, "factor": 50.0},
        {"mixture": {"size_ratio": 2.0, "f_large": 0.9, "initial": "mixed"}, "factor": 50.0},
        {"mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "snb"}, "flow": {"angle_deg": 28.8}},
        {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "flow": {"angle_deg": 19.2}, "t_end": 2e4},
    ],
    ids=["r3-f0.1-fast", "r2-f0.9-fast", "near-mu_m", "near-mu_s"],
)
def test_conservation_and_bounds_at_the_extremes(extreme):
    extreme = dict(extreme)
    sc = scene(factor=extreme.pop("factor", 1.0), t_end=extreme.pop("t_end", None), cells=60, n_out=41, **extreme)
    ds = solve(sc)
    f = ds.f_L.values
    assert np.all(f >= 0.0) and np.all(f <= 1.0)
    np.testing.assert_allclose(f.mean(axis=1), f[0].mean(), rtol=1e-10)
    assert np.all(np.isfinite(ds.u_x))
    # a run shorter than a few relaxation times ends while the layer is still speeding up
    relaxed = sc["continuum"]["t_end"] > 5 * time_scales(Model.from_scene(load_scene(sc)))["t_u"]
    assert ds.attrs["momentum_outcome"] == ("flowing" if relaxed else "accelerating")


def test_outputs_round_trip_through_netcdf(tmp_path):
    ds = solve(scene(cells=20, n_out=5))
    assert ds.u_x.dims == ("time", "y") and ds.u_x.attrs["units"] == "sqrt(g*d)"
    assert ds.shear_rate.attrs["units"] == "sqrt(g/d)"
    back = read_netcdf(write_netcdf(ds, tmp_path / "prediction.nc"))
    np.testing.assert_array_equal(back.u_x, ds.u_x)
    assert back.attrs["momentum_model"] == "transient"


def test_auto_chooses_by_the_measured_bound_and_records_it(caplog):
    with caplog.at_level(logging.INFO, logger="pysegregate.continuum.auto"):
        slow = solve(scene("auto", t_end=5000.0, n_out=3))
    ratio = time_scales(Model.from_scene(load_scene(scene())))["ratio"]
    assert time_scales(Model.from_scene(load_scene(scene("quasi_steady"))))["ratio"] == pytest.approx(ratio)
    assert slow.attrs["momentum_model"] == "quasi_steady" and "momentum_outcome" not in slow.attrs
    assert slow.attrs["momentum_ratio"] == pytest.approx(ratio) and ratio < 0.01
    assert slow.attrs["momentum_error_bound"] == pytest.approx(AUTO_SLOPE * ratio)
    assert "model: auto" in slow.attrs["scene"]
    assert "-> quasi_steady" in caplog.text

    fast = solve(scene("auto", factor=16.0, n_out=3))
    assert fast.attrs["momentum_model"] == "transient" and "u_x" in fast
    assert fast.attrs["momentum_ratio"] > 0.01

    strict, info = choose_model(Model.from_scene(load_scene(scene({"model": "auto", "tolerance": 0.5 * AUTO_SLOPE * ratio}))))
    assert strict == "transient" and info["bound"] > info["tolerance"]

    # constant closures do not read the flow: the cheap model is exact, even at 35 degrees
    blind = validate_scene({
        "mixture": {"size_ratio": 1.5, "f_large": 0.5},
        "flow": {"angle_deg": 35.0},
        "segregation": {"model": "constant", "q": 0.01},
        "diffusion": {"model": "constant", "D": 0.01},
        "momentum": {"model": "auto"},
    })
    assert choose_model(Model.from_scene(load_scene(blind)))[0] == "quasi_steady"


def test_angle_outside_the_flowing_range():
    with pytest.raises(SceneError, match=r"'flow.angle_deg' = 15.0: must lie strictly between atan"):
        solve(scene("quasi_steady", t_end=100.0, flow={"angle_deg": 15.0}))

    with pytest.warns(FlowRegimeWarning, match="the layer will stop"):
        stopped = solve(scene("transient", t_end=300.0, n_out=5, flow={"angle_deg": 15.0}))
    assert stopped.attrs["momentum_outcome"] == "stopped"
    # no shear, no segregation: the LNB start stays where it was (up to the creep at the floor eps)
    np.testing.assert_allclose(stopped.f_L.isel(time=-1), stopped.f_L.isel(time=0), atol=0.01)

    with pytest.warns(FlowRegimeWarning, match="accelerate without bound"):
        steep = solve(scene("auto", t_end=300.0, n_out=5, flow={"angle_deg": 32.0}))
    assert steep.attrs["momentum_model"] == "transient"
    assert steep.attrs["momentum_outcome"] == "accelerating"
    assert math.isinf(steep.attrs["momentum_ratio"])
    assert np.all(np.isfinite(steep.u_x)) and np.all((steep.f_L >= 0) & (steep.f_L <= 1))


def test_basal_slip_and_a_given_initial_profile_in_a_monodisperse_layer():
    # r = 1: d_mix = 1, so the coupled steady flow is the Bagnold profile plus the basal slip
    flow = {"angle_deg": 25.0, "height": 30.0, "phi": 0.58}
    mono = {"size_ratio": 1.0, "initial": "mixed"}
    equal = {"alpha0": 0.0}  # equal grains feel no segregation force (alpha0 > 0 at r = 1 is refused)
    sc = scene({"model": "transient", "slip_velocity": 0.5}, t_end=3000.0, n_out=3, mixture=mono, segregation=equal)
    ds = solve(sc)
    theta = math.radians(flow["angle_deg"])
    rheology = JopRheology.from_section(load_scene(sc).rheology)
    exact = bagnold_velocity(ds.y.values, theta, flow["height"], flow["phi"], rheology)
    np.testing.assert_allclose(ds.u_x.isel(time=-1) - exact, 0.5, atol=2e-3)

    nodes = np.linspace(0.0, flow["height"], 31)
    profile = bagnold_velocity(nodes, theta, flow["height"], flow["phi"], rheology)
    given = {"model": "transient", "initial_velocity": profile.tolist()}
    ds = solve(scene(given, t_end=500.0, n_out=3, mixture=mono, segregation=equal))
    np.testing.assert_allclose(ds.u_x.isel(time=0), np.interp(ds.y, nodes, profile))
    # started on the steady flow, the layer stays there (up to the interpolation of the profile)
    drift = float(np.abs(ds.u_x.isel(time=-1) - ds.u_x.isel(time=0)).max())
    assert drift < 0.01 * profile.max()


def test_transient_run_stops_at_steady_state():
    sc = scene(factor=16.0, cells=30, n_out=51, t_end=None)
    sc["continuum"].update(stop_at_steady=True, steady_tol=1e-4, t_end=20 * sc["continuum"]["t_end"])
    ds = solve(sc)
    assert "steady_time" in ds.attrs and ds.time[-1] < sc["continuum"]["t_end"]
    assert ds.attrs["momentum_outcome"] == "flowing"


def test_newton_converges_at_400_cells():
    # with R(y1) re-evaluated at each accepted state (the Newton error of the stiff velocity
    # modes times h lambda) the predictors sheared some faces backwards and Newton failed at
    # 174 of 316 steps; with the BDF2 stage derivative at 7 of 179 (docs/momentum.md)
    ds = solve(scene(cells=400, t_end=300.0, n_out=3))
    assert ds.attrs["newton_failures"] <= 0.1 * ds.attrs["steps"], (ds.attrs["newton_failures"], ds.attrs["steps"])
    np.testing.assert_allclose(ds.f_L.mean("y"), 0.5, rtol=0, atol=1e-12)
