"""Reference data machinery: packing round trip, the loader and its errors, the steady-state
criterion, and the workflow path that calibrates and compares from shipped fields (real
snakemake, no DEM). The physics of the shipped campaign is checked in test_data_reference.py."""

import json

import numpy as np
import pytest
import xarray as xr
import yaml

from _analysis_data import fields
from pysegregate import data
from pysegregate.continuum.solve import solve
from pysegregate.io import write_netcdf

from test_workflow import job_counts, read_config, snakemake

SCENE = "r1.5_fL0.5_lnb_th25"
ALPHA0 = 0.2


def model_fields(t_end=3000.0, n_times=61, height=10.0, alpha0=ALPHA0):
    """Continuum solution at a known alpha0, binned in 1 d bins like reduced DEM fields."""
    mixture = {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"}
    flow = {"angle_deg": 25.0, "height": height}
    times = [float(t) for t in np.linspace(0.0, t_end, n_times)]
    m = solve({"mixture": mixture, "flow": flow, "segregation": {"alpha0": alpha0},
               "continuum": {"cells": 40, "t_end": t_end, "output_times": times}})
    bins = int(height)
    f = m["f_L"].values.reshape(n_times, bins, -1).mean(axis=2)
    ds = fields(m["time"].values, np.arange(0.5, height, 1.0), f, m["y_com_L"].values, m["y_com_S"].values,
                scene={"name": SCENE, "mixture": mixture, "flow": flow,
                       "dem": {"box": {"x": 10.0, "y": 10.0}, "contact": {"kn": 2.0e4}}})
    ds["n_frames"] = ("time", np.ones(n_times, dtype=np.int64), {"units": "1", "long_name": "frames averaged"})
    return ds


def fake_runs(folder, outcomes):
    """DEM run folders holding only the metadata.json that pack reads."""
    dirs = []
    for k, state in enumerate(outcomes, start=1):
        run = folder / f"dem_seed{k}"
        run.mkdir(parents=True)
        (run / "metadata.json").write_text(json.dumps({
            "lammps_version": "20250722", "flow_outcome": {"state": state},
            "timings": {"wall_seconds": 100.0 * k, "atom_steps_per_second": 6.0e6}}))
        dirs.append(run)
    return dirs


@pytest.fixture(scope="module")
def packed(tmp_path_factory):
    """One packed reference file (two seeds) in its own data folder, and the fields it came from."""
    tmp = tmp_path_factory.mktemp("packed")
    ds = model_fields()
    write_netcdf(ds, tmp / "fields.nc")
    folder = tmp / "data"
    data.pack(tmp / "fields.nc", fake_runs(tmp / "runs", ["flowing", "flowing"]), folder / f"{SCENE}.nc")
    return folder, ds


def test_pack_round_trip_keeps_the_fields_to_float32_precision(packed):
    folder, ds = packed
    out = data.load(SCENE, folder)
    assert out["f_L"].dtype == np.float32 and out["n_frames"].dtype == np.int64
    assert out["time"].dtype == np.float64  # coordinates keep full precision
    for name in ("f_L", "y_com_L", "y_com_S"):
        np.testing.assert_allclose(out[name].values, ds[name].values, rtol=2e-7, atol=1e-7)
    # stored compressed (zlib with the shuffle filter), variable by variable
    assert all(out[name].encoding.get("zlib") and out[name].encoding.get("shuffle") for name in out.data_vars)


def test_packed_attributes_name_the_scene_lammps_timings_and_outcome(packed):
    out = data.load(SCENE, packed[0])
    assert yaml.safe_load(out.attrs["scene"])["name"] == SCENE
    assert out.attrs["lammps_version"] == "20250722"
    assert [t["wall_seconds"] for t in json.loads(out.attrs["dem_timings"])] == [100.0, 200.0]
    assert [o["state"] for o in json.loads(out.attrs["flow_outcome"])] == ["flowing", "flowing"]
    assert out.attrs["dem_dirs"] == "dem_seed1\ndem_seed2"  # no local paths
    assert "r = 1.5, f_L = 0.5, lnb start" in out.attrs["description"] and "2 seeds" in out.attrs["description"]
    for var in out.variables.values():
        assert {"units", "long_name"} <= set(var.attrs)
    # self-described like every file the package writes: CF conventions, LAMMPS named in source
    with xr.open_dataset(data.path(SCENE, packed[0]), engine="netcdf4") as raw:
        assert raw.attrs["Conventions"] == "CF-1.10" and "LAMMPS 20250722" in raw.attrs["source"]
        assert raw["y"].attrs["units"] == "1" and raw["y"].attrs["units_scale"].startswith("d ")


def test_a_packed_mixture_of_three_species_is_described_species_by_species(tmp_path):
    species = [{"name": "small", "diameter": 1.0, "density": 1.0, "fraction": 0.5},
               {"name": "medium", "diameter": 1.5, "density": 1.0, "fraction": 0.25},
               {"name": "heavy", "diameter": 1.5, "density": 2.0, "fraction": 0.25}]
    scene = {"name": "three", "mixture": {"species": species, "initial": "mixed"}, "flow": {"angle_deg": 25.0},
             "continuum": {"cells": 20, "t_end": 10.0, "output_times": [0.0, 5.0, 10.0]}}
    write_netcdf(solve(scene), tmp_path / "fields.nc")
    out = data.pack(tmp_path / "fields.nc", fake_runs(tmp_path / "runs", ["flowing"]), tmp_path / "three.nc",
                    campaign="config/mixtures.yaml")
    description = data.available(tmp_path)["three"]
    assert description.startswith("small (d = 1, density 1, f = 0.5), medium (d = 1.5, density 1, f = 0.25), "
                                  "heavy (d = 1.5, density 2, f = 0.25), mixed start, 25 deg")
    with xr.open_dataset(out, engine="netcdf4") as raw:
        assert raw.attrs["title"] == "pysegregate reference DEM fields (config/mixtures.yaml)"
        assert list(raw["species"].values) == ["small", "medium", "heavy"] and raw["f"].dtype == np.float32


def test_available_lists_ids_with_descriptions_and_a_missing_id_names_them(packed):
    folder = packed[0]
    listing = data.available(folder)
    assert list(listing) == [SCENE] and "H = 10 d" in listing[SCENE]
    with pytest.raises(KeyError, match=rf"no reference data for scene 'r9_x'.*available: {SCENE}"):
        data.load("r9_x", folder)
    with pytest.raises(KeyError, match="available: none"):
        data.path(SCENE, folder / "empty")


def test_the_shipped_folder_is_package_data():
    # the package's data folder is data/ of the source tree (a symbolic link, like the schemas)
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "data"
    assert data._directory(None).resolve() == root.resolve()
    assert data.campaign_directory("v1").resolve() == (root / "v1").resolve()
    assert data.campaign_directory("mixtures").resolve() == (root / "mixtures").resolve()
    for folder in (None, data.campaign_directory("v1")):
        for sid, description in data.available(folder).items():
            assert description.startswith("r = ") and data.path(sid, folder).suffix == ".nc"
    assert len(data.available(data.campaign_directory("v1"))) == 11


def test_an_unknown_campaign_is_refused_naming_the_shipped_ones():
    with pytest.raises(ValueError, match=r"campaign: 'v0' is not shipped; choose None \(the current one\) or one of \['v1', 'mixtures'\]"):
        data.campaign_directory("v0")


# ---------------------------------------------------------------------------- steady state


def relaxing(t_end, tau=300.0, rise=3.0, noise=0.05, seed=1, outcome="flowing"):
    """y_com_L relaxing exponentially to 6 d (by ``rise``) with time scale tau, plus white noise."""
    t = np.arange(0.0, t_end + 1e-9, 10.0)
    y = 6.0 - rise * np.exp(-t / tau) + noise * np.random.default_rng(seed).standard_normal(t.size)
    ds = xr.Dataset({"y_com_L": ("time", y)}, coords={"time": t})
    ds.attrs["flow_outcome"] = json.dumps([{"state": outcome}])
    return ds


def test_a_run_long_after_its_relaxation_time_is_steady():
    state = data.steady_state(relaxing(t_end=3000.0))
    assert state.steady and state.flowing and state.levelled
    assert abs(state.steady_value - 6.0) < 0.05 and abs(state.total_change - 3.0) < 0.1


def test_a_run_still_rising_is_not_steady():
    # quarters 3 and 4 of a 600 run with tau = 300: the mean still rises by
    # 3 (tau / 150) (2 e^-1.5 - e^-1 - e^-2) = 0.342 d, far above 2 sem and 5 % of the change
    state = data.steady_state(relaxing(t_end=600.0))
    assert not state.steady and not state.levelled
    assert state.drift == pytest.approx(0.342, abs=0.05) and state.drift > 4 * state.drift_sem


def test_noise_alone_is_steady_and_a_stopped_flow_is_not():
    for seed in range(1, 6):  # no trend: the drift stays within its 2 standard errors (~95 %)
        assert data.steady_state(relaxing(t_end=2000.0, rise=0.0, noise=0.3, seed=seed)).levelled
    stopped = data.steady_state(relaxing(t_end=3000.0, outcome="stopped"))
    assert stopped.levelled and not stopped.flowing and not stopped.steady


def test_the_steady_state_of_a_mixture_is_judged_species_by_species():
    rising, levelled = relaxing(t_end=600.0)["y_com_L"], relaxing(t_end=600.0, rise=0.0)["y_com_L"]
    species = xr.DataArray(["light", "heavy"], dims="species")
    ds = xr.Dataset({"y_com": xr.concat([rising, levelled], dim=species).transpose("time", "species")})
    ds.attrs["flow_outcome"] = json.dumps([{"state": "flowing"}])
    assert not data.steady_state(ds, "y_com", species="light").levelled
    assert data.steady_state(ds, "y_com", species="heavy").levelled


def test_steady_state_needs_enough_frames():
    with pytest.raises(ValueError, match="y_com_L has 11 frames; needs at least 20"):
        data.steady_state(relaxing(t_end=100.0))


# ------------------------------------------------------------------------- workflow path


def test_workflow_calibrates_and_compares_from_shipped_fields_without_dem(packed, tmp_path):
    folder, ds = packed
    config = read_config("test.yaml")
    config["sweep"] = [{"size_ratios": [1.5], "initial": ["lnb"], "f_large": [0.5], "angles_deg": [25.0],
                        "fields_from": "data"}]
    config["data_dir"] = str(folder)
    config["scene"]["flow"]["height"] = 10.0
    config["scene"]["continuum"] = {"cells": 40}
    config["analysis"] = {"window": {"exclude_base": 0.0, "exclude_surface": 0.0},
                          "calibrate": {"target": "y_com", "rheology": "scene", "free": ["segregation.alpha0"]}}
    (tmp_path / "data.yaml").write_text(yaml.safe_dump(config))
    args = ("--cores", "1", "--configfile", str(tmp_path / "data.yaml"))
    dry = job_counts(snakemake(tmp_path, "-n", *args, configfile=None).stdout)
    assert dry["fields_from_data"] == 1 and not {"dem", "dem_seed", "reduce"} & set(dry)
    assert dry["calibrate"] == dry["compare"] == dry["figures"] == 1
    # the calibration runs for real on the copied file (compare and the figures are the same
    # stages as after a DEM run; tests/test_workflow_run.py runs them)
    snakemake(tmp_path, f"results/{SCENE}/fit.yaml", *args, configfile=None)
    copied = xr.open_dataset(tmp_path / "results" / SCENE / "fields.nc")
    assert copied.attrs["lammps_version"] == "20250722"
    copied.close()
    # the continuum solution the file was made from is recovered
    fit = yaml.safe_load((tmp_path / "results" / SCENE / "fit.yaml").read_text())
    assert fit["parameters"]["segregation"]["alpha0"] == pytest.approx(ALPHA0, rel=0.02)


def test_a_data_scene_that_is_not_shipped_is_refused_naming_the_available_ids(packed, tmp_path):
    config = read_config("test.yaml")
    config["sweep"] = [{"size_ratios": [2.0], "initial": ["snb"], "f_large": [0.5], "angles_deg": [25.0],
                        "fields_from": "data"}]
    config["data_dir"] = str(packed[0])
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(config))
    proc = snakemake(tmp_path, "-n", "--configfile", str(tmp_path / "bad.yaml"), configfile=None, check=False)
    assert proc.returncode != 0
    assert "no reference data for scene 'r2_fL0.5_snb_th25'" in proc.stdout + proc.stderr
    assert f"available: {SCENE}" in proc.stdout + proc.stderr


def test_ship_data_packs_only_the_scenes_whose_dem_runs_have_finished(tmp_path):
    finished = "r2_fL0.5_lnb_th25"  # test.yaml: r = 2 from LNB and mixed
    (tmp_path / "results" / finished / "dem").mkdir(parents=True)
    (tmp_path / "results" / finished / "dem" / "metadata.json").write_text("{}")
    proc = snakemake(tmp_path, "-n", "--cores", "1", "ship_data", configfile="test.yaml")
    counts = job_counts(proc.stdout)
    assert (counts["ship_fields"], counts["reduce"]) == (1, 1) and "dem" not in counts
    assert f"data/{finished}.nc" in proc.stdout and "data/r2_fL0.5_mixed_th25.nc" not in proc.stdout
