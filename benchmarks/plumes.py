"""Does the unstable start overturn in two dimensions? Plumes of large grains along the flow direction.

Every DEM run given (``dem_seed<k>/`` folders of a scene's results folder, or run folders) is
reduced with ``reduce.lateral_columns`` = ``--columns`` (the largest species' centre of mass
in equal columns along x, the down-slope direction) and gives, against time:

* ``spread``: the standard deviation of y_com_L across the columns;
* ``noise``: what the grain numbers alone give a layer that is uniform along x, sigma_L /
  sqrt(n_L / K) with sigma_L the standard deviation of the large grains' heights (from the
  reduced f profile) and n_L / K the large grains per column;
* ``ratio`` = spread / noise, about 1 for a uniform layer (a few for K columns by chance), well
  above it where the large grains rise in some columns before others;
* the dominant Fourier mode of y_com_L(x) at the time of the largest ratio: wavelength L_x / m.

The table gives per run the largest ratio, when, its wavelength, and the mean ratio over the
first ``--early`` sqrt(d/g) and over the last quarter (the steady, mixed-in-x reference).

    python benchmarks/plumes.py results/r2_fL0.5_lnb_th25 results/r2_fL0.5_lnb_th25_ramp --columns 8
    python benchmarks/plumes.py --quick       # seconds: one tiny DEM run
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from _common import add_quick, finished_runs, tiny_lnb_results

from pysegregate.analysis.fields import dataset_scene
from pysegregate.reduce import reduce_run


def plume_series(run: Path, columns: int) -> dict:
    """spread, noise and ratio against time, and y_com_L(x) of one run (see the module notes)."""
    ds = reduce_run(run, {"lateral_columns": columns})
    mixture = dataset_scene(ds).mixture
    large = mixture.names[int(np.argmax(mixture.diameters))]  # the largest species
    f = np.nan_to_num(ds.f.sel(species=large).values * ds.phi.values)  # its volume per bin volume, (time, y)
    y = ds.y.values
    weight = f / f.sum(axis=1, keepdims=True)
    mean = (weight * y).sum(axis=1)
    sigma = np.sqrt((weight * (y - mean[:, None]) ** 2).sum(axis=1) + 1.0 / 12.0)  # + the bin's own width
    n_large = int(ds.attrs[f"n_{large}"])
    noise = sigma / math.sqrt(n_large / columns)
    spread = ds.y_com_spread.sel(species=large).values
    return {"time": ds.time.values, "spread": spread, "noise": noise, "ratio": spread / noise,
            "profile": ds.y_com_x.sel(species=large).values, "lx": float(ds.x.values[-1] + ds.x.values[0])}


def dominant_wavelength(profile: np.ndarray, lx: float) -> float:
    """L_x / m of the largest Fourier mode m >= 1 of one y_com_L(x) profile."""
    power = np.abs(np.fft.rfft(profile - profile.mean()))[1:]
    return lx / (1 + int(np.argmax(power)))


def row(run: Path, columns: int, early: float) -> dict:
    """The table row of one run."""
    s = plume_series(run, columns)
    t, ratio = s["time"], s["ratio"]
    k = int(np.nanargmax(ratio))
    last = t >= t[0] + 0.75 * (t[-1] - t[0])
    return {"run": f"{run.parent.name}/{run.name}", "max_ratio": float(ratio[k]), "t_max": float(t[k]),
            "wavelength": dominant_wavelength(s["profile"][k], s["lx"]),
            "early": float(np.nanmean(ratio[t <= early])), "late": float(np.nanmean(ratio[last]))}


def main() -> None:
    """Reduce every run with columns and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="*", type=Path, help="results folders of scenes (dem_seed*/) or DEM run folders")
    parser.add_argument("--columns", type=int, default=8, help="columns along x (default 8)")
    parser.add_argument("--early", type=float, default=100.0, help="the early window in sqrt(d/g) (default 100)")
    add_quick(parser, "one tiny DEM run, 3 columns")
    args = parser.parse_args()
    if args.quick:
        args.folders, args.columns, args.early = [tiny_lnb_results("plumes-")], 3, 10.0
    runs = [run for folder in args.folders for run in finished_runs(folder)]
    if not runs:
        parser.error("no finished DEM run in the folders given (or use --quick)")
    print(f"{args.columns} columns along x; ratio = spread of y_com_L across them / grain-number noise")
    print(f"| run | max ratio | at t | wavelength (d) | mean ratio t <= {args.early:g} | mean ratio, last quarter |")
    print("|---|---|---|---|---|---|")
    for run in runs:
        r = row(run, args.columns, args.early)
        print(f"| {r['run']} | {r['max_ratio']:.2f} | {r['t_max']:.0f} | {r['wavelength']:.2f} | {r['early']:.2f} | {r['late']:.2f} |")


if __name__ == "__main__":
    main()
