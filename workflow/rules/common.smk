# Config validation and the scene table shared by every rule.

import os
import re

from snakemake.utils import validate

from pysegregate.sweep import build_scenes, stage_settings


validate(config, "../../config/schema/config.schema.yaml")

# {scene id: scene}; ids are explicit strings, never numbers parsed back from paths.
SCENES = build_scenes(config)
SCENE_IDS = list(SCENES)


wildcard_constraints:
    scene="|".join(map(re.escape, SCENE_IDS)),


def stage_scene(scene, stage):
    """The part of a scene that `stage` reads (with its name and mixture, to be a valid scene)."""
    return {"name": scene, "mixture": SCENES[scene]["mixture"], **stage_settings(SCENES[scene], stage)}


def cli_options(command):
    """The options of `pysegregate <command>` that the config's `analysis` section sets."""
    analysis = config["analysis"]
    window = analysis["window"]
    options = {"exclude-base": window["exclude_base"], "exclude-surface": window["exclude_surface"]}
    options.update({key.replace("_", "-"): value for key, value in analysis[command].items()})
    return " ".join(
        f"--{key} {' '.join(map(str, value)) if isinstance(value, list) else value}"
        for key, value in options.items()
        if value is not None
    )
