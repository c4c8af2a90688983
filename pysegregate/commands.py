"""Subcommands that belong to no single stage: ``validate``."""

from __future__ import annotations

import argparse

from pysegregate.scene import STAGES, dump_scene, load_scene


def _validate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene YAML file")
    p.add_argument(
        "--stage", choices=STAGES, action="append", dest="stages",
        help="apply only this stage's cross-field checks (repeatable; default: every stage)",
    )
    p.add_argument("--show", action="store_true", help="print the scene with every default filled in (YAML)")
    p.set_defaults(func=_validate)


PARSERS = {"validate": _validate_arguments}


def _validate(args: argparse.Namespace) -> int:
    stages = tuple(args.stages or STAGES)
    scene = load_scene(args.scene, stages)
    if args.show:
        print(dump_scene(scene), end="")
    else:
        mixture = scene.mixture
        if mixture.is_binary:
            what = f"size ratio {mixture.size_ratio}, large fraction {mixture.f_large}"
        else:
            what = "species " + ", ".join(f"{s.name} (d {s.diameter:g}, density {s.density:g}, fraction {s.fraction:.4g})"
                                          for s in mixture.species)
        print(f"{args.scene}: valid scene ({what}, initial {mixture.start}); "
              f"checked for: {', '.join(stages) or 'no stage'}")
    return 0
