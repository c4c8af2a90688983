"""Closure error or kinematic error? The same closure fitted with four kinematics, against the DEM.

For each reduced DEM fields file (with stresses), the particle-force / shear-rate closures
(alpha0, b free; I0 from the DEM's inertial number, as ``pysegregate calibrate`` does) are
calibrated with each kinematics and compared with the DEM (the metrics of ``pysegregate
compare``):

* ``quasi_steady``: the paper's steady mu(I) flow at every instant;
* ``transient``: the 1-D momentum balance from rest, coupled both ways;
* ``quasi_steady+mixture`` (``--mixture``): the steady flow of the composition-dependent mu(I)
  and basal slip of :mod:`pysegregate.continuum.mixture_rheology`, measured in the given files of
  the same size ratio (all starts pooled) with ``fit_mixture_rheology``, and
  ``transient+mixture``: the transient momentum balance with that rheology (mu_s(f), I0(f) at each
  face, the basal slip as a Navier slip length);
* ``dem``: the DEM's own measured shear rate and shear stress (``momentum: dem``), and
  ``dem+dilation`` (``dilation: true``) with ``--dilation``.

Each row fits and compares on the same file (held-out predictions: ``benchmarks/verdict.py``).

Usage::

    nice -n 5 python benchmarks/kinematics_vs_dem.py results/*/fields.nc --mixture --dilation \
        [--target y_com] --figures out/ --json rows.json
    python benchmarks/kinematics_vs_dem.py --quick        # seconds: one shipped scene, 20 cells
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from _common import add_quick

from pysegregate import data, load_scene, solve
from pysegregate.analysis import apply_fit, calibrate, compare, model_scene
from pysegregate.analysis.calibration import DEFAULT_TARGET
from pysegregate.analysis.fields import Window, dataset_scene, kinematic_fields
from pysegregate.analysis.metrics import compare_kinematics
from pysegregate.analysis.plots import kinematics_figure, save_figure
from pysegregate.analysis.rheology import fit_mixture_rheology
from pysegregate.io import read_netcdf
from pysegregate.scene import Scene


def kinematics_cases(path: Path, dilation: bool, mixture: dict | None) -> dict[str, dict]:
    """Label -> (momentum section, rheology override or None) of the kinematics compared."""
    cases = {"quasi_steady": ({"model": "quasi_steady"}, None), "transient": ({"model": "transient"}, None)}
    if mixture is not None:
        cases["quasi_steady+mixture"] = ({"model": "quasi_steady"}, mixture)
        cases["transient+mixture"] = ({"model": "transient"}, mixture)
    cases["dem"] = ({"model": "dem", "fields": str(path)}, None)
    if dilation:
        cases["dem+dilation"] = ({"model": "dem", "fields": str(path), "dilation": True}, None)
    return cases


def scene_for(fields, momentum: dict, rheology: dict | None, cells: int) -> Scene:
    """The model scene of a fields file with the given kinematics (and rheology)."""
    raw = {**dataset_scene(fields).to_dict(), "momentum": momentum, "continuum": {"cells": cells}}
    if rheology is not None:
        raw["rheology"] = rheology
    return model_scene(fields, load_scene(raw))


START = 300.0
"""End of the start-up window (sqrt(d/g)) of the second U metric: the fast flow after an LNB start."""


def peak_time(ds) -> float | None:
    """Time of the largest bulk mean velocity U."""
    kinematics = kinematic_fields(ds)
    return float(kinematics["time"][int(np.argmax(kinematics["U"].values))]) if "U" in kinematics else None


def metrics_row(fields, prediction) -> dict:
    """The numbers of the table for one prediction."""
    m = compare(fields, prediction)
    return {
        "rms_y_com_L": m["rms_y_com_L"],
        "rms_y_com_S": m["rms_y_com_S"],
        "rms_f_L": m["rms_f_L_bulk_overall"],
        "rms_U": m["rms_U"],
        "U_dem_max": m["U"]["dem"]["max"] if m["U"] else None,
        "U_model_max": m["U"]["model"]["max"] if m["U"] else None,
        "rms_U_start": compare_kinematics(fields, prediction, Window(t_max=START))["rms_U"],
        "t_U_max_dem": peak_time(fields),
        "t_U_max_model": peak_time(prediction),
        "t90_ratio": m["t90"]["ratio"],
    }


def mixture_rheologies(data: dict) -> dict[float, dict]:
    """The mixture rheology measured per size ratio (all files of that ratio pooled)."""
    groups: dict[float, list] = {}
    for fields in data.values():
        groups.setdefault(dataset_scene(fields).mixture.size_ratio, []).append(fields)
    out = {}
    for ratio, group in groups.items():
        fit = fit_mixture_rheology(group, dataset_scene(group[0]).rheology)
        print(f"mixture rheology r = {ratio:g}: {json.dumps(fit)}", flush=True)
        out[ratio] = fit["rheology"]
    return out


def _name(path: Path) -> str:
    """The scene of a fields file: its folder for results/<scene>/fields.nc, else its stem."""
    return path.parent.name if path.name == "fields.nc" else path.stem


def study(paths: list[Path], args) -> list[dict]:
    """Fit and compare every kinematics on every file (and held out, if asked)."""
    files = {p: read_netcdf(p).isel(time=slice(None, args.frames)) for p in paths}
    mixtures = mixture_rheologies(files) if args.mixture else {}
    rows = []
    for path, fields in files.items():
        predictions = {}
        mixture = mixtures.get(dataset_scene(fields).mixture.size_ratio)
        for label, (momentum, rheology) in kinematics_cases(path, args.dilation, mixture).items():
            scene = scene_for(fields, momentum, rheology, args.cells)
            start = time.perf_counter()
            try:
                fit = calibrate([fields], scene, target=args.target,
                                rheology_from_dem=rheology is None and momentum["model"] != "dem")
            except ValueError as err:  # e.g. IdentifiabilityError: a result, not a crash
                rows.append({"fields": _name(path), "kinematics": label, "fit_on": "own", "error": str(err)})
                continue
            predictions[label] = solve(apply_fit(scene, fit.to_dict()))
            row = {"fields": _name(path), "kinematics": label, "fit_on": "own",
                   **{n.split(".")[1]: float(v) for n, v in zip(fit.names, fit.values)},
                   **metrics_row(fields, predictions[label]), "seconds": time.perf_counter() - start}
            rows.append(row)
            print(json.dumps(row), flush=True)
        if args.figures is not None:
            args.figures.mkdir(parents=True, exist_ok=True)
            save_figure(kinematics_figure(fields, predictions), args.figures / f"{_name(path)}_kinematics")
    return rows


def table(rows: list[dict]) -> str:
    """Markdown table of the rows."""
    head = ("| scene | kinematics | fit on | alpha0 | b | RMS y_com_L | RMS y_com_S | RMS f_L | RMS U | "
            f"RMS U, t <= {START:g} | U max DEM / model | t of U max DEM / model | t90 ratio |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]

    def num(v, fmt=".3g"):
        return "" if v is None else format(v, fmt)

    for r in rows:
        if "error" in r:
            lines.append(f"| {r['fields']} | {r['kinematics']} | {r['fit_on']} | fit failed: {r['error'][:80]} |")
            continue
        lines.append(
            f"| {r['fields']} | {r['kinematics']} | {r['fit_on']} | {num(r.get('alpha0'))} | {num(r.get('b'))} | "
            f"{num(r['rms_y_com_L'], '.2f')} | {num(r['rms_y_com_S'], '.2f')} | {num(r['rms_f_L'], '.3f')} | "
            f"{num(r['rms_U'], '.2f')} | {num(r.get('rms_U_start'), '.2f')} | "
            f"{num(r['U_dem_max'], '.2f')} / {num(r['U_model_max'], '.2f')} | "
            f"{num(r.get('t_U_max_dem'), '.0f')} / {num(r.get('t_U_max_model'), '.0f')} | {num(r['t90_ratio'], '.2f')} |")
    return "\n".join(lines)


def summary(rows: list[dict]) -> str:
    """Markdown table: mean RMS of y_com_L, y_com_S and U per size ratio, kinematics, own / held out."""
    groups: dict[tuple, list] = {}
    for r in rows:
        if "error" in r:
            continue
        ratio = r["fields"].split("_")[0]
        groups.setdefault((ratio, r["kinematics"], "own" if r["fit_on"] == "own" else "held out"), []).append(r)
    lines = ["| size ratio | kinematics | fit | n | mean RMS y_com_L | mean RMS y_com_S | mean RMS U | median t90 ratio |",
             "|---|---|---|---|---|---|---|---|"]
    for (ratio, label, fit), group in sorted(groups.items()):
        t90 = [g["t90_ratio"] for g in group if g["t90_ratio"] is not None]
        lines.append(f"| {ratio} | {label} | {fit} | {len(group)} | {sum(g['rms_y_com_L'] for g in group) / len(group):.2f} | "
                     f"{sum(g['rms_y_com_S'] for g in group) / len(group):.2f} | {sum(g['rms_U'] for g in group) / len(group):.2f} | "
                     f"{sorted(t90)[len(t90) // 2] if t90 else float('nan'):.2f} |")
    return "\n".join(lines)


def main() -> None:
    """Fit every kinematics on every file; print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="*", type=Path, help="reduced DEM fields files (with stresses)")
    parser.add_argument("--cells", type=int, default=50, help="continuum cells (default 50)")
    parser.add_argument("--target", choices=("f_L", "y_com", "both"), default=DEFAULT_TARGET,
                        help=f"calibration target (default {DEFAULT_TARGET}, the package's)")
    parser.add_argument("--dilation", action="store_true", help="also run the dem kinematics with dilation")
    parser.add_argument("--mixture", action="store_true", help="also the quasi-steady and transient flows of the measured mixture rheology")
    parser.add_argument("--figures", type=Path, help="folder for one kinematics figure per scene")
    parser.add_argument("--json", type=Path, help="write the rows to this JSON file")
    parser.add_argument("--from-json", type=Path, help="only print the tables of rows written by --json")
    parser.add_argument("--frames", type=int, help="use only the first FRAMES frames of each file")
    add_quick(parser, "the first 30 frames of the first scene of the first shipped campaign (data/v1), 20 cells")
    args = parser.parse_args()
    if args.quick:
        v1 = data.campaign_directory("v1")
        args.fields, args.cells, args.frames = [data.path(next(iter(data.available(v1))), v1)], 20, 30
    if not args.fields and not args.from_json:
        parser.error("give reduced DEM fields files (or --quick, or --from-json)")
    rows = json.loads(args.from_json.read_text()) if args.from_json else study(args.fields, args)
    if not args.from_json:
        print(f"\ntarget: {args.target}, cells: {args.cells}\n")
    print(table(rows))
    print()
    print(summary(rows))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
