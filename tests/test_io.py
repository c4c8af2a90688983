"""Atomic writes: a failed write leaves nothing behind, a good one has the usual permissions."""

import os

import numpy as np
import pytest
import xarray as xr

from pysegregate.io import atomic_path, read_netcdf, write_json, write_netcdf


def dataset():
    return xr.Dataset(
        {"f_L": (("y",), np.linspace(0.0, 1.0, 5), {"units": "1", "long_name": "large fraction"})},
        coords={"y": ("y", np.arange(5.0) + 0.5, {"units": "d", "long_name": "height"})},
        attrs={"scene": "mixture: {size_ratio: 2}\n"},
    )


def test_netcdf_round_trip_keeps_values_and_attributes(tmp_path):
    path = write_netcdf(dataset(), tmp_path / "sub" / "out.nc")
    back = read_netcdf(path)
    xr.testing.assert_identical(back, dataset())
    assert os.listdir(tmp_path / "sub") == ["out.nc"]


def test_failed_write_leaves_the_old_file_and_no_partial_file(tmp_path):
    target = tmp_path / "metrics.json"
    write_json({"good": 1}, target)
    with pytest.raises(RuntimeError, match="interrupted"):
        with atomic_path(target) as tmp:
            tmp.write_text('{"half": ')
            raise RuntimeError("interrupted")
    assert target.read_text() == '{\n  "good": 1\n}\n'
    assert os.listdir(tmp_path) == ["metrics.json"]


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
