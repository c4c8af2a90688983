"""Accuracy of the continuum solver against the exact Cole-Hopf solution (constant model).

Constant model (q = 1, H = 1, D = 1/Pe), mixed start at f_L = 0.7: the largest error over all
cells (wall cells included) against the exact cell averages
(:func:`pysegregate.continuum.exact.cole_hopf_cell_averages`, 600 modes) at t = 0.05 ... 5 (the
last two outputs are the steady state), with the cell where it occurs. Run:

    python benchmarks/accuracy_cole_hopf.py [--pe 60 100] [--cells 100 200 400] [--rtol 1e-8] [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np
from _common import add_quick

from pysegregate import solve
from pysegregate.continuum.exact import cole_hopf_cell_averages

TIMES = (0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0)


def errors(pe: float, cells: int, rtol: float, backend: str):
    """(max error, time, cell) per output time, and the solver statistics."""
    scene = {
        "mixture": {"size_ratio": 1.5, "f_large": 0.7, "initial": "mixed"},
        "flow": {"height": 1.0},
        "segregation": {"model": "constant", "q": 1.0},
        "diffusion": {"model": "constant", "D": 1.0 / pe},
        "continuum": {"cells": cells, "rtol": rtol, "atol": 1e-2 * rtol, "t_end": TIMES[-1],
                      "output_times": list(TIMES), "backend": backend},
    }
    ds = solve(scene)
    edges = np.linspace(0.0, 1.0, cells + 1)
    rows = []
    for f, t in zip(ds.f_L.values, TIMES):
        err = np.abs(f - cole_hopf_cell_averages(edges, t, pe, 1.0 / pe, 0.7, "mixed", 600))
        rows.append((float(err.max()), t, int(err.argmax())))
    return rows, ds.attrs


def main() -> None:
    """Print the errors of every Peclet number and grid."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pe", type=float, nargs="+", default=[60.0, 100.0])
    parser.add_argument("--cells", type=int, nargs="+", default=[100, 200, 400])
    parser.add_argument("--rtol", type=float, default=1e-8)
    parser.add_argument("--backend", default="auto")
    add_quick(parser, "Pe = 20 on 50 and 100 cells")
    args = parser.parse_args()
    if args.quick:
        args.pe, args.cells, args.rtol = [20.0], [50, 100], 1e-6
    for pe in args.pe:
        previous = None
        for cells in args.cells:
            rows, attrs = errors(pe, cells, args.rtol, args.backend)
            worst = max(rows)
            order = "" if previous is None else \
                f", order {np.log(previous[1] / worst[0]) / np.log(cells / previous[0]):.2f}"
            print(f"Pe = {pe:g}, {cells} cells: max error {worst[0]:.2e} (t = {worst[1]:g}, cell {worst[2]}"
                  f"{order}); steady {rows[-1][0]:.2e}; {attrs['steps']} steps, {attrs['backend']}")
            print("    " + "  ".join(f"t={t:g}: {e:.1e}@{j}" for e, t, j in rows))
            previous = (cells, worst[0])


if __name__ == "__main__":
    main()
