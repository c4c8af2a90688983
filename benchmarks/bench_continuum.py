"""Benchmark: TR-BDF2 continuum solver vs the method of lines with SciPy's BDF.

One transient solve of the constant-coefficient (Gray-Thornton) model on 200 cells from a
large-near-base start to steady state, Pe = q H / D = 20. Both integrators advance the same
finite-volume system; accuracy is the max error of f_L against the Cole-Hopf series at the
output times, timings are medians of repeats. Run:

    python benchmarks/bench_continuum.py [--repeats 15] [--cells 200] [--pe 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from pysegregate.continuum.exact import cole_hopf
from pysegregate.continuum.initial import initial_profile
from pysegregate.continuum.solve import build_system, output_times
from pysegregate.continuum.timestep import integrate
from pysegregate.scene import validate_scene


def scene(cells: int, pe: float, rtol: float, atol: float) -> dict:
    height, q = 30.0, 0.01
    return validate_scene({
        "mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"},
        "flow": {"height": height},
        "segregation": {"model": "constant", "q": q},
        "diffusion": {"model": "constant", "D": q * height / pe},
        "continuum": {"cells": cells, "t_end": 3.0 * height / q, "n_out": 11, "rtol": rtol, "atol": atol},
    })


def error(grid, times, states, sc) -> float:
    q, D, H = sc["segregation"]["q"], sc["diffusion"]["D"], grid.height
    worst = 0.0
    for t, f in zip(times[1:], states[1:]):
        exact = cole_hopf(grid.centres / H, t, q * H / D, D / H**2, sc["mixture"]["f_large"], "lnb", modes=600)
        worst = max(worst, float(np.abs(f - exact).max()))
    return worst


def median_time(func, repeats: int) -> tuple[float, object]:
    samples, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--cells", type=int, default=200)
    parser.add_argument("--pe", type=float, default=20.0)
    parser.add_argument("--rtol", type=float, default=1e-4)
    parser.add_argument("--atol", type=float, default=1e-6)
    args = parser.parse_args()
    sc = scene(args.cells, args.pe, args.rtol, args.atol)
    grid, system = build_system(sc)
    f0 = initial_profile(grid, "lnb", sc["mixture"]["f_large"])
    times = output_times(sc["continuum"])

    ours_time, run = median_time(lambda: integrate(system, f0, times, args.rtol, args.atol), args.repeats)
    n = grid.cells
    sparsity = sp.diags([np.ones(n - abs(k)) for k in range(-2, 3)], range(-2, 3))

    def bdf():
        return solve_ivp(lambda t, f: system.rhs(f), (0.0, times[-1]), f0, method="BDF", t_eval=times,
                         rtol=args.rtol, atol=args.atol, jac_sparsity=sparsity)

    bdf_time, ref = median_time(bdf, max(3, args.repeats // 3))
    ours_err = error(grid, run.times, run.states, sc)
    bdf_err = error(grid, ref.t, ref.y.T, sc)
    print(f"{n} cells, Pe = {args.pe:g}, LNB to t = {times[-1]:g} (steady), rtol = {args.rtol:g}, atol = {args.atol:g}")
    print(f"TR-BDF2 (pysegregate): {1e3 * ours_time:8.2f} ms  max|f - exact| = {ours_err:.3e}  "
          f"steps = {run.stats['steps']}, jacobians = {run.stats['jacobian_evaluations']}")
    print(f"solve_ivp BDF (MOL)  : {1e3 * bdf_time:8.2f} ms  max|f - exact| = {bdf_err:.3e}  "
          f"steps = {ref.t.size and ref.nfev} rhs, jacobians = {ref.njev}")
    print(f"speed-up: {bdf_time / ours_time:.1f}x")
    print(f"mass drift: {abs(run.states[-1].mean() - f0.mean()):.1e}, "
          f"min/max f = {run.states.min():.3g} / {run.states.max():.3g}")


if __name__ == "__main__":
    main()
