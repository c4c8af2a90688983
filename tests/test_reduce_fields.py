"""Synthetic dumps with exact answers, reduced end to end through MDAnalysis (reduce_run)."""

import numpy as np
import pytest

from _reduce_data import BASE_TOP, BOX, RATIO, frame, layer, write_run
from pysegregate.io import read_netcdf
from pysegregate.reduce import reduce_run
from pysegregate.cli import main

SPACING = 1.5  # layer spacing = large diameter: every grain lies inside its layer's slab
# sites per layer: 16; large sites per layer (bottom to top) -> known compositions
N_LARGE = [16, 12, 8, 4, 0, 2]


def mixed_layers():
    out = []
    for k, n_large in enumerate(N_LARGE):
        kinds = np.where(np.arange(16) < n_large, 2, 1)
        out.append(layer(SPACING * (k + 0.5), kinds, SPACING))
    return out


def exact_layer_fractions():
    """phi and f_L of each layer from the grain volumes alone (no geometry of the cut)."""
    v_small, v_large = np.pi / 6.0, np.pi / 6.0 * RATIO**3
    n_large = np.array(N_LARGE, dtype=float)
    solid = n_large * v_large + (16 - n_large) * v_small
    return solid / (BOX * BOX * SPACING), n_large * v_large / solid


@pytest.mark.parametrize("per_layer", [1, 2])
def test_lattice_layers_give_exact_volume_fractions(tmp_path, per_layer):
    run = write_run(tmp_path, [frame(mixed_layers())] * 2)
    ds = reduce_run(run, {"bin_width": SPACING / per_layer, "y_max": SPACING * len(N_LARGE)})
    phi, f_L = exact_layer_fractions()
    # a bin of half a layer holds exactly half of every grain of that layer (symmetry)
    np.testing.assert_allclose(ds.phi.values, np.tile(np.repeat(phi, per_layer), (2, 1)), rtol=1e-13)
    np.testing.assert_allclose(ds.f_L.values, np.tile(np.repeat(f_L, per_layer), (2, 1)), rtol=1e-13)
    assert ds.y.values[0] == pytest.approx(SPACING / per_layer / 2)
    assert float(ds.mass_below.max()) == 0.0 and float(ds.mass_above.max()) == 0.0


#: Three species of other sizes and densities (types 1 .. 3), and their layers of 16 sites.
TERNARY = {"species": [{"name": "fine", "diameter": 1.0, "density": 1.0, "fraction": 0.3},
                       {"name": "coarse", "diameter": 1.5, "density": 0.5, "fraction": 0.3},
                       {"name": "heavy", "diameter": 1.2, "density": 3.0, "fraction": 0.4}]}
TERNARY_DIAMETERS = {1: 1.0, 2: 1.5, 3: 1.2}
TERNARY_SITES = [[1] * 16, [2] * 8 + [3] * 8, [1, 2, 3, 3] * 4, [3] * 16, [2] * 15 + [1]]


def test_three_species_lattice_gives_exact_fractions_summing_to_one(tmp_path):
    layers = [layer(SPACING * (k + 0.5), kinds, SPACING, TERNARY_DIAMETERS) for k, kinds in enumerate(TERNARY_SITES)]
    run = write_run(tmp_path, [frame(layers, vx=lambda h: 0.5 * h)] * 2, scene={"mixture": TERNARY})
    ds = reduce_run(run, {"bin_width": SPACING, "y_max": SPACING * len(TERNARY_SITES)})
    assert list(ds.species.values) == ["fine", "coarse", "heavy"] and "f_L" not in ds
    volume = {t: np.pi / 6 * d**3 for t, d in TERNARY_DIAMETERS.items()}
    exact = np.array([[sum(volume[t] for t in sites if t == k) for k in (1, 2, 3)] for sites in TERNARY_SITES])
    exact /= exact.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(ds.f.isel(time=0).values.T, exact, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(ds.f.sum("species").values, 1.0, rtol=1e-14)
    # u_x is mass weighted with each species' density: every grain of a layer moves at 0.5 h
    np.testing.assert_allclose(ds.u_x.values[0], 0.5 * ds.y.values, rtol=1e-6)
    # centres of mass of each species: the mean centre height of its grains
    heights = {k: [SPACING * (j + 0.5) for j, sites in enumerate(TERNARY_SITES) for t in sites if t == k] for k in (1, 2, 3)}
    np.testing.assert_allclose(ds.y_com.isel(time=0).values, [np.mean(heights[k]) for k in (1, 2, 3)], rtol=1e-12)
    densities = {1: 1.0, 2: 0.5, 3: 3.0}
    mass = sum(6 / np.pi * densities[t] * volume[t] for sites in TERNARY_SITES for t in sites)
    assert ds.attrs["mass_total"] == pytest.approx(mass, rel=1e-12)
    assert ds.attrs["n_heavy"] == sum(sites.count(3) for sites in TERNARY_SITES)


def test_uniform_velocity_block(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(6)]
    ds = reduce_run(write_run(tmp_path, [frame(layers, vx=1.3)]), {"bin_width": 0.7})
    occupied = ds.phi.values > 0
    np.testing.assert_allclose(ds.u_x.values[occupied], 1.3, rtol=1e-7)  # float32 velocities
    assert np.all(np.isnan(ds.u_x.values[~occupied]))
    np.testing.assert_allclose(ds.shear_rate.values[occupied], 0.0, atol=1e-6)


def test_free_surface_of_a_uniform_block(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 2, SPACING) for k in range(6)]  # a block of height 9
    ds = reduce_run(write_run(tmp_path, [frame(layers)]), {"bin_width": SPACING, "y_max": 15.0})
    assert ds.free_surface.values[0] == pytest.approx(6 * SPACING, rel=1e-12)


