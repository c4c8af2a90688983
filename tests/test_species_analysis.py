"""Calibration, comparison and figures on fields of N species (solver-generated, DEM-like noise)."""

import numpy as np
import pytest
import xarray as xr

from pysegregate.analysis import calibrate, compare, leave_one_out
from pysegregate.analysis.calibration.problem import free_parameters
from pysegregate.analysis.plots import SPECIES_STYLES, com_figure, profile_figure
from pysegregate.continuum.solve import solve
from pysegregate.scene import dump_scene, load_scene

TERNARY = [{"name": "small", "diameter": 1.0, "density": 1.0, "fraction": 0.3},
           {"name": "medium", "diameter": 1.5, "density": 1.0, "fraction": 0.3},
           {"name": "large", "diameter": 2.0, "density": 1.0, "fraction": 0.4}]
DENSITY = [{"name": "light", "diameter": 1.0, "density": 1.0, "fraction": 0.5},
           {"name": "heavy", "diameter": 1.0, "density": 2.0, "fraction": 0.5}]
HEIGHT, BINS = 20.0, np.arange(0.5, 20.0, 1.0)
NOISE_F, NOISE_COM = 0.03, 0.05


def dem_like(species, initial, segregation, seed, t_end=4000.0, n_times=40):
    """Solver output on 200 cells averaged into 20 bins of width d, plus white noise."""
    mixture = {"species": species, "initial": initial}
    flow = {"angle_deg": 25.0, "height": HEIGHT}
    m = solve({"mixture": mixture, "flow": flow, "segregation": segregation, "diffusion": {"b": 0.05},
               "continuum": {"cells": 200, "t_end": t_end, "output_times": list(np.linspace(0.0, t_end, n_times))}})
    rng = np.random.default_rng(seed)
    f = m["f"].values.reshape(n_times, len(species), 20, 10).mean(axis=3) + NOISE_F * rng.standard_normal((n_times, len(species), 20))
    com = m["y_com"].values + NOISE_COM * rng.standard_normal(m["y_com"].shape)
    return xr.Dataset(
        {"f": (("time", "species", "y"), f, {"units": "1", "long_name": "species fraction"}),
         "y_com": (("time", "species"), com, {"units": "d", "long_name": "species centre of mass"})},
        coords={"time": ("time", m["time"].values, {"units": "sqrt(d/g)", "long_name": "time"}),
                "y": ("y", BINS, {"units": "d", "long_name": "height"}),
                "species": ("species", [s["name"] for s in species], {"long_name": "species name"})},
        attrs={"scene": dump_scene({"mixture": mixture, "flow": flow})},
    )


def start(species, **sections):
    return {"mixture": {"species": species}, "continuum": {"cells": 50}, **sections}


def test_free_parameters_follow_what_differs():
    def names(species):
        return free_parameters(load_scene({"mixture": {"species": species}}))

    assert names(TERNARY) == ["segregation.alpha0", "diffusion.b"]
    assert names(DENSITY) == ["segregation.c", "diffusion.b"]
    both = [dict(TERNARY[0]), {**TERNARY[2], "density": 3.0, "fraction": 0.7}]
    assert names(both) == ["segregation.c", "segregation.alpha0", "diffusion.b"]


@pytest.mark.parametrize("species, initial, segregation, truth", [
    (TERNARY, ["large", "medium", "small"], {"model": "particle_force", "alpha0": 0.25}, {"alpha0": 0.25}),
    (DENSITY, ["light", "heavy"], {"model": "particle_force", "c": 1.5}, {"c": 1.5}),
])
def test_parameters_of_n_species_are_recovered_from_every_profile_and_centre_of_mass(species, initial, segregation, truth):
    ds = dem_like(species, initial, segregation, seed=1)
    fit = calibrate([ds], start(species), target="both")
    truth = {**truth, "b": 0.05}
    for name, value, se in zip(fit.names, fit.values, fit.standard_errors):
        assert abs(value - truth[name.split(".")[1]]) < 3 * se and se / value < 0.1
    # the residual of every species' profile is the noise put in (the model itself is exact)
    assert fit.info["rms_residual"]["f_L"] == pytest.approx(NOISE_F, rel=0.15)
    assert fit.info["rms_residual"]["y_com"] == pytest.approx(NOISE_COM, rel=0.3)


def test_held_out_prediction_and_metrics_per_species():
    segregation = {"model": "particle_force", "alpha0": 0.25}
    mixed = dem_like(TERNARY, "mixed", segregation, seed=2, n_times=25)
    layered = dem_like(TERNARY, ["large", "medium", "small"], segregation, seed=3, n_times=25)
    loo = leave_one_out([mixed, layered], start(TERNARY))
    for entry in loo:
        metrics = entry["metrics"]
        assert set(metrics["rms_y_com"]) == {"small", "medium", "large"}
        assert all(v < 0.2 for v in metrics["rms_y_com"].values())
        assert metrics["rms_f_bulk_overall"] == pytest.approx(NOISE_F, rel=0.2)
        assert "rms_y_com_L" not in metrics and "species" in metrics["scene"]


def test_compare_refuses_a_prediction_of_other_species():
    dem = dem_like(TERNARY, "mixed", {"model": "particle_force"}, seed=4, n_times=10)
    other = solve({"mixture": {"species": [{**s, "diameter": s["diameter"] * (1.2 if s["diameter"] > 1 else 1.0)}
                                           for s in TERNARY]},
                   "flow": {"height": HEIGHT}, "continuum": {"cells": 40, "t_end": 4000.0, "n_out": 5}})
    with pytest.raises(ValueError, match="describe different scenes: mixture"):
        compare(dem, other)


def test_figures_draw_one_style_per_species_and_refuse_too_many():
    dem = dem_like(TERNARY, "mixed", {"model": "particle_force"}, seed=5, n_times=10)
    model = solve({"mixture": {"species": TERNARY}, "flow": {"height": HEIGHT},
                   "continuum": {"cells": 40, "t_end": 4000.0, "n_out": 10}})
    fig = com_figure(dem, {"quasi-steady": model})
    lines = fig.axes[0].get_lines()
    dem_lines = [line for line in lines if line.get_linestyle() == "None"]
    assert len(dem_lines) == 3 and len({line.get_marker() for line in dem_lines}) == 3
    assert len({line.get_color() for line in lines}) == 3
    assert len(profile_figure(dem, model).axes) == 3
    many = [{"name": f"s{k}", "diameter": 1.0 + 0.1 * k, "density": 1.0, "fraction": 1 / 9} for k in range(9)]
    many[-1]["fraction"] = 1 - 8 / 9
    crowded = solve({"mixture": {"species": many}, "flow": {"height": HEIGHT},
                     "continuum": {"cells": 30, "t_end": 10.0, "n_out": 2}})
    assert len(SPECIES_STYLES) == 8
    with pytest.raises(ValueError, match="9 species for one figure: at most 8"):
        com_figure(None, crowded)
