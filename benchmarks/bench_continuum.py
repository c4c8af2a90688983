"""Benchmark: the TR-BDF2 continuum solver against the method of lines with SciPy's BDF.

One transient solve of the constant-coefficient (Gray-Thornton) model on 200 cells from a
large-near-base start to steady state (Pe = q H / D = 20, t = 0 to 3 H / q, 11 outputs). Both
integrators advance the *same* finite-volume system (same right-hand side; BDF gets the banded
``jac_sparsity``, as a user of ``solve_ivp`` would give it). For each tolerance pair the script
reports the median CPU time over interleaved repeats, the max error of f_L against the Cole-Hopf
series at the outputs (space + time error) and against a tightly converged run of the same system
(time error only), and the speed ratio at equal tolerance and at equal time error (BDF's cost
interpolated log-log at our time error). CPU time, not wall time: the machine may be shared.

    python benchmarks/bench_continuum.py [--repeats 7] [--cells 200] [--pe 20]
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

TOLERANCES = [(1e-3, 1e-5), (1e-4, 1e-6), (1e-5, 1e-7)]


def scene(cells: int, pe: float) -> dict:
    """The benchmark scene: constant closures, LNB start, H = 30 d, q = 0.01 sqrt(g d)."""
    height, q = 30.0, 0.01
    return validate_scene({
        "mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"},
        "flow": {"height": height},
        "segregation": {"model": "constant", "q": q},
        "diffusion": {"model": "constant", "D": q * height / pe},
        "continuum": {"cells": cells, "t_end": 3.0 * height / q, "n_out": 11},
    })


def exact_profiles(grid, times, sc) -> np.ndarray:
    q, diff, height = sc["segregation"]["q"], sc["diffusion"]["D"], grid.height
    return np.array([
        cole_hopf(grid.centres / height, t, q * height / diff, diff / height**2,
                  sc["mixture"]["f_large"], "lnb", modes=800)
        for t in times[1:]
    ])


def cpu_median(funcs: dict, repeats: int) -> dict:
    """Median CPU seconds of each function, repeats interleaved."""
    samples = {name: [] for name in funcs}
    for _ in range(repeats):
        for name, func in funcs.items():
            start = time.process_time()
            func()
            samples[name].append(time.process_time() - start)
    return {name: statistics.median(values) for name, values in samples.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cells", type=int, default=200)
    parser.add_argument("--pe", type=float, default=20.0)
    args = parser.parse_args()
    sc = scene(args.cells, args.pe)
    grid, system = build_system(sc)
    f0 = initial_profile(grid, "lnb", sc["mixture"]["f_large"])
    times = output_times(sc["continuum"])
    n = grid.cells
    sparsity = sp.diags([np.ones(n - abs(k)) for k in range(-2, 3)], range(-2, 3))

    def ours(rtol, atol):
        return integrate(system, f0, times, rtol, atol)

    def bdf(rtol, atol):
        return solve_ivp(lambda t, f: system.rhs(f), (0.0, times[-1]), f0, method="BDF",
                         t_eval=times, rtol=rtol, atol=atol, jac_sparsity=sparsity)

    exact = exact_profiles(grid, times, sc)
    reference = ours(1e-10, 1e-12).states[1:]
    print(f"{n} cells, Pe = {args.pe:g}, LNB start to t = {times[-1]:g} (steady), 11 outputs; "
          f"CPU medians of {args.repeats} interleaved repeats")
    print(f"space error floor (converged in time) max|f - exact| = {np.abs(reference - exact).max():.3e}")
    print(f"{'rtol':>7} {'atol':>7} | {'TR-BDF2 ms':>10} {'steps':>5} {'jac':>4} {'err exact':>9} {'err time':>9}"
          f" | {'BDF ms':>8} {'nfev':>5} {'err exact':>9} {'err time':>9} | ratio")
    rows = []
    for rtol, atol in TOLERANCES:
        cpu = cpu_median({"ours": lambda: ours(rtol, atol), "bdf": lambda: bdf(rtol, atol)}, args.repeats)
        run, ref = ours(rtol, atol), bdf(rtol, atol)
        ours_f, bdf_f = run.states[1:], ref.y.T[1:]
        row = dict(
            ours_ms=1e3 * cpu["ours"], bdf_ms=1e3 * cpu["bdf"],
            ours_exact=np.abs(ours_f - exact).max(), bdf_exact=np.abs(bdf_f - exact).max(),
            ours_time=np.abs(ours_f - reference).max(), bdf_time=np.abs(bdf_f - reference).max(),
        )
        rows.append(row)
        print(f"{rtol:7.0e} {atol:7.0e} | {row['ours_ms']:10.2f} {run.stats['steps']:5d} "
              f"{run.stats['jacobian_evaluations']:4d} {row['ours_exact']:9.2e} {row['ours_time']:9.2e} | "
              f"{row['bdf_ms']:8.2f} {ref.nfev:5d} {row['bdf_exact']:9.2e} {row['bdf_time']:9.2e} | "
              f"{row['bdf_ms'] / row['ours_ms']:5.2f}")
    # equal time error: BDF's cost at our time error, interpolated in log-log
    bdf_err = np.log([r["bdf_time"] for r in rows])
    bdf_ms = np.log([r["bdf_ms"] for r in rows])
    order = np.argsort(bdf_err)
    for (rtol, atol), r in zip(TOLERANCES, rows):
        cost = np.exp(np.interp(np.log(r["ours_time"]), bdf_err[order], bdf_ms[order]))
        print(f"equal time error {r['ours_time']:.2e} (our rtol {rtol:.0e}): BDF {cost:.2f} ms vs "
              f"{r['ours_ms']:.2f} ms, ratio {cost / r['ours_ms']:.2f}")


if __name__ == "__main__":
    main()
