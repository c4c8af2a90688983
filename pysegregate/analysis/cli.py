"""Subcommands ``calibrate``, ``compare`` and ``plot``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pysegregate.analysis import calibration as cal
from pysegregate.analysis import plots
from pysegregate.analysis.metrics import compare
from pysegregate.analysis.fields import Window, check_pair
from pysegregate.cli import UsageError
from pysegregate.io import check_output, read_netcdf, write_json, write_yaml


def _calibrate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("fields", nargs="+", help="reduced DEM fields netCDF file(s); several give a joint fit")
    p.add_argument("--scene", help="scene YAML whose model sections (closures, start values) are used; "
                   "default: the first fields file's scene")
    p.add_argument("-o", "--output", required=True, help="output YAML (parameters: ... to merge into a scene, fit: ...)")
    p.add_argument("--target", choices=cal.TARGETS, default=cal.DEFAULT_TARGET,
                   help="fit the bulk f_L(y, t), the centres of mass y_com(t), or both (default "
                   f"{cal.DEFAULT_TARGET}: it predicted held-out DEM scenes best, docs/calibration.md)")
    p.add_argument("--free", nargs="+", metavar="SECTION.KEY",
                   help="fit only these parameters (default: all that the closures use)")
    p.add_argument("--rheology", choices=("dem", "scene"), default="dem",
                   help="take the inertial number from the DEM fields when they have it (default), or keep the scene's")
    p.add_argument("--bootstrap", type=_count, default=0, metavar="N", help="number of bootstrap refits (default 0)")
    p.add_argument("--bootstrap-by", choices=("auto", "seeds", "time"), default="auto",
                   help="resample replicate files (seeds) or blocks of output times (default: auto)")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap draws")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--per-size-ratio", action="store_true", help="one joint fit per size ratio")
    mode.add_argument("--leave-one-out", action="store_true",
                      help="fit on all files but one and predict it, for each file in turn")
    _window_arguments(p)
    p.set_defaults(func=_calibrate)


def _compare_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("fields", help="reduced DEM fields netCDF file")
    p.add_argument("prediction", help="continuum prediction netCDF file")
    p.add_argument("-o", "--output", required=True, help="output JSON file")
    p.add_argument("--steady-fraction", type=_fraction, default=0.1,
                   help="steady value = mean over this last fraction of the time range (default 0.1)")
    p.add_argument("--level", type=_fraction, default=0.9, help="fraction of the final segregation for t90 (default 0.9)")
    p.add_argument("--force", action="store_true",
                   help="compare even when the files describe different scenes (mixture, start or height)")
    _window_arguments(p)
    p.set_defaults(func=_compare)


def _plot_arguments(p: argparse.ArgumentParser) -> None:
    kinds = p.add_subparsers(dest="kind", required=True, metavar="KIND")
    for kind, text in (("profiles", "f_L(y) at several times (Fig. 1a)"), ("com", "y_com(t) of both species (Fig. 1b)"),
                       ("kinematics", "U(t) and u_x, shear rate, I, phi profiles")):
        q = kinds.add_parser(kind, help=text)
        q.add_argument("fields", help="DEM fields netCDF file")
        q.add_argument("predictions", nargs="*", help="prediction netCDF file(s), drawn as lines")
        q.add_argument("--label", nargs="+", help="one legend label per prediction (default: file stem)")
        q.add_argument("-o", "--output", required=True, help="output stem: writes STEM.png and STEM.pdf")
        if kind in ("profiles", "kinematics"):
            q.add_argument("--times", nargs="+", type=float, help="times to show (default: 5 evenly spaced)")
        q.add_argument("--force", action="store_true",
                       help="draw predictions of another scene (mixture, start or height) than the DEM fields")
        q.set_defaults(func=_plot)
    q = kinds.add_parser("summary", help="one metric per size ratio and configuration over scenes")
    q.add_argument("metrics", nargs="+", help="metrics JSON files written by `pysegregate compare`")
    q.add_argument("--metric", default="rms_y_com_L", help="dotted metric key (default rms_y_com_L; e.g. t90.ratio)")
    q.add_argument("-o", "--output", required=True, help="output stem: writes STEM.png and STEM.pdf")
    q.set_defaults(func=_plot)


PARSERS = {"calibrate": _calibrate_arguments, "compare": _compare_arguments, "plot": _plot_arguments}


def _count(text: str) -> int:
    """argparse type: an integer >= 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def _fraction(text: str) -> float:
    """argparse type: a number in (0, 1]."""
    value = float(text)
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text}")
    return value


