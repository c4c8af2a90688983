"""The ``dem`` kinematics: prescribed shear rate and stress from fields files, against exact limits."""

import math

import numpy as np
import pytest
import xarray as xr

from pysegregate import solve
from pysegregate.analysis import apply_fit, calibrate
from pysegregate.continuum.closures import RHO, JopRheology
from pysegregate.continuum.kinematics import smooth_fields
from pysegregate.io import write_netcdf
from pysegregate.scene import SceneError, dump_scene, load_scene

ANGLE, PHI, H = 25.0, 0.58, 10.0
BASE = {
    "mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"},
    "flow": {"angle_deg": ANGLE, "height": H, "phi": PHI},
    "segregation": {"model": "particle_force", "alpha0": 2.0},
    "continuum": {"cells": 40, "t_end": 400.0, "n_out": 41, "backend": "numpy"},
}
EXACT = {"time_window": 0.0, "height_smoothing": 0.0, "shear_rate_floor": 1e-9, "stress_floor": 1e-9}
A = {"units": "1", "long_name": "test field"}


def fields_file(path, time, y, shear_rate, pressure, shear_stress, scene=BASE, **extra):
    """A fields-like netCDF file with the kinematic variables (and contract placeholders)."""
    shape = (time.size, y.size)
    f_l = extra.pop("f_L", np.full(shape, 0.5))
    ds = xr.Dataset(
        {"shear_rate": (("time", "y"), np.broadcast_to(shear_rate, shape), A),
         "pressure": (("time", "y"), np.broadcast_to(pressure, shape), A),
         "shear_stress": (("time", "y"), np.broadcast_to(shear_stress, shape), A),
         "f_L": (("time", "y"), f_l, A),
         "y_com_L": ("time", extra.pop("y_com_L", np.full(time.size, 5.0)), A),
         "y_com_S": ("time", extra.pop("y_com_S", np.full(time.size, 5.0)), A),
         **{k: (("time", "y"), np.broadcast_to(v, shape), A) for k, v in extra.items()}},
        coords={"time": ("time", time, A), "y": ("y", y, A)},
        attrs={"scene": dump_scene(scene)},
    )
    return write_netcdf(ds, path)


def quasi_steady_fields(path, prediction, bins=160):
    """The kinematics of a quasi-steady prediction on fine bins, hydrostatic stresses."""
    y = (np.arange(bins) + 0.5) * H / bins
    theta = math.radians(ANGLE)
    f = prediction["f_L"].interp(y=y, kwargs={"fill_value": "extrapolate"}).values
    inertial = JopRheology(0.342, 0.557, 0.069).inertial_number(math.tan(theta))
    depth = H - y
    rate = inertial * np.sqrt(PHI * math.cos(theta) * depth) / (1.0 + 0.5 * f)
    return fields_file(path, prediction["time"].values, y, rate, PHI * RHO * math.cos(theta) * depth,
                       PHI * RHO * math.sin(theta) * depth, f_L=f, y_com_L=prediction["y_com_L"].values,
                       y_com_S=prediction["y_com_S"].values)


def dem_scene(path, **momentum):
    return {**BASE, "momentum": {"model": "dem", "fields": str(path), **EXACT, **momentum}}


def test_dem_kinematics_of_a_quasi_steady_run_reproduce_it_to_the_frame_interpolation_error(tmp_path):
    errors = []
    for n_out in (21, 41):
        scene = {**BASE, "continuum": {**BASE["continuum"], "n_out": n_out}}
        qs = solve(scene)
        path = quasi_steady_fields(tmp_path / f"qs{n_out}.nc", qs)
        dem = solve({**dem_scene(path), "continuum": scene["continuum"]})
        assert dem.attrs["momentum_model"] == "dem"
        # the species are conserved and bounded under the measured kinematics
        np.testing.assert_allclose(dem["f_L"].mean("y"), 0.5, atol=1e-12)
        assert float(dem["f_L"].min()) >= -1e-12 and float(dem["f_L"].max()) <= 1 + 1e-12
        errors.append(float(np.abs(dem["y_com_L"] - qs["y_com_L"]).max()))
    # the flow depends on f, so frames every 20 or 10 sqrt(d/g) leave a linear-interpolation error
    # in time: small, and second order in the frame spacing
    assert errors[1] < 0.02
    assert errors[0] / errors[1] > 3.0


