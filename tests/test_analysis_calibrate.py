"""Calibration: parameters recovered from solver-generated fields with DEM-like noise, honest
uncertainties, clear identifiability errors, joint fits, leave-one-out, the CLI and the output."""

import math

import numpy as np
import pytest
import yaml

from _analysis_data import fields
from pysegregate.analysis import IdentifiabilityError, Window, apply_fit, calibrate, calibrate_by_size_ratio, leave_one_out
from pysegregate.analysis.calibration import dem_inertial_number, hydrostatic_inertial_number
from pysegregate.analysis.fields import bulk_mask, dataset_scene, surface_height
from pysegregate.cli import main
from pysegregate.continuum.solve import solve
from pysegregate.io import write_netcdf, write_yaml
from pysegregate.scene import load_scene

TRUE = {"alpha0": 0.2, "b": 0.05}
NOISE_F, NOISE_COM = 0.03, 0.05  # per bin and frame; per frame (d): DEM-like for ~30 bins of d
BINS = np.arange(0.5, 30.0, 1.0)


def dem_like(initial="lnb", size_ratio=1.5, n_times=100, t_end=20000.0, seed=None, inertial=None, I0=0.069,
             segregation=None):
    """Solver output on 300 cells averaged into 30 bins of width d, plus white noise."""
    mixture = {"size_ratio": size_ratio, "f_large": 0.5, "initial": initial}
    scene = {"mixture": mixture, "flow": {"angle_deg": 25.0, "height": 30.0},
             "rheology": {"I0": I0}, "segregation": segregation or {"alpha0": TRUE["alpha0"]},
             "diffusion": {"b": TRUE["b"]},
             "continuum": {"cells": 300, "t_end": t_end, "output_times": [float(t) for t in np.linspace(0, t_end, n_times)]}}
    m = solve(scene)
    f = m["f_L"].values.reshape(n_times, 30, 10).mean(axis=2)
    yl, ys = m["y_com_L"].values, m["y_com_S"].values
    if seed is not None:
        rng = np.random.default_rng(seed)
        f = f + NOISE_F * rng.standard_normal(f.shape)
        yl = yl + NOISE_COM * rng.standard_normal(n_times)
        ys = ys + NOISE_COM * rng.standard_normal(n_times)
    extra = {} if inertial is None else {"inertial_number": np.full(f.shape, inertial)}
    return fields(m["time"].values, BINS, f, yl, ys, scene={"mixture": mixture, "flow": scene["flow"]}, **extra)


def start(cells=60, **sections):
    """Start scene: the schema's defaults (alpha0(1.5) = 0.235, b = 0.04), a coarse grid."""
    return {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "continuum": {"cells": cells}, **sections}


def test_one_scene_is_recovered_with_the_rheology_from_the_dem():
    """~100 output times, 30 bins, two parameters; I taken from the DEM's I field.

    Its speed (under 10 s) is measured by benchmarks/bench_calibrate.py, not here.
    """
    tan = math.tan(math.radians(25.0))
    inertial = 0.069 * (tan - 0.342) / (0.557 - tan) * 1.3  # the DEM flows 30 % faster than the scene says
    ds = dem_like(seed=1, inertial=inertial, I0=0.069 * 1.3)
    fit = calibrate([ds], start(cells=100), target="f_L")
    assert fit.sections["rheology"].I0 == pytest.approx(0.069 * 1.3, rel=1e-12)
    assert "inertial_number (DEM stresses)" in fit.info["rheology_source"]
    for name, se, value in zip(fit.names, fit.standard_errors, fit.values):
        assert abs(value - TRUE[name.split(".")[1]]) < 3 * se
        assert 1e-4 < se / value < 0.05
    assert fit.info["rms_residual"]["f_L"] == pytest.approx(NOISE_F, rel=0.1)
    assert fit.info["n_forward_solves"] >= 3 and fit.info["wall_time_s"] > 0


def test_inertial_number_from_the_overburden_when_the_dumps_have_no_stress():
    """Bagnold flow: phi uniform up to H, shear rate I sqrt(phi g cos(theta) (H - y)) / d_mix."""
    theta, inertial, height, phi, d_mix = 25.0, 0.11, 24.0, 0.58, 1.2
    y = BINS  # 30 bins of d; the layer fills the 24 lowest
    depth = np.clip(height - y, 0.0, None)
    filled = (y < height)[None, :].repeat(3, axis=0).astype(float)
    rate = inertial * np.sqrt(phi * math.cos(math.radians(theta)) * depth) / d_mix
    ds = fields([0.0, 1.0, 2.0], y, 0.5 * filled, [5, 5, 5], [5, 5, 5],
                phi=phi * filled, shear_rate=np.tile(rate, (3, 1)), d_mix=np.full((3, y.size), d_mix))
    ds["free_surface"] = ("time", np.full(3, height), {"units": "d", "long_name": "free surface"})
    got = hydrostatic_inertial_number(ds, theta).values
    assert np.allclose(got[:, y < height], inertial, rtol=1e-12)
    value, source = dem_inertial_number(ds, Window(), theta)
    assert value == pytest.approx(inertial, rel=1e-12) and "hydrostatic" in source
    assert dem_inertial_number(ds.drop_vars("shear_rate"), Window(), theta) is None


