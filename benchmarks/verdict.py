"""The paper's verdict on the reference DEM data, one protocol: held-out predictions against the seed noise.

Every scene (default: the untagged scenes of the shipped reference data, ``pysegregate.data``) is
predicted by a model calibrated jointly on the OTHER scenes of its group (``calibrate`` on y_com
by default; I0 matched to the DEM's inertial number), for each kinematics. A group is a size ratio
for the paper's mixtures (two sizes of equal density), and the species' diameters and densities
for any other mixture (``--campaign mixtures``: the starts of one mixture predict each other).

* ``quasi_steady``: the paper's model, the steady mu(I) flow at every instant;
* ``transient``: the 1-D momentum balance from rest, coupled both ways;
* ``dem``: an ORACLE, not a prediction: the closures are fitted under the DEM's own measured
  kinematics of each training scene, and the predicted scene is driven by its own measured
  kinematics; it tells whether the flow explains the misfit (the paper's claim);

and by the ``literature`` row: no fit at all, the paper's structure (particle force with k = r,
shear-rate diffusion) with constants from the literature, since the paper's own values could not
be read: alpha0(r) of Jing et al. (2021, the package's size-ratio form), c = 3 (Stokes), b = 0.042
(Utter & Behringer 2004); only I0 is matched to the DEM's inertial number, as in every fit.

Each prediction is compared with the DEM (``pysegregate.analysis.compare``) on the species that
ends on top (the large grains of the paper's mixtures): the RMS over time of its y_com. Beside it:
the DEM's steady separation Delta = y_com(top) - y_com(bottom), the species ending highest and
lowest (means of the last 10 %; y_com_L - y_com_S for two sizes), and its noise floor, the
seed-to-seed RMS of the top species' y_com (sigma_seed: the RMS over time of the standard
deviation across seeds, sem sqrt(n)). A scene FAILS when its held-out RMS exceeds both
``FAIL_FRACTION`` (10 %) of Delta and ``NOISE_MULTIPLE`` (3) sigma_seed: a miss larger than the
criterion of the paper's figures and than the DEM's own run-to-run scatter.

With ``--own-fit`` each scene is also fitted to itself (target "<target> (own fit)"): the best
the model can do on it, beside what it predicts.

Outputs in ``--output``: ``verdict.csv`` (every row; per species ``rms_y_com_<name>`` and ``steady_error_<name>``,
and the species missed most, ``worst``), ``verdict.md`` (the table), and with
``--figures`` one y_com figure per scene (DEM seed band, the predictions of each kinematics).

    python benchmarks/verdict.py -o verdict/                        # the shipped reference data
    python benchmarks/verdict.py --campaign v1 -o verdict-v1/       # the first campaign (data/v1)
    python benchmarks/verdict.py --campaign mixtures -o verdict-mixtures/   # N species (data/mixtures)
    python benchmarks/verdict.py results/*/fields.nc -o verdict/    # other fields files
    python benchmarks/verdict.py --closures particle_force linear_shear asymmetric --targets y_com f_L -o out/
    python benchmarks/verdict.py data/r2_fL0.5_{lnb,snb,mixed}_th25.nc data/r2_fL0.5_lnb_th25_paper-box.nc \
        --predict r2_fL0.5_lnb_th25_paper-box -o box/     # fitted on the three others
    python benchmarks/verdict.py data/r1.5_fL0.5_lnb_th25.nc data/v1/r1.5_fL0.5_{snb,mixed}_th25.nc --until 2000 \
        --predict r1.5_fL0.5_lnb_th25 -o r15/    # the current LNB runs judged over the v1 runs' 2000
    python benchmarks/verdict.py --quick -o /tmp/verdict            # seconds
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import time
from pathlib import Path

import numpy as np
from _common import add_quick

from pysegregate import data, load_scene, solve
from pysegregate.analysis import Window, calibrate, com_figure, compare, model_scene, save_figure
from pysegregate.analysis.calibration import IdentifiabilityError, dem_inertial_number, oracle_kinematics
from pysegregate.analysis.calibration.problem import rheology_matching
from pysegregate.analysis.fields import com_seed_spread, dataset_scene, with_species
from pysegregate.io import atomic_path, read_netcdf, write_netcdf

KINEMATICS = ("quasi_steady", "transient", "dem")
CLOSURES = {"particle_force": {"model": "particle_force"}, "linear_shear": {"model": "linear_shear"},
            "asymmetric": {"model": "asymmetric"}}
LITERATURE = {"segregation": {"model": "particle_force", "alpha0": None, "c": 3.0, "k": None},
              "diffusion": {"model": "shear_rate", "b": 0.042}, "momentum": {"model": "quasi_steady"}}
FAIL_FRACTION = 0.10
NOISE_MULTIPLE = 3.0


def reference_files(args) -> dict[str, Path]:
    """Scene name -> fields file: the files given, else the shipped reference data (untagged only)."""
    if args.fields:
        return {p.parent.name if p.name == "fields.nc" else p.stem: p for p in args.fields}
    folder = args.data_dir or data.campaign_directory(args.campaign)
    files = {sid: data.path(sid, folder) for sid in data.available(folder)}
    return {sid: path for sid, path in files.items() if tag(sid, read_netcdf(path)) is None or args.tags}


def tag(name: str, fields) -> str | None:
    """The tag of a scene id, what follows its angle (``r2_fL0.5_lnb_th25_ramp`` -> ``ramp``); None if untagged."""
    return name.partition(f"_th{dataset_scene(fields).flow.angle_deg:g}")[2][1:] or None


def group(fields) -> str:
    """What a scene shares with the scenes that predict it: the size ratio of two sizes of equal
    density (``2``), else the species' diameters and densities (``1 : 2, density 1 : 3``)."""
    mixture = dataset_scene(fields).mixture
    if mixture.is_binary:
        return f"{mixture.size_ratio:g}"
    return (" : ".join(f"{d:g}" for d in mixture.diameters) + ", density "
            + " : ".join(f"{rho:g}" for rho in mixture.densities))


