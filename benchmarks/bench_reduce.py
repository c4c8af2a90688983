"""Benchmark of the dump reduction: frames/s against plain MDAnalysis reading, and peak memory.

Writes a synthetic 8000-grain chute dump (with the six stress columns) in a temporary folder,
then reports the median over repeats of

* plain iteration of MDAnalysis' DumpReader (default columns only),
* iteration with the columns the reduction reads (``z``, ``radius``, stress into ``ts.data``),
* the full reduction (:class:`pysegregate.reduce.ChuteProfiles`, 1 d bins),

and the peak resident memory of a fresh process reducing 100 and 1000 frames (it must be flat).

Speeds are frames per CPU second (robust on a shared machine). Run:
``python benchmarks/bench_reduce.py`` (about 5 minutes on one idle core; ``--quick``: seconds).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import add_quick

from pysegregate.reduce import ChuteDumpReader, ChuteProfiles, write_dump
from pysegregate.reduce.binning import STRESS_COLUMNS

BOX, HEIGHT, DT = 20.0, 35.0, 1e-4
EXTRA = ["z", "radius", *STRESS_COLUMNS.values()]


def write_synthetic(path: Path, n_atoms: int, n_frames: int, seed: int = 1) -> Path:
    """A dump of random bidisperse grains in a 20 x 20 x 35 d box, with velocities and stresses."""
    rng = np.random.default_rng(seed)
    large = rng.random(n_atoms) < 0.3
    base = {"id": np.arange(1, n_atoms + 1), "type": np.where(large, 2, 1), "radius": np.where(large, 0.75, 0.5)}

    def frames():
        for k in range(n_frames):
            z = rng.uniform(0.0, HEIGHT, n_atoms)
            cols = {**base, "x": rng.uniform(0, BOX, n_atoms), "y": rng.uniform(0, BOX, n_atoms), "z": z,
                    "vx": 0.2 * z + rng.normal(0, 0.1, n_atoms), "vy": rng.normal(0, 0.1, n_atoms),
                    "vz": rng.normal(0, 0.1, n_atoms)}
            cols.update({f"c_stress[{j}]": rng.normal(-5.0, 1.0, n_atoms) for j in range(1, 7)})
            yield 1000 * k, [[0, BOX], [0, BOX], [-0.5 - 0.01 * k, HEIGHT + 1]], cols

    return write_dump(path, frames(), fmt="%.8g")


def plain(path: Path, columns) -> int:
    reader = ChuteDumpReader(str(path), additional_columns=columns, dt=DT)
    n = sum(1 for _ in reader)
    reader.close()
    return n


def reduction(path: Path):
    reader = ChuteDumpReader(str(path), additional_columns=EXTRA, dt=DT)
    edges = np.arange(0.0, HEIGHT + 1.0, 1.0)
    species = (reader.ts.data["radius"] > 0.6).astype(int)  # the reader stands at frame 0
    analysis = ChuteProfiles(reader, edges, species, [1.0, 1.0], 0.0, 0, DT, stress=True).run()
    reader.close()
    return analysis


def frames_per_second(funcs: dict, n_frames: int, repeat: int) -> dict:
    """Median frames per CPU second of each function; repeats interleaved so that load on a
    shared machine hits all alike (CPU time, not wall time, for the same reason)."""
    times = {name: [] for name in funcs}
    for _ in range(repeat):
        for name, func in funcs.items():
            start = time.process_time()
            func()
            times[name].append(time.process_time() - start)
    return {name: n_frames / statistics.median(values) for name, values in times.items()}


def peak_memory(path: Path) -> float:
    """Peak RSS in MiB of a fresh process that reduces ``path``."""
    out = subprocess.run([sys.executable, __file__, "--memory-of", str(path)], check=True, capture_output=True, text=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    """Speeds of reading and reducing, and the peak memory."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--atoms", type=int, default=8000)
    parser.add_argument("--frames", type=int, default=100, help="frames of the speed test")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--memory-frames", type=int, nargs="+", default=[100, 1000])
    add_quick(parser, "1000 grains, 10 frames, memory for 10 and 50")
    parser.add_argument("--memory-of", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_of:
        reduction(Path(args.memory_of))
        print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
        return
    if args.quick:
        args.atoms, args.frames, args.repeat, args.memory_frames = 1000, 10, 1, [10, 50]
    with tempfile.TemporaryDirectory() as tmp:
        path = write_synthetic(Path(tmp) / "speed.dump", args.atoms, args.frames)
        fps = frames_per_second({"plain": lambda: plain(path, None), "columns": lambda: plain(path, EXTRA),
                                 "reduce": lambda: reduction(path)}, args.frames, args.repeat)
        print(f"{args.atoms} grains, {args.frames} frames, median of {args.repeat} (frames per CPU second):")
        print(f"  plain DumpReader iteration          {fps['plain']:8.2f}")
        print(f"  iteration with the reduced columns  {fps['columns']:8.2f}")
        print(f"  full reduction (ChuteProfiles)      {fps['reduce']:8.2f}")
        print(f"  binning overhead over reading the same columns: {fps['columns'] / fps['reduce'] - 1:+.1%}")
        print(f"  reduction time / plain iteration time:          {fps['plain'] / fps['reduce']:.2f}")
        path.unlink()
        for n in args.memory_frames:
            mem_path = write_synthetic(Path(tmp) / f"mem{n}.dump", args.atoms, n)
            print(f"  peak RSS reducing {n:5d} frames: {peak_memory(mem_path):8.1f} MiB", flush=True)
            mem_path.unlink()


if __name__ == "__main__":
    main()
