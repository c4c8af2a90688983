"""Benchmark: the continuum solver of N species against the method of lines with SciPy's BDF.

The ``constant`` closure of N = 2, 3, 4 species (drift velocities w_i = 0.01 (i - (N - 1) / 2),
D = 0.015: Pe = (max w_i - min w_i) H / D = 20, 40, 60 at N = 2, 3, 4;
diameters 1, 1.25, ..., which the constant closure does not use), equal fractions, stratified start (the species in the order of their drift from the base up, the
unstable order), H = 30 d, 200 cells, t = 0 to 5 H / min(w_i - w_j) (steady), 11 outputs. The
package's TR-BDF2 (numpy, the only backend of the N-species solver: the numba path is binary-only
and refuses it by name) and ``solve_ivp(method="BDF")`` with the banded ``jac_sparsity`` advance the
same finite-volume system. For each N: the median CPU time of interleaved repeats and the max error
of the last output against the exact steady state (:func:`pysegregate.continuum.exact.species_steady_state`);
at N = 2, also the binary solver's numba path on the same scene written with ``q``.

    python benchmarks/bench_species.py [--repeats 5] [--cells 200] [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from _common import add_quick, cpu_median

from pysegregate.continuum.exact import species_steady_state
from pysegregate.continuum.output import output_times
from pysegregate.continuum.species_model import SpeciesModel
from pysegregate.continuum.timestep import integrate
from pysegregate import solve
from pysegregate.scene import load_scene

HEIGHT, STEP, DIFFUSIVITY = 30.0, 0.01, 0.015
RTOL, ATOL = 1e-4, 1e-6


def species_scene(n: int, cells: int, backend: str = "numpy") -> dict:
    """The dict form of the N-species benchmark scene (see the module notes)."""
    velocities = {f"s{i}": STEP * (i - (n - 1) / 2) for i in range(n)}
    fractions = [1.0 / n] * (n - 1) + [1.0 - (n - 1) / n]
    return {"mixture": {"species": [{"name": name, "diameter": 1.0 + 0.25 * i, "density": 1.0, "fraction": f}
                                    for i, (name, f) in enumerate(zip(velocities, fractions))], "initial": list(velocities)[::-1]},
            "flow": {"angle_deg": 25.0, "height": HEIGHT},
            "segregation": {"model": "constant", "velocity": velocities},
            "diffusion": {"model": "constant", "D": DIFFUSIVITY},
            "continuum": {"cells": cells, "t_end": 5.0 * HEIGHT / STEP, "n_out": 11, "backend": backend,
                          "rtol": RTOL, "atol": ATOL}}


def binary_numba_scene(cells: int) -> dict:
    """N = 2 as the binary solver's scene: q = w_1 - w_0, LNB start, numba backend."""
    scene = species_scene(2, cells)
    scene["mixture"] = {"size_ratio": 2.0, "f_large": 0.5, "initial": "lnb"}
    scene["segregation"] = {"model": "constant", "q": STEP}
    scene["continuum"]["backend"] = "numba"
    return scene


def main() -> None:
    """Print, for N = 2, 3, 4, the CPU time and steady error of TR-BDF2 and BDF."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cells", type=int, default=200)
    add_quick(parser, "40 cells, one repeat")
    args = parser.parse_args()
    if args.quick:
        args.cells, args.repeats = 40, 1
    print(f"{args.cells} cells, rtol {RTOL:g}, atol {ATOL:g}, stratified start to steady; CPU medians of "
          f"{args.repeats} interleaved repeats")
    for n in (2, 3, 4):
        scene = load_scene(species_scene(n, args.cells))
        model = SpeciesModel.from_scene(scene)
        system = model.system()
        y0 = system.state_vector(model.initial_fractions())
        times = output_times(scene.continuum)
        m = n - 1  # unknowns per cell
        band = 3 * m - 1
        sparsity = sp.diags([np.ones(y0.size - abs(k)) for k in range(-band, band + 1)], range(-band, band + 1))
        funcs = {"trbdf2": lambda: integrate(system, y0, times, RTOL, ATOL),
                 "bdf": lambda: solve_ivp(lambda t, y: system.rhs(y), (0.0, times[-1]), y0, method="BDF",
                                          t_eval=times, rtol=RTOL, atol=ATOL, jac_sparsity=sparsity)}
        if n == 2:
            binary = load_scene(binary_numba_scene(args.cells))
            solve(binary)  # compile or load the numba cache outside the timing
            funcs["binary numba"] = lambda: solve(binary)
        cpu = cpu_median(funcs, args.repeats)
        exact = species_steady_state(np.linspace(0.0, HEIGHT, args.cells + 1), list(scene.segregation.velocity.values()), DIFFUSIVITY,
                                     scene.mixture.fractions)
        ours = system.fractions(integrate(system, y0, times, RTOL, ATOL).states[-1])
        theirs = system.fractions(funcs["bdf"]().y[:, -1])
        line = (f"N = {n}: TR-BDF2 {1e3 * cpu['trbdf2']:8.1f} ms (steady error {np.abs(ours - exact).max():.1e}), "
                f"BDF {1e3 * cpu['bdf']:8.1f} ms ({np.abs(theirs - exact).max():.1e}), "
                f"BDF / TR-BDF2 {cpu['bdf'] / cpu['trbdf2']:.2f}")
        if n == 2:
            line += f"; the binary solver's numba path (whole solve) {1e3 * cpu['binary numba']:.1f} ms"
        print(line)


if __name__ == "__main__":
    main()
