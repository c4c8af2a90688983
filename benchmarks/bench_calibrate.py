"""Cost of one calibration: forward solves and wall time (goal: under 10 s).

One scene (r = 1.5, f_L = 0.5, LNB, 25 deg, H = 30 d), 100 output times over 2e4 sqrt(d/g),
30 bins of width d, two free parameters (alpha0, b). The DEM-like data are the solver's output on
300 cells averaged into the bins, plus white noise (0.03 in f_L, 0.05 d in y_com); the fit starts
from the schema's defaults (alpha0(1.5) = 0.235, b = 0.04), fits the default target (y_com) and
runs on the given number of cells.

Run: ``python benchmarks/bench_calibrate.py [--repeats 3] [--cells 100 200] [--quick]``.
Prints, per grid, the median wall and CPU time of a calibration (CPU time is the fair number on a
shared machine), the number of forward solves, the
median time of one forward solve, and the fitted values with their errors.
"""

from __future__ import annotations

import argparse

import numpy as np
import xarray as xr
from _common import add_quick, base_scene, timed

from pysegregate import solve
from pysegregate.analysis import calibrate
from pysegregate.scene import dump_scene

TRUE = {"alpha0": 0.2, "b": 0.05}
T_END, N_TIMES = 20000.0, 100


def dem_like(seed: int = 1, cells: int = 300) -> xr.Dataset:
    """The solver's output on ``cells`` cells averaged into 30 bins of width d, plus white noise."""
    scene = base_scene(segregation={"alpha0": TRUE["alpha0"]}, diffusion={"b": TRUE["b"]})
    times = [float(t) for t in np.linspace(0.0, T_END, N_TIMES)]
    m = solve({**scene, "continuum": {"cells": cells, "t_end": T_END, "output_times": times}})
    rng = np.random.default_rng(seed)
    f = m["f_L"].values.reshape(N_TIMES, 30, cells // 30).mean(axis=2) + 0.03 * rng.standard_normal((N_TIMES, 30))
    com = {k: ("time", m[k].values + 0.05 * rng.standard_normal(N_TIMES), m[k].attrs) for k in ("y_com_L", "y_com_S")}
    return xr.Dataset(
        {"f_L": (("time", "y"), f, m["f_L"].attrs), **com},
        coords={"time": m["time"], "y": ("y", np.arange(0.5, 30.0, 1.0), m["y"].attrs)},
        attrs={"scene": dump_scene({"mixture": scene["mixture"], "flow": scene["flow"]})},
    )


def main() -> None:
    """Time calibrations and one forward solve per grid."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cells", type=int, nargs="+", default=[100, 200])
    add_quick(parser, "data from 60 cells, one calibration on 30 cells")
    args = parser.parse_args()
    if args.quick:
        args.repeats, args.cells = 1, [30]
    data = dem_like(cells=60 if args.quick else 300)
    times = [float(t) for t in data["time"].values]
    for cells in args.cells:
        start = base_scene(continuum={"cells": cells})
        wall, cpu, fit = timed(lambda: calibrate([data], start), args.repeats)
        one, _, _ = timed(lambda: solve(base_scene(continuum={"cells": cells, "t_end": T_END, "output_times": times})),
                          args.repeats)
        values = ", ".join(f"{n} = {v:.4f} +- {s:.4f}" for n, v, s in zip(fit.names, fit.values, fit.standard_errors))
        print(f"cells = {cells}: calibration median {wall:.2f} s wall, {cpu:.2f} s CPU "
              f"({fit.info['n_forward_solves']} forward solves; one solve median {one:.3f} s); "
              f"{values} (true alpha0 = {TRUE['alpha0']}, b = {TRUE['b']})")


if __name__ == "__main__":
    main()
