"""The start of the flow, seed by seed: tilted from rest, with a velocity ramp, on a base of large grains.

Each variant is given as NAME=FOLDER, a scene's results folder with one DEM run per seed
(``dem_seed<k>/``, as the workflow writes them; ``dem/`` for a single run). Every seed is reduced on its own
(:func:`pysegregate.reduce.reduce_run`) and gives:

* ``U_peak`` and ``t_peak``: the largest bulk velocity U (mass-weighted mean u_x of the flowing
  grains at each progress report, ``flow_history.json``) and when; ``U_end``: U over the last quarter;
* ``t90``: when y_com_L first covers 90 % of its change from t = 0 to its steady value (the mean
  over the last quarter), :func:`pysegregate.analysis.metrics.time_to_fraction`;
* ``sep``: the steady separation y_com_L - y_com_S (last quarter);
* ``t_cross``: when the large grains' centre of mass first passes the small grains' (LNB starts);
* at the frame nearest ``t_peak`` and over the last quarter, where the layer moves and how: the
  slip u_x of the lowest bin (``u_base``), the bulk-mean shear rate, solids fraction and
  inertial number (bins of the bulk window, :func:`pysegregate.analysis.fields.bulk_mask`).

With ``--until T`` every run is read up to t = T only (the last quarter is then that of
[0, T]), so that variants run for different times compare over the same time. The table gives
each quantity's mean over the seeds and their standard deviation (the seed-to-seed spread of one
run), and with ``--json`` writes every seed's row. With two variants or more, each variant's seed-mean
y_com_L and y_com_S are compared with the first variant's: their RMS difference over the time both ran.

    python benchmarks/protocol.py rest=results/r2_fL0.5_lnb_th25 ramp=results/r2_fL0.5_lnb_th25_ramp \\
        base-large=results/r2_fL0.5_lnb_th25_base-large
    python benchmarks/protocol.py rest=results/r1.5_fL0.5_lnb_th25 ramp=results/r1.5_fL0.5_lnb_th25_ramp --until 2000
    python benchmarks/protocol.py --quick      # seconds: one tiny DEM run (the test config's box)
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

import numpy as np
import xarray as xr

from _common import add_quick, finished_runs, tiny_lnb_results

from pysegregate.analysis import Window
from pysegregate.analysis.fields import bulk_mask
from pysegregate.analysis.metrics import time_to_fraction
from pysegregate.dem.outcome import read_history
from pysegregate.reduce import reduce_run

QUANTITIES = ("U_peak", "t_peak", "U_end", "t90", "sep", "t_cross", "u_base_peak", "u_base_end", "rate_peak", "rate_end",
              "phi_peak", "phi_end", "I_peak", "I_end")


def last_quarter(values: np.ndarray) -> np.ndarray:
    """The last quarter of a series (along the first axis)."""
    return values[3 * len(values) // 4:]


def crossing_time(time: np.ndarray, rising: np.ndarray, other: np.ndarray) -> float | None:
    """First time at which ``rising`` (below ``other`` at the start) reaches ``other``, interpolated
    linearly between frames; ``None`` when it never does."""
    return time_to_fraction(time, rising - other, 0.0, level=1.0)


def seed_row(run: Path, until: float = math.inf):
    """The quantities of one DEM run (see the module notes), from its first ``until`` sqrt(d/g), and its
    species' centres of mass (a dataset of ``y_com_L`` and ``y_com_S`` against time)."""
    history = read_history(run)
    t_hist, u_hist = np.asarray(history["time"]), np.asarray(history["u_x"])
    t_hist, u_hist = t_hist[t_hist <= until], u_hist[t_hist <= until]
    peak = int(np.argmax(u_hist))
    ds = reduce_run(run)
    ds = ds.sel(time=ds.time <= until)
    time = ds.time.values
    y_l, y_s = ds["y_com_L"].values, ds["y_com_S"].values
    steady = float(last_quarter(y_l).mean())
    bulk = bulk_mask(ds, Window())
    at_peak = int(np.argmin(np.abs(time - t_hist[peak])))

    def bulk_mean(name: str, frames) -> float:
        values = ds[name].values[frames][..., bulk]
        return float(np.nanmean(values))

    end = slice(3 * len(time) // 4, None)
    base = ds["u_x"].values[:, 0]
    inertial = "inertial_number" if "inertial_number" in ds else None
    row = {
        "U_peak": float(u_hist[peak]), "t_peak": float(t_hist[peak]), "U_end": float(last_quarter(u_hist).mean()),
        "t90": time_to_fraction(time, y_l, steady),
        "sep": float(last_quarter(y_l - y_s).mean()),
        "t_cross": crossing_time(time, y_l, y_s),
        "u_base_peak": float(base[at_peak]), "u_base_end": float(np.nanmean(base[end])),
        "rate_peak": bulk_mean("shear_rate", at_peak), "rate_end": bulk_mean("shear_rate", end),
        "phi_peak": bulk_mean("phi", at_peak), "phi_end": bulk_mean("phi", end),
        "I_peak": bulk_mean(inertial, at_peak) if inertial else math.nan,
        "I_end": bulk_mean(inertial, end) if inertial else math.nan,
    }
    return {k: (math.nan if v is None else v) for k, v in row.items()}, ds[["y_com_L", "y_com_S"]]


def com_rms_difference(reference: xr.Dataset, other: xr.Dataset) -> dict[str, float]:
    """RMS difference of ``other``'s y_com_L and y_com_S from ``reference``'s, in d, over the time both
    ran (``other`` interpolated onto ``reference``'s times), with ``t_end``, the last common time."""
    common = reference.sel(time=reference.time <= float(other.time[-1]))
    moved = other.interp(time=common.time)
    rms = {k: float(np.sqrt(np.nanmean((moved[k] - common[k]).values ** 2))) for k in ("y_com_L", "y_com_S")}
    return {**rms, "t_end": float(common.time[-1])}


def com_differences(series: dict[str, list]) -> str:
    """One line per variant after the first: :func:`com_rms_difference` of its seed mean from the first's."""
    means = {name: xr.concat(runs, "seed", join="inner").mean("seed") for name, runs in series.items()}
    first, *others = means
    lines = []
    for name in others:
        rms = com_rms_difference(means[first], means[name])
        lines.append(f"{name} against {first} over t <= {rms['t_end']:g}: RMS difference of y_com_L "
                     f"{rms['y_com_L']:.2f} d, of y_com_S {rms['y_com_S']:.2f} d")
    return "\n".join(lines)


def summary(rows: list[dict]) -> dict:
    """Mean and seed-to-seed standard deviation of each quantity."""
    out = {}
    for name in QUANTITIES:
        values = [r[name] for r in rows if not math.isnan(r[name])]
        mean = statistics.fmean(values) if values else math.nan
        spread = statistics.stdev(values) if len(values) > 1 else math.nan
        out[name] = (mean, spread)
    return out


def cell(mean: float, spread: float) -> str:
    """``mean ± spread``; the mean alone for one seed, a dash where the runs have no value."""
    if math.isnan(mean):
        return "–"
    return f"{mean:.3g}" if math.isnan(spread) else f"{mean:.3g} ± {spread:.2g}"


def table(results: dict[str, list[dict]]) -> str:
    """A markdown table: one row per quantity, one column per variant (mean ± seed spread)."""
    names = list(results)
    stats = {name: summary(rows) for name, rows in results.items()}
    lines = ["| quantity | " + " | ".join(f"{n} ({len(results[n])} seed{'s' * (len(results[n]) > 1)})"
                                          for n in names) + " |",
             "|---|" + "---|" * len(names)]
    for q in QUANTITIES:
        cells = [cell(*stats[n][q]) for n in names]
        lines.append(f"| {q} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    """Reduce every seed of every variant and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="*", metavar="NAME=FOLDER")
    parser.add_argument("--json", type=Path, help="write every seed's row to this file")
    parser.add_argument("--until", type=float, default=math.inf, metavar="T",
                        help="use each run up to t = T only (variants of different lengths compared over the same time)")
    add_quick(parser, "one seed of a tiny DEM run")
    args = parser.parse_args()
    if args.quick:
        folders = {"quick": tiny_lnb_results("protocol-")}
    else:
        if not args.variants:
            parser.error("give NAME=FOLDER for each variant (or --quick)")
        folders = dict(v.split("=", 1) for v in args.variants)
    results, series = {}, {}
    for name, folder in folders.items():
        runs = finished_runs(folder)
        if not runs:
            raise SystemExit(f"{name}: no finished DEM run (dem_seed*/ or dem/ with metadata.json) in {folder}")
        results[name], series[name] = zip(*(seed_row(run, args.until) for run in runs))
    print(table(results))
    if len(series) > 1:
        print(com_differences(series))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