def steady_ends(fields) -> tuple[str, str, float]:
    """The species ending highest and lowest (mean y_com over the last 10 % of the run) and the
    separation Delta between them, in d."""
    ds = with_species(fields)
    t = ds["time"].values
    steady = ds["y_com"].values[t >= t[-1] - 0.1 * (t[-1] - t[0])].mean(axis=0)
    names = [str(n) for n in ds["species"].values]
    top, bottom = int(np.argmax(steady)), int(np.argmin(steady))
    return names[top], names[bottom], float(steady[top] - steady[bottom])


def seed_noise(fields, species: str) -> float:
    """sigma_seed of a species' y_com: RMS over time of its standard deviation across seeds (NaN for one seed)."""
    spread = com_seed_spread(fields, species)
    return math.nan if spread is None else float(np.sqrt(np.nanmean(spread ** 2)))


def template(closure: str, kinematics: str, cells: int) -> dict:
    """The model choice of a fit (the dict form of its model sections)."""
    momentum = {"model": "quasi_steady" if kinematics == "dem" else kinematics}
    return {"segregation": CLOSURES[closure], "diffusion": {"model": "shear_rate"}, "momentum": momentum,
            "continuum": {"cells": cells}}


def held_out(files: dict, name: str, peers: list[str], closure: str, kinematics: str, target: str,
             cells: int) -> tuple[dict, object]:
    """Fit on ``peers``, predict ``name``: the metrics row and the prediction (``peers`` = [name]: the own fit)."""
    fields = read_netcdf(files[name])
    oracle = kinematics == "dem"
    fit = calibrate([files[p] for p in peers], template(closure, kinematics, cells), target=target, oracle=oracle)
    scene = model_scene(fields, fit.template, oracle_kinematics(files[name]) if oracle else None)
    prediction = solve(scene)
    params = {f"fit_{n.split('.')[1]}": float(v) for n, v in zip(fit.names, fit.values)}
    return {**params, **judged(fields, prediction)}, prediction


def literature(files: dict, name: str, cells: int) -> tuple[dict, object]:
    """The prediction with the literature constants, no fit (I0 matched to the DEM's inertial number)."""
    fields = read_netcdf(files[name])
    chosen = load_scene({**dataset_scene(fields).to_dict(), **LITERATURE, "continuum": {"cells": cells}})
    angle = chosen.flow.angle_deg
    inertial, _ = dem_inertial_number(fields, Window(), angle)
    prediction = solve(model_scene(fields, chosen.replace(rheology=rheology_matching(chosen.rheology, [angle], [inertial]))))
    return judged(fields, prediction), prediction