def test_the_bulk_ends_below_the_surface_of_the_frames_where_it_is_defined():
    """A dilated layer that reaches the top bin has no surface in that frame (NaN): the others set it."""
    y = BINS
    ds = fields([0.0, 1.0, 2.0], y, np.full((3, y.size), 0.5), [5, 5, 5], [5, 5, 5])
    ds["free_surface"] = ("time", [20.0, np.nan, 22.0], {"units": "d", "long_name": "free surface"})
    assert surface_height(ds) == 21.0
    assert y[bulk_mask(ds, Window(exclude_base=1.0, exclude_surface=2.0))].max() == 18.5
    ds["free_surface"] = ("time", np.full(3, np.nan), {"units": "d", "long_name": "free surface"})
    assert surface_height(ds) == dataset_scene(ds).flow.height


def test_uncertainty_covers_the_truth_over_noise_seeds():
    clean = dem_like(n_times=50)
    z, estimates, errors = [], [], []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        noisy = clean.copy(deep=True)
        noisy["f_L"].values += NOISE_F * rng.standard_normal(noisy["f_L"].shape)
        fit = calibrate([noisy], start(), target="f_L")
        truth = np.array([TRUE["alpha0"], TRUE["b"]])
        z.append((fit.values - truth) / fit.standard_errors)
        estimates.append(fit.values)
        errors.append(fit.standard_errors)
    z = np.abs(np.array(z))
    assert z.max() < 4.0 and np.mean(z < 2.0) >= 0.7
    # the scatter of the estimates matches the reported error (neither absurdly large nor small)
    ratio = np.std(estimates, axis=0, ddof=1) / np.mean(errors, axis=0)
    assert np.all((ratio > 0.3) & (ratio < 3.0)), ratio
    assert fit.info["variance_inflation"] < 1.3  # white noise: hardly any correction


def test_noise_correlated_in_time_inflates_the_error_enough():
    """DEM frames close in time share fluctuations: AR(1) noise with lag-1 correlation 0.8."""
    clean, rho = dem_like(n_times=50), 0.8
    z = []
    for seed in range(3):
        rng = np.random.default_rng(50 + seed)
        e = np.empty(clean["f_L"].shape)
        e[0] = rng.standard_normal(e.shape[1])
        for i in range(1, e.shape[0]):
            e[i] = rho * e[i - 1] + math.sqrt(1 - rho**2) * rng.standard_normal(e.shape[1])
        noisy = clean.copy(deep=True)
        noisy["f_L"].values += NOISE_F * e
        fit = calibrate([noisy], start(), target="f_L")
        assert 5.0 < fit.info["variance_inflation"] < 15.0  # (1 + 0.8) / (1 - 0.8) = 9
        z.append((fit.values - [TRUE["alpha0"], TRUE["b"]]) / fit.standard_errors)
    assert np.abs(z).max() < 3.0


def test_no_segregation_in_the_data_is_a_clear_error(rng):
    t = np.linspace(0, 20000, 50)
    ds = fields(t, BINS, 0.5 + NOISE_F * rng.standard_normal((t.size, BINS.size)),
                15 + NOISE_COM * rng.standard_normal(t.size), 15 + NOISE_COM * rng.standard_normal(t.size))
    with pytest.raises(IdentifiabilityError, match="no segregation in the data") as err:
        calibrate([ds], start())
    assert "segregation.alpha0 cannot be determined" in str(err.value)
    assert "diffusion.b cannot be determined" in str(err.value)


@pytest.mark.parametrize("model, key, truth, t_end", [("linear_shear", "C_S", 0.15, 5000.0),
                                                      ("asymmetric", "B", 0.2, 20000.0)])
