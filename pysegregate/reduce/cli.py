"""``pysegregate reduce DEM_DIR [DEM_DIR ...] -o fields.nc``: dumps to depth profiles."""

from __future__ import annotations

import argparse
import logging

from pysegregate.cli import positive_int
from pysegregate.io import check_output, read_yaml, write_netcdf


def _reduce_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Bin the dumps of DEM output directories along the wall-normal direction and write "
        "f_L, phi, u_x, stresses, centres of mass and the free surface over time as netCDF. "
        "Settings come from the scene's `reduce` section, overridden by --settings and the options."
    )
    p.add_argument("dem_dirs", nargs="+", metavar="DEM_DIR", help="DEM output directory (results/<scene-id>/dem/)")
    p.add_argument("-o", "--output", required=True, help="netCDF file to write")
    p.add_argument("--settings", help="YAML file with reduce settings (keys of config/schema/reduce.schema.yaml)")
    p.add_argument("--bin-width", type=float, help="bin width in d")
    p.add_argument("--time-window", type=float, help="averaging window in sqrt(d/g) (0: every frame)")
    p.add_argument("--lateral-columns", type=int, help="also the centres of mass in this many columns along x (0: none)")
    p.add_argument("--keep-good-frames", action="store_true", default=None,
                   help="on a truncated or corrupted dump, keep the frames read before the bad one")
    p.add_argument("-j", "--workers", type=positive_int, default=1, help="processes over which the frames are split (>= 1)")
    p.set_defaults(func=_reduce)


PARSERS = {"reduce": _reduce_arguments}


def _reduce(args: argparse.Namespace) -> int:
    from pysegregate.reduce.run import reduce_run

    check_output(args.output)
    if not args.verbose:
        logging.getLogger("MDAnalysis").setLevel(logging.WARNING)
    settings = dict(read_yaml(args.settings) or {}) if args.settings else {}
    options = {"bin_width": args.bin_width, "time_window": args.time_window, "lateral_columns": args.lateral_columns,
               "keep_good_frames": args.keep_good_frames}
    settings.update({key: value for key, value in options.items() if value is not None})
    ds = reduce_run(args.dem_dirs, settings, n_workers=args.workers)
    write_netcdf(ds, args.output, title="pysegregate DEM fields: depth profiles of a bidisperse chute flow over time",
                 source=f"LAMMPS {ds.attrs['lammps_version']}")
    print(f"wrote {args.output}: {ds.sizes['time']} times x {ds.sizes['y']} bins from {len(args.dem_dirs)} run(s)")
    return 0
