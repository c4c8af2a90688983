"""Measure how far the quasi-steady model is from the transient one, against R = t_u / t_seg.

For each scene of a sweep both momentum models are solved on the same grid and the differences

    E   = max_t |y_com_L(transient) - y_com_L(quasi-steady)| / H,
    E_f = max_{t, y} |f_L(transient) - f_L(quasi-steady)|

are printed beside R (pysegregate.continuum.auto.relaxation_and_segregation_times). Each run goes to 3 t_seg with
301 outputs. The sweep: size ratio x initial arrangement x a factor s multiplying both alpha0 and
b (same steady profile: docs/physics.md, What follows; segregation s times faster, so R grows
like s); then single changes of angle, mean composition, height and grid from the base case
(r = 1.5, LNB).
max(E / R) bounds E from above over the sweep; ``AUTO_SLOPE`` in pysegregate/continuum/auto.py
must not be smaller.

Usage: python benchmarks/momentum_auto.py [--cells 50] [--quick]
"""

import argparse
import dataclasses
import itertools

import numpy as np
from _common import add_quick, base_scene

from pysegregate import load_scene, solve
from pysegregate.continuum.auto import AUTO_SLOPE, relaxation_and_segregation_times
from pysegregate.continuum.model import Model

FACTORS = (1, 4, 16, 64, 256)
VARIANTS = (
    {"flow": {"angle_deg": 22.0}},
    {"flow": {"angle_deg": 27.0}},
    {"mixture": {"f_large": 0.25}},
    {"mixture": {"f_large": 0.75}},
    {"mixture": {"f_large": 0.9}},
    {"mixture": {"size_ratio": 1.25, "f_large": 0.75}},
    {"flow": {"height": 20.0}},
    {"flow": {"height": 45.0}},
    {"continuum": {"cells": 100}},
)


def scene(factor, cells, r=1.5, initial="lnb", change=None):
    """The base scene at size ratio ``r``, alpha0 and b times ``factor``, with the ``change`` sections."""
    return load_scene(base_scene(**{
        "mixture": {"size_ratio": r, "initial": initial, **(change or {}).get("mixture", {})},
        "segregation": {"alpha0": 0.261 * factor},
        "diffusion": {"b": 0.04 * factor},
        "flow": (change or {}).get("flow", {}),
        "continuum": {"cells": cells, **(change or {}).get("continuum", {})},
    }))


def differences(sc):
    """(R, E, E_f) for one scene."""
    scales = relaxation_and_segregation_times(Model.from_scene(sc))
    sc = sc.replace(continuum=dataclasses.replace(sc.continuum, t_end=3.0 * scales["t_seg"], n_out=301))
    qs = solve({**sc.to_dict(), "momentum": {"model": "quasi_steady"}})
    tr = solve({**sc.to_dict(), "momentum": {"model": "transient"}})
    e = float(np.abs(tr.y_com_L - qs.y_com_L).max()) / sc.flow.height
    return scales["ratio"], e, float(np.abs(tr.f_L - qs.f_L).max())


def main():
    """Print E against R for every scene of the sweep and the largest E / R."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=50)
    add_quick(parser, "two scenes on 20 cells")
    args = parser.parse_args()
    if args.quick:
        cases = [("r=1.5 lnb", scene(1, 20), 1), ("r=2 mixed", scene(16, 20, 2.0, "mixed"), 16)]
    else:
        cases = [
            (f"r={r:g} {initial}", scene(s, args.cells, r, initial), s)
            for r, initial, s in itertools.product((1.5, 2.0), ("lnb", "mixed", "snb"), FACTORS)
        ] + [
            (" ".join(f"{k}={v:g}" for sec in change.values() for k, v in sec.items()) + " lnb",
             scene(s, args.cells, change=change), s)
            for change, s in itertools.product(VARIANTS, (0.25, 1, 16))
        ]
    print(f"{'case':>22} {'s':>4} {'R':>9} {'E':>9} {'E/R':>6} {'E_f':>7}")
    slopes = []
    for label, sc, s in cases:
        ratio, e, ef = differences(sc)
        slopes.append(e / ratio)
        print(f"{label:>22} {s:4g} {ratio:9.3g} {e:9.3g} {e / ratio:6.3f} {ef:7.3g}")
    print(f"max E/R = {max(slopes):.3g} over {len(slopes)} scenes (AUTO_SLOPE = {AUTO_SLOPE}); "
          f"bound holds: {max(slopes) <= AUTO_SLOPE}")


if __name__ == "__main__":
    main()
