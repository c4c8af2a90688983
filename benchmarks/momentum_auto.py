"""Measure how far the quasi-steady model is from the transient one, against R = t_u / t_seg.

For each scene of a small sweep (size ratio, initial arrangement, and a factor s multiplying both
alpha0 and b, which keeps the steady profile, physics.md §2.2, and shortens the segregation time
t_seg by s) both momentum models are solved on the same grid and the error measure

    E = max_t |y_com_L(transient) - y_com_L(quasi-steady)| / H

is printed beside R (pysegregate.continuum.coupled.time_scales). The slope max(E / R) bounds E
from above over the sweep; ``AUTO_SLOPE`` in coupled.py must not be smaller.

Usage: python benchmarks/momentum_auto.py [--cells 50]
"""

import argparse
import math

import numpy as np

from pysegregate.continuum.coupled import AUTO_SLOPE, time_scales
from pysegregate.continuum.solve import solve
from pysegregate.scene import validate_scene

FACTORS = (1, 4, 16, 64, 256)


def scene(r, initial, factor, cells):
    return validate_scene({
        "mixture": {"size_ratio": r, "f_large": 0.5, "initial": initial},
        "segregation": {"alpha0": 0.261 * factor},
        "diffusion": {"b": 0.04 * factor},
        "continuum": {"cells": cells, "t_end": 1.0, "n_out": 2},
    })


def error(sc):
    """(R, E) for one scene, run to 3 segregation times with 301 outputs."""
    scales = time_scales(sc)
    sc["continuum"].update(t_end=3.0 * scales["t_seg"], n_out=301)
    qs = solve({**sc, "momentum": {"model": "quasi_steady"}})
    tr = solve({**sc, "momentum": {"model": "transient"}})
    e = float(np.abs(tr.y_com_L - qs.y_com_L).max()) / sc["flow"]["height"]
    return scales["ratio"], e


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=50)
    args = parser.parse_args()
    print(f"{'r':>4} {'initial':>7} {'factor':>6} {'R':>9} {'E':>9} {'E/R':>7}")
    slopes = []
    for r in (1.5, 2.0):
        for initial in ("lnb", "mixed", "snb"):
            for factor in FACTORS:
                ratio, e = error(scene(r, initial, factor, args.cells))
                slopes.append(e / ratio)
                print(f"{r:4.2g} {initial:>7} {factor:6d} {ratio:9.3g} {e:9.3g} {e / ratio:7.3g}")
    print(f"max E/R = {max(slopes):.3g} (AUTO_SLOPE = {AUTO_SLOPE}); "
          f"ok: {max(slopes) <= AUTO_SLOPE}")


if __name__ == "__main__":
    main()
