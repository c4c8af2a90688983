"""Does a settled bed flow when the chute is tilted from rest, and which kick starts a jammed one?

For every size ratio, start and seed asked for, the bed of the reference box (10 d x 10 d x 15 d,
kn = 2e4, dt = 5e-4) is settled to the paper's criterion (KE < 1e-6 m g d per grain), tilted to
25 degrees and run for ``--time`` sqrt(d/g): from rest, and with each ramp surface velocity of
``--kicks`` (the smallest first; a bed that flows needs no larger one). The flow outcome of each
run (``pysegregate.dem.outcome``: stopped, accelerating or flowing; a bed that starts is still
accelerating after 80 sqrt(d/g)) and the mean bulk velocity of its last quarter are printed as a
table. Runs go to ``--workdir`` and are reused when the command is repeated.

    python benchmarks/start_from_rest.py --workdir /tmp/rest               # every reference start
    python benchmarks/start_from_rest.py --ratios 2 --starts mixed --seeds 1 2 3 --kicks 0.1 0.25
    python benchmarks/start_from_rest.py --quick                           # seconds: a tiny bed
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from _common import add_quick

from pysegregate.dem import run_dem

BOX = {"box": {"x": 10.0, "y": 10.0}, "contact": {"kn": 20000.0}, "dt": 5.0e-4,
       "settle": {"max_time": 600.0, "ke_threshold": 1.0e-6}, "checkpoint_interval": 100.0,
       "progress_interval": 5.0}
QUICK = {"box": {"x": 6.0, "y": 6.0}, "contact": {"kn": 5000.0}, "dt": 1.5e-3,
         "settle": {"max_time": 100.0, "ke_threshold": 1.0e-5}, "checkpoint_interval": 100.0,
         "progress_interval": 2.0}


def scene(ratio: float, start: str, seed: int, kick: float, time: float, quick: bool) -> dict:
    """The probe scene of one size ratio, start, seed and ramp velocity (0: tilted from rest)."""
    method = {"method": "ramp", "surface_velocity": kick} if kick > 0 else {"method": "rest"}
    dem = {**(QUICK if quick else BOX), "seed": seed, "start": method, "run_time": time, "dump_interval": time}
    return {"name": f"rest_r{ratio:g}_{start}_s{seed}_k{kick:g}",
            "mixture": {"size_ratio": ratio, "f_large": 0.5, "initial": start},
            "flow": {"angle_deg": 25.0, "height": 6.0 if quick else 15.0}, "dem": dem}


def probe(args: tuple) -> dict:
    """Run one probe (or read its finished run); return its outcome."""
    workdir, ratio, start, seed, kick, time, quick = args
    case = scene(ratio, start, seed, kick, time, quick)
    outcome = run_dem(case, Path(workdir) / case["name"])["flow_outcome"]
    last = outcome["u_x_quarters"][-1]["u_x"]
    return {"ratio": ratio, "start": start, "seed": seed, "kick": kick, "state": outcome["state"], "U_last": last}


def main(argv: list[str] | None = None) -> list[dict]:
    """Probe every bed from rest, then the kicks on the jammed ones; print the table."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--workdir", default="start_from_rest")
    p.add_argument("--ratios", type=float, nargs="+", default=[1.25, 1.5, 2.0])
    p.add_argument("--starts", nargs="+", default=["lnb", "snb", "mixed"])
    p.add_argument("--seeds", type=int, nargs="+", default=[1])
    p.add_argument("--kicks", type=float, nargs="*", default=[0.1, 0.25, 0.5, 1.0],
                   help="ramp surface velocities tried, smallest first, on the beds that stay jammed")
    p.add_argument("--time", type=float, default=80.0, help="flow time of each probe in sqrt(d/g)")
    p.add_argument("--jobs", type=int, default=2)
    add_quick(p, "a tiny soft bed and 20 sqrt(d/g)")
    args = p.parse_args(argv)
    time = 20.0 if args.quick else args.time
    pending = list(itertools.product(args.ratios, args.starts, args.seeds))
    rows: list[dict] = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for kick in [0.0, *args.kicks]:
            jobs = [(args.workdir, r, s, seed, kick, time, args.quick) for r, s, seed in pending]
            done = list(pool.map(probe, jobs))
            rows += done
            pending = [(d["ratio"], d["start"], d["seed"]) for d in done if d["state"] == "stopped"]
            if not pending:
                break
    print(f"{'r':>5} {'start':>6} {'seed':>4} {'kick':>5} {'outcome':>13} {'U last quarter':>15}")
    for row in rows:
        print(f"{row['ratio']:5g} {row['start']:>6} {row['seed']:4d} {row['kick']:5g} {row['state']:>13} {row['U_last']:15.3g}")
    Path(args.workdir, "start_from_rest.json").write_text(json.dumps(rows, indent=1))
    return rows


if __name__ == "__main__":
    main()
