"""Atomic writes, self-describing netCDF (CF conventions, units no CF tool misreads), YAML reading."""

import os
import shlex
import sys
from datetime import datetime, timezone

import cf_units
import netCDF4
import numpy as np
import pytest
import xarray as xr

from pysegregate import __version__
from pysegregate.io import REFERENCES, SCALED_UNITS, atomic_path, read_netcdf, read_yaml, write_json, write_netcdf


def dataset():
    return xr.Dataset(
        {
            "f_L": (("time", "y"), np.linspace(0.0, 1.0, 10).reshape(2, 5), {"units": "1", "long_name": "large fraction"}),
            "y_com_L": ("time", [2.0, 3.0], {"units": "d", "long_name": "centre of mass"}),
            "u_x": (("time", "y"), np.ones((2, 5)), {"units": "sqrt(g*d)", "long_name": "velocity"}),
            "wall_time_s": ((), 1.5, {"units": "s", "long_name": "wall time"}),
        },
        coords={
            "time": ("time", [0.0, 10.0], {"units": "sqrt(d/g)", "long_name": "time since the tilt"}),
            "y": ("y", np.arange(5.0) + 0.5, {"units": "d", "long_name": "height"}),
        },
        attrs={"scene": "mixture: {size_ratio: 2}\n"},
    )


def test_netcdf_round_trip_keeps_values_and_attributes(tmp_path):
    before = datetime.now(timezone.utc).replace(microsecond=0)
    ds = dataset()
    path = write_netcdf(ds, tmp_path / "sub" / "out.nc", title="test fields", source="LAMMPS 22 Jul 2025")
    xr.testing.assert_identical(ds, dataset())  # the dataset written is not modified
    back = read_netcdf(path)
    # the package units come back; the CF description is added, nothing else changes
    for name, var in {**dataset().coords, **dataset().data_vars}.items():
        xr.testing.assert_identical(back[name].drop_attrs(), var.drop_attrs())
        assert {k: v for k, v in back[name].attrs.items() if k not in ("axis", "positive")} == var.attrs
    assert back.y.attrs["axis"] == "Y" and back.y.attrs["positive"] == "up"
    assert back.attrs["scene"] == dataset().attrs["scene"]
    assert back.attrs["Conventions"] == "CF-1.10" and back.attrs["title"] == "test fields"
    assert back.attrs["source"] == f"pysegregate {__version__}; LAMMPS 22 Jul 2025"
    assert "Kumawat" in back.attrs["references"] and back.attrs["references"] == REFERENCES
    when, command = back.attrs["history"].split(": ", 1)
    assert before <= datetime.strptime(when, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=timezone.utc) <= datetime.now(timezone.utc)
    assert command == shlex.join(sys.orig_argv)
    assert os.listdir(tmp_path / "sub") == ["out.nc"]


def test_file_units_parse_in_udunits_as_what_they_are(tmp_path):
    # UDUNITS (cf_units wraps it, as CF tools do) reads the package's symbols as other units:
    assert cf_units.Unit("d").definition == "86400 s"  # a day, not a grain diameter
    assert cf_units.Unit("m").definition == "m"  # a metre, not a grain mass
    with pytest.raises(ValueError):
        cf_units.Unit("sqrt(d/g)")
    path = write_netcdf(dataset(), tmp_path / "out.nc", title="test")
    with netCDF4.Dataset(path) as nc:
        variables = {name: {k: nc[name].getncattr(k) for k in nc[name].ncattrs()} for name in nc.variables}
    for name, attrs in variables.items():
        unit = cf_units.Unit(attrs["units"])  # every units attribute parses
        symbol = dataset()[name].attrs["units"]
        if symbol in SCALED_UNITS:
            assert unit.is_dimensionless() and attrs["units_scale"] == f"{symbol} ({SCALED_UNITS[symbol]})"
        else:
            assert unit == cf_units.Unit(symbol) and "units_scale" not in attrs
    assert variables["y"]["units_scale"] == "d (small-grain diameter)"
    assert cf_units.Unit(variables["wall_time_s"]["units"]).convert(1.0, "ms") == 1000.0


