"""A real LAMMPS dump, reduced end to end: grains and mass conserved, centres of mass exact.

The run is a small granular bed (156 grains requested, r = 1.5) dropped onto a frictional wall
under gravity tilted by 25 degrees, with a shrink-wrapped z boundary and the DEM stage's dump
format (one file per frame, sorted by id, stress/atom columns, %.8g).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from pysegregate.dem.engine import open_lammps
from pysegregate.reduce import reduce_run

DT, STEPS, EVERY = 5e-4, 30000, 3000
SCRIPT = f"""
units lj
atom_style sphere
boundary p p sm
comm_modify vel yes
region box block 0 6 0 6 0 16
create_box 2 box
region fill block 0 6 0 6 1 15
create_atoms 1 random 120 12345 fill overlap 1.0 maxtry 200
create_atoms 2 random 36 6789 fill overlap 1.5 maxtry 200
set type 1 diameter 1.0
set type 2 diameter 1.5
set group all density {6 / np.pi!r}
pair_style gran/hooke/history 20000.0 NULL 50.0 NULL 0.5 0
pair_coeff * *
neighbor 0.3 bin
neigh_modify delay 0
fix wall all wall/gran hooke/history 20000.0 NULL 50.0 NULL 0.5 0 zplane 0.0 NULL
fix integrate all nve/sphere
fix grav all gravity 1.0 chute 25.0
timestep {DT}
compute stress all stress/atom NULL
dump flow all custom {EVERY} flow.*.dump id type radius x y z vx vy vz {" ".join(f"c_stress[{k}]" for k in range(1, 7))}
dump_modify flow sort id format float %.8g
run {STEPS}
"""


def run_lammps(folder: Path) -> None:
    lmp = open_lammps(folder / "log.lammps")
    try:
        lmp.command(f"shell cd {folder}")
        lmp.commands_string(SCRIPT)
    finally:
        lmp.close()


@pytest.fixture(scope="module")
def lammps_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lammps")
    run_lammps(folder)
    files = [f"flow.{step}.dump" for step in range(0, STEPS + 1, EVERY)]
    meta = {"scene": {"mixture": {"size_ratio": 1.5, "f_large": 0.5}}, "dump_files": files, "base_top": 0.0,
            "tilt_step": 0, "dt": DT, "layer_height": 8.0, "diameters": {"1": 1.0, "2": 1.5}}
    (folder / "metadata.json").write_text(json.dumps(meta))
    return folder, [np.loadtxt(folder / name, skiprows=9) for name in files]


def test_real_dump_conserves_grains_and_mass(lammps_run):
    folder, tables = lammps_run
    width = 0.5
    ds = reduce_run(folder, {"bin_width": width, "y_min": -1.0, "y_max": 16.0})  # grains press into the wall
    np.testing.assert_allclose(ds.time.values, DT * np.arange(0, STEPS + 1, EVERY))
    types, radius = tables[0][:, 1], tables[0][:, 2]
    assert ds.attrs["n_small"] == np.sum(types == 1) and ds.attrs["n_large"] == np.sum(types == 2)
    mass = np.sum((2 * radius) ** 3)  # m = rho pi d^3 / 6 with rho = 6 / pi
    bin_volume = 6.0 * 6.0 * width
    binned = (ds.phi * bin_volume * 6 / np.pi).sum("y") + ds.mass_below + ds.mass_above
    np.testing.assert_allclose(binned, mass, rtol=1e-12)
    large = (ds.phi * ds.f_L).fillna(0).sum("y") * bin_volume / (np.pi / 6 * 1.5**3)
    np.testing.assert_allclose(large, np.sum(types == 2), rtol=1e-12)
    for t, table in enumerate(tables):
        order = np.argsort(table[:, 0])
        z, kind = table[order, 5], table[order, 1]
        assert ds.y_com_L.values[t] == pytest.approx(z[kind == 2].mean(), rel=1e-12)
        assert ds.y_com_S.values[t] == pytest.approx(z[kind == 1].mean(), rel=1e-12)


def test_real_dump_stresses_are_compressive_and_sheared_downslope(lammps_run):
    folder, _ = lammps_run
    ds = reduce_run(folder, {"bin_width": 1.0, "y_max": 16.0}).isel(time=-1)  # the settled, sliding bed
    bulk = (ds.y > 1.0) & (ds.y < ds.free_surface - 1.0)
    assert bool(bulk.any()) and 2.0 < float(ds.free_surface) < 8.0
    assert np.all(ds.pressure.values[bulk] > 0) and np.all(ds.shear_stress.values[bulk] > 0)
    assert np.all(np.isfinite(ds.mu.values[bulk])) and np.all(ds.u_x.values[bulk] > 0)
