"""Is the steady state a fixed point of the solver, whatever the tolerance and the backend?

For each segregation closure (shear-rate diffusion, quasi-steady flow; r = 1.5, f_L = 0.4, H = 10 d,
200 cells, t_end = 2e5 sqrt(d/g), far beyond the relaxation), each backend that takes it and
each rtol (atol = rtol / 100), without ``stop_at_steady``: the largest change of f_L between the
last two outputs and between any two of the last five, and the accepted steps. A solver whose
error control lets the solution wander at steady state shows changes at the tolerance level;
a fixed point shows 0.

    python benchmarks/steady_fixed_point.py [--rtol 1e-3 1e-4 1e-5] [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np

from _common import add_quick, base_scene

from pysegregate import SceneError, solve

CLOSURES = ("particle_force", "linear_shear", "asymmetric")


def scene(closure: str, rtol: float, backend: str, cells: int) -> dict:
    """The scene of one row (see the module notes)."""
    return base_scene(mixture={"f_large": 0.4, "initial": "mixed"}, flow={"height": 10.0},
                      segregation={"model": closure}, diffusion={"model": "shear_rate", "b": 0.04},
                      continuum={"cells": cells, "t_end": 2e5, "n_out": 41, "rtol": rtol, "atol": rtol / 100,
                                 "backend": backend})


def main() -> None:
    """Print one row per closure, backend and tolerance."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rtol", type=float, nargs="+", default=[1e-3, 1e-4, 1e-5])
    parser.add_argument("--cells", type=int, default=200)
    add_quick(parser, "particle_force, numpy, rtol 1e-4, 40 cells")
    args = parser.parse_args()
    closures, backends = CLOSURES, ("numpy", "numba")
    if args.quick:
        closures, backends, args.rtol, args.cells = ("particle_force",), ("numpy",), [1e-4], 40
    for closure in closures:
        for backend in backends:
            for rtol in args.rtol:
                try:
                    ds = solve(scene(closure, rtol, backend, args.cells))
                except SceneError as exc:  # numba takes the built-in closures only
                    print(f"{closure:15s} {backend:6s}: refused ({str(exc)[:60]}...)")
                    break
                f = ds.f_L.values
                changes = np.abs(np.diff(f[-5:], axis=0)).max(axis=1)
                print(f"{closure:15s} {backend:6s} rtol {rtol:.0e}: last two outputs {changes[-1]:.1e}, "
                      f"last five {changes.max():.1e}, {ds.attrs['steps']} steps")


if __name__ == "__main__":
    main()
