"""The DEM stage's own output (a tiny real run of pysegregate.dem), reduced end to end.

Checks what must hold whatever the flow does: grains and mass in the fields equal those of the
dumps, the centres of mass equal a direct numpy computation on the same dump files, and the
wall-normal pressure carries the weight of the grains above (no vertical acceleration on average).
"""

import numpy as np
import pytest

from pysegregate.dem import run_dem
from pysegregate.reduce import reduce_run

ANGLE = 25.0
SCENE = {
    "mixture": {"size_ratio": 1.5, "f_large": 0.5},
    "flow": {"angle_deg": ANGLE},
    "dem": {"box": {"x": 5.0, "y": 5.0}, "layer_height": 5.0, "contact": {"model": "granular", "kn": 20000.0},
            "dt": 5e-4, "settle": {"ke_threshold": 1e-3, "max_time": 30.0}, "run_time": 4.0, "dump_interval": 1.0,
            "stress": True, "checkpoint_interval": 10.0, "progress_interval": 10.0, "ranks": 1},
}


@pytest.fixture(scope="module")
def dem_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dem")
    meta = run_dem(SCENE, folder)
    tables = []
    for name in meta["dump_files"]:
        table = np.loadtxt(folder / name, skiprows=9)
        tables.append(table[np.argsort(table[:, 0])])
    return folder, meta, tables


def test_dem_dumps_reduce_with_grains_mass_and_centres_conserved(dem_run):
    folder, meta, tables = dem_run
    width = 0.5
    ds = reduce_run(folder, {"bin_width": width, "y_min": -1.0})
    assert ds.sizes["time"] == len(meta["dump_files"]) and ds.time.values[0] == 0.0
    kind, radius = tables[0][:, 1], tables[0][:, 2]
    assert (ds.attrs["n_small"], ds.attrs["n_large"]) == (meta["counts"]["1"], meta["counts"]["2"])
    bin_volume = meta["scene"]["dem"]["box"]["x"] * meta["scene"]["dem"]["box"]["y"] * width
    mass = (ds.phi * bin_volume * 6 / np.pi).sum("y") + ds.mass_below + ds.mass_above
    np.testing.assert_allclose(mass, np.sum((2 * radius) ** 3), rtol=1e-12)
    n_large = (ds.phi * ds.f_L).fillna(0).sum("y") * bin_volume / (np.pi / 6 * 1.5**3)
    np.testing.assert_allclose(n_large, meta["counts"]["2"], rtol=1e-12)
    base = meta["base_top"]
    for t, table in enumerate(tables):
        z = table[:, 5]
        assert ds.y_com_L.values[t] == pytest.approx(z[kind == 2].mean() - base, rel=1e-12)
        assert ds.y_com_S.values[t] == pytest.approx(z[kind == 1].mean() - base, rel=1e-12)


def test_dem_pressure_carries_the_weight_above(dem_run):
    folder, _, _ = dem_run
    ds = reduce_run(folder, {"bin_width": 1.0, "y_min": -1.0, "time_window": 1000.0}).isel(time=0)
    phi = ds.phi.values
    overburden = (np.cumsum(phi[::-1])[::-1] - phi / 2) * 6 / np.pi * np.cos(np.radians(ANGLE))
    bulk = (ds.y.values > 1.0) & (ds.y.values < float(ds.free_surface) - 1.0)
    assert bulk.sum() >= 2
    np.testing.assert_allclose(ds.pressure.values[bulk], overburden[bulk], rtol=0.15)
    assert np.all(ds.shear_stress.values[bulk] > 0) and np.all(ds.u_x.values[bulk] > 0)