def test_coordinates_have_no_fill_value_and_y_is_the_vertical_axis(tmp_path):
    path = write_netcdf(dataset(), tmp_path / "out.nc", title="test")
    with netCDF4.Dataset(path) as nc:
        assert "_FillValue" not in nc["y"].ncattrs() and "_FillValue" not in nc["time"].ncattrs()
        assert "_FillValue" in nc["f_L"].ncattrs()  # data variables keep theirs (NaN marks empty bins)
        assert nc["y"].axis == "Y" and nc["y"].positive == "up"
        assert nc.Conventions == "CF-1.10"


def test_files_of_the_old_convention_read_unchanged(tmp_path):
    # written before the CF description: units "d" and "sqrt(d/g)" in the file
    path = tmp_path / "old.nc"
    dataset().to_netcdf(path, engine="netcdf4")
    back = read_netcdf(path)
    assert back.y.attrs["units"] == "d" and back.time.attrs["units"] == "sqrt(d/g)"
    xr.testing.assert_identical(back, dataset())


def test_failed_write_leaves_the_old_file_and_no_partial_file(tmp_path):
    target = tmp_path / "metrics.json"
    write_json({"good": 1}, target)
    with pytest.raises(RuntimeError, match="interrupted"):
        with atomic_path(target) as tmp:
            tmp.write_text('{"half": ')
            raise RuntimeError("interrupted")
    assert target.read_text() == '{\n  "good": 1\n}\n'
    assert os.listdir(tmp_path) == ["metrics.json"]


def test_a_fifo_or_a_directory_is_never_replaced(tmp_path):
    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match=r"out.json exists and is not a regular file"):
        write_json({"a": 1}, fifo)
    with pytest.raises(ValueError, match=r"is a directory"):
        write_json({"a": 1}, tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["out.json"]


def test_written_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_json([1, 2], tmp_path / "a.json")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644


def test_variables_without_units_are_refused(tmp_path):
    ds = dataset()
    ds["f_L"].attrs.pop("units")
    with pytest.raises(ValueError, match=r"f_L \(units\)"):
        write_netcdf(ds, tmp_path / "out.nc")
    assert not any(tmp_path.iterdir())


def test_yaml_numbers_follow_yaml_1_2_and_duplicates_are_refused(tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text("a: 1e5\nb: -2.5E-3\nc: .5\nd: 7\nf: .inf\ng: 1e\nh: 0x1F\ni: '1e5'\nj: 1.5\n")
    assert read_yaml(path) == {"a": 1e5, "b": -2.5e-3, "c": 0.5, "d": 7, "f": float("inf"), "g": "1e", "h": 31,
                               "i": "1e5", "j": 1.5}
    assert isinstance(read_yaml(path)["d"], int)
    path.write_text("a: 1\nb:\n  c: 2\n  c: 3\n")
    with pytest.raises(ValueError, match=r"a.yaml, line 4, column 3: not valid YAML: .*duplicated key 'c' on line 4 \(first given on line 3\)"):
        read_yaml(path)


def test_every_unit_the_package_writes_is_scaled_or_a_udunits_unit():
    from pysegregate.reduce.fields import VARIABLES
    from pysegregate.study.errors import ERROR_COLUMNS

    for name, (symbol, _) in {**VARIABLES, **ERROR_COLUMNS}.items():
        if symbol is None:  # a label (the species names): CF asks no units of strings
            assert name == "species"
            continue
        if symbol not in SCALED_UNITS:  # then it must mean in UDUNITS what it means here
            assert symbol in ("1", "s"), f"{name}: unit {symbol!r} is neither scaled nor a plain unit"
            assert cf_units.Unit(symbol).is_dimensionless() == (symbol == "1")
