"""Benchmark: start-up time of the command line (``pysegregate --help``, ``pysegregate validate``).

Each command runs as a fresh ``python -m pysegregate.cli`` process; the wall time and the CPU
time (user + system) of the whole process are measured, repeated ``--repeats`` times, interleaved
over the commands and over the source trees given with ``--tree`` (e.g. a checkout before a
change and one after), and the medians are reported. On a shared machine the CPU time is the
fairer number (the wall time includes waiting for a core); ``python -c pass`` is the floor. The validate command checks ``--scene`` (default: a paper scene written to a
temporary file) for every stage.

    python benchmarks/bench_cli_startup.py [--repeats 9] [--tree /path/to/old --tree /path/to/new] [--quick]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import add_quick

SCENE = "mixture: {size_ratio: 1.5, f_large: 0.5, initial: lnb}\n"


def run_once(tree: str, args: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of ``python -m pysegregate.cli ARGS`` (``args`` None: ``python -c pass``)."""
    env = {**os.environ, "PYTHONPATH": tree}  # run from a neutral folder: -m puts the working folder first
    argv = [sys.executable, "-c", "pass"] if args is None else [sys.executable, "-m", "pysegregate.cli", *args]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, env=env, cwd=tempfile.gettempdir(), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    """Time every command in every tree; print the medians."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--tree", action="append", help="source tree on PYTHONPATH (repeatable; default: this one)")
    parser.add_argument("--scene", help="scene file for validate (default: a paper scene)")
    add_quick(parser, "one repeat")
    args = parser.parse_args()
    if args.quick:
        args.repeats = 1
    trees = args.tree or [str(Path(__file__).resolve().parents[1])]
    with tempfile.TemporaryDirectory() as tmp:
        scene = args.scene or str(Path(tmp) / "scene.yaml")
        if not args.scene:
            Path(scene).write_text(SCENE)
        commands = {"python -c pass": None, "--help": ["--help"], "validate": ["validate", scene],
                    "validate --stage dem": ["validate", scene, "--stage", "dem"]}
        times: dict[tuple[str, str], list[tuple[float, float]]] = {}
        for tree in trees:  # warm the file cache and the bytecode
            for argv in commands.values():
                run_once(tree, argv)
        for _ in range(args.repeats):
            for tree in trees:
                for name, argv in commands.items():
                    times.setdefault((tree, name), []).append(run_once(tree, argv))
    print(f"python {sys.version.split()[0]}, {args.repeats} interleaved repeats, medians over the repeats")
    print(f"{'tree':<32} {'command':<22} {'wall s':>7} {'CPU s':>7}")
    for (tree, name), values in times.items():
        wall, cpu = (statistics.median(v) for v in zip(*values))
        print(f"{tree:<32} {name:<22} {wall:7.3f} {cpu:7.3f}")


if __name__ == "__main__":
    main()