def _window_arguments(p: argparse.ArgumentParser) -> None:
    d = Window()
    p.add_argument("--exclude-base", type=float, default=d.exclude_base,
                   help=f"leave out bins within this height of the base, in d (default {d.exclude_base})")
    p.add_argument("--exclude-surface", type=float, default=d.exclude_surface,
                   help=f"leave out bins within this depth of the free surface, in d (default {d.exclude_surface})")
    p.add_argument("--t-min", type=float, help="first time used, sqrt(d/g) (default: first output)")
    p.add_argument("--t-max", type=float, help="last time used, sqrt(d/g) (default: last output)")
    p.add_argument("--min-phi-fraction", type=float,
                   help="also leave out bins whose median solids fraction is below this fraction of the largest")


def _window(args: argparse.Namespace) -> Window:
    return Window(args.exclude_base, args.exclude_surface, args.t_min, args.t_max, args.min_phi_fraction)


def _calibrate(args: argparse.Namespace) -> int:
    check_output(args.output)
    kwargs = dict(scene=args.scene, target=args.target, window=_window(args), free=args.free,
                  rheology_from_dem=args.rheology == "dem")
    if args.leave_one_out:
        out = {"leave_one_out": cal.leave_one_out(args.fields, **kwargs)}
    else:
        kwargs.update(bootstrap=args.bootstrap, bootstrap_by=args.bootstrap_by, seed=args.seed)
        if args.per_size_ratio:
            out = cal.calibrate_by_size_ratio(args.fields, **kwargs)
        else:
            out = cal.calibrate(args.fields, **kwargs).to_dict()
        for group in out.get("groups", [out]):
            fit = group["fit"]
            where = f"size_ratio {group['size_ratio']}: " if "size_ratio" in group else ""
            print(where + ", ".join(f"{n} = {fit['values'][n]:.4g} +- {fit['standard_errors'][n]:.2g}" for n in fit["free"])
                  + f" ({fit['n_forward_solves']} forward solves, {fit['wall_time_s']:.1f} s)")
    write_yaml(out, args.output)
    print(f"wrote {args.output}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    check_output(args.output)
    metrics = compare(read_netcdf(args.fields), read_netcdf(args.prediction), _window(args),
                      steady_fraction=args.steady_fraction, level=args.level, force=args.force)
    metrics["files"] = {"fields": args.fields, "prediction": args.prediction}
    write_json(metrics, args.output)
    print(f"wrote {args.output}")
    return 0


def _read_metrics(path: str) -> dict:
    """Read a metrics file of ``pysegregate compare``; errors name the file."""
    what = "a metrics JSON file written by `pysegregate compare`"
    try:
        metrics = json.loads(Path(path).read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} is not {what}: {exc}") from None
    scene = metrics.get("scene") if isinstance(metrics, dict) else None
    if not isinstance(scene, dict) or not ({"size_ratio", "species"} & set(scene)):
        raise ValueError(f"{path} is not {what}: it has no scene.size_ratio or scene.species")
    return metrics


def _plot(args: argparse.Namespace) -> int:
    check_output(f"{args.output}.png")
    if args.kind == "summary":
        fig = plots.summary_figure([_read_metrics(p) for p in args.metrics], args.metric)
    else:
        labels = args.label or [Path(p).stem for p in args.predictions]
        if len(labels) != len(args.predictions):
            raise UsageError(f"--label: {len(labels)} labels for {len(args.predictions)} predictions")
        models = {label: read_netcdf(p) for label, p in zip(labels, args.predictions)}
        dem = read_netcdf(args.fields)
        if not args.force:
            for label, path in zip(labels, args.predictions):
                check_pair(dem, models[label], f"the prediction {path}")
        if args.kind == "profiles":
            fig = plots.profile_figure(dem, models, times=args.times)
        elif args.kind == "kinematics":
            fig = plots.kinematics_figure(dem, models, times=args.times)
        else:
            fig = plots.com_figure(dem, models)
    for path in plots.save_figure(fig, args.output):
        print(f"wrote {path}")
    return 0
