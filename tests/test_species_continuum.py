"""The continuum of N species: exact steady states, conservation, bounds, zero net flux, the binary
limit, equal grains, and what the N-species solver refuses."""

import numpy as np
import pytest

from pysegregate.continuum.discretisation import BOUND_TOL
from pysegregate.continuum.exact import species_steady_state
from pysegregate.continuum.model import Model
from pysegregate.continuum.runners import build_system
from pysegregate.continuum.solve import solve
from pysegregate.continuum.species_model import SpeciesModel
from pysegregate.scene import SceneError, load_scene


def species(*rows):
    """Species entries from (name, diameter, density, fraction) rows."""
    return [{"name": n, "diameter": d, "density": rho, "fraction": f} for n, d, rho, f in rows]


def constant_scene(velocities, fractions, D=0.05, cells=200, height=10.0, initial="mixed", t_end=2000.0, **numerics):
    names = [f"s{i}" for i in range(len(velocities))]
    rows = [(n, 1.0 + 0.5 * i, 1.0, f) for i, (n, f) in enumerate(zip(names, fractions))]
    return {
        "mixture": {"species": species(*rows), "initial": initial},
        "flow": {"height": height},
        "segregation": {"model": "constant", "velocity": dict(zip(names, velocities))},
        "diffusion": {"model": "constant", "D": D},
        "continuum": {"cells": cells, "t_end": t_end, "n_out": 3, **numerics},
    }


TERNARY = species(("small", 1.0, 1.0, 1 / 3), ("medium", 1.5, 1.0, 1 / 3), ("large", 2.0, 1.0, 1 / 3))
FORCE = {"flow": {"height": 15.0}, "segregation": {"model": "particle_force"}, "diffusion": {"model": "shear_rate"},
         "continuum": {"cells": 60, "t_end": 300.0, "n_out": 7}}


@pytest.mark.parametrize("velocities, fractions, initial", [
    ([-0.05, 0.02, 0.08], [0.3, 0.3, 0.4], "mixed"),
    ([0.09, -0.03, 0.01], [0.5, 0.2, 0.3], ["s0", "s2", "s1"]),
    ([-0.04, 0.0, 0.03, 0.06], [0.1, 0.2, 0.3, 0.4], "mixed"),
    ([0.05, -0.06, 0.02, -0.01], [0.25, 0.25, 0.25, 0.25], ["s0", "s1", "s2", "s3"]),
])
def test_constant_velocities_reach_the_exact_steady_state(velocities, fractions, initial):
    # Pe = (max w - min w) H / D = 20 - 30: the scheme's error at 200 cells is ~4e-5 there
    # (second order: 1.3e-4, 3.4e-5, 8.8e-6 on 100, 200, 400 cells at Pe = 26)
    ds = solve(constant_scene(velocities, fractions, initial=initial, rtol=1e-6, atol=1e-9))
    exact = species_steady_state(np.linspace(0.0, 10.0, 201), velocities, 0.05, fractions)
    assert np.abs(ds.f.values[-1].T - exact).max() < 1e-4
    assert "steady_time" in ds.attrs


def test_steady_error_is_second_order():
    w, fr = [-0.05, 0.02, 0.08], [0.3, 0.3, 0.4]
    errors = []
    for cells in (100, 200):
        ds = solve(constant_scene(w, fr, cells=cells, rtol=1e-8, atol=1e-11))
        exact = species_steady_state(np.linspace(0.0, 10.0, cells + 1), w, 0.05, fr)
        errors.append(np.abs(ds.f.values[-1].T - exact).max())
    assert np.log2(errors[0] / errors[1]) > 1.8


@pytest.mark.parametrize("velocities, fractions", [
    ([1e-3, 1e-1, 1.0], [1e-6, 0.5, 0.5 - 1e-6]),        # a trace species; w over three decades
    ([1.0, 1e-3, 0.5, 1e-1], [0.4, 1e-6, 0.3, 0.3 - 1e-6]),
])
def test_extreme_inputs_conserve_and_stay_bounded(velocities, fractions):
    scene = constant_scene(velocities, fractions, D=1e-3, cells=100, t_end=50.0, initial="mixed")
    scene["continuum"]["n_out"] = 11
    ds = solve(scene)
    f = ds.f.values  # (time, species, y)
    assert np.abs(f.sum(axis=1) - 1.0).max() < 1e-14
    assert f.min() >= -BOUND_TOL and f.max() <= 1.0 + BOUND_TOL
    inventory = f.mean(axis=2)
    np.testing.assert_allclose(inventory, np.broadcast_to(np.asarray(fractions), inventory.shape), rtol=1e-10, atol=1e-15)