def test_free_surface_is_nan_when_the_layer_fills_the_bin_range(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 2, SPACING) for k in range(6)]
    ds = reduce_run(write_run(tmp_path, [frame(layers)]), {"bin_width": SPACING, "y_max": 6 * SPACING})
    assert np.isnan(ds.free_surface.values[0])


def test_seeds_with_other_frame_times_are_refused(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(4)]
    runs = [write_run(tmp_path / f"seed{k}", [frame(layers)] * 2, dt=dt) for k, dt in enumerate((0.01, 0.02))]
    with pytest.raises(ValueError, match="seed run 1 has other frame times"):
        reduce_run(runs)


def test_linear_shear_profile_and_stresses(tmp_path):
    gamma, p0, q0, tau0 = 0.7, 3.0, 2.0, 1.2

    def stress(height, volume, mass, vx):
        # LAMMPS stress/atom: stress * volume, tension positive, kinetic part with the full velocity
        zero = 0.0 * height
        return [-(q0 * volume + mass * vx**2), -q0 * volume, -p0 * volume, zero, tau0 * volume, zero]

    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(6)]
    run = write_run(tmp_path, [frame(layers, vx=lambda h: gamma * h, stress=stress)])
    ds = reduce_run(run, {"bin_width": SPACING, "y_max": 9.0})
    assert "pressure" not in reduce_run(run, {"stress": False}).data_vars
    phi = ds.phi.values[0]
    np.testing.assert_allclose(ds.u_x.values[0], gamma * ds.y.values, rtol=1e-6)
    np.testing.assert_allclose(ds.shear_rate.values[0], gamma, rtol=1e-6)
    np.testing.assert_allclose(ds.pressure.values[0], p0 * phi, rtol=1e-12)
    np.testing.assert_allclose(ds.pressure_trace.values[0], (2 * q0 + p0) / 3 * phi, rtol=1e-6)  # streaming removed
    np.testing.assert_allclose(ds.shear_stress.values[0], tau0 * phi, rtol=1e-12)
    np.testing.assert_allclose(ds.mu.values[0], tau0 / p0, rtol=1e-12)
    d_mix = np.where(np.arange(6) % 2, RATIO, 1.0)  # layers alternate small, large
    np.testing.assert_allclose(ds.inertial_number.values[0], gamma * d_mix / np.sqrt(p0 * phi * np.pi / 6), rtol=1e-6)
    assert "wall-normal" in ds.attrs["pressure_convention"]


def random_frames(rng, n_frames, n=300):
    frames = []
    types = rng.choice([1, 2], n)
    for _ in range(n_frames):
        z = BASE_TOP + rng.uniform(0.0, 10.0, n)
        frames.append({"id": np.arange(1, n + 1), "type": types, "radius": np.where(types == 2, 0.5 * RATIO, 0.5),
                       "x": rng.uniform(0, BOX, n), "y": rng.uniform(0, BOX, n), "z": z,
                       "vx": rng.normal(size=n), "vy": rng.normal(size=n), "vz": rng.normal(size=n)})
    return frames


def test_centres_of_mass_match_numpy_and_mass_is_conserved(tmp_path, rng):
    frames = random_frames(rng, 5)
    ds = reduce_run(write_run(tmp_path, frames, tilt_step=1000, dt=0.002), {"bin_width": 0.45, "y_min": -1.0, "y_max": 12.0})
    for t, fr in enumerate(frames):
        large = fr["type"] == 2
        assert ds.y_com_L.values[t] == pytest.approx(np.mean(fr["z"][large]) - BASE_TOP, rel=1e-14)
        assert ds.y_com_S.values[t] == pytest.approx(np.mean(fr["z"][~large]) - BASE_TOP, rel=1e-14)
    np.testing.assert_allclose(ds.time.values, 0.2 * np.arange(5))
    bin_volume = BOX * BOX * 0.45
    mass = (ds.phi * bin_volume * 6 / np.pi).sum("y") + ds.mass_below + ds.mass_above
    n_small = (ds.phi * (1 - ds.f_L)).fillna(0).sum("y") * bin_volume / (np.pi / 6)
    np.testing.assert_allclose(mass, ds.attrs["mass_total"], rtol=1e-12)
    np.testing.assert_allclose(n_small, ds.attrs["n_small"], rtol=1e-12)


