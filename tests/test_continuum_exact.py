"""The continuum solver against exact solutions, with orders of convergence.

The solutions and their reference values: docs/physics.md, Exact solutions used as checks.
"""

import numpy as np
import pytest

from _continuum_cases import H, Q, assert_physical, constant_scene, paper_scene
from pysegregate import load_scene, solve
from pysegregate.continuum.exact import (
    cole_hopf,
    cole_hopf_cell_averages,
    lambda_group,
    particle_force_steady,
    shock_centre_of_mass,
    steady_logistic,
)


def orders(errors):
    errors = np.asarray(errors)
    return np.log2(errors[:-1] / errors[1:])


def com(z, f):
    return (z * f).sum() / f.sum()


# --- the exact solutions themselves (the reference values of docs/physics.md) ------------------

@pytest.mark.parametrize(
    "pe, f_mean, large, small",
    [(5, 0.25, 0.7405, 0.4198), (10, 0.5, 0.7187, 0.2813), (20, 0.75, 0.6197, 0.1410), (50, 0.5, 0.7487, 0.2513)],
)
def test_steady_logistic_reference_centres_of_mass(pe, f_mean, large, small):
    z = (np.arange(20000) + 0.5) / 20000
    f = steady_logistic(z, pe, f_mean)
    assert f.mean() == pytest.approx(f_mean, abs=1e-9)
    assert com(z, f) == pytest.approx(large, abs=6e-5)
    assert com(z, 1 - f) == pytest.approx(small, abs=6e-5)


@pytest.mark.parametrize(
    "initial, expected", [("lnb", (0.2582, 0.3391, 0.6177)), ("snb", (0.7472, 0.7429, 0.7419))]
)
def test_cole_hopf_reference_transient(initial, expected):
    z = (np.arange(2000) + 0.5) / 2000
    for t, value in zip((0.05, 0.3, 1.0), expected):
        f = cole_hopf(z, t, 20.0, 1.0 / 20.0, 0.5, initial)  # S = q / H = 1, D = S / Pe
        assert f.mean() == pytest.approx(0.5, abs=1e-6)
        assert com(z, f) == pytest.approx(value, abs=1.2e-4)  # reference rounds SNB t=1 up


def test_cole_hopf_cell_averages_integrate_the_point_values():
    edges = np.linspace(0.0, 1.0, 41)
    nodes, weights = np.polynomial.legendre.leggauss(12)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    for initial in ("mixed", "snb"):
        points = cole_hopf(mid[:, None] + half[:, None] * nodes, 0.05, 60.0, 1 / 60, 0.7, initial, 600)
        averages = cole_hopf_cell_averages(edges, 0.05, 60.0, 1 / 60, 0.7, initial, 600)
        np.testing.assert_allclose(averages, (points * weights).sum(-1) / 2, rtol=0, atol=1e-10)
        assert averages.mean() == pytest.approx(0.7, abs=1e-12)


def test_cole_hopf_starts_at_the_initial_profile_and_ends_at_the_logistic():
    z = np.linspace(0.02, 0.98, 49)
    # at t = 1e-3 the diffusion length sqrt(D t) is 0.01: the step is intact 0.05 away from it
    near_walls = (z > 0.05) & (z < 0.95)
    np.testing.assert_allclose(cole_hopf(z, 1e-3, 10.0, 0.1, 0.3, "mixed")[near_walls], 0.3, atol=2e-3)
    away = np.abs(z - 0.3) > 0.05
    np.testing.assert_allclose(cole_hopf(z, 1e-3, 10.0, 0.1, 0.3, "lnb")[away], (z < 0.3)[away], atol=2e-3)
    np.testing.assert_allclose(cole_hopf(z, 50.0, 10.0, 0.1, 0.3, "snb"), steady_logistic(z, 10.0, 0.3), atol=1e-12)