def test_empirical_closures_recover_their_constant(model, key, truth, t_end, rng):
    """C_S (Fan/Schlick) and B (Trewhela et al.) with b, from their schema defaults (0.26, 0.3744)."""
    ds = dem_like(seed=12, n_times=40, t_end=t_end, segregation={"model": model, key: truth})
    fit = calibrate([ds], start(segregation={"model": model}))
    assert fit.names == [f"segregation.{key}", "diffusion.b"]
    for value, se, true in zip(fit.values, fit.standard_errors, (truth, TRUE["b"])):
        assert abs(value - true) < 3 * se and se / value < 0.05
    assert fit.sections["segregation"].model == model
    flat = fields(ds.time.values, BINS, 0.5 + NOISE_F * rng.standard_normal(ds.f_L.shape),
                  15 + NOISE_COM * rng.standard_normal(ds.time.size), 15 + NOISE_COM * rng.standard_normal(ds.time.size))
    with pytest.raises(IdentifiabilityError, match=f"segregation.{key} cannot be determined"):
        calibrate([flat], start(segregation={"model": model}))


def test_a_layer_that_never_changes_bounds_no_parameter(rng):
    """A jammed LNB layer: the step stays put, so the best fit has no segregation at all."""
    t = np.linspace(0, 20000, 30)
    f = (BINS < 15).astype(float)[None, :] + NOISE_F * rng.standard_normal((t.size, BINS.size))
    ds = fields(t, BINS, f, 7.5 + NOISE_COM * rng.standard_normal(t.size), 22.5 + NOISE_COM * rng.standard_normal(t.size))
    with pytest.raises(IdentifiabilityError, match=r"segregation.alpha0 ran to the lower end.*do not bound it"):
        calibrate([ds], start(cells=40))


def test_a_parameter_the_model_ignores_is_named():
    """The real solver with b disconnected (always the true value): a zero Jacobian column."""
    def solver_ignoring_b(scene):
        return solve({**scene.to_dict(), "diffusion": {"model": "shear_rate", "b": TRUE["b"]}})

    ds = dem_like(seed=9, n_times=30)
    with pytest.raises(IdentifiabilityError, match="diffusion.b does not change the model"):
        calibrate([ds], start(cells=40), solver=solver_ignoring_b)


def test_steady_data_alone_determine_only_the_combination():
    ds = dem_like(seed=2, n_times=40, t_end=200000.0)
    # the steady data fix alpha0 / b alone: by how much the Jacobian is singular (a huge standard
    # error with a correlation of 1, or an exactly singular Jacobian) is round-off; either way the
    # error names both parameters and their combination
    with pytest.raises(IdentifiabilityError, match=r"combination of segregation.alpha0, diffusion.b|"
                                                   r"not determined.*strongly correlated.*combination") as err:
        calibrate([ds], start(), window=Window(t_min=100000.0))
    assert "segregation.alpha0" in str(err.value) and "diffusion.b" in str(err.value)


def test_fitting_one_parameter_with_the_other_fixed():
    ds = dem_like(seed=3, n_times=40)
    fit = calibrate([ds], start(diffusion={"b": TRUE["b"]}), free=["segregation.alpha0"], target="y_com")
    assert fit.names == ["segregation.alpha0"]
    assert abs(fit.values[0] - TRUE["alpha0"]) < 3 * fit.standard_errors[0]
    assert fit.sections["diffusion"].b == TRUE["b"]
    with pytest.raises(ValueError, match=r"closures use \['segregation.alpha0', 'diffusion.b'\]"):
        calibrate([ds], start(), free=["segregation.c"])


def test_constant_closures_fit_q_and_D():
    ds = dem_like(seed=4, n_times=40)
    fit = calibrate([ds], start(segregation={"model": "constant", "q": 0.003}, diffusion={"model": "constant", "D": 0.02}),
                    target="both")
    assert fit.names == ["segregation.q", "diffusion.D"]
    assert np.all(fit.standard_errors / fit.values < 0.2)
    assert set(fit.info["rms_residual"]) == {"f_L", "y_com"}


def test_joint_fit_and_leave_one_out():
    lnb, snb = dem_like("lnb", n_times=30, seed=5), dem_like("snb", n_times=30, seed=6)
    joint = calibrate([lnb, snb], start(cells=40))
    assert joint.info["fields"] == ["fields[0]", "fields[1]"]
    for name, value, se in zip(joint.names, joint.values, joint.standard_errors):
        assert abs(value - TRUE[name.split(".")[1]]) < 3 * se
    loo = leave_one_out([lnb, snb], start(cells=40))
    assert [entry["held_out"] for entry in loo] == ["fields[0]", "fields[1]"]
    for entry in loo:
        assert entry["fit"]["fit"]["fields"] != [entry["held_out"]]
        assert entry["metrics"]["rms_f_L_bulk_overall"] == pytest.approx(NOISE_F, rel=0.15)
        assert entry["metrics"]["rms_y_com_L"] < 0.2


