"""Benchmark: cost of the coupled transient-momentum model against the quasi-steady model.

Both models solve the same scene on the same grid with the same tolerances and outputs
(defaults: r = 1.5, f_L = 0.5, LNB, 25 deg, H = 30, placeholder closures, 200 cells, rtol 1e-4,
t = 0 .. 20000 with 101 outputs). Timings are medians of repeats of ``pysegregate.continuum.solve.solve``;
the report gives the ratio, the step and Jacobian counts, and the differences between the models
(max |y_com_L| difference / H, max |f_L| difference). ``--factor`` multiplies alpha0 and b
(same steady state, segregation ``factor`` times faster). Run:

    python benchmarks/bench_momentum.py [--repeats 7] [--cells 200] [--factor 1] [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np
from _common import add_quick, base_scene, timed

from pysegregate import load_scene, solve
from pysegregate.continuum.auto import relaxation_and_segregation_times
from pysegregate.continuum.model import Model


def main() -> None:
    """Time both momentum models on one scene."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cells", type=int, default=200)
    parser.add_argument("--factor", type=float, default=1.0)
    parser.add_argument("--t-end", type=float, default=20000.0)
    add_quick(parser, "one repeat on 30 cells")
    args = parser.parse_args()
    if args.quick:
        args.repeats, args.cells = 1, 30
    base = base_scene(segregation={"alpha0": 0.261 * args.factor}, diffusion={"b": 0.04 * args.factor},
                      continuum={"cells": args.cells, "t_end": args.t_end, "n_out": 101})
    scales = relaxation_and_segregation_times(Model.from_scene(load_scene(base)))
    results = {}
    for model in ("quasi_steady", "transient"):
        sc = {**base, "momentum": {"model": model}}
        wall, _, ds = timed(lambda: solve(sc), args.repeats)
        results[model] = (wall, ds)
    (t_qs, qs), (t_tr, tr) = results["quasi_steady"], results["transient"]
    print(f"{args.cells} cells, r = 1.5, f_L = 0.5, LNB, t_end = {args.t_end:g}, factor = {args.factor:g}: "
          f"t_u = {scales['t_u']:.3g}, t_seg = {scales['t_seg']:.3g}, R = {scales['ratio']:.3g}")
    for name, (t, ds) in results.items():
        print(f"{name:13s}: {1e3 * t:9.1f} ms  steps = {ds.attrs['steps']}, "
              f"Newton failures = {ds.attrs['newton_failures']}, jacobians = {ds.attrs['jacobian_evaluations']}, "
              f"rhs = {ds.attrs['rhs_evaluations']}")
    print(f"cost ratio transient / quasi-steady: {t_tr / t_qs:.2f}")
    dy = float(np.abs(tr.y_com_L - qs.y_com_L).max()) / load_scene(base).flow.height
    df = float(np.abs(tr.f_L - qs.f_L).max())
    print(f"max |y_com_L difference| / H = {dy:.3g}, max |f_L difference| = {df:.3g}")


if __name__ == "__main__":
    main()
