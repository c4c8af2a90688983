"""DEM speed: the contact models against each other, the cheap knobs, and the Python driver's cost.

For each system size (about 600, 2000 and 8000 atoms, r = 1.5 mixed) a flowing bed is prepared once
(soft contacts, quick settling: the state only has to be a dense flowing layer). Every timed run
then continues that bed from its checkpoint for the same number of steps with the contacts and
time step of the scene benchmarked (paper: kn = 2e5, dt = 1e-4), by ``lmp -in in.resume`` or the
Python driver (``python -m pysegregate.dem.worker``, what ``pysegregate dem`` runs), serial or
under ``mpiexec -n 2``. All variants of a size run interleaved, ``--repeats`` rounds, so that
the load of a shared machine falls on all of them alike; the report gives medians of wall-clock
time, CPU time (summed over the MPI ranks) and LAMMPS loop time (the time steps alone, without
start-up, reading the restart and setup, which a run of hours spends nothing on), and ratios
between variants measured in the same rounds; rates are atom-steps per second of loop time.

1. contacts: ``granular`` against ``hooke_pairwise``, serial and 2 ranks, every size, with the
   loop time and its pair-force part; with ``--bound`` also ``hooke_history`` (serial), one
   ``gran/hooke/history`` instance for all pairs: the same kernel as ``hooke_pairwise``'s five
   in one pass, so the speed no hybrid of them can pass;
2. driver overhead: the driver against ``lmp``, serial, ``hooke_pairwise``, every size;
3. knobs at the middle size, serial, ``hooke_pairwise``: neighbour skin, ``atom_modify sort``,
   dump frames with and without per-atom stress, thermo output (cost per frame or output);
4. estimated wall time of the paper's scenes at the measured rates of the largest size;
5. threads against ranks (``--threads``): ``hooke_pairwise`` by ``lmp -sf omp -pk omp 2`` (the
   OPENMP package's ``gran/hooke/history/omp``, two threads in one process) against
   ``mpiexec -n 2 lmp`` and serial, every size;
6. species (``--species``): ``granular`` against ``hooke_pairwise`` (N (N + 1) / 2 + N instances)
   for mixtures of N = 2, 3, 4 sizes (diameters 1, 1.25, ..., equal volume fractions, mixed),
   serial, at the middle size.

    nice -n 5 python benchmarks/bench_dem.py                  # paper contacts
    nice -n 5 python benchmarks/bench_dem.py --preset quick   # the quick preset's contacts
    python benchmarks/bench_dem.py --bound --skip-knobs       # the contacts and their bound
    python benchmarks/bench_dem.py --skip-contacts --skip-knobs --threads --species
    python benchmarks/bench_dem.py --quick                    # seconds: the smallest size, a few steps
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _common import add_quick

from pysegregate.dem import apply_preset, run_dem
from pysegregate.dem.bed import species_counts
from pysegregate.dem.contact import pair_commands
from pysegregate.dem.engine import lmp_executable, mpiexec
from pysegregate.dem.inputs import SKIN, flow_values, model_values, render
from pysegregate.io import write_yaml
from pysegregate.scene import Box, Scene, load_scene

#: Base length and layer height of each system size (atoms, base included, at r = 1.5).
SIZES = {600: (8.0, 12.0), 2000: (10.0, 28.0), 8000: (20.0, 28.0)}
MIXTURE = {"size_ratio": 1.5, "f_large": 0.5, "initial": "mixed"}
MODELS = ("granular", "hooke_pairwise")
#: What the driver process does before LAMMPS runs: imports and loading liblammps.
STARTUP = "from pysegregate.dem.engine import open_lammps; import pysegregate.dem.runner; open_lammps(None).close()"
#: Steps between dump frames and between thermo outputs in the knob runs that measure their cost.
OUTPUT_STEPS = 100


def species_mixture(n: int) -> dict:
    """N sizes 1, 1.25, ... of equal volume fractions, mixed (section 6)."""
    fractions = [1.0 / n] * (n - 1) + [1.0 - (n - 1) / n]
    return {"species": [{"name": f"d{k}", "diameter": 1.0 + 0.25 * k, "density": 1.0, "fraction": f}
                        for k, f in enumerate(fractions)], "initial": "mixed"}


def prepare(workdir: Path, box: float, height: float, mixture: dict = MIXTURE) -> Path:
    """A settled, tilted, flowing bed; returns its run folder (checkpoint at step 4000)."""
    scene = {
        "mixture": mixture,
        "dem": {
            "box": {"x": box, "y": box}, "layer_height": height, "contact": {"model": "granular", "kn": 2.0e4},
            "dt": 5.0e-4, "settle": {"ke_threshold": 1.0e-3, "max_time": 200.0}, "run_time": 2.0,
            "dump_interval": 2.0, "checkpoint_interval": 2.0, "progress_interval": 2.0,
        },
    }
    label = "" if mixture == MIXTURE else f"-{len(mixture['species'])}species"
    outdir = workdir / f"prepare-{box:g}x{height:g}{label}"
    run_dem(scene, outdir)
    return outdir


def bench_folder(prepared: Path, folder: Path, scene: Scene, steps: int, model_extra: str = "",
                 flow_changes: dict | None = None) -> Path:
    """Folder whose ``in.resume`` runs ``steps`` steps of ``scene``'s contacts from the prepared bed.

    ``model_extra`` is appended to ``in.model`` (e.g. ``atom_modify``), ``flow_changes`` replaces
    values of ``flow.in``. The contact model is issued after ``read_restart`` in full: the prepared
    checkpoint holds another pair style.
    """
    shutil.rmtree(folder, ignore_errors=True)
    (folder / "dumps").mkdir(parents=True)
    (folder / "checkpoints").mkdir()
    shutil.copy(prepared / "checkpoints" / "restart.4000", folder / "start.restart")
    flow = flow_values(scene)
    flow.update(flow_steps=4000 + steps, checkpoint_steps=steps, dump_steps=steps // 4, thermo_steps=steps)
    flow.update(flow_changes or {})
    (folder / "in.model").write_text(render("model.in", model_values(scene)) + model_extra + "\n")
    (folder / "in.flow").write_text(render("flow.in", flow))
    pair_style = pair_commands(scene.dem.contact, scene.mixture)[0]
    resume = render("resume.in", {"angle_deg": "25", "model_file": "in.model", "flow_file": "in.flow",
                                  "restart_file": "start.restart", "pair_style": pair_style})
    (folder / "in.resume").write_text(resume)
    progress = steps // 4 * scene.dem.dt
    write_yaml(scene.replace(dem=dataclasses.replace(scene.dem, progress_interval=progress)).to_dict(), folder / "scene.yaml")
    return folder


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def log_seconds(log: Path) -> tuple[float, float]:
    """Loop and pair-force seconds of a LAMMPS log, summed over its ``run`` commands.

    The loop time is the time steps without start-up, reading the restart and the setup (what a
    run of hours spends its time on); the pair time is the ``Pair`` row of the timing breakdown
    (average over the ranks), the part the contact model changes; NaN when a run printed no
    breakdown (the driver's ``run ... post no`` chunks).
    """
    text = log.read_text()
    loops = [float(m.group(1)) for m in re.finditer(r"^Loop time of (\S+) on", text, re.MULTILINE)]
    pairs = [float(m.group(1)) for m in re.finditer(r"^Pair\s+\|\s+\S+\s+\|\s+(\S+)", text, re.MULTILINE)]
    return sum(loops), (sum(pairs) if len(pairs) == len(loops) else math.nan)


def timed(cmd: list[str], cwd: Path) -> tuple[float, float, float, float]:
    """Wall-clock, CPU (summed over all processes, e.g. MPI ranks), loop and pair seconds of ``cmd``."""
    started, cpu = time.perf_counter(), _child_cpu()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall, cpu = time.perf_counter() - started, _child_cpu() - cpu
    log = cwd / ("log.resume.lammps" if "pysegregate.dem.worker" in cmd else "log.lmp")
    return (wall, cpu, *(log_seconds(log) if "-c" not in cmd else (0.0, 0.0)))


def command(folder: Path, runner: str, ranks: int, threads: int = 1) -> list[str]:
    """The command line of one timed run (``lmp`` or the package's driver, serial or under MPI;
    ``lmp`` with ``threads`` > 1 runs the OPENMP package's styles on that many threads)."""
    if runner == "driver":
        cmd = [sys.executable, "-m", "pysegregate.dem.worker", str(folder), "in.resume"]
    else:
        cmd = [lmp_executable(), "-in", "in.resume", "-log", "log.lmp", "-screen", "none"]
        if threads > 1:
            cmd = ["env", f"OMP_NUM_THREADS={threads}", *cmd, "-sf", "omp", "-pk", "omp", str(threads)]
    return [mpiexec(), "-n", str(ranks), *cmd] if ranks > 1 else cmd


def interleaved(runs: dict[str, tuple[Path, list[str]]], repeats: int) -> dict[str, tuple[float, ...]]:
    """Median wall, CPU, loop and pair seconds of each named run, all run once per round."""
    times = {name: [] for name in runs}
    for _ in range(repeats):
        for name, (folder, cmd) in runs.items():
            times[name].append(timed(cmd, folder))
    return {name: tuple(statistics.median(column) for column in zip(*times[name])) for name in runs}


def sized_scene(scene: Scene, size: int, model: str) -> Scene:
    """``scene`` in the box of ``size`` atoms with the contact ``model``."""
    box, height = SIZES[size]
    dem = dataclasses.replace(scene.dem, box=Box(box, box), layer_height=height,
                              contact=dataclasses.replace(scene.dem.contact, model=model))
    return load_scene(scene.replace(dem=dem))


def contacts_and_driver(args, scene: Scene) -> dict:
    """Sections 1 and 2; returns the atom-step rates of every variant and size."""
    rates = {}
    for size in args.sizes:
        box, height = SIZES[size]
        prepared = prepare(args.workdir, box, height)
        counts = json.loads((prepared / "settle.json").read_text())["counts"]
        natoms = sum(counts.values())
        steps = max(400, int(args.atom_steps / natoms) // 400 * 400)
        runs = {}
        for model in MODELS + (("hooke_history",) if args.bound else ()):
            folder = bench_folder(prepared, args.workdir / f"bench-{size}-{model}", sized_scene(scene, size, model), steps)
            for ranks in (1, 2) if model in MODELS else (1,):
                runs[f"{model} lmp {ranks}"] = folder, command(folder, "lmp", ranks)
            if model == "hooke_pairwise":
                runs[f"{model} driver 1"] = folder, command(folder, "driver", 1)
        runs["startup"] = folder, [sys.executable, "-c", STARTUP]
        medians = interleaved(runs, args.repeats)
        print(f"\n{natoms} atoms ({counts['3']} base), {steps} steps, median of {args.repeats}; "
              f"1-min load average after the runs: {os.getloadavg()[0]:.1f}")
        for name, (wall, cpu, loop, pair) in medians.items():
            if name != "startup":
                rates[(size, name)] = natoms * steps / loop
                print(f"  {name:24s} {wall:7.2f} s wall, {cpu:7.2f} s CPU, {loop:7.2f} s loop, {pair:7.2f} s pair "
                      f"{natoms * steps / loop:9.3g} atom-steps/s")
        for ranks in (1, 2):
            old, new = (medians[f"{m} lmp {ranks}"] for m in MODELS)
            print(f"  speed-up hooke_pairwise / granular, {ranks} rank(s): {old[0] / new[0]:.2f}x wall, "
                  f"{old[1] / new[1]:.2f}x CPU, {old[2] / new[2]:.2f}x loop, {old[3] / new[3]:.2f}x pair")
        if args.bound:
            old, new, one = (medians[f"{m} lmp 1"] for m in (*MODELS, "hooke_history"))
            print(f"  one gran/hooke/history for all pairs (hooke_history), serial: {old[0] / one[0]:.2f}x wall, "
                  f"{old[3] / one[3]:.2f}x pair over granular; hooke_pairwise's five instances cost "
                  f"{100 * (new[0] / one[0] - 1):+.1f} % wall, {100 * (new[3] / one[3] - 1):+.1f} % pair over it")
        (lmp_wall, lmp_cpu, lmp_loop, _), (drv_wall, drv_cpu, drv_loop, _) = (
            medians["hooke_pairwise lmp 1"], medians["hooke_pairwise driver 1"])
        print(f"  driver loop time / lmp loop time (serial): {100 * (drv_loop / lmp_loop - 1):+.1f} %")
        startup_wall, startup_cpu, *_ = medians["startup"]
        print(f"  driver overhead (serial): {100 * (drv_wall / lmp_wall - 1):+.1f} % wall, "
              f"{100 * (drv_cpu / lmp_cpu - 1):+.1f} % CPU; without the Python start-up ({startup_wall:.2f} s wall, "
              f"{startup_cpu:.2f} s CPU): {100 * ((drv_wall - startup_wall) / lmp_wall - 1):+.1f} % wall, "
              f"{100 * ((drv_cpu - startup_cpu) / lmp_cpu - 1):+.1f} % CPU")
    return rates


def knobs(args, scene: Scene) -> None:
    """Section 3 at the middle size."""
    size = sorted(args.sizes)[len(args.sizes) // 2]
    box, height = SIZES[size]
    prepared = prepare(args.workdir, box, height)
    natoms = sum(json.loads((prepared / "settle.json").read_text())["counts"].values())
    steps = max(400, int(args.atom_steps / natoms) // 400 * 400)
    sized = sized_scene(scene, size, "hooke_pairwise")
    frames = steps // OUTPUT_STEPS
    stress = flow_values(sized.replace(dem=dataclasses.replace(sized.dem, stress=True)))
    variants = {
        "baseline": ("", {}),
        **{f"skin {skin:g}": (f"neighbor        {skin:g} bin", {}) for skin in (0.1, 0.3, 0.4)},
        "sort off": ("atom_modify     sort 0 0.0", {}),
        "sort every 100": ("atom_modify     sort 100 0.0", {}),
        f"dump every {OUTPUT_STEPS}": ("", {"dump_steps": OUTPUT_STEPS}),
        f"dump every {OUTPUT_STEPS}, stress": ("", {"dump_steps": OUTPUT_STEPS, **{k: stress[k] for k in ("stress_compute", "dump_columns")}}),
        f"thermo every {OUTPUT_STEPS}": ("", {"thermo_steps": OUTPUT_STEPS}),
    }
    runs = {}
    for name, (extra, changes) in variants.items():
        folder = bench_folder(prepared, args.workdir / f"knob-{name.replace(' ', '_').replace(',', '')}", sized, steps, extra, changes)
        runs[name] = folder, command(folder, "lmp", 1)
    medians = interleaved(runs, args.repeats)
    base_wall, base_cpu, base_loop, _ = medians["baseline"]
    print(f"\nknobs, {natoms} atoms, {steps} steps, hooke_pairwise, lmp serial, skin {SKIN} and LAMMPS's sort by "
          f"default; median of {args.repeats}, 1-min load {os.getloadavg()[0]:.1f}")
    for name, (wall, cpu, loop, _) in medians.items():
        line = (f"  {name:24s} {wall:7.2f} s wall ({wall / base_wall:5.3f}x), {cpu:7.2f} s CPU ({cpu / base_cpu:5.3f}x), "
                f"{loop:7.2f} s loop ({loop / base_loop:5.3f}x)")
        if "every" in name and "sort" not in name:
            per_output = (loop - base_loop) / frames
            per_step = base_loop / steps
            production = {"dump": 5.0, "thermo": 5.0}[name.split()[0]] / sized.dem.dt
            line += (f"; {1e3 * per_output:+.2f} ms loop per output = {per_output / per_step:+.1f} steps, "
                     f"{100 * per_output / (per_step * production):+.3f} % at one output per 5 sqrt(d/g)")
        print(line)


def paper_estimates(rates: dict, scene: Scene, sizes: list[int]) -> None:
    """Section 4."""
    largest = max(sizes)
    print(f"\nestimated wall time of the paper's scenes (20 d x 20 d x 30 d, run_time {scene.dem.run_time:g}, "
          f"40 sqrt(d/g) settling), hooke_pairwise at the lmp loop rates of the {largest}-atom system:")
    for r in (1.25, 1.5, 2.0):
        for f_large in (0.25, 0.5, 0.75):
            n = sum(species_counts(400.0, 30.0, 0.58, [1.0, r], [1 - f_large, f_large])) + 280
            total_steps = (scene.dem.run_time + 40.0) / scene.dem.dt
            hours = {k: n * total_steps / rates[(largest, f"hooke_pairwise lmp {k}")] / 3600 for k in (1, 2)}
            print(f"  r = {r:4g}, f_L = {f_large:4g}: {n:6d} atoms, {hours[1]:6.1f} h serial, {hours[2]:6.1f} h on 2 ranks")


def threads_against_ranks(args, scene: Scene) -> None:
    """Section 5."""
    for size in args.sizes:
        box, height = SIZES[size]
        prepared = prepare(args.workdir, box, height)
        natoms = sum(json.loads((prepared / "settle.json").read_text())["counts"].values())
        steps = max(400, int(args.atom_steps / natoms) // 400 * 400)
        folder = bench_folder(prepared, args.workdir / f"threads-{size}", sized_scene(scene, size, "hooke_pairwise"), steps)
        runs = {"serial": (folder, command(folder, "lmp", 1)), "2 threads": (folder, command(folder, "lmp", 1, 2)),
                "2 ranks": (folder, command(folder, "lmp", 2))}
        medians = interleaved(runs, args.repeats)
        print(f"\nthreads against ranks, hooke_pairwise, {natoms} atoms, {steps} steps, median of {args.repeats}, "
              f"1-min load {os.getloadavg()[0]:.1f}")
        serial = medians["serial"]
        for name, (wall, cpu, loop, pair) in medians.items():
            print(f"  {name:10s} {wall:7.2f} s wall, {cpu:7.2f} s CPU, {loop:7.2f} s loop: speed-up over serial "
                  f"{serial[0] / wall:.2f}x wall, {serial[2] / loop:.2f}x loop")
        print(f"  2 ranks / 2 threads: {medians['2 threads'][0] / medians['2 ranks'][0]:.2f}x wall, "
              f"{medians['2 threads'][2] / medians['2 ranks'][2]:.2f}x loop")


def species_contacts(args, scene: Scene) -> None:
    """Section 6 at the middle size."""
    size = sorted(args.sizes)[len(args.sizes) // 2]
    box, height = SIZES[size]
    for n in (2, 3, 4):
        mixture = species_mixture(n)
        prepared = prepare(args.workdir, box, height, mixture)
        natoms = sum(json.loads((prepared / "settle.json").read_text())["counts"].values())
        steps = max(400, int(args.atom_steps / natoms) // 400 * 400)
        runs = {}
        for model in MODELS:
            sized = sized_scene(load_scene(scene.to_dict() | {"mixture": mixture}), size, model)
            folder = bench_folder(prepared, args.workdir / f"species-{n}-{model}", sized, steps)
            runs[model] = folder, command(folder, "lmp", 1)
        medians = interleaved(runs, args.repeats)
        (g_wall, _, g_loop, g_pair), (h_wall, _, h_loop, h_pair) = (medians[m] for m in MODELS)
        instances = n * (n + 1) // 2 + n
        print(f"\n{n} species, {natoms} atoms, {steps} steps, serial, median of {args.repeats}: granular "
              f"{g_loop:.2f} s loop, hooke_pairwise ({instances} instances) {h_loop:.2f} s loop; speed-up "
              f"{g_wall / h_wall:.2f}x wall, {g_loop / h_loop:.2f}x loop, {g_pair / h_pair:.2f}x pair")


def main() -> None:
    """The sections of the module docstring, in order."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/pysegregate-bench-dem"))
    parser.add_argument("--preset", help="benchmark this DEM preset's contacts instead of the paper's")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--atom-steps", type=float, default=2.0e7, help="work per timed run")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), choices=list(SIZES))
    parser.add_argument("--skip-knobs", action="store_true")
    parser.add_argument("--skip-contacts", action="store_true", help="skip sections 1, 2 and 4")
    parser.add_argument("--threads", action="store_true", help="section 5: OpenMP threads against MPI ranks")
    parser.add_argument("--species", action="store_true", help="section 6: the contact models for N = 2, 3, 4")
    parser.add_argument("--bound", action="store_true",
                        help="also time hooke_history (one gran/hooke/history instance, serial): the speed that "
                             "no hybrid of gran/hooke/history instances can exceed")
    add_quick(parser, "the 600-atom size, 400 steps, one repeat, no knobs")
    args = parser.parse_args()
    if args.quick:
        args.sizes, args.atom_steps, args.repeats, args.skip_knobs = [600], 1.0, 1, True
        args.threads = args.species = True
    args.workdir.mkdir(parents=True, exist_ok=True)
    raw = {"mixture": MIXTURE}
    scene = load_scene(apply_preset(raw, args.preset) if args.preset else raw)
    print(f"kn = {scene.dem.contact.kn:g}, dt = {scene.dem.dt:g}")
    if not args.skip_contacts:
        rates = contacts_and_driver(args, scene)
    if not args.skip_knobs:
        knobs(args, scene)
    if not args.skip_contacts:
        paper_estimates(rates, scene, args.sizes)
    if args.threads:
        threads_against_ranks(args, scene)
    if args.species:
        species_contacts(args, scene)


if __name__ == "__main__":
    main()
