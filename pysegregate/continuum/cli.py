"""The ``pysegregate solve`` subcommand: scene file in, prediction netCDF out."""

from __future__ import annotations

import argparse
import logging

from pysegregate.io import check_output
from pysegregate.scene import load_scene


def _solve_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene YAML file")
    p.add_argument("-o", "--output", required=True, help="prediction netCDF file to write")
    p.set_defaults(func=_solve)


PARSERS = {"solve": _solve_arguments}

log = logging.getLogger(__name__)


def _solve(args: argparse.Namespace) -> int:
    from pysegregate.continuum.solve import write_prediction

    check_output(args.output)
    scene = load_scene(args.scene, stages=("continuum",))
    log.info("solving %s: %d cells, t_end = %g", args.scene, scene.continuum.cells, scene.continuum.t_end)
    path = write_prediction(scene, args.output)
    print(f"wrote {path}")
    return 0
