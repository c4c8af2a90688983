"""Benchmark: the TR-BDF2 continuum solver (numpy reference and numba fast path) against the
method of lines with SciPy's BDF.

One transient solve of the constant-coefficient (Gray-Thornton) model on 200 cells from a
large-near-base start to steady state (Pe = q H / D = 20, t = 0 to 3 H / q, 11 outputs). Both
integrators advance the *same* finite-volume system (same right-hand side; BDF gets the banded
``jac_sparsity``, as a user of ``solve_ivp`` would give it). For each tolerance pair the script
reports the median CPU time over interleaved repeats, the max error of f_L against the Cole-Hopf
series at the outputs (space + time error) and against a tightly converged run of the same system
(time error only), and the speed ratio at equal tolerance and at equal time error (BDF's cost
interpolated log-log at our time error). CPU time, not wall time: the machine may be shared.
The two TR-BDF2 paths take the same steps; the table gives the fast path's errors and the max
difference between the paths. The numba compile time is measured first in a subprocess with an
empty cache directory (cold JIT), then the first call of this process (loads the cache).

With ``--against FILE`` (another version of ``pysegregate/continuum/fast.py``, for example
``git show REV:pysegregate/continuum/fast.py > /tmp/fast_rev.py``) the script instead times that
version's fast path interleaved with this one on the same scene (both must take the same steps)
and prints the CPU medians and their ratio: the check that a change of the kernels costs no speed.

    python benchmarks/bench_continuum.py [--repeats 7] [--cells 200] [--pe 20] [--against FILE] [--quick]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from _common import add_quick, base_scene, cpu_median

from pysegregate.continuum.exact import cole_hopf
from pysegregate.continuum.fast import fast_model, integrate_fast
from pysegregate.continuum.initial import initial_profile
from pysegregate.continuum.model import Model
from pysegregate.continuum.output import output_times
from pysegregate.continuum.runners import build_system
from pysegregate.continuum.timestep import integrate
from pysegregate.scene import Scene, load_scene

TOLERANCES = [(1e-3, 1e-5), (1e-4, 1e-6), (1e-5, 1e-7)]


def scene(cells: int, pe: float) -> Scene:
    """The benchmark scene: constant closures, LNB start, H = 30 d, q = 0.01 sqrt(g d)."""
    height, q = 30.0, 0.01
    return load_scene(base_scene(segregation={"model": "constant", "q": q},
                                 diffusion={"model": "constant", "D": q * height / pe},
                                 continuum={"cells": cells, "t_end": 3.0 * height / q, "n_out": 11}))


def exact_profiles(grid, times, sc: Scene) -> np.ndarray:
    """The Cole-Hopf solution at the cell centres at ``times[1:]``."""
    q, diff, height = sc.segregation.q, sc.diffusion.D, grid.height
    return np.array([
        cole_hopf(grid.centres / height, t, q * height / diff, diff / height**2, sc.mixture.f_large, "lnb", modes=800)
        for t in times[1:]
    ])


def cold_compile_seconds(cells: int, pe: float) -> float:
    """Wall seconds of the first fast-path solve in a fresh process with an empty numba cache."""
    code = (f"import time; t = time.perf_counter(); import bench_continuum as b; b.first_call({cells}, {pe}); "
            "print(time.perf_counter() - t)")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", code], env=env, cwd=os.path.dirname(__file__),
                             capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def first_call(cells: int, pe: float) -> None:
    """One fast-path solve of the benchmark scene (compiles or loads the kernels)."""
    sc = scene(cells, pe)
    continuum = Model.from_scene(sc)
    grid, system = continuum.grid, build_system(continuum)
    integrate_fast(fast_model(system), initial_profile(grid, "lnb", sc.mixture.f_large),
                   output_times(sc.continuum), 1e-4, 1e-6)


def load_fast(path: str):
    """Another version of fast.py imported from ``path`` (numba caches its kernels beside it)."""
    spec = importlib.util.spec_from_file_location(Path(path).stem, path)  # the cache records the name
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def compare_fast_paths(path: str, model, f0, times, repeats: int) -> None:
    """CPU medians of the fast path in ``path`` and in this tree, interleaved, at each tolerance."""
    import pysegregate.continuum.fast as this

    other = load_fast(path)
    print(f"fast path of {path} ('other') against this tree's; CPU medians of {repeats} interleaved repeats")
    for rtol, atol in TOLERANCES:
        runs = {name: module.integrate_fast(model, f0, times, rtol, atol)
                for name, module in (("other", other), ("this", this))}
        if runs["other"].stats != runs["this"].stats:
            raise SystemExit(f"rtol {rtol:g}: the two versions take different steps "
                             f"({runs['other'].stats} against {runs['this'].stats})")
        cpu = cpu_median({"other": lambda: other.integrate_fast(model, f0, times, rtol, atol),
                          "this": lambda: this.integrate_fast(model, f0, times, rtol, atol)}, repeats)
        print(f"rtol {rtol:7.0e}: {runs['this'].stats['steps']:4d} steps, other {1e3 * cpu['other']:.3f} ms, "
              f"this {1e3 * cpu['this']:.3f} ms, this/other {cpu['this'] / cpu['other']:.3f}, "
              f"max |this - other| {np.abs(runs['this'].states - runs['other'].states).max():.1e}")


def main() -> None:
    """The speed and error table of both paths and of BDF at every tolerance."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cells", type=int, default=200)
    parser.add_argument("--pe", type=float, default=20.0)
    parser.add_argument("--against", metavar="FILE", help="another fast.py to time against this one")
    add_quick(parser, "40 cells, one repeat, no cold compile")
    args = parser.parse_args()
    if args.quick:
        args.cells, args.repeats = 40, 1
    cold = float("nan")
    if not args.against:
        if not args.quick:
            cold = cold_compile_seconds(args.cells, args.pe)
        start = time.perf_counter()
        first_call(args.cells, args.pe)
        warm = time.perf_counter() - start
    sc = scene(args.cells, args.pe)
    continuum = Model.from_scene(sc)
    grid, system = continuum.grid, build_system(continuum)
    model = fast_model(system)
    f0 = initial_profile(grid, "lnb", sc.mixture.f_large)
    times = output_times(sc.continuum)
    if args.against:
        compare_fast_paths(args.against, model, f0, times, args.repeats)
        return
    n = grid.cells
    sparsity = sp.diags([np.ones(n - abs(k)) for k in range(-2, 3)], range(-2, 3))

    def numpy_path(rtol, atol):
        return integrate(system, f0, times, rtol, atol)

    def numba_path(rtol, atol):
        return integrate_fast(model, f0, times, rtol, atol)

    def bdf(rtol, atol):
        return solve_ivp(lambda t, f: system.rhs(f), (0.0, times[-1]), f0, method="BDF",
                         t_eval=times, rtol=rtol, atol=atol, jac_sparsity=sparsity)

    exact = exact_profiles(grid, times, sc)
    reference = numba_path(1e-10, 1e-12).states[1:]
    print(f"{n} cells, Pe = {args.pe:g}, LNB start to t = {times[-1]:g} (steady), 11 outputs; "
          f"CPU medians of {args.repeats} interleaved repeats")
    print(f"numba first call: {cold:.1f} s cold (compile, empty cache), {warm:.2f} s warm (cache load)")
    print(f"space error floor (converged in time) max|f - exact| = {np.abs(reference - exact).max():.3e}")
    print(f"{'rtol':>7} {'atol':>7} | {'numpy ms':>8} {'numba ms':>8} {'steps':>5} {'jac':>4} {'err exact':>9}"
          f" {'err time':>9} {'|nb-np|':>8} | {'BDF ms':>8} {'nfev':>5} {'err exact':>9} {'err time':>9}"
          f" | BDF/numba numpy/numba")
    rows = []
    for rtol, atol in TOLERANCES:
        cpu = cpu_median({"numpy": lambda: numpy_path(rtol, atol), "numba": lambda: numba_path(rtol, atol),
                          "bdf": lambda: bdf(rtol, atol)}, args.repeats)
        run, slow, ref = numba_path(rtol, atol), numpy_path(rtol, atol), bdf(rtol, atol)
        fast_f, bdf_f = run.states[1:], ref.y.T[1:]
        row = dict(
            numpy_ms=1e3 * cpu["numpy"], numba_ms=1e3 * cpu["numba"], bdf_ms=1e3 * cpu["bdf"],
            fast_exact=np.abs(fast_f - exact).max(), bdf_exact=np.abs(bdf_f - exact).max(),
            fast_time=np.abs(fast_f - reference).max(), bdf_time=np.abs(bdf_f - reference).max(),
            paths=np.abs(run.states - slow.states).max(),
        )
        rows.append(row)
        print(f"{rtol:7.0e} {atol:7.0e} | {row['numpy_ms']:8.2f} {row['numba_ms']:8.2f} {run.stats['steps']:5d} "
              f"{run.stats['jacobian_evaluations']:4d} {row['fast_exact']:9.2e} {row['fast_time']:9.2e} "
              f"{row['paths']:8.1e} | {row['bdf_ms']:8.2f} {ref.nfev:5d} {row['bdf_exact']:9.2e} "
              f"{row['bdf_time']:9.2e} | {row['bdf_ms'] / row['numba_ms']:9.1f} "
              f"{row['numpy_ms'] / row['numba_ms']:11.1f}")
    # equal time error: BDF's cost at our time error, interpolated in log-log
    bdf_err = np.log([r["bdf_time"] for r in rows])
    bdf_ms = np.log([r["bdf_ms"] for r in rows])
    order = np.argsort(bdf_err)
    for (rtol, atol), r in zip(TOLERANCES, rows):
        cost = np.exp(np.interp(np.log(r["fast_time"]), bdf_err[order], bdf_ms[order]))
        print(f"equal time error {r['fast_time']:.2e} (our rtol {rtol:.0e}): BDF {cost:.2f} ms vs numba "
              f"{r['numba_ms']:.2f} ms, ratio {cost / r['numba_ms']:.1f}")


if __name__ == "__main__":
    main()
