"""DEM speed: atom-steps per second of the chute flow, serial and MPI, Python driver against ``lmp``.

For each system size a flowing bed is prepared once (soft contacts, quick settling: the state only
has to be a dense flowing layer), then the same rendered input ``in.resume`` (contact model and time
step of the scene benchmarked, dumps and one checkpoint as in a production run) is run from its
checkpoint by

* ``lmp -in in.resume`` and ``mpiexec -n 2 lmp -in in.resume`` (the LAMMPS executable), and
* ``python -m pysegregate.dem.worker`` and the same under ``mpiexec -n 2`` (the Python driver that
  ``pysegregate dem`` uses, with its progress reports).

Each variant is timed ``--repeats`` times (wall clock and CPU time of the whole process, CPU summed
over the MPI ranks; on a shared machine the CPU time is the steadier number); the report gives
medians, atom-steps per second (all atoms, base included: the base takes part in the neighbour
lists and contacts), the driver overhead and the estimated wall time of the paper's scenes.

    python benchmarks/bench_dem.py                      # paper contacts (kn 2e5, dt 1e-4)
    python benchmarks/bench_dem.py --preset quick       # the quick preset's contacts
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from pysegregate.dem import apply_preset, run_dem
from pysegregate.dem.bed import species_counts
from pysegregate.dem.engine import lmp_executable, mpiexec
from pysegregate.dem.inputs import flow_values, model_values, render, write_resume_input
from pysegregate.io import write_yaml
from pysegregate.scene import load_scene

#: Base lengths and layer heights giving about 2000 and about 8000 flowing grains at r = 1.5.
SIZES = {2000: (10.0, 28.0), 8000: (20.0, 28.0)}
MIXTURE = {"size_ratio": 1.5, "f_large": 0.5, "initial": "mixed"}
#: What the driver process does before LAMMPS runs: imports and loading liblammps.
STARTUP = "from pysegregate.dem.engine import open_lammps; import pysegregate.dem.runner; open_lammps(None).close()"


def prepare(workdir: Path, box: float, height: float) -> Path:
    """A settled, tilted, flowing bed; returns its run folder (checkpoint at step 4000)."""
    scene = {
        "mixture": MIXTURE,
        "dem": {
            "box": {"x": box, "y": box}, "layer_height": height, "contact": {"kn": 2.0e4}, "dt": 5.0e-4,
            "settle": {"ke_threshold": 1.0e-3, "max_time": 200.0}, "run_time": 2.0,
            "dump_interval": 2.0, "checkpoint_interval": 2.0, "progress_interval": 2.0,
        },
    }
    outdir = workdir / f"prepare-{box:g}x{height:g}"
    run_dem(scene, outdir)
    return outdir


def bench_folder(prepared: Path, workdir: Path, scene: dict, steps: int) -> tuple[Path, dict]:
    """Folder with ``in.resume`` running ``steps`` steps of ``scene``'s contacts from the checkpoint."""
    folder = workdir / f"bench-{prepared.name}"
    shutil.rmtree(folder, ignore_errors=True)
    (folder / "dumps").mkdir(parents=True)
    (folder / "checkpoints").mkdir()
    shutil.copy(prepared / "checkpoints" / "restart.4000", folder / "start.restart")
    flow = flow_values(scene)
    flow.update(flow_steps=4000 + steps, checkpoint_steps=steps, dump_steps=steps // 4, thermo_steps=steps)
    (folder / "in.model").write_text(render("model.in", model_values(scene)))
    (folder / "in.flow").write_text(render("flow.in", flow))
    write_resume_input(scene, folder, "start.restart")
    progress = steps // 4 * scene["dem"]["dt"]
    write_yaml(dict(scene, dem=dict(scene["dem"], progress_interval=progress)), folder / "scene.yaml")
    counts = json.loads((prepared / "settle.json").read_text())["counts"]
    return folder, counts


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(cmd: list[str], cwd: Path) -> tuple[float, float]:
    """Wall-clock and CPU seconds (summed over all processes, e.g. MPI ranks) of ``cmd``."""
    started, cpu = time.perf_counter(), _child_cpu()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started, _child_cpu() - cpu


def variants(folder: Path) -> dict[str, list[str]]:
    driver = [sys.executable, "-m", "pysegregate.dem.worker", str(folder), "in.resume"]
    lmp = [lmp_executable(), "-in", "in.resume", "-log", "log.lmp", "-screen", "none"]
    return {
        "lmp serial": lmp,
        "driver serial": driver,
        "lmp 2 ranks": [mpiexec(), "-n", "2", *lmp],
        "driver 2 ranks": [mpiexec(), "-n", "2", *driver],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/pysegregate-bench-dem"))
    parser.add_argument("--preset", help="benchmark this DEM preset's contacts instead of the paper's")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--atom-steps", type=float, default=1.0e8, help="work per timed run")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    args = parser.parse_args()
    args.workdir.mkdir(parents=True, exist_ok=True)
    raw = {"mixture": MIXTURE}
    scene = load_scene(apply_preset(raw, args.preset) if args.preset else raw)
    contact = scene["dem"]["contact"]
    print(f"contact model {contact['model']}, kn = {contact['kn']:g}, dt = {scene['dem']['dt']:g}")
    rates = {}
    for size in args.sizes:
        box, height = SIZES[size]
        prepared = prepare(args.workdir, box, height)
        sized = load_scene(dict(scene, dem=dict(scene["dem"], box={"x": box, "y": box}, layer_height=height)))
        natoms_guess = sum(species_counts(box * box, height, 0.58, 1.5, 0.5))
        steps = max(400, int(args.atom_steps / natoms_guess) // 400 * 400)
        folder, counts = bench_folder(prepared, args.workdir, sized, steps)
        natoms = sum(counts.values())
        walls = {name: [] for name in variants(folder)}
        cpus = {name: [] for name in variants(folder)}
        for _ in range(args.repeats):
            for name, cmd in variants(folder).items():
                wall, cpu = timed(cmd, folder)
                walls[name].append(wall)
                cpus[name].append(cpu)
        print(f"\n{natoms} atoms ({counts['3']} base), {steps} steps, median of {args.repeats}; "
              f"1-min load average after the runs: {os.getloadavg()[0]:.1f}")
        for name, times in walls.items():
            median, cpu = statistics.median(times), statistics.median(cpus[name])
            rates[(size, name)] = natoms * steps / median
            print(f"  {name:15s} {median:8.2f} s wall {natoms * steps / median:10.3g} atom-steps/s, "
                  f"{cpu:8.2f} s CPU {natoms * steps / cpu:10.3g} atom-steps per CPU second")
        startup = statistics.median(timed([sys.executable, "-c", STARTUP], folder)[0] for _ in range(args.repeats))
        for ranks in ("serial", "2 ranks"):
            driver, lmp = statistics.median(walls[f"driver {ranks}"]), statistics.median(walls[f"lmp {ranks}"])
            print(f"  driver overhead ({ranks}): {100 * (driver / lmp - 1):+.1f} % with, "
                  f"{100 * ((driver - startup) / lmp - 1):+.1f} % without the Python start-up ({startup:.2f} s)")
    largest = max(args.sizes)
    print(f"\nestimated wall time of the paper's scenes (20 d x 20 d x 30 d, run_time "
          f"{scene['dem']['run_time']:g}, 40 sqrt(d/g) settling), at the rates of the {largest}-grain system:")
    for r in (1.25, 1.5, 2.0):
        for f_large in (0.25, 0.5, 0.75):
            n = sum(species_counts(400.0, 30.0, 0.58, r, f_large)) + 280
            total_steps = (scene["dem"]["run_time"] + 40.0) / scene["dem"]["dt"]
            hours = {k: n * total_steps / rates[(largest, k)] / 3600 for k in ("driver serial", "driver 2 ranks")}
            print(f"  r = {r:4g}, f_L = {f_large:4g}: {n:6d} atoms, {hours['driver serial']:7.1f} h serial, "
                  f"{hours['driver 2 ranks']:7.1f} h on 2 ranks")


if __name__ == "__main__":
    main()
