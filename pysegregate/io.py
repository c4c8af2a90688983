"""File I/O shared by every stage: atomic writes of netCDF, JSON and YAML.

Nothing here knows about physics. A file is written under a temporary name in its target folder
and renamed into place, so a failed or interrupted stage never leaves a half-written file that
the next stage would trust.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator, Mapping

import xarray as xr
import yaml

__all__ = [
    "atomic_path",
    "write_netcdf",
    "read_netcdf",
    "write_json",
    "write_yaml",
    "read_yaml",
    "check_attrs",
]

NETCDF_ENGINE = "netcdf4"


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    tmp.chmod(0o666 & ~_umask())  # mkstemp makes it private; give it the usual permissions
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_attrs(ds: xr.Dataset) -> None:
    """Raise ``ValueError`` if a variable or coordinate lacks ``units`` or ``long_name``."""
    missing = [
        f"{name} ({', '.join(a for a in ('units', 'long_name') if a not in var.attrs)})"
        for name, var in {**ds.coords, **ds.data_vars}.items()
        if not {"units", "long_name"} <= set(var.attrs)
    ]
    if missing:
        raise ValueError(f"variables lack CF attributes: {missing}")


def write_netcdf(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to ``path`` atomically with the pinned netCDF engine.

    Every variable and coordinate must carry ``units`` and ``long_name``.
    """
    check_attrs(ds)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine=NETCDF_ENGINE)
    return Path(path)


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Read a netCDF file fully into memory (the file is closed on return)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"netCDF file {path} does not exist")
    with xr.open_dataset(path, engine=NETCDF_ENGINE) as ds:
        return ds.load()


def write_json(data: Any, path: str | Path) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")
    return Path(path)


def write_yaml(data: Mapping, path: str | Path) -> Path:
    """Write ``data`` as YAML, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(yaml.safe_dump(dict(data), sort_keys=False))
    return Path(path)


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file."""
    return yaml.safe_load(Path(path).read_text())
