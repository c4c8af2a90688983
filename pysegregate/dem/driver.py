"""Executing a rendered LAMMPS input through the Python module, with progress reports.

Every command of the input file (``include`` files are expanded) is passed to LAMMPS unchanged,
except ``run``: it is executed as a series of chunks ``run <end> upto`` (the first with the usual
setup, the following ones with ``pre no post no``), so the trajectory is the one the ``lmp``
executable computes for the same file, while progress (simulated time, rate, estimated time left)
is logged between chunks. A chunk that ends early (``fix halt``) ends the ``run``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shlex
import time
from pathlib import Path
from typing import Callable, Iterator

from pysegregate.dem.engine import LammpsError

__all__ = ["read_commands", "execute", "working_directory"]

log = logging.getLogger("pysegregate.dem")


@contextlib.contextmanager
def working_directory(path: str | Path) -> Iterator[None]:
    """Run the block with ``path`` as the current directory (LAMMPS resolves relative file names)."""
    old = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def read_commands(path: str | Path) -> list[str]:
    """The commands of a LAMMPS input file, with ``include`` expanded, comments and blanks dropped.

    Lines continued with ``&`` are joined. Relative ``include`` paths are taken relative to the
    current directory, as LAMMPS does.
    """
    commands: list[str] = []
    pending = ""
    for raw in Path(path).read_text().splitlines():
        line = pending + _strip_comment(raw).rstrip()
        if line.endswith("&"):
            pending = line[:-1] + " "
            continue
        pending = ""
        words = line.split()
        if not words:
            continue
        if words[0] == "include":
            commands += read_commands(words[1])
        else:
            commands.append(line.strip())
    return commands


def _strip_comment(line: str) -> str:
    """``line`` without its comment: a ``#`` outside single, double or triple quotes."""
    quote = ""
    i = 0
    while i < len(line):
        for q in ('"""', '"', "'"):
            if line.startswith(q, i) and (not quote or quote == q):
                quote = "" if quote else q
                i += len(q) - 1
                break
        else:
            if line[i] == "#" and not quote:
                return line[:i]
        i += 1
    return line


def _parse_run(command: str, step: int) -> tuple[int, bool]:
    """End step of a plain ``run N [upto]`` command, and whether it uses ``upto``."""
    words = shlex.split(command)
    if len(words) > 3 or (len(words) == 3 and words[2] != "upto"):
        raise ValueError(f"only 'run N' and 'run N upto' are supported by the driver, got: {command}")
    upto = len(words) == 3
    n = int(words[1])
    return (n if upto else step + n), upto


def _format_seconds(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600:d}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _run_chunked(lmp, command: str, progress_steps: int, dt: float, report: bool) -> None:
    step = int(lmp.get_thermo("step"))
    end, upto = _parse_run(command, step)
    label = "flow" if upto else "settle"
    first, start_wall, start_step = True, time.perf_counter(), step
    natoms = lmp.get_natoms()
    while step < end or first:
        target = min(end, (step // progress_steps + 1) * progress_steps)
        lmp.command(f"run {target} upto" + ("" if first else " pre no") + ("" if target == end else " post no"))
        first = False
        reached = int(lmp.get_thermo("step"))
        halted = reached < target
        step = reached
        wall = time.perf_counter() - start_wall
        rate = (step - start_step) / wall if wall > 0 else float("nan")
        ke = lmp.extract_variable("ke_per")  # collective under MPI: every rank evaluates it
        if report:
            eta = (end - step) / rate if rate > 0 and not halted else 0.0
            log.info(
                "%s: t = %.6g of %.6g sqrt(d/g), %.3g sqrt(d/g)/s (%.0f steps/s, %.3g atom-steps/s), "
                "KE/grain %.3g, time left %s",
                label, step * dt, end * dt, rate * dt, rate, rate * natoms,
                ke, _format_seconds(eta),
            )
        if halted:
            break


def execute(
    lmp,
    script: str | Path,
    progress_steps: int,
    dt: float,
    log_path: str | Path | None = None,
    on_run: Callable[[object, str], None] | None = None,
    report: bool = True,
) -> None:
    """Execute the input file ``script`` command by command on the LAMMPS instance ``lmp``.

    Parameters
    ----------
    lmp : lammps.lammps
    script : path
        Input file, read relative to the current directory (see :func:`working_directory`).
    progress_steps : int
        Steps between progress reports.
    dt : float
        Time step, for reporting simulated time.
    log_path : path, optional
        LAMMPS log file, named in errors.
    on_run : callable, optional
        Called as ``on_run(lmp, command)`` after each ``run`` command.
    report : bool
        Log progress (only rank 0 should).

    Raises
    ------
    LammpsError
        With the LAMMPS message and the log path.
    """
    for command in read_commands(script):
        try:
            if command.split()[0] == "run":
                _run_chunked(lmp, command, progress_steps, dt, report)
            else:
                lmp.command(command)
        except Exception as exc:  # the lammps module raises plain Exception
            if isinstance(exc, (LammpsError, ValueError)) or "ERROR" not in str(exc):
                raise
            raise LammpsError(str(exc), log_path) from None
        if command.split()[0] == "run" and on_run is not None:
            on_run(lmp, command)
