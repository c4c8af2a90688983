"""``pysegregate reduce DEM_DIR [DEM_DIR ...] -o fields.nc``: dumps to depth profiles."""

from __future__ import annotations

import argparse
import logging

from pysegregate.io import read_yaml, write_netcdf
from pysegregate.reduce.run import reduce_run


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reduce`` subcommand."""
    p = sub.add_parser(
        "reduce",
        help="reduce DEM dumps to depth profiles (fields.nc); several DEM dirs are averaged as seeds",
        description="Bin the dumps of DEM output directories along the wall-normal direction and write "
                    "f_L, phi, u_x, stresses, centres of mass and the free surface over time as netCDF. "
                    "Settings come from the scene's `reduce` section, overridden by --settings and the options.",
    )
    p.add_argument("dem_dirs", nargs="+", metavar="DEM_DIR", help="DEM output directory (results/<scene-id>/dem/)")
    p.add_argument("-o", "--output", required=True, help="netCDF file to write")
    p.add_argument("--settings", help="YAML file with reduce settings (keys of config/schema/reduce.schema.yaml)")
    p.add_argument("--bin-width", type=float, help="bin width in d")
    p.add_argument("--time-window", type=float, help="averaging window in sqrt(d/g) (0: every frame)")
    p.add_argument("--keep-good-frames", action="store_true", default=None,
                   help="on a truncated or corrupted dump, keep the frames read before the bad one")
    p.add_argument("-j", "--workers", type=int, default=1, help="processes over which the frames are split")
    p.set_defaults(func=_reduce)


def _reduce(args: argparse.Namespace) -> int:
    if not getattr(args, "verbose", False):
        logging.getLogger("MDAnalysis").setLevel(logging.WARNING)
    settings = dict(read_yaml(args.settings) or {}) if args.settings else {}
    options = {"bin_width": args.bin_width, "time_window": args.time_window, "keep_good_frames": args.keep_good_frames}
    settings.update({key: value for key, value in options.items() if value is not None})
    ds = reduce_run(args.dem_dirs, settings, n_workers=args.workers)
    write_netcdf(ds, args.output)
    print(f"wrote {args.output}: {ds.sizes['time']} times x {ds.sizes['y']} bins from {len(args.dem_dirs)} run(s)")
    return 0
