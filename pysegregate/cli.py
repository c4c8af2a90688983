"""The ``pysegregate`` command line: one subcommand per pipeline stage.

Each stage module exposes ``register(subparsers)``, which adds its subcommand and sets
``func(args) -> int`` as the handler. The CLI only parses arguments and reports errors; the work
is done by the same functions the Python API exports.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from pysegregate.scene import SceneError

# Modules providing subcommands, in the order of the pipeline.
COMMAND_MODULES = (
    "pysegregate.commands",
    "pysegregate.dem.cli",
    "pysegregate.reduce.cli",
    "pysegregate.continuum.cli",
    "pysegregate.analysis.cli",
    "pysegregate.study.cli",
)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every stage's subcommand."""
    parser = argparse.ArgumentParser(
        prog="pysegregate",
        description="Size segregation in granular chute flows: DEM, reduction, continuum model.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input, 1 failure)."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    try:
        return args.func(args) or 0
    except SceneError as exc:
        print(f"pysegregate {args.command}: invalid input: {exc}", file=sys.stderr)
        return 2
    except (OSError, ValueError, RuntimeError) as exc:
        print(f"pysegregate {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
