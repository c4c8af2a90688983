"""Exact sphere-slab volumes: every sphere is split among the bins without loss."""

import numpy as np
import pytest

from pysegregate.reduce import bin_frame, cap_volume, slab_pieces


def slab_volume(a, b, zc, radius):
    """Reference: integral of the cross-section pi (R^2 - (z - zc)^2) from a to b (clipped to the sphere)."""
    lo, hi = (np.clip(v - zc, -radius, radius) for v in (a, b))
    primitive = lambda t: np.pi * (radius**2 * t - t**3 / 3.0)  # noqa: E731
    return primitive(hi) - primitive(lo)


def per_bin(zc, radius, edges):
    index, volume = slab_pieces(zc, radius, edges)
    return np.bincount(index.ravel(), weights=volume.ravel(), minlength=edges.size + 1)


@pytest.mark.parametrize("zc", [0.5, 1.0, 1.234567, 2.9999])
@pytest.mark.parametrize("radius", [0.5, 0.75, 1.6])
def test_single_sphere_crossing_edges_is_split_exactly(zc, radius):
    edges = np.array([-0.2, 0.3, 1.0, 1.05, 1.7, 2.4, 3.1])
    got = per_bin(np.array([zc]), np.array([radius]), edges)
    inner = slab_volume(edges[:-1], edges[1:], zc, radius)
    below = slab_volume(-np.inf, edges[0], zc, radius)
    above = slab_volume(edges[-1], np.inf, zc, radius)
    np.testing.assert_allclose(got, np.r_[below, inner, above], rtol=1e-12, atol=1e-14)
    assert got.sum() == pytest.approx(4.0 / 3.0 * np.pi * radius**3, rel=1e-14)


def test_sphere_centred_on_an_edge_splits_in_halves():
    got = per_bin(np.array([2.0]), np.array([0.5]), np.arange(0.0, 5.0, 1.0))
    half = 2.0 / 3.0 * np.pi * 0.5**3
    np.testing.assert_allclose(got, [0, 0, half, half, 0, 0], rtol=1e-14, atol=0)


def test_cap_volume_limits():
    assert cap_volume(-np.inf, 0.0, 1.0) == 0.0
    assert cap_volume(np.inf, 0.0, 1.0) == pytest.approx(4.0 / 3.0 * np.pi)
    assert cap_volume(0.0, 0.0, 1.0) == pytest.approx(2.0 / 3.0 * np.pi)


def test_many_spheres_conserve_volume_and_match_the_reference(rng):
    n = 500
    zc = rng.uniform(-2.0, 12.0, n)
    radius = rng.choice([0.5, 0.75, 1.0], n)
    edges = np.linspace(0.0, 10.0, 28)  # bins narrower than the grains
    got = per_bin(zc, radius, edges)
    ref = sum(slab_volume(edges[:-1], edges[1:], z, r) for z, r in zip(zc, radius))
    np.testing.assert_allclose(got[1:-1], ref, rtol=1e-11, atol=1e-12)
    assert got.sum() == pytest.approx(np.sum(4.0 / 3.0 * np.pi * radius**3), rel=1e-13)


def test_bin_frame_mass_momentum_and_stress_shares(rng):
    n = 300
    zc, radius = rng.uniform(0.0, 8.0, n), rng.choice([0.5, 0.75, 0.6], n)
    species = np.searchsorted([0.5, 0.6, 0.75], radius)  # three species, 0 .. 2
    densities = np.array([1.0, 2.5, 0.7])
    vx, vz = rng.normal(size=n), rng.normal(size=n)
    stress = {key: rng.normal(size=n) for key in ("stress_xx", "stress_yy", "stress_zz", "stress_xz")}
    edges = np.linspace(1.0, 7.0, 13)
    out = bin_frame(zc, radius, species, densities, vx, vz, edges, stress=stress, remove_streaming=False)
    volume = 4.0 / 3.0 * np.pi * radius**3
    for k in range(3):
        np.testing.assert_allclose(out[k].sum(), volume[species == k].sum(), rtol=1e-13)
    np.testing.assert_allclose(out[3].sum(), np.sum(2.0 * radius * volume), rtol=1e-13)  # volume x diameter
    mass = 6.0 / np.pi * densities[species] * volume
    np.testing.assert_allclose(out[4].sum(), np.sum(mass * vx), rtol=1e-12)
    np.testing.assert_allclose(out[5].sum(), np.sum(mass * vz), rtol=1e-12)
    for row, key in enumerate(("stress_xx", "stress_yy", "stress_zz", "stress_xz"), start=6):
        np.testing.assert_allclose(out[row].sum(), stress[key].sum(), rtol=1e-12)