def test_shrink_wrapped_box_does_not_move_the_bins(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(4)]
    ds = reduce_run(write_run(tmp_path, [frame(layers, vx=lambda h: h)] * 4), {"bin_width": 0.4})
    for name in ("phi", "f_L", "u_x"):
        values = ds[name].values
        np.testing.assert_array_equal(np.isnan(values), np.isnan(values[:1]).repeat(4, 0))
        np.testing.assert_allclose(values, np.repeat(values[:1], 4, 0), rtol=0, atol=0)


def test_time_window_averages_sums_then_fields(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(4)]
    frames = [frame(layers, vx=float(k)) for k in range(6)]
    ds = reduce_run(write_run(tmp_path, frames, dt=0.01), {"time_window": 2.0})  # frames at t = 0, 1, ..., 5
    np.testing.assert_allclose(ds.time.values, [0.5, 2.5, 4.5])
    np.testing.assert_array_equal(ds.n_frames.values, [2, 2, 2])
    occupied = ds.phi.values[0] > 0
    np.testing.assert_allclose(ds.u_x.values[:, occupied].T, np.tile([0.5, 2.5, 4.5], (occupied.sum(), 1)), rtol=1e-7)


def test_seed_average_and_standard_error(tmp_path):
    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(4)]
    speeds = [1.0, 2.0, 4.0]
    runs = [write_run(tmp_path / f"seed{k}", [frame(layers, vx=u)] * 2) for k, u in enumerate(speeds)]
    ds = reduce_run(runs)
    occupied = ds.phi.values[0] > 0
    np.testing.assert_allclose(ds.u_x.values[:, occupied], np.mean(speeds), rtol=1e-7)
    np.testing.assert_allclose(ds.u_x_sem.values[:, occupied], np.std(speeds, ddof=1) / np.sqrt(3), rtol=1e-6)
    assert ds.attrs["n_seeds"] == 3 and np.all(ds.phi_sem.values == 0)


def test_split_files_repeated_frame_and_parallel_workers(tmp_path, rng):
    frames = random_frames(rng, 5)
    frames.insert(3, frames[2])  # the frame a restarted run writes again at the start of its file
    run = write_run(tmp_path, frames, steps=[0, 100, 200, 200, 300, 400], files=2)
    serial = reduce_run(run)
    np.testing.assert_allclose(serial.time.values, [0, 1, 2, 3, 4])
    one_file = write_run(tmp_path / "one", frames[:3] + frames[4:])
    for parallel in (reduce_run(run, n_workers=2), reduce_run(one_file, n_workers=2)):  # files / frames split
        for name in ("phi", "f_L", "u_x", "y_com_L"):
            np.testing.assert_array_equal(serial[name].values, parallel[name].values)


def test_cli_writes_netcdf_with_units(tmp_path, capsys):
    layers = [layer(SPACING * (k + 0.5), 1 + k % 2, SPACING) for k in range(4)]
    run = write_run(tmp_path / "dem", [frame(layers, vx=1.0)] * 3)
    out = tmp_path / "fields.nc"
    assert main(["reduce", str(run), "-o", str(out), "--bin-width", "0.5", "--time-window", "2"]) == 0
    ds = read_netcdf(out)
    assert ds.sizes["time"] == 2 and ds.y.values[1] - ds.y.values[0] == pytest.approx(0.5)
    for var in ds.variables.values():
        assert var.attrs["long_name"] and (var.dtype.kind in "USO" or var.attrs["units"])  # (labels have no units)
    assert "size_ratio: 1.5" in ds.attrs["scene"] and "bin_width: 0.5" in ds.attrs["reduction"]


def test_lateral_columns_give_each_columns_centre_of_mass_and_their_spread(tmp_path):
    # large grains at two heights: the left half of the box (x < 3) low, the right half high
    low, high = layer(SPACING * 0.5, 2, SPACING), layer(SPACING * 3.5, 2, SPACING)

    def part(lay, keep):
        return {k: np.asarray(v)[keep] for k, v in lay.items()}

    grains = [part(low, low["x"] < 3.0), part(high, high["x"] > 3.0),
              layer(SPACING * 1.5, 1, SPACING), layer(SPACING * 2.5, 1, SPACING)]
    run = write_run(tmp_path, [frame(grains)] * 2)
    ds = reduce_run(run, {"bin_width": SPACING, "y_max": 6 * SPACING, "lateral_columns": 2})
    np.testing.assert_allclose(ds.x.values, [1.5, 4.5], rtol=1e-12)
    large = ds.y_com_x.sel(species="large").isel(time=0).values
    np.testing.assert_allclose(large, [SPACING * 0.5, SPACING * 3.5], rtol=1e-12)
    np.testing.assert_allclose(ds.y_com_spread.sel(species="large").values, SPACING * 1.5, rtol=1e-12)
    # the small grains fill both columns alike: no spread; the mean over columns is y_com
    np.testing.assert_allclose(ds.y_com_spread.sel(species="small").values, 0.0, atol=1e-12)
    np.testing.assert_allclose(ds.y_com_x.mean("x").values, ds.y_com.values, rtol=1e-12)
    assert ds.y_com_x.attrs["units"] == "d" and "column" in ds.y_com_x.attrs["long_name"]
    # without the option the file has no column variables
    assert "y_com_x" not in reduce_run(run, {"bin_width": SPACING})