def test_face_fluxes_sum_to_zero_and_vanish_for_a_missing_species(rng):
    scene = load_scene(constant_scene([1e-3, 0.3, 1.0, -0.5], [0.25, 0.25, 0.25, 0.25], cells=40))
    model = SpeciesModel.from_scene(scene)
    system = model.system()
    F = rng.dirichlet(np.ones(4), size=40)
    flux = system.operator.face_fluxes(F, None)
    assert np.abs(flux.sum(axis=1)).max() < 1e-15 * np.abs(flux).max() * 10
    F[:, 2] = 0.0
    F /= F.sum(axis=1, keepdims=True)
    assert np.abs(system.operator.face_fluxes(F, None)[:, 2]).max() == 0.0


def test_the_coloured_jacobian_is_the_binary_exact_one():
    raw = constant_scene([0.0, 0.2], [0.6, 0.4], cells=30)
    raw["mixture"]["species"][1]["diameter"] = 1.5
    species_system = SpeciesModel.from_scene(load_scene(raw)).system()
    binary = dict(raw, segregation={"model": "constant", "q": 0.2})
    binary_system = build_system(Model.from_scene(load_scene(binary)))
    f = 0.4 + 0.3 * np.sin(np.linspace(0.0, 3.0, 30))
    # the species state holds s0 (small) = 1 - f_L: d(1 - f)/dt = -R(f), J the same
    exact = binary_system.jacobian(f)
    coloured = species_system.jacobian(1.0 - f)
    # (finite differences of step 1.5e-8 on the limiter's curvature: ~1e-6 relative)
    np.testing.assert_allclose(coloured, exact, atol=1e-5 * np.abs(exact).max())


@pytest.mark.parametrize("rows", [
    [("small", 1.0, 1.0, 0.5), ("large", 1.5, 1.0, 0.5)],
    [("large", 1.5, 1.0, 0.5), ("small", 1.0, 1.0, 0.5)],
])
def test_a_binary_scene_is_bit_identical_through_either_spelling(rows):
    common = dict(FORCE, continuum={**FORCE["continuum"], "backend": "numpy"})
    short = solve(dict(common, mixture={"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"}))
    spelled = solve(dict(common, mixture={"species": species(*rows), "initial": "lnb"}))
    assert np.array_equal(short.f_L.values, spelled.f_L.values)
    assert np.array_equal(short.u_x.values, spelled.u_x.values)
    assert np.array_equal(short.f.sel(species="large").values, spelled.f.sel(species="large").values)


def test_the_species_solver_reduces_to_the_binary_one():
    raw = dict(FORCE, mixture={"size_ratio": 2.0, "f_large": 0.3, "initial": "lnb"},
               continuum={**FORCE["continuum"], "rtol": 1e-9, "atol": 1e-12, "backend": "numpy"})
    binary = solve(raw)
    from pysegregate.continuum.species_model import run_species

    scene = load_scene(raw)
    model = SpeciesModel.from_scene(scene)
    system, binary_system = model.system(), build_system(Model.from_scene(scene))
    f = 0.3 + 0.25 * np.sin(np.linspace(0.0, 4.0, 60))
    # the species state is s0 = small = 1 - f_L, whose rate is -R(f_L): the same operator to round-off
    np.testing.assert_allclose(system.rhs(1.0 - f), -binary_system.rhs(f), rtol=1e-11, atol=1e-14)
    through_species = run_species(model)
    # the two runs differ by their Newton iterates (coloured vs exact Jacobian): within the error control
    np.testing.assert_allclose(through_species.f_L.values, binary.f_L.values, atol=1e-6)
    np.testing.assert_allclose(through_species.u_x.values, binary.u_x.values, rtol=1e-5)


@pytest.mark.parametrize("segregation", [{"model": "particle_force"}, {"model": "particle_force", "alpha0": 0.0},
                                         {"model": "constant", "velocity": {"a": 0.1, "b": 0.1, "c": 0.1}}])