def judged(fields, prediction) -> dict:
    """RMS of the top species' y_com, the t90 ratio of the separation, the verdict against the separation
    and the noise; the species worst predicted and its RMS; per species the RMS of y_com and the error of
    its steady value (model - DEM); the RMS of every species' f in the bulk."""
    m = compare(fields, prediction, Window())
    top, _, delta = steady_ends(fields)
    noise, rms = seed_noise(fields, top), m["rms_y_com"][top]
    fails = rms > FAIL_FRACTION * delta and not rms <= NOISE_MULTIPLE * noise
    worst = max(m["rms_y_com"], key=m["rms_y_com"].get)
    return {"rms_y_com": rms, "rms_over_separation": rms / delta, "rms_over_noise": rms / noise,
            "t90_ratio": m["t90"]["ratio"], "worst": worst, "rms_y_com_worst": m["rms_y_com"][worst],
            **{f"rms_y_com_{name}": value for name, value in m["rms_y_com"].items()},
            **{f"steady_error_{name}": value["difference"] for name, value in m["steady_y_com"].items()},
            "rms_f": m["rms_f_bulk_overall"], "fails": bool(fails)}


def rows_of(files: dict, args) -> tuple[list[dict], dict]:
    """Every scene x closure x kinematics x target, and the literature row; and the predictions."""
    meta = {name: read_netcdf(path) for name, path in files.items()}
    groups = {name: group(ds) for name, ds in meta.items()}
    rows, predictions = [], {}
    for name, fields in meta.items():
        if args.predict and name not in args.predict:
            continue
        peers = [p for p in files if p != name and groups[p] == groups[name] and p not in args.predict]
        top, bottom, delta = steady_ends(fields)
        base = {"scene": name, "group": groups[name], "top": top, "bottom": bottom, "separation": delta,
                "seed_noise": seed_noise(fields, top), "n_seeds": int(fields.attrs.get("n_seeds", 1))}
        fits = ([(peers, "")] if peers else []) + ([([name], " (own fit)")] if args.own_fit else [])
        cases = [(c, k, t) for c in args.closures for k in args.kinematics for t in args.targets]
        for (fitted_on, label), (closure, kinematics, target) in itertools.product(fits, cases):
            clock = time.perf_counter()
            try:
                row, prediction = held_out(files, name, fitted_on, closure, kinematics, target, args.cells)
                if not label:
                    predictions.setdefault(name, {})[f"{kinematics}{' (oracle)' * (kinematics == 'dem')}"] = prediction
            except (IdentifiabilityError, RuntimeError, ValueError) as err:
                row = {"error": str(err).splitlines()[0][:200]}
            rows.append({**base, "closure": closure, "kinematics": kinematics, "target": target + label,
                         "fitted_on": " ".join(fitted_on), **row, "seconds": round(time.perf_counter() - clock, 1)})
            print(_line(rows[-1]), flush=True)
        if args.literature:
            row, prediction = literature(files, name, args.cells)
            predictions.setdefault(name, {})["literature"] = prediction
            rows.append({**base, "closure": "particle_force", "kinematics": "quasi_steady", "target": "none (literature)",
                         **row})
            print(_line(rows[-1]), flush=True)
    return rows, {"meta": meta, "predictions": predictions}


def until(files: dict, t_end: float, folder: Path) -> dict[str, Path]:
    """The files cut at ``t_end`` (written to ``folder``), so that runs of different lengths are judged alike."""
    folder.mkdir(parents=True, exist_ok=True)
    cut = {}
    for name, path in files.items():
        ds = read_netcdf(path)
        if float(ds["time"][-1]) < t_end:
            raise SystemExit(f"--until {t_end:g}: {name} ends at t = {float(ds['time'][-1]):g}")
        cut[name] = write_netcdf(ds.sel(time=slice(None, t_end)), folder / f"{name}.nc")
    return cut


def _line(row: dict) -> str:
    keys = ("scene", "closure", "kinematics", "target", "rms_y_com", "separation", "seed_noise", "t90_ratio", "fails",
            "error")
    return " | ".join(f"{row[k]:.3g}" if isinstance(row.get(k), float) else str(row.get(k, "-")) for k in keys)


