"""Writing a :class:`~pysegregate.dem.bed.Bed` as a LAMMPS data file (``atom_style sphere``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pysegregate.dem.bed import BASE, Bed
from pysegregate.io import atomic_path

__all__ = ["DENSITY", "write_data"]

#: Grain density in m / d^3 that gives the small grains (diameter 1) unit mass.
DENSITY = 6 / math.pi


def write_data(bed: Bed, path: str | Path) -> Path:
    """Write ``bed`` to ``path`` (atomically); atom ids follow the order of ``bed``.

    Columns of the ``Atoms # sphere`` section: id, type, diameter, density, x, y, z.
    """
    xlo, xhi, ylo, yhi, zlo, zhi = bed.box
    n = len(bed.types)
    head = [
        "pysegregate chute bed (types: 1 small, 2 large, 3 base)",
        "",
        f"{n} atoms",
        f"{BASE} atom types",
        "",
        f"{xlo:.10g} {xhi:.10g} xlo xhi",
        f"{ylo:.10g} {yhi:.10g} ylo yhi",
        f"{zlo:.10g} {zhi:.10g} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    rows = np.column_stack([np.arange(1, n + 1), bed.types, bed.diameters, np.full(n, DENSITY), bed.positions])
    with atomic_path(path) as tmp:
        with open(tmp, "w") as out:
            out.write("\n".join(head) + "\n")
            np.savetxt(out, rows, fmt=["%d", "%d", "%.10g", "%.17g", "%.17g", "%.17g", "%.17g"])
    return Path(path)
