"""Subcommands that belong to no single stage: ``validate``."""

from __future__ import annotations

import argparse

from pysegregate.scene import STAGES, dump_scene, load_scene


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``validate`` subcommand."""
    p = sub.add_parser("validate", help="check a scene file and print it with defaults filled in")
    p.add_argument("scene", help="scene YAML file")
    p.add_argument(
        "--stage", choices=STAGES, action="append", dest="stages",
        help="apply only this stage's cross-field checks (repeatable; default: every stage)",
    )
    p.set_defaults(func=_validate)


def _validate(args: argparse.Namespace) -> int:
    print(dump_scene(load_scene(args.scene, tuple(args.stages or STAGES))), end="")
    return 0