@pytest.mark.parametrize("replicates, by", [(2, "seeds"), (1, "time")])
def test_bootstrap_spread_agrees_with_the_jacobian_error(replicates, by):
    data = [dem_like(n_times=30, seed=10 + k) for k in range(replicates)]
    fit = calibrate(data, start(cells=40, diffusion={"b": TRUE["b"]}), free=["segregation.alpha0"], bootstrap=4, seed=2)
    boot = fit.info["bootstrap"]
    assert boot["by"] == by and boot["n_ok"] + boot["n_failed"] == 4 and boot["n_ok"] >= 3
    ratio = boot["standard_errors"]["segregation.alpha0"] / fit.standard_errors[0]
    assert 0.2 < ratio < 5.0
    assert boot["percentile_2.5"]["segregation.alpha0"] <= boot["percentile_97.5"]["segregation.alpha0"]


def test_per_size_ratio_output_merges_into_a_scene_and_reproduces_the_data(tmp_path):
    data = [dem_like(size_ratio=r, n_times=30, seed=7) for r in (1.25, 1.5)]
    out = calibrate_by_size_ratio(data, start(cells=40, diffusion={"b": TRUE["b"]}), free=["segregation.alpha0"])
    assert [g["size_ratio"] for g in out["groups"]] == [1.25, 1.5]
    write_yaml(out, tmp_path / "fit.yaml")
    back = yaml.safe_load((tmp_path / "fit.yaml").read_text())
    scene = apply_fit(load_scene({"mixture": {"size_ratio": 1.25, "f_large": 0.5, "initial": "lnb"}}), back)
    assert scene.segregation.alpha0 == back["groups"][0]["parameters"]["segregation"]["alpha0"]
    assert scene.segregation.c == 3.0 and scene.diffusion.model == "shear_rate"
    prediction = solve({**scene.to_dict(), "continuum": {"cells": 100, "t_end": 20000.0, "n_out": 30}})
    rms = np.sqrt(np.mean((prediction["y_com_L"].values - data[0]["y_com_L"].values) ** 2))
    assert rms < 1.5 * NOISE_COM
    with pytest.raises(ValueError, match="no parameters for size_ratio = 2"):
        apply_fit(load_scene({"mixture": {"size_ratio": 2, "f_large": 0.5}}), back)


def test_cli_calibrate_writes_a_scene_includable_yaml(tmp_path):
    write_netcdf(dem_like(n_times=30, seed=8), tmp_path / "fields.nc")
    # a model file without `mixture`: the mixture comes from the fields
    write_yaml({"continuum": {"cells": 40}, "segregation": {"alpha0": TRUE["alpha0"]}}, tmp_path / "start.yaml")
    out = tmp_path / "fit.yaml"
    argv = ["calibrate", str(tmp_path / "fields.nc"), "--scene", str(tmp_path / "start.yaml"), "-o", str(out),
            "--free", "diffusion.b", "--exclude-base", "3", "--exclude-surface", "4"]
    assert main(argv) == 0
    fit = yaml.safe_load(out.read_text())
    assert set(fit["parameters"]) == {"segregation", "diffusion", "rheology"}
    assert fit["fit"]["window"]["exclude_base"] == 3.0 and fit["fit"]["free"] == ["diffusion.b"]
    assert fit["fit"]["data_used"] == [{"y": [3.5, 25.5], "time": [0.0, 20000.0], "n_bins": 23, "n_times": 30, "height": 30.0}]
    assert fit["fit"]["values"]["diffusion.b"] == pytest.approx(TRUE["b"], rel=0.05)
    assert main(argv[:-2] + ["--exclude-base", "40"]) == 1  # empty window: clear error, exit 1


def test_cli_leave_one_out(tmp_path):
    paths = []
    for k, initial in enumerate(("lnb", "snb")):
        paths.append(str(tmp_path / f"{initial}.nc"))
        write_netcdf(dem_like(initial, n_times=20, seed=20 + k), paths[-1])
    write_yaml(start(cells=40, segregation={"alpha0": TRUE["alpha0"]}), tmp_path / "start.yaml")
    out = tmp_path / "loo.yaml"
    assert main(["calibrate", *paths, "--scene", str(tmp_path / "start.yaml"), "--free", "diffusion.b",
                 "--leave-one-out", "-o", str(out)]) == 0
    loo = yaml.safe_load(out.read_text())["leave_one_out"]
    assert [entry["held_out"] for entry in loo] == paths
    assert [entry["fit"]["fit"]["fields"] for entry in loo] == [paths[1:], paths[:1]]
    assert all(entry["metrics"]["rms_y_com_L"] < 0.2 for entry in loo)
