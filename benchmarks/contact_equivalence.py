"""Flow statistics of the ``hooke_pairwise`` contact model against ``granular``, over several seeds.

Two small systems with the quick preset's contacts (kn = 2e4, dt = 5e-4), 6 d x 6 d base, 10 d layer:

* a monodisperse layer at 25 deg (``size_ratio`` 1, stresses dumped): the bulk solids fraction
  phi, effective friction mu = |sigma_xz| / P and inertial number I, averaged over the bulk
  (0.2 to 0.8 of the free-surface height) and over the second half of the run;
* a bidisperse r = 2, f_L = 0.5 LNB layer at 25 deg: the segregation curve
  y_com_L(t) - y_com_S(t).

Each is run with ``--seeds`` seeds per model (the seed sets the base and the fill). The report gives
each model's mean over the seeds and the seed-to-seed standard deviation; the models agree when the
difference of the means is within the noise (the standard error of that difference,
sqrt(s_a^2 + s_b^2) / sqrt(n)). Fields come from the reduction stage (``pysegregate.reduce``).

    nice -n 5 python benchmarks/contact_equivalence.py --workdir /tmp/contact-eq [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from _common import add_quick

from pysegregate.dem import run_dem
from pysegregate.reduce import reduce_run

MODELS = ("granular", "hooke_pairwise")
DEM = {
    "box": {"x": 6.0, "y": 6.0}, "layer_height": 10.0, "contact": {"kn": 2.0e4}, "dt": 5.0e-4,
    "settle": {"max_time": 100.0, "ke_threshold": 1.0e-4}, "dump_interval": 2.0,
    "checkpoint_interval": 50.0, "progress_interval": 10.0,
}
SYSTEMS = {
    "mono": {"mixture": {"size_ratio": 1.0, "f_large": 0.5, "initial": "mixed"}, "run_time": 150.0, "stress": True},
    "r2": {"mixture": {"size_ratio": 2.0, "f_large": 0.5, "initial": "lnb"}, "run_time": 300.0, "stress": False},
}
#: ``--quick``: soft contacts, a thin layer and short runs (seconds; the statistics mean nothing).
QUICK = {"layer_height": 6.0, "contact": {"kn": 5.0e3}, "dt": 1.5e-3, "run_time": {"mono": 12.0, "r2": 24.0}}
#: Bulk of the layer as fractions of the free-surface height, for phi, mu and I.
BULK = (0.2, 0.8)


def scene(system: str, model: str, seed: int, quick: bool = False) -> dict:
    """The dict form of one run: system, contact model, seed."""
    spec = SYSTEMS[system]
    dem = {**DEM, "contact": {**DEM["contact"], "model": model}, "seed": seed,
           "run_time": spec["run_time"], "stress": spec["stress"]}
    if quick:
        dem.update(layer_height=QUICK["layer_height"], contact={**dem["contact"], **QUICK["contact"]}, dt=QUICK["dt"],
                   run_time=QUICK["run_time"][system])
    return {"mixture": spec["mixture"], "flow": {"angle_deg": 25.0}, "dem": dem}


def bulk_statistics(ds) -> dict[str, float]:
    """phi, mu and I over the bulk of the layer and the second half of the run."""
    late = ds.sel(time=slice(float(ds.time[-1]) / 2, None))
    h = float(late.free_surface.median())
    bulk = late.sel(y=slice(BULK[0] * h, BULK[1] * h))
    return {name: float(bulk[name].mean()) for name in ("phi", "mu", "inertial_number")}


def segregation(ds) -> tuple[np.ndarray, np.ndarray]:
    return ds.time.values, (ds.y_com_L - ds.y_com_S).values


def run_all(workdir: Path, seeds: list[int], quick: bool = False) -> dict:
    """Run (or read) every system, model and seed; their statistics."""
    results = {}
    for seed in seeds:  # interleaved: both models of a seed run next to each other in time
        for system in SYSTEMS:
            for model in MODELS:
                outdir = workdir / f"{system}-{model}-seed{seed}"
                started = time.process_time()
                meta = run_dem(scene(system, model, seed, quick), outdir)
                ds = reduce_run(outdir)
                entry = {"atom_steps_per_second": meta["timings"]["atom_steps_per_second"],
                         "wall_seconds": meta["timings"]["wall_seconds"]}
                if system == "mono":
                    entry.update(bulk_statistics(ds))
                else:
                    t, dy = segregation(ds)
                    entry.update(time=t.tolist(), dy=dy.tolist())
                results[f"{system}/{model}/{seed}"] = entry
                print(f"{system} {model} seed {seed}: {time.process_time() - started:.0f} s CPU here, "
                      f"{meta['timings']['wall_seconds']:.0f} s wall DEM", flush=True)
    return results


def report(results: dict, seeds: list[int]) -> None:
    """Print the comparison of the two models' statistics."""
    n = len(seeds)
    print(f"\nmonodisperse 25 deg layer, bulk {BULK[0]}-{BULK[1]} h, second half of the run; mean (seed std) over {n} seeds")
    for name in ("phi", "mu", "inertial_number"):
        values = {m: np.array([results[f"mono/{m}/{s}"][name] for s in seeds]) for m in MODELS}
        mean = {m: v.mean() for m, v in values.items()}
        std = {m: v.std(ddof=1) for m, v in values.items()}
        noise = math.sqrt(sum(s**2 for s in std.values()) / n)
        diff = mean["hooke_pairwise"] - mean["granular"]
        print(f"  {name:16s} granular {mean['granular']:.4f} ({std['granular']:.4f})  hooke_pairwise "
              f"{mean['hooke_pairwise']:.4f} ({std['hooke_pairwise']:.4f})  difference {diff:+.4f}, "
              f"noise {noise:.4f} ({abs(diff) / noise:.1f} sigma)")
    print(f"\nr = 2 LNB segregation y_com_L - y_com_S (d); mean (seed std) over {n} seeds")
    t = np.array(results[f"r2/{MODELS[0]}/{seeds[0]}"]["time"])
    curves = {m: np.array([results[f"r2/{m}/{s}"]["dy"] for s in seeds]) for m in MODELS}
    for t_show in (0, 25, 50, 100, 150, 200, 300):
        i = int(np.argmin(np.abs(t - t_show)))
        cells = "  ".join(f"{m} {curves[m][:, i].mean():6.2f} ({curves[m][:, i].std(ddof=1):.2f})" for m in MODELS)
        print(f"  t = {t[i]:5.0f}: {cells}")
    diff = curves["hooke_pairwise"].mean(0) - curves["granular"].mean(0)
    noise = np.sqrt((curves["granular"].var(0, ddof=1) + curves["hooke_pairwise"].var(0, ddof=1)) / n)
    print(f"  RMS over time of the difference of the mean curves {np.sqrt(np.mean(diff**2)):.3f} d, "
          f"RMS of its standard error {np.sqrt(np.mean(noise**2)):.3f} d")
    for system in SYSTEMS:
        rates = {m: np.median([results[f"{system}/{m}/{s}"]["atom_steps_per_second"] for s in seeds]) for m in MODELS}
        print(f"  {system}: median atom-steps/s granular {rates['granular']:.3g}, hooke_pairwise "
              f"{rates['hooke_pairwise']:.3g} (ratio {rates['hooke_pairwise'] / rates['granular']:.2f}, loaded machine)")


def main() -> None:
    """Run every system with both models and every seed; print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/pysegregate-contact-equivalence"))
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    add_quick(parser, "two seeds of thin, soft, short runs")
    args = parser.parse_args()
    if args.quick:
        args.seeds = [1, 2]
    args.workdir.mkdir(parents=True, exist_ok=True)
    results = run_all(args.workdir, args.seeds, args.quick)
    (args.workdir / "results.json").write_text(json.dumps(results))
    report(results, args.seeds)


if __name__ == "__main__":
    main()