def markdown(rows: list[dict]) -> str:
    """One line per scene: Delta, sigma_seed, and the held-out RMS of the top species' y_com per kinematics
    (target y_com, particle force first), failures in bold; then the count of failures per group and kinematics."""
    columns = list(dict.fromkeys((r["closure"], r["kinematics"], r["target"]) for r in rows))
    head = " | ".join(f"{k}{' (oracle)' if k == 'dem' else ''}, {c}, {t}" for c, k, t in columns)
    lines = [f"| scene | Delta (d) | sigma_seed (d) | {head} |", "|---|---|---|" + "---|" * len(columns)]
    by_scene: dict[str, dict] = {}
    for r in rows:
        by_scene.setdefault(r["scene"], {})[(r["closure"], r["kinematics"], r["target"])] = r
    for scene, cells in by_scene.items():
        first = next(iter(cells.values()))
        values = []
        for key in columns:
            r = cells.get(key)
            if r is None or "rms_y_com" not in r:
                values.append("-" if r is None else "error")
                continue
            text = f"{r['rms_y_com']:.2f} ({r['t90_ratio']:.2f})" if r["t90_ratio"] else f"{r['rms_y_com']:.2f}"
            values.append(f"**{text}**" if r["fails"] else text)
        lines.append(f"| {scene} | {first['separation']:.2f} | {first['seed_noise']:.3f} | " + " | ".join(values) + " |")
    lines += ["", "| group | " + " | ".join(f"{k}, {c}, {t}" for c, k, t in columns) + " |",
              "|---|" + "---|" * len(columns)]
    for name in sorted({row["group"] for row in rows}):
        counts = []
        for key in columns:
            judged_rows = [row for row in rows if row["group"] == name and "fails" in row
                           and (row["closure"], row["kinematics"], row["target"]) == key]
            counts.append(f"{sum(r['fails'] for r in judged_rows)} of {len(judged_rows)} fail" if judged_rows else "-")
        lines.append(f"| {name} | " + " | ".join(counts) + " |")
    return "\n".join(lines) + "\n"


def _write_csv(rows: list[dict], path: Path) -> None:
    keys = list(dict.fromkeys(k for row in rows for k in row))
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)


def main() -> None:
    """Run the protocol, write the table and the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="*", type=Path, help="reduced fields files (default: the shipped reference data)")
    parser.add_argument("--data-dir", type=Path, help="folder of reference files instead of the shipped data/")
    parser.add_argument("--campaign", choices=data.CAMPAIGNS, help="an earlier shipped campaign instead of the current one")
    parser.add_argument("--tags", action="store_true", help="include the tagged variants of the reference data")
    parser.add_argument("--kinematics", nargs="+", choices=KINEMATICS, default=list(KINEMATICS))
    parser.add_argument("--closures", nargs="+", choices=CLOSURES, default=["particle_force"])
    parser.add_argument("--targets", nargs="+", choices=("y_com", "f_L", "both"), default=["y_com"])
    parser.add_argument("--predict", nargs="+", default=[], metavar="SCENE",
                        help="predict only these scenes (names as in the table), each from the files of its group that are not predicted")
    parser.add_argument("--own-fit", action="store_true",
                        help="also fit each scene to itself: how well the model can fit it, not a prediction")
    parser.add_argument("--no-literature", dest="literature", action="store_false", help="leave out the literature row")
    parser.add_argument("--until", type=float, metavar="T",
                        help="judge every scene over t <= T only (the cut files go to OUTPUT/until-T)")
    parser.add_argument("--cells", type=int, default=50, help="continuum cells (50: y_com error ~0.01 d)")
    parser.add_argument("--figures", action="store_true", help="one y_com figure per scene in OUTPUT/figures")
    parser.add_argument("-o", "--output", type=Path, required=True, help="folder for verdict.csv and verdict.md")
    add_quick(parser, "the first two scenes of one group of the first campaign (v1), quasi_steady, 20 cells")
    args = parser.parse_args()
    if args.quick:
        args.campaign = "v1"
    files = reference_files(args)
    if args.quick:
        first = group(read_netcdf(files[next(iter(files))]))
        same = [n for n in files if group(read_netcdf(files[n])) == first][:2]
        files, args.kinematics, args.cells, args.literature = {n: files[n] for n in same}, ["quasi_steady"], 20, False
    if not files:
        raise SystemExit("no fields: no reference data shipped and no files given")
    if unknown := sorted(set(args.predict) - set(files)):
        raise SystemExit(f"--predict: no fields for {', '.join(unknown)} (scenes: {', '.join(files)})")
    args.output.mkdir(parents=True, exist_ok=True)
    if args.until is not None:
        files = until(files, args.until, args.output / f"until-{args.until:g}")
    rows, out = rows_of(files, args)
    _write_csv(rows, args.output / "verdict.csv")
    text = markdown(rows)
    with atomic_path(args.output / "verdict.md") as tmp:
        tmp.write_text(text)
    print("\n" + text)
    if args.figures:
        folder = args.output / "figures"
        folder.mkdir(exist_ok=True)
        for name, models in out["predictions"].items():
            save_figure(com_figure(out["meta"][name], models), folder / f"{name}_com")


if __name__ == "__main__":
    main()
