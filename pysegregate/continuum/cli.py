"""The ``pysegregate solve`` subcommand: scene file in, prediction netCDF out."""

from __future__ import annotations

import argparse
import logging

from pysegregate.continuum.solve import write_prediction
from pysegregate.scene import load_scene

log = logging.getLogger(__name__)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``solve`` subcommand."""
    p = sub.add_parser("solve", help="solve the continuum segregation model of a scene")
    p.add_argument("scene", help="scene YAML file")
    p.add_argument("-o", "--output", required=True, help="prediction netCDF file to write")
    p.set_defaults(func=_solve)


def _solve(args: argparse.Namespace) -> int:
    path = write_prediction(load_scene(args.scene, stages=("continuum",)), args.output)
    log.info("wrote %s", path)
    return 0
