"""Loading LAMMPS through its Python module, and turning its errors into Python exceptions.

The PyPI ``lammps`` wheel links against MPICH's ``libmpi.so.12``, which the ``mpich`` wheel puts in
``<prefix>/lib``, outside the loader's search path. :func:`preload_mpi` loads it with
``RTLD_GLOBAL`` before the first ``lammps()`` object, so a plain ``pip install`` works without
``LD_LIBRARY_PATH``. Nothing here knows about chutes or scenes.
"""

from __future__ import annotations

import ctypes
import functools
import os
import shutil
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["LammpsError", "preload_mpi", "open_lammps", "mpiexec", "lmp_executable", "world_rank"]

MPI_LIBRARY = "libmpi.so.12"


class LammpsError(RuntimeError):
    """LAMMPS stopped with an error; carries the LAMMPS message and the path of its log file."""

    def __init__(self, message: str, log_path: str | Path | None = None):
        self.lammps_message = message.strip()
        self.log_path = Path(log_path) if log_path is not None else None
        where = f" (LAMMPS log: {self.log_path})" if self.log_path else ""
        super().__init__(f"LAMMPS error: {self.lammps_message}{where}")


def _mpi_library_candidates() -> list[Path]:
    """Places where the mpich wheel may have put ``libmpi.so.12``, most likely first."""
    candidates = [Path(sys.prefix) / "lib" / MPI_LIBRARY]
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        files = []
    candidates += [Path(f.locate()) for f in files if Path(str(f)).name == MPI_LIBRARY]
    return candidates


@functools.cache
def preload_mpi() -> Path | None:
    """Load MPICH's ``libmpi.so.12`` globally so that ``liblammps.so`` resolves against it.

    Returns
    -------
    Path or None
        The library loaded, or None when none was found (LAMMPS may then still load if the system
        provides the library).
    """
    for path in _mpi_library_candidates():
        if path.is_file():
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
            return path
    return None


def open_lammps(log_path: str | Path | None, screen: bool = False):
    """Create a ``lammps.lammps`` instance writing its log to ``log_path``.

    Parameters
    ----------
    log_path : path or None
        LAMMPS log file (``None``: no log).
    screen : bool
        Let LAMMPS print to the terminal as well.

    Returns
    -------
    lammps.lammps
    """
    preload_mpi()
    import lammps  # imported here: needs the preloaded MPI library

    args = ["-log", str(log_path) if log_path else "none", "-nocite"]
    if not screen:
        args += ["-screen", "none"]
    return lammps.lammps(cmdargs=args)


def world_rank() -> int:
    """MPI rank of this process as set by ``mpiexec`` (0 outside MPI), readable before LAMMPS starts."""
    for key in ("PMI_RANK", "OMPI_COMM_WORLD_RANK"):
        if key in os.environ:
            return int(os.environ[key])
    return 0


def _bin_tool(name: str) -> str:
    """Path of an executable installed next to this Python (pip wheels' ``bin``), else from PATH."""
    local = Path(sys.executable).parent / name
    if local.is_file():
        return str(local)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"'{name}' not found beside {sys.executable} or on PATH")
    return found


def mpiexec() -> str:
    """The ``mpiexec`` of the mpich wheel (or of the system)."""
    return _bin_tool("mpiexec")


def lmp_executable() -> str:
    """The ``lmp`` executable of the lammps wheel (or of the system)."""
    return _bin_tool("lmp")
