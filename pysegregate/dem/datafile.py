"""Writing a :class:`~pysegregate.dem.bed.Bed` as a LAMMPS data file (``atom_style sphere``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pysegregate.dem.bed import Bed
from pysegregate.io import atomic_path

__all__ = ["DENSITY", "write_data"]

#: Material density in m / d^3 of the first species (relative density 1): a grain of it of
#: diameter 1 has unit mass.
DENSITY = 6 / math.pi


def write_data(bed: Bed, path: str | Path) -> Path:
    """Write ``bed`` to ``path`` (atomically); atom ids follow the order of ``bed``.

    Columns of the ``Atoms # sphere`` section: id, type, diameter, density, x, y, z; the density
    is :data:`DENSITY` times the grain's relative density.
    """
    xlo, xhi, ylo, yhi, zlo, zhi = bed.box
    n = len(bed.types)
    head = [
        f"pysegregate chute bed (types 1 .. {bed.n_types - 1}: the species; {bed.n_types}: base)",
        "",
        f"{n} atoms",
        f"{bed.n_types} atom types",
        "",
        f"{xlo:.10g} {xhi:.10g} xlo xhi",
        f"{ylo:.10g} {yhi:.10g} ylo yhi",
        f"{zlo:.10g} {zhi:.10g} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    rows = np.column_stack([np.arange(1, n + 1), bed.types, bed.diameters, DENSITY * bed.densities, bed.positions])
    with atomic_path(path) as tmp:
        with open(tmp, "w") as out:
            out.write("\n".join(head) + "\n")
            np.savetxt(out, rows, fmt=["%d", "%d", "%.10g", "%.17g", "%.17g", "%.17g", "%.17g"])
    return Path(path)
