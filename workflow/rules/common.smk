# Config validation and the scene table shared by every rule.

import os
import re

from snakemake.utils import validate

from snakemake.logging import logger

from pysegregate import data, load_scene
from pysegregate.dem.rundir import closed_early
from pysegregate.sweep import build_scenes, dem_runs, fields_sources, held_out_peers, scene_seeds, stage_settings


validate(config, "../../config/schema/config.schema.yaml")

# {scene id: scene}; ids are explicit strings, never numbers parsed back from paths.
SCENES = build_scenes(config)
SCENE_IDS = list(SCENES)

# {scene id: {DEM run folder: seed}}: `dem` (the scene's dem.seed) or one `dem_seed<k>` per seed.
DEM_RUNS = {sid: dem_runs(seeds) for sid, seeds in scene_seeds(config).items()}

# Scenes whose fields come from their own DEM runs, and scenes that take the shipped reference
# fields instead (a sweep block's `fields_from: data`; no DEM runs for them).
FIELDS_FROM = fields_sources(config)
DEM_IDS = [sid for sid in SCENE_IDS if FIELDS_FROM[sid] == "dem"]
DATA_IDS = [sid for sid in SCENE_IDS if FIELDS_FROM[sid] == "data"]

# Held-out prediction of a scene: parameters fitted jointly to the OTHER scenes of its size ratio
# (and tag).
# A scene alone at its size ratio has none (said once here, at the start of every run).
PEERS = held_out_peers(config)
HELDOUT_IDS = [sid for sid in SCENE_IDS if PEERS[sid]]
for _sid in sorted(set(SCENE_IDS) - set(HELDOUT_IDS)):
    _mixture = SCENES[_sid]["mixture"]
    _group = (f"size_ratio = {_mixture['size_ratio']:g}" if "size_ratio" in _mixture
              else f"its mixture ({', '.join(s['name'] for s in _mixture['species'])})")
    logger.warning(
        f"no held-out prediction for {_sid}: it is the only scene with {_group} (and its tag), so no other "
        "scene can calibrate the model for it"
    )


def id_pattern(ids):
    """A wildcard constraint matching exactly the scene ids `ids` (nothing when empty)."""
    return "|".join(map(re.escape, ids)) or "(?!)"


wildcard_constraints:
    scene=id_pattern(SCENE_IDS),
    seed="[0-9]+",


def stage_scene(scene, stage):
    """The part of a scene that `stage` reads (with its name and mixture, to be a valid scene)."""
    return {"name": scene, "mixture": SCENES[scene]["mixture"], **stage_settings(SCENES[scene], stage)}


def dem_priority(wildcards):
    """DEM runs start in the order of the sweep (the first scene has the highest priority)."""
    return len(SCENE_IDS) - SCENE_IDS.index(wildcards.scene)


def seed_scene(scene, seed):
    """The DEM part of `scene` (see stage_scene) with `dem.seed` set to `seed`."""
    settings = stage_scene(scene, "dem")
    settings["dem"] = {**settings.get("dem", {}), "seed": int(seed)}
    return settings


def dem_metadata(wildcards):
    """The metadata.json of every DEM run of `wildcards.scene` (one per seed)."""
    return [f"results/{wildcards.scene}/{run}/metadata.json" for run in DEM_RUNS[wildcards.scene]]


def warn_closed_early():
    """Say which DEM runs were closed before their scene's run_time (Snakemake takes them as done)."""
    for sid in DEM_IDS:
        finished = [f"results/{sid}/{run}" for run in DEM_RUNS[sid] if os.path.isfile(f"results/{sid}/{run}/metadata.json")]
        if not finished:
            continue  # (the scene is parsed only for runs that may have been closed)
        run_time = load_scene(stage_scene(sid, "dem")).dem.run_time  # the same for every seed
        for outdir in finished:
            closed = closed_early(outdir, run_time)
            if closed is not None:
                logger.warning(
                    f"{outdir} was closed at t = {closed:g} of the {run_time:g} sqrt(d/g) its scene asks for, so it "
                    f"counts as done; to continue it, add --forcerun {outdir}/metadata.json"
                )


warn_closed_early()


def reference_fields(wildcards):
    """The shipped reference fields of `wildcards.scene` (error naming the available ids)."""
    return str(data.path(wildcards.scene, config.get("data_dir")))


def finished_dem_ids():
    """The DEM scenes whose DEM runs have all finished (every metadata.json present)."""
    return [sid for sid in DEM_IDS if all(os.path.isfile(f"results/{sid}/{run}/metadata.json") for run in DEM_RUNS[sid])]


def peer_fields(wildcards):
    """The DEM fields of the scenes that calibrate the held-out prediction of `wildcards.scene`."""
    if not PEERS[wildcards.scene]:
        raise ValueError(f"{wildcards.scene} has no held-out prediction: no other scene shares its size ratio")
    return expand(rules.reduce.output.fields, scene=PEERS[wildcards.scene])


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
