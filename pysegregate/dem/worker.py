"""One MPI rank of a DEM session: ``mpiexec -n N python -m pysegregate.dem.worker OUTDIR SCRIPT``.

Started by :func:`pysegregate.dem.run_dem` for every session (serial: ``python -m
pysegregate.dem.worker OUTDIR SCRIPT``). Every rank drives its part of the same LAMMPS instance;
rank 0 logs progress to stderr as ``LEVEL logger: message`` lines, which the parent process logs
again, and on failure writes ``error.json`` for the parent process.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from pysegregate.dem.engine import LammpsError, world_rank
from pysegregate.dem.launch import run_session
from pysegregate.dem.rundir import ERROR
from pysegregate.io import write_json


def main(argv: list[str]) -> int:
    """Run the session given by ``argv = [outdir, script]``; return the exit status."""
    outdir, script = Path(argv[0]).resolve(), argv[1]
    rank = world_rank()
    if rank == 0:
        logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        run_session(outdir, script)
    except (LammpsError, RuntimeError) as exc:
        if rank == 0:
            kind = "lammps" if isinstance(exc, LammpsError) else "runtime"
            message = exc.lammps_message if isinstance(exc, LammpsError) else str(exc)
            log = str(exc.log_path) if isinstance(exc, LammpsError) else None
            write_json({"kind": kind, "message": message, "log": log}, outdir / ERROR)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
