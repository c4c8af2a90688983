"""Extreme but valid scenes: solved when the model is well posed, or a message naming the keys."""

import numpy as np
import pytest

from pysegregate import SceneError, load_scene, solve
from pysegregate.continuum.exact import lambda_group, particle_force_steady
from pysegregate.continuum.timestep import SolverError
from pysegregate.scene import validate_scene


def paper(**sections):
    scene = {"mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"},
             "continuum": {"cells": 50, "n_out": 3}}
    for section, values in sections.items():
        scene.setdefault(section, {}).update(values)
    return load_scene(scene, stages=("continuum",))


@pytest.mark.parametrize("sections", [
    {"flow": {"height": 1e-9}},  # time scales ~1e-13: steady long before t_end
    {"rheology": {"I0": 1e12}},  # inertial number ~1e11: the same, through the shear rate
], ids=["height-1e-9", "I0-1e12"])
def test_extreme_time_scales_reach_the_exact_steady_state(sections):
    # before: "time step underflow at t = 0" (the shortest step was 1e-14 whatever the scene)
    scene = paper(**sections)
    ds = solve(scene)
    height = scene.flow.height
    _, (y_l, y_s) = particle_force_steady([0.5], lambda_group(scene), 1.5, 0.5)
    assert ds.y_com_L.values[-1] / height == pytest.approx(y_l, abs=2e-3)
    assert ds.y_com_S.values[-1] / height == pytest.approx(y_s, abs=2e-3)
    np.testing.assert_allclose(ds.f_L.values.mean(axis=1), 0.5, rtol=0, atol=1e-12)


def test_a_shock_beyond_the_solver_names_the_peclet_number_and_the_keys():
    # phi = 1e-12 makes Lambda ~ 1e12: a profile steeper than any grid
    with pytest.raises(SolverError, match=r"Peclet number max\(w\) H / max\(D\) = \d\.\d+e\+12.* flow\.phi"):
        solve(paper(flow={"phi": 1e-12}))


def test_an_end_time_below_what_the_arithmetic_honours_is_refused():
    with pytest.raises(SceneError, match=r"'continuum.t_end' = 1e-300: must be >= 1e-100"):
        validate_scene({"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "continuum": {"t_end": 1e-300}},
                       stages=("continuum",))
