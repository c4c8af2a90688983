"""Stability at the edges of what the pipeline accepts: r = 3, compositions 0.05 and 0.95, a
single large grain, empty bins, data with almost no segregation, and DEM layers that stop or
keep accelerating (detected by :func:`pysegregate.study.stages.flow_state`, not a silent run)."""

import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pysegregate.analysis import IdentifiabilityError, calibrate
from pysegregate.continuum.solve import solve
from pysegregate.dem.runner import run_dem
from pysegregate.reduce import read_metadata, reduce_run
from pysegregate.scene import dump_scene
from pysegregate.study import write_synthetic_run
from pysegregate.study.stages import flow_state

sys.path.insert(0, str(Path(__file__).parent))
from _analysis_data import fields  # noqa: E402


@pytest.mark.parametrize("f_large", [0.05, 0.95])
@pytest.mark.parametrize("momentum", ["quasi_steady", "transient"])
def test_continuum_r3_dilute_and_dense_conserves_bounds_and_segregates(f_large, momentum):
    scene = {"mixture": {"size_ratio": 3.0, "f_large": f_large, "initial": "mixed"}, "momentum": {"model": momentum},
             "continuum": {"cells": 60, "t_end": 20000.0, "n_out": 11}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # transient: its own note on the flowing range is not the subject here
        ds = solve(scene)
    f = ds.f_L.values
    assert np.all((f >= -1e-10) & (f <= 1.0 + 1e-10))  # bounded up to Newton round-off (-8e-13 seen at r = 3, 0.05)
    np.testing.assert_allclose(f.mean(axis=1), f_large, rtol=1e-9)  # conservative (equal cells)
    H = 30.0
    com = ds.y_com_L.values
    assert com[0] == pytest.approx(H / 2, abs=1e-9)
    assert np.all(np.diff(com) > -1e-4 * H)  # large rise, monotonically up to the time-step error control (rtol 1e-4)
    assert com[-1] > H / 2 + 0.1 and com[-1] < H * (1 - f_large / 2) + 1e-9  # below the perfect-segregation bound


def _field(f, height=10.0, f_large=None, ratio=1.5):
    y = np.arange(0.25, height, 0.5)
    f = np.broadcast_to(f, y.shape).astype(float)
    scene = {"mixture": {"size_ratio": ratio, "f_large": float(f.mean()) if f_large is None else f_large},
             "flow": {"height": height, "phi": 0.58}}
    return xr.Dataset({"f_L": (("time", "y"), np.vstack([f, f]))}, coords={"time": [0.0, 10.0], "y": y},
                      attrs={"scene": dump_scene(scene)})


def test_single_large_grain_and_empty_bins_reduce_cleanly(tmp_path):
    """One large grain among ~280 small: y_com_L is its centre; bins above the layer are empty (NaN)."""
    run = write_synthetic_run(_field(0.01, f_large=0.001), tmp_path / "one", 5.0, np.array([0.0, 5.0, 10.0]), seed=1)
    meta = read_metadata(run)
    assert meta["counts"]["2"] == 1
    ds = reduce_run(run, {"bin_width": 0.5, "y_max": 20.0})
    rows = np.loadtxt(run / "flow.dump", skiprows=9, max_rows=meta["counts"]["1"] + 1)
    large = rows[rows[:, 1] == 2]
    assert ds.y_com_L.values[0] == pytest.approx(large[0, 5] - meta["base_top"], abs=1e-5)
    f = ds.f_L.values
    assert np.all(np.isnan(f[:, ds.y.values > 11.5]))  # empty bins: NaN, not 0/0 noise or a warning
    finite = f[np.isfinite(f)]
    assert np.all((finite >= 0) & (finite <= 1)) and 0 < finite.max() < 1
    assert np.all(ds.phi.values[:, ds.y.values > 11.5] == 0.0)


def _noisy(alpha0, rng, n_out=30):
    scene = {"mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "mixed"}, "segregation": {"alpha0": alpha0},
             "continuum": {"cells": 300, "t_end": 20000.0, "n_out": n_out}}
    m = solve(scene)
    f = m.f_L.values.reshape(n_out, 30, 10).mean(axis=2) + 0.03 * rng.standard_normal((n_out, 30))
    yl = m.y_com_L.values + 0.05 * rng.standard_normal(n_out)
    ys = m.y_com_S.values + 0.05 * rng.standard_normal(n_out)
    return fields(m.time.values, np.arange(0.5, 30.0), f, yl, ys,
                  scene={"mixture": scene["mixture"], "flow": {"angle_deg": 25.0, "height": 30.0}})


def test_calibration_on_almost_no_segregation(rng):
    """y_com_L - y_com_S of 0.07 d under 0.05 d noise: a clear error; 0.7 d: a fit whose errors cover the truth."""
    start = {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "continuum": {"cells": 60}}
    with pytest.raises(IdentifiabilityError, match="segregation.alpha0 cannot be determined"):
        calibrate([_noisy(0.261 * 0.003, rng)], start)
    fit = calibrate([_noisy(0.261 * 0.03, rng)], start)
    truth = {"segregation.alpha0": 0.261 * 0.03, "diffusion.b": 0.04}
    for name, value, se in zip(fit.names, fit.values, fit.standard_errors):
        assert abs(value - truth[name]) < 3 * se, name
        assert se / value > 0.05  # weak data: honestly uncertain


TINY = {"mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "mixed"}, "flow": {"height": 4.0},
        "momentum": {"model": "transient"},  # the quasi-steady check refuses angles outside the placeholder mu(I) range
        "dem": {"box": {"x": 4.5, "y": 4.5}, "contact": {"kn": 20000.0}, "dt": 5.0e-4, "settle": {"max_time": 100.0, "ke_threshold": 1.0e-4},
                "run_time": 16.0, "dump_interval": 2.0, "checkpoint_interval": 8.0, "progress_interval": 8.0}}


@pytest.mark.parametrize("angle, state", [(12.0, "stopped"), (40.0, "accelerating")])
def test_dem_outside_the_flowing_range_is_detected(tmp_path, angle, state):
    """Near the ends of the flowing range the run is bounded (run_time) and its outcome is reported.

    The DEM stage itself records no outcome in metadata.json (see the study report); the study
    classifies the reduced bulk velocity.
    """
    scene = {**TINY, "flow": {**TINY["flow"], "angle_deg": angle}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meta = run_dem(scene, tmp_path / "dem")
    ds = reduce_run(tmp_path / "dem")
    assert flow_state(ds) == state
    speed = ds.u_x.mean("y").values
    if state == "stopped":
        assert np.nanmax(np.abs(speed[-3:])) < 0.05
    else:
        assert speed[-1] > 1.5 * speed[len(speed) // 2] > 0
    assert meta["counts"]["2"] > 0


@pytest.mark.xfail(strict=True, reason="BUG (continuum transient, found by the study): with rtol = 1e-2 the coupled "
                   "integrator needs more steps and far more Newton failures than with rtol = 1e-4 at 100 cells "
                   "(318 steps, 358 Newton failures vs 104 and 9); at 200+ cells it runs for many minutes")
def test_transient_looser_tolerance_is_not_more_expensive():
    def steps(rtol):
        scene = {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "momentum": {"model": "transient"},
                 "continuum": {"cells": 100, "t_end": 20000.0, "n_out": 41, "rtol": rtol}}
        return solve(scene).attrs["steps"]

    assert steps(1e-2) <= steps(1e-4)