@pytest.mark.parametrize(
    "r, lam, f_mean, large, small",
    [(1.25, 1, 0.25, 0.7029, 0.4324), (1.5, 3, 0.5, 0.6955, 0.3045), (2, 3, 0.75, 0.5772, 0.2684), (2, 1, 0.5, 0.5925, 0.4075)],
)
def test_particle_force_steady_reference_numbers(r, lam, f_mean, large, small):
    _, (y_l, y_s) = particle_force_steady([0.5], lam, r, f_mean)
    assert y_l == pytest.approx(large, abs=6e-5) and y_s == pytest.approx(small, abs=6e-5)


def test_particle_force_steady_solves_its_ode():
    r, lam = 1.5, 3.0
    eta = np.linspace(0.05, 0.9, 50)
    step = 1e-6
    f, _ = particle_force_steady(eta, lam, r, 0.5)
    fp, _ = particle_force_steady(eta + step, lam, r, 0.5)
    fm, _ = particle_force_steady(eta - step, lam, r, 0.5)
    slope = lam * f * (1 - f) * (1 + r * f) / ((1 + (r - 1) * f) ** 2 * (1 - eta))
    np.testing.assert_allclose((fp - fm) / (2 * step), slope, rtol=1e-5)


# --- the solver against them ----------------------------------------------------------------------

def test_steady_logistic_second_order():
    # stated tolerance: max error 1e-4 at 100 cells (Pe = 10); order -> 2
    errors = []
    for cells in (25, 50, 100):
        ds = solve(constant_scene(10.0, cells, "mixed", t_end=2e5, n_out=2))
        assert_physical(ds, 0.5)
        errors.append(np.abs(ds.f_L[-1].values - steady_logistic(ds.y.values / H, 10.0, 0.5)).max())
    assert errors[-1] < 1e-4
    assert np.all(orders(errors) > 1.9), errors


@pytest.mark.parametrize("initial, tolerance", [("mixed", 1.5e-5), ("lnb", 1e-4), ("snb", 5e-5)])
def test_cole_hopf_transients(initial, tolerance):
    # Pe = 20; outputs at tau = q t / H = 0.6, 1.5; stated tolerance = max error at 200 cells
    # (the van Leer slopes gave 1.7e-5, 1.5e-4, 8.7e-5). Tight rtol: the time error would blur
    # the order on the finer grids. Observed orders 200 -> 400 -> 800: 1.97, 1.98 (mixed),
    # 1.76, 1.88 (LNB), 1.81, 1.92 (SNB); 2 is approached from below as the limiter's share
    # of the error shrinks.
    pe, times = 20.0, [600.0, 1500.0]
    errors = []
    for cells in (200, 400, 800):
        ds = solve(constant_scene(pe, cells, initial, rtol=1e-9, atol=1e-11, t_end=1500.0, output_times=times))
        assert_physical(ds, 0.5)
        errors.append(max(
            np.abs(ds.f_L.sel(time=t).values - cole_hopf(ds.y.values / H, t, pe, Q / (pe * H), 0.5, initial, 800)).max()
            for t in times
        ))
    assert errors[0] < tolerance
    assert orders(errors)[-1] > 1.85, errors


def unit_mixed_scene(pe, cells, times):
    """Constant model q = 1, H = 1, D = 1 / pe from a mixed start at f_L = 0.7, tight tolerances."""
    return {
        "mixture": {"size_ratio": 1.5, "f_large": 0.7, "initial": "mixed"},
        "flow": {"height": 1.0},
        "segregation": {"model": "constant", "q": 1.0},
        "diffusion": {"model": "constant", "D": 1.0 / pe},
        "continuum": {"cells": cells, "rtol": 1e-7, "atol": 1e-9, "t_end": times[-1], "output_times": times},
    }


def unit_mixed_errors(pe, cells, times, bound_tol=0.0):
    """|f - exact| of :func:`unit_mixed_scene` per output time and cell (Cole-Hopf cell averages),
    after checking the bounds (within ``bound_tol``) and the mass at every output."""
    f = solve(unit_mixed_scene(pe, cells, times)).f_L.values
    assert f.min() >= -bound_tol and f.max() <= 1.0 + bound_tol
    np.testing.assert_allclose(f.mean(axis=1), 0.7, rtol=0, atol=1e-12)
    edges = np.linspace(0.0, 1.0, cells + 1)
    return np.array([np.abs(f[k] - cole_hopf_cell_averages(edges, t, pe, 1.0 / pe, 0.7, "mixed", 600))
                     for k, t in enumerate(times)])