def test_time_varying_shear_rate_is_followed_exactly_through_the_clock(tmp_path):
    """w and D both scale with gammadot(t): f(y, t) is the constant-rate solution at s = int g dt / g0."""
    time = np.array([0.0, 100.0, 200.0, 400.0])
    y = np.linspace(0.25, H - 0.25, 20)
    g0, tau = 0.3, 2.0
    factor = np.array([1.0, 1.0, 3.0, 3.0])  # ramps from g0 to 3 g0 between t = 100 and 200
    constant = fields_file(tmp_path / "c.nc", time, y, np.full(y.size, g0), 5.0, tau)
    varying = fields_file(tmp_path / "v.nc", time, y, g0 * factor[:, None] * np.ones(y.size), 5.0, tau)
    t_out = np.linspace(0.0, 400.0, 17)
    s = np.where(t_out <= 100, t_out, np.where(t_out <= 200, 100 + (t_out - 100) + (t_out - 100) ** 2 / 100,
                                                400 + 3 * (t_out - 200)))
    # k = 0: the mobility does not depend on f, so both closures are proportional to gammadot(t)
    seg = {"model": "particle_force", "alpha0": 0.5, "k": 0.0}
    tight = {"rtol": 1e-7, "atol": 1e-9, "backend": "numpy", "cells": 40}
    fast = solve({**dem_scene(varying), "segregation": seg,
                  "continuum": {**tight, "t_end": 400.0, "output_times": t_out.tolist()}})
    reference_scene = {**dem_scene(constant), "segregation": seg,
                       "continuum": {**tight, "t_end": 400.0, "output_times": s[s <= 400].tolist()}}
    slow = solve(reference_scene)
    n = slow.sizes["time"]
    np.testing.assert_allclose(fast["f_L"].values[:n], slow["f_L"].values, atol=2e-6)
    assert float(np.abs(fast["f_L"].values[n - 1] - fast["f_L"].values[0]).max()) > 0.1  # it segregated


def test_dilation_maps_the_centres_of_mass_onto_the_swelling_layer(tmp_path):
    """A layer dilating uniformly to height h(t): y_com is the fixed-layer one times h / H."""
    time = np.array([0.0, 50.0, 100.0])
    y = np.arange(0.25, 15.0, 0.5)  # bins of 0.5 d; h(t) falls on bin edges
    h = np.array([10.0, 12.0, 11.0])
    phi = np.where(y[None, :] < h[:, None], PHI * H / h[:, None], 0.0)
    path = fields_file(tmp_path / "d.nc", time, y, 0.5, 3.0, 1.0, phi=phi)
    constant = {"model": "constant", "q": 0.05}
    scene = {**dem_scene(path, dilation=True), "segregation": constant, "diffusion": {"model": "constant", "D": 0.01},
             # the two runs are different systems, so their steps differ: tight tolerances keep their
             # time-integration errors (about rtol) far below the 1e-6 asserted of the mapping
             "continuum": {"cells": 40, "t_end": 100.0, "n_out": 21, "backend": "numpy", "rtol": 1e-9, "atol": 1e-11}}
    dilated = solve(scene)
    fixed = solve({**scene, "momentum": {"model": "quasi_steady"}})
    scale = np.interp(dilated["time"], time, h) / H
    np.testing.assert_allclose(dilated["y_com_L"], fixed["y_com_L"] * scale, rtol=1e-6)
    np.testing.assert_allclose(dilated["y_com_S"], fixed["y_com_S"] * scale, rtol=1e-6)
    np.testing.assert_allclose(dilated["height"].isel(time=-1), fixed["y"] * 1.1, rtol=1e-9)


def test_missing_kinematic_variables_and_files_name_what_is_wrong(tmp_path):
    time, y = np.array([0.0, 400.0]), np.array([1.0, 2.0])
    ds = xr.Dataset({"shear_rate": (("time", "y"), np.ones((2, 2)), A), "pressure": (("time", "y"), np.ones((2, 2)), A)},
                    coords={"time": ("time", time, A), "y": ("y", y, A)})
    path = write_netcdf(ds, tmp_path / "nostress.nc")
    with pytest.raises(SceneError, match=r"nostress\.nc.*missing variable\(s\) \['shear_stress'\]"):
        solve(dem_scene(path))
    with pytest.raises(SceneError, match=r"momentum\.fields = .*absent\.nc.*no such file"):
        solve(dem_scene(tmp_path / "absent.nc"))
    short = fields_file(tmp_path / "short.nc", np.array([0.0, 100.0]), y, 1.0, 1.0, 1.0)
    with pytest.raises(SceneError, match=r"continuum\.t_end = 400 is beyond the last time .*100"):
        solve(dem_scene(short))
    with pytest.raises(SceneError, match="momentum"):
        solve({**BASE, "momentum": {"model": "dem"}})  # fields is required


