"""File I/O shared by every stage: atomic writes of netCDF, JSON and YAML; YAML reading.

Nothing here knows about physics. A file is written under a temporary name in its target folder
and renamed into place, so a failed or interrupted stage never leaves a half-written file that
the next stage would trust. :func:`check_output` refuses an output path before the work starts.

netCDF files follow the CF conventions (:func:`write_netcdf`): global ``Conventions``,
``title``, ``history``, ``source`` and ``references``; no ``_FillValue`` on coordinates; ``axis``
and ``positive`` on the wall-normal coordinate ``y``. The package's units (the small-grain
diameter d, the grain mass m, the time sqrt(d/g), ...) are not UDUNITS units: ``d`` would be read
as a day, ``m`` as a metre and ``sqrt(d/g)`` as a root of days per gram. In the file such a
variable therefore has ``units = "1"`` (a dimensionless number) and names its scale in
``units_scale`` (e.g. ``"d (small-grain diameter)"``); :func:`read_netcdf` restores the
package's unit symbol in ``units``, so files written before this convention read the same.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shlex
import stat
import sys
import tempfile
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator, Mapping

import yaml

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "atomic_path",
    "check_output",
    "write_netcdf",
    "read_netcdf",
    "write_json",
    "write_yaml",
    "read_yaml",
    "YAMLLoader",
    "check_attrs",
    "SCALED_UNITS",
    "REFERENCES",
]

NETCDF_ENGINE = "netcdf4"

#: The package's units that are not UDUNITS units, and what each scale is. In a netCDF file a
#: variable in one of them is written as a number in that scale (``units = "1"``,
#: ``units_scale = "<symbol> (<meaning>)"``).
SCALED_UNITS = {
    "d": "small-grain diameter",
    "sqrt(d/g)": "time scale, d small-grain diameter, g gravity",
    "sqrt(g*d)": "velocity scale, d small-grain diameter, g gravity",
    "sqrt(g/d)": "rate scale, d small-grain diameter, g gravity",
    "m": "small-grain mass",
    "m*g/d^2": "stress scale, m small-grain mass, g gravity, d small-grain diameter",
}
#: CF ``Conventions`` written to every netCDF file.
CONVENTIONS = "CF-1.10"
#: CF ``references`` written to every netCDF file.
REFERENCES = "Kumawat and Tripathi, Transient size segregation of binary granular mixtures"
#: Name of the wall-normal coordinate (CF ``axis = "Y"``, ``positive = "up"``).
WALL_NORMAL = "y"


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` if the block succeeds.

    Raises
    ------
    ValueError
        If ``path`` cannot be written (see :func:`check_output`).
    """
    path = Path(path)
    check_output(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
    os.close(fd)
    tmp = Path(tmp)
    tmp.chmod(0o666 & ~_umask())  # mkstemp makes it private; give it the usual permissions
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:  # name the user's file, not the temporary one
        raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        tmp.unlink(missing_ok=True)


def check_output(path: str | Path, kind: str = "file") -> Path:
    """Refuse an output path that cannot be written, before any work is done.

    Parameters
    ----------
    path : str or Path
        The file (or, with ``kind="directory"``, the folder) to be written.
    kind : {"file", "directory"}
        What ``path`` will be. A file must be absent or a regular file (an atomic rename would
        replace a FIFO or a device); a directory must be absent or a directory.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        Naming the path and what is wrong with it: it is a directory (or not one), it is not a
        regular file, a parent is a file, or no file can be created in the nearest existing
        folder (permissions, a read-only or special file system).
    """
    path = Path(path)
    if kind == "file" and path.is_dir():
        raise ValueError(f"output {path} is a directory; give a file name")
    if kind == "directory" and path.exists() and not path.is_dir():
        raise ValueError(f"output directory {path} exists and is not a directory")
    if kind == "file" and path.exists() and not stat.S_ISREG(path.stat().st_mode):
        raise ValueError(f"output {path} exists and is not a regular file (a FIFO, socket or device); "
                         "refusing to replace it")
    parent = path if kind == "directory" else path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"output {path}: {parent} is a file, not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"output {path}: directory {parent} is not writable")
    try:  # what access() cannot tell: a read-only or special file system (root passes access())
        fd, probe = tempfile.mkstemp(prefix=".pysegregate-write-test.", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"output {path}: cannot create files in {parent} ({exc.strerror or exc})") from None
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _is_text(var) -> bool:
    """Whether a variable holds strings (CF: a label needs no ``units``)."""
    return var.dtype.kind in "USO"


def check_attrs(ds: xr.Dataset) -> None:
    """Raise ``ValueError`` if a variable or coordinate lacks ``units`` (numbers only) or ``long_name``."""
    missing = []
    for name, var in {**ds.coords, **ds.data_vars}.items():
        wanted = ("long_name",) if _is_text(var) else ("units", "long_name")
        absent = [a for a in wanted if a not in var.attrs]
        if absent:
            missing.append(f"{name} ({', '.join(absent)})")
    if missing:
        raise ValueError(f"variables lack CF attributes: {missing}")


def _history() -> str:
    """One CF ``history`` line: the UTC time and the command line of this process."""
    when = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"{when}: {shlex.join(sys.orig_argv)}"


def _cf_dataset(ds: xr.Dataset, title: str, source: str) -> xr.Dataset:
    """Return a copy of ``ds`` with CF global attributes and file units (see the module docstring)."""
    from pysegregate import __version__

    out = ds.copy()
    for name, var in {**out.coords, **out.data_vars}.items():
        symbol = var.attrs.get("units")
        if symbol in SCALED_UNITS:
            var.attrs.update(units="1", units_scale=f"{symbol} ({SCALED_UNITS[symbol]})")
        if name in out.coords:
            var.encoding["_FillValue"] = None
    if WALL_NORMAL in out.coords:
        out[WALL_NORMAL].attrs.update(axis="Y", positive="up")
    history = "\n".join(filter(None, [_history(), str(ds.attrs.get("history", ""))]))
    out.attrs.update(
        Conventions=CONVENTIONS,
        title=title,
        history=history,
        source="; ".join(filter(None, [f"pysegregate {__version__}", source])),
        references=REFERENCES,
    )
    return out


#: netCDF4 compression of ``write_netcdf(..., compress=True)``: zlib level 6 with the shuffle
#: filter (the fields are smooth in y and t, so this is most of the gain).
COMPRESSION = {"zlib": True, "complevel": 6, "shuffle": True}


def write_netcdf(ds: xr.Dataset, path: str | Path, title: str | None = None, source: str = "",
                 compress: bool = False) -> Path:
    """Write ``ds`` to ``path`` atomically, self-described by the CF conventions.

    Parameters
    ----------
    ds : xarray.Dataset
        Every variable and coordinate must carry ``units`` and ``long_name``.
    path : str or Path
        Output file.
    title : str, optional
        What the file holds (CF ``title``); default: ``ds.attrs["title"]``, else a generic one.
    source : str, optional
        Software besides pysegregate that made the data (e.g. ``"LAMMPS 29 Aug 2024"``).
    compress : bool, optional
        Compress every variable (:data:`COMPRESSION`), e.g. for files shipped with the package.

    Returns
    -------
    Path
        ``path``.
    """
    check_attrs(ds)
    out = _cf_dataset(ds, title or str(ds.attrs.get("title", "pysegregate output")), source)
    encoding = None
    if compress:  # (an encoding given here replaces the variables' own: keep coordinates without fill)
        encoding = {name: {**({} if _is_text(var) else COMPRESSION), **({"_FillValue": None} if name in out.coords else {})}
                    for name, var in out.variables.items()}
    with atomic_path(path) as tmp:
        out.to_netcdf(tmp, engine=NETCDF_ENGINE, encoding=encoding)
    return Path(path)


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Read a netCDF file fully into memory (the file is closed on return).

    A variable written with ``units = "1"`` and a ``units_scale`` gets its package unit symbol
    back in ``units`` (``units_scale`` is dropped), so the dataset compares equal to the one
    written.
    """
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"netCDF file {path} does not exist")
    try:
        with xr.open_dataset(path, engine=NETCDF_ENGINE) as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path} is not a readable netCDF file: {exc}") from None
    for var in {**ds.coords, **ds.data_vars}.values():
        scale = var.attrs.pop("units_scale", None)
        if scale is not None:
            var.attrs["units"] = scale.split(" (", 1)[0]
    return ds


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


class YAMLLoader(yaml.SafeLoader):
    """Safe YAML loader with YAML 1.2 floats and no duplicated keys.

    YAML 1.1 (PyYAML's default) needs a decimal point in a float, so ``1e5`` would be the string
    ``"1e5"``; here it is the number 100000.0. A key given twice in one mapping is an error
    naming the key and both lines, where YAML 1.1 would silently keep the last value.
    """


_FLOAT = "tag:yaml.org,2002:float"
YAMLLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != _FLOAT]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
# The YAML 1.2 core schema's float (https://yaml.org/spec/1.2.2/#1032-tag-resolution).
YAMLLoader.add_implicit_resolver(
    _FLOAT,
    re.compile(
        r"""^(?:[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?
        |[-+]?[0-9]+[eE][-+]?[0-9]+
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _construct_mapping(loader: YAMLLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    first_line: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue  # keys merged in with << may be overridden
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if key in first_line:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicated key {key!r} on line {line} (first given on line {first_line[key]})",
                key_node.start_mark,
            )
        first_line[key] = line
    return loader.construct_mapping(node, deep=deep)


YAMLLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _text(path: Path) -> str:
    """The UTF-8 text of ``path``; ValueError naming the file, with a hint at the encoding it has."""
    raw = path.read_bytes()
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ValueError(f"{path} is UTF-16 text (it starts with a UTF-16 byte-order mark); save it as UTF-8")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        if b"\x00" in raw[:1024]:
            raise ValueError(f"{path} is not UTF-8 text (byte {exc.start}: {exc.reason}; it holds NUL bytes: "
                             "a binary file, or UTF-16/32 text without a byte-order mark)") from None
        raise ValueError(
            f"{path} is not UTF-8 text (byte {exc.start}: {exc.reason}): it is probably Latin-1 or another "
            "8-bit encoding; save it as UTF-8 (e.g. iconv -f latin1 -t utf-8)") from None


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file with :class:`YAMLLoader`.

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a file.
    ValueError
        If it is not UTF-8 text (with a hint at the encoding it seems to have) or not valid YAML;
        the message names the file, and the line and column of a YAML error.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist" + (" (it is a directory)" if path.is_dir() else ""))
    text = _text(path)
    try:
        return yaml.load(text, Loader=YAMLLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = " ".join(filter(None, [getattr(exc, "context", None), getattr(exc, "problem", None)])) or str(exc)
        raise ValueError(f"{path}{where}: not valid YAML: {problem}") from None