def test_wall_cells_are_second_order_in_the_max_norm():
    # constant model q = 1, H = 1, D = 1 / 60 (Pe = 60), mixed start at f_L = 0.7: the boundary
    # layers at the base and the surface are a few cells thick at t = 0.05. With a zero slope in
    # the wall cells their error was 4.8e-3 at 200 cells (the neighbours' 1.1e-4), order ~1.6.
    pe, times = 60.0, [0.05, 0.1, 0.25, 1.0]
    errors = [unit_mixed_errors(pe, cells, times).max() for cells in (100, 200)]
    # the wall slope b d / (|b| + d) gave 2.9e-3 and 9.4e-4 (docs/numerics.md)
    assert errors[-1] <= 7e-4, errors
    assert orders(errors)[0] > 2.0, errors


def test_wall_cells_in_a_steep_boundary_layer():
    # Pe = 100, 200 cells (cell Peclet 0.5), mixed start: at t = 0.05 the base layer falls from
    # f_L = 0.57 to 0.20 over the first five cells. The wall slope b d / (|b| + d) cut the wall
    # cell's slope by 28 % there, an error of 3.0e-3 in the wall cell; b d / hypot(b, d): 9.3e-4,
    # in an inner cell.
    errors = unit_mixed_errors(100.0, 200, [0.05, 0.1])
    assert errors.max() <= 1e-3, errors.max(axis=1)
    assert errors[:, [0, -1]].max() <= 7e-4, errors[:, [0, -1]]  # the wall cells: 3.0e-3 before


def test_pe_100_on_200_cells_within_1e_3_from_t_005_to_steady():
    # The steady front at cell Peclet 0.5 is where the error peaks (van Leer's slopes: 1.9e-3 at
    # the front's foot); the kappa = 1/3 face values leave 8.0e-4. The observed max-norm order,
    # wall cells included, approaches 2 on finer grids: 1.44 (200 -> 400), 1.78, 1.90 (-> 1600).
    # Near the steady state the banded solves' round-off puts f up to 1e-12 above 1.
    times = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0]
    errors = [unit_mixed_errors(100.0, cells, times, bound_tol=1e-12).max() for cells in (200, 800, 1600)]
    assert errors[0] <= 1e-3, errors
    assert np.log2(errors[1] / errors[2]) > 1.85, errors


def test_zero_diffusion_limit_approaches_the_shock_solution():
    # Pe = 1000: the centres of mass follow the Gray-Thornton shock solution to O(1/Pe + dy)
    times = [750.0, 1500.0, 3000.0, 6000.0]
    ds = solve(constant_scene(1000.0, 200, "mixed", f_large=0.3, rtol=1e-4, atol=1e-6, t_end=6000.0, output_times=times))
    assert_physical(ds, 0.3)
    large, small = shock_centre_of_mass(Q * np.array(times) / H, 0.3)
    np.testing.assert_allclose(ds.y_com_L.values / H, large, atol=4e-3)
    np.testing.assert_allclose(ds.y_com_S.values / H, small, atol=4e-3)


@pytest.mark.parametrize("size_ratio", [1.5, 3.0])
def test_paper_model_steady_state_matches_the_independent_ode(size_ratio):
    errors = []
    for cells in (50, 100):
        scene = load_scene(paper_scene(size_ratio, initial="mixed", cells=cells, t_end=1e5, n_out=2,
                                       stop_at_steady=True, steady_tol=1e-8))
        ds = solve(scene)
        assert_physical(ds, 0.5)
        exact, (y_l, y_s) = particle_force_steady(ds.y.values / H, lambda_group(scene), size_ratio, 0.5)
        errors.append(np.abs(ds.f_L[-1].values - exact).max())
        assert ds.y_com_L.values[-1] / H == pytest.approx(y_l, abs=2e-4)
    # stated tolerance: 3e-4 at 100 cells
    assert errors[-1] < 3e-4 and orders(errors)[0] > 1.9, errors