def test_smoothing_keeps_linear_fields_and_skips_empty_bins():
    time = np.arange(0.0, 100.0, 5.0)
    y = np.arange(0.5, 12.0, 1.0)
    linear = 2.0 + 0.1 * time[:, None] + 0.3 * y[None, :]
    holed = linear.copy()
    holed[:, -2:] = np.nan  # above the free surface
    out = smooth_fields(holed, time, y, time_window=20.0, height_smoothing=1.0)
    assert np.all(np.isnan(out[:, -2:]) == False)  # noqa: E712  (filled from the bins below)
    interior = (slice(2, -2), slice(3, -5))  # a symmetric window fits inside the data
    np.testing.assert_allclose(out[interior], linear[interior], rtol=1e-12)
    np.testing.assert_allclose(smooth_fields(np.full((3, 4), 7.0), time[:3], y[:4], 20.0, 1.0), 7.0)
    # noise falls as 1 / sqrt(frames in the window)
    rng = np.random.default_rng(1)
    noise = rng.normal(size=(2000, 1))
    smoothed = smooth_fields(noise, np.arange(2000.0), np.array([0.0]), 24.0, 0.0)
    assert np.std(smoothed[50:-50]) == pytest.approx(1 / math.sqrt(25), rel=0.1)


def test_quasi_steady_prediction_carries_its_bagnold_velocity():
    ds = solve({**BASE, "mixture": {**BASE["mixture"], "initial": "mixed"}})
    assert ds["u_x"].attrs["units"] == "sqrt(g*d)" and ds["shear_rate"].attrs["units"] == "sqrt(g/d)"
    theta = math.radians(ANGLE)
    inertial = JopRheology(0.342, 0.557, 0.069).inertial_number(math.tan(theta))
    y = ds["y"].values
    d_mix = 1.25  # uniform at the mixed start
    exact = inertial * math.sqrt(PHI * math.cos(theta)) * (2 / 3) * (H**1.5 - (H - y) ** 1.5) / d_mix
    np.testing.assert_allclose(ds["u_x"].isel(time=0), exact, rtol=1e-12)
    np.testing.assert_allclose(ds["shear_rate"].isel(time=0), inertial * np.sqrt(PHI * math.cos(theta) * (H - y)) / d_mix,
                               rtol=1e-12)
    # later, the velocity still integrates the shear rate of the evolving d_mix
    u, rate = ds["u_x"].isel(time=-1).values, ds["shear_rate"].isel(time=-1).values
    # (midpoint rule: away from the (H - y)^(1/2) singularity at the surface)
    np.testing.assert_allclose((np.diff(u) / np.diff(y))[:-1], 0.5 * (rate[1:] + rate[:-1])[:-1], rtol=0.01)
    # beyond the flowing range no steady flow exists to report (constant closures still solve)
    steep = {**BASE, "flow": {**BASE["flow"], "angle_deg": 40.0}, "segregation": {"model": "constant", "q": 0.01},
             "diffusion": {"model": "constant", "D": 0.01}}
    assert not {"u_x", "shear_rate"} & set(solve(steep).data_vars)


def test_calibration_with_dem_kinematics_recovers_known_parameters(tmp_path):
    """Synthetic DEM: a quasi-steady run with known alpha0, b; its kinematics given as a fields file."""
    truth = {"segregation": {"model": "particle_force", "alpha0": 1.2}, "diffusion": {"model": "shear_rate", "b": 0.08}}
    scene = {**BASE, **truth, "continuum": {**BASE["continuum"], "cells": 30, "n_out": 31, "t_end": 600.0}}
    qs = solve(scene)
    path = quasi_steady_fields(tmp_path / "synthetic.nc", qs, bins=120)
    fields = xr.open_dataset(path).load()
    fields["free_surface"] = ("time", np.full(fields.sizes["time"], H), A)
    start = {**dem_scene(path), "segregation": {"model": "particle_force", "alpha0": 0.5},
             "diffusion": {"model": "shear_rate", "b": 0.03}, "continuum": {"cells": 30, "backend": "numpy"}}
    fit = calibrate([fields], start, target="f_L", window=_window(), rheology_from_dem=False)
    values = dict(zip(fit.names, fit.values))
    assert values["segregation.alpha0"] == pytest.approx(1.2, rel=0.03)
    assert values["diffusion.b"] == pytest.approx(0.08, rel=0.03)
    # and predicting with the fit uses the dem kinematics again
    fitted = apply_fit(load_scene({**start, "continuum": {"cells": 30, "t_end": 600.0, "n_out": 31, "backend": "numpy"}}),
                       fit.to_dict())
    assert solve(fitted).attrs["momentum_model"] == "dem"


def _window():
    from pysegregate.analysis import Window

    return Window(exclude_base=1.0, exclude_surface=1.0)