def test_equal_grains_do_not_segregate(segregation):
    raw = dict(FORCE, segregation=segregation,
               mixture={"species": species(("a", 1.0, 1.0, 0.2), ("b", 1.0, 1.0, 0.3), ("c", 1.0, 1.0, 0.5)),
                        "initial": ["c", "a", "b"]})
    ds = solve(raw)
    diffusion_only = solve(dict(raw, segregation={"model": "constant", "velocity": {"a": 0.0, "b": 0.0, "c": 0.0}}))
    # the layers only diffuse: every pairwise drift w_i - w_j is exactly 0
    assert np.array_equal(ds.f.values, diffusion_only.f.values)
    assert np.abs(ds.f.values[-1] - ds.f.values[0]).max() > 0.1  # (and they did diffuse)


def test_identical_species_with_different_velocities_are_refused():
    raw = constant_scene([0.1, 0.2], [0.5, 0.5])
    raw["mixture"]["species"][1]["diameter"] = 1.0
    with pytest.raises(SceneError, match="equal size and density"):
        solve(raw)


def test_density_mixture_the_heavy_species_sinks_and_the_pressure_is_hydrostatic():
    raw = dict(FORCE, mixture={"species": species(("light", 1.0, 1.0, 0.5), ("heavy", 1.0, 2.0, 0.5)), "initial": "mixed"})
    ds = solve(raw)
    light, heavy = ds.y_com.sel(species="light").values, ds.y_com.sel(species="heavy").values
    assert light[-1] > 7.5 + 0.3 > 7.5 - 0.3 > heavy[-1]
    assert np.all(np.diff(light) >= -1e-9)
    model = SpeciesModel.from_scene(load_scene(raw))
    F = np.tile([0.5, 0.5], (60, 1))
    p = model.flow.pressure(F)
    # P = phi rho_mix g cos(theta) (H - y) with rho_mix = 1.5 rho
    from pysegregate.continuum.closures import RHO

    depth = 15.0 - model.grid.faces
    np.testing.assert_allclose(p, model.flow.phi * 1.5 * RHO * np.cos(np.radians(25.0)) * depth, rtol=1e-12)


def test_the_equal_density_flow_is_the_binary_quasi_steady_flow():
    raw = dict(FORCE, mixture={"species": TERNARY, "initial": ["large", "medium", "small"]})
    ds = solve(raw)
    from pysegregate.continuum.flow import bagnold_kinematics

    model = SpeciesModel.from_scene(load_scene(raw))
    F = np.moveaxis(ds.f.values, 1, 2)
    u, rate = bagnold_kinematics(model.grid, np.sqrt(model.flow.phi * np.cos(np.radians(25.0))), model.flow.inertial_number,
                                 F @ np.array([1.0, 1.5, 2.0]))
    np.testing.assert_allclose(ds.u_x.values, u, rtol=1e-12)
    np.testing.assert_allclose(ds.shear_rate.values, rate, rtol=1e-12)
    # from the inverted start the large grains rise and the small ones sink all along
    com = ds.y_com.values
    assert np.all(np.diff(com[:, 2]) > 0) and np.all(np.diff(com[:, 0]) < 0)


@pytest.mark.parametrize("change, message", [
    ({"momentum": {"model": "transient"}}, "binary mixtures of equal density only"),
    ({"segregation": {"model": "linear_shear"}}, "binary mixtures of equal density only"),
    ({"continuum": {"backend": "numba"}}, "compiled path is binary-only"),
    ({"rheology": {"mu_s_large": 0.4}}, "binary-only"),
])
def test_binary_only_settings_are_refused_by_name(change, message):
    raw = dict(FORCE, mixture={"species": TERNARY, "initial": "mixed"})
    for key, value in change.items():
        raw[key] = {**raw.get(key, {}), **value} if key == "continuum" else value
    with pytest.raises(SceneError, match=message):
        solve(raw)


def test_constant_needs_one_velocity_per_species():
    raw = constant_scene([0.1, 0.2, 0.3], [0.3, 0.3, 0.4])
    raw["segregation"]["velocity"].pop("s1")
    with pytest.raises(SceneError, match=r"missing \['s1'\]"):
        solve(raw)
    raw = constant_scene([0.1, 0.2, 0.3], [0.3, 0.3, 0.4])
    raw["segregation"] = {"model": "constant", "q": 0.1}
    with pytest.raises(SceneError, match="one velocity per species"):
        solve(raw)
