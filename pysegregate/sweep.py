"""Sweeps: from a workflow config to one scene per point of the sweep.

The workflow config (``config/config.yaml``, schema ``config/schema/config.schema.yaml``) lists
blocks of size ratios x initial configurations x compositions x angles (binary mixtures), or of
named mixtures x initial configurations x angles (any species), plus the scene sections every
scene shares. Each point becomes a scene with an explicit string id such as
``r1.25_fL0.5_lnb_th25`` or ``ternary_large-medium-small_th25``; the Snakefile uses these ids as its only wildcard, so no float is ever
parsed back from a file name. A block may list DEM ``seeds``: each scene of the block then gets one
DEM run per seed (:func:`dem_runs`), and the reduction averages them; with ``fields_from: data``
its scenes take the shipped reference fields instead of running the DEM (:func:`fields_sources`). A
block's ``tag`` marks a variant of the same sweep points (another start or base, say): it is
appended to the ids, and held-out fits stay within one tag.
"""

from __future__ import annotations

import itertools
from typing import Mapping

from pysegregate.scene import SceneError, merge, parse_scene

__all__ = [
    "scene_id",
    "start_label",
    "build_scenes",
    "scene_seeds",
    "fields_sources",
    "dem_runs",
    "stage_settings",
    "held_out_peers",
    "STAGE_SECTIONS",
]

# The scene sections each stage reads beyond name and mixture (the workflow writes them to the
# stage's own scene file, so that a change elsewhere does not rerun the stage).
STAGE_SECTIONS = {
    "dem": ("mixture", "flow", "dem"),
    "reduce": ("reduce",),
}


def scene_id(size_ratio: float, f_large: float, initial: str, angle_deg: float, tag: str | None = None) -> str:
    """Return the id of one sweep point, e.g. ``r2_fL0.5_lnb_th25`` (``r2_fL0.5_lnb_th25_ramp``
    with the block's ``tag`` ``ramp``).

    Numbers are written with up to six significant digits (``format(x, "g")``).
    """
    return f"r{size_ratio:g}_fL{f_large:g}_{initial}_th{angle_deg:g}" + (f"_{tag}" if tag else "")


def start_label(initial) -> str:
    """The id part of a start: ``lnb``, ``snb``, ``mixed``, or the layer names joined by ``-``."""
    return initial if isinstance(initial, str) else "-".join(initial)


def _points(sweep: list[Mapping]):
    """Yield ``scene id, point, block`` for every point of every block.

    A point is ``(size_ratio, f_large, initial, angle)`` in a block of binary mixtures and
    ``(mixture, initial, angle)`` (``mixture`` the block's entry: a name and its species) in a
    block of ``mixtures``.
    """
    for block in sweep:
        tag = f"_{block['tag']}" if block.get("tag") else ""
        if "mixtures" in block:
            for point in itertools.product(block["mixtures"], block["initial"], block["angles_deg"]):
                mixture, initial, angle = point
                yield f"{mixture['name']}_{start_label(initial)}_th{angle:g}{tag}", point, block
            continue
        for point in itertools.product(
            block["size_ratios"], block["f_large"], block["initial"], block["angles_deg"]
        ):
            yield scene_id(*point, block.get("tag")), point, block


def _mixture(point: tuple) -> tuple[dict, float]:
    """The ``mixture`` section and the angle of a sweep point."""
    if len(point) == 3:
        mixture, initial, angle = point
        return {"species": [dict(s) for s in mixture["species"]], "initial": initial}, angle
    size_ratio, f_large, initial, angle = point
    return {"size_ratio": size_ratio, "f_large": f_large, "initial": initial}, angle


def _group(point: tuple) -> object:
    """What a point shares with its held-out peers: its size ratio, or its mixture's name."""
    return point[0]["name"] if len(point) == 3 else float(point[0])


def _block_settings(block: Mapping) -> tuple:
    """What a block sets beyond its points: DEM seeds, scene sections, source of the fields."""
    seeds = tuple(block["seeds"]) if block.get("seeds") else None
    return seeds, dict(block.get("scene", {})), block.get("fields_from", "dem")


def build_scenes(config: Mapping) -> dict[str, dict]:
    """Return ``{scene id: scene}`` for every point of the config's sweep, in sweep order.

    Each scene is the config's shared ``scene`` sections, with the block's own ``scene`` sections
    merged over them key by key, plus ``name``, ``mixture`` and ``flow.angle_deg`` from the sweep
    point, and ``dem.seed`` when the block lists a single seed. Every scene is validated (every
    stage's checks); the scenes returned are the dict form as written in the config (no defaults
    filled), so that the scene files read like the config that made them.

    Parameters
    ----------
    config : mapping
        The workflow config, already checked against ``config.schema.yaml``.

    Raises
    ------
    SceneError
        If a scene is invalid (the message names the scene, the config key and the allowed range)
        or two different sweep points would share an id.
    """
    scenes: dict[str, dict] = {}
    points: dict[str, tuple] = {}
    for sid, point, block in _points(config["sweep"]):
        mixture, angle = _mixture(point)
        seeds, overrides, _ = settings = _block_settings(block)
        if sid in points:
            if points[sid] != (point, settings):
                raise SceneError(
                    f"'sweep': points {points[sid][0]} and {point} both give scene id {sid!r} with "
                    "different values, seeds, scene sections or fields_from; values must differ in "
                    "their first six significant digits, and a scene listed twice must be listed alike"
                )
            continue
        scene = {
            "name": sid,
            "mixture": mixture,
            **merge(config.get("scene", {}), overrides),
        }
        scene["flow"] = {"angle_deg": angle, **scene.get("flow", {})}
        if seeds is not None and len(seeds) == 1:
            scene["dem"] = {**scene.get("dem", {}), "seed": seeds[0]}
        try:
            parse_scene(scene, stages=("continuum", "dem"))
        except SceneError as exc:
            raise SceneError(f"config 'scene' section, in scene {sid}: {exc}") from None
        points[sid] = (point, settings)
        scenes[sid] = scene
    return scenes


def scene_seeds(config: Mapping) -> dict[str, tuple[int, ...] | None]:
    """Return ``{scene id: DEM seeds of its block}``, ``None`` where the block lists no ``seeds``.

    Call after :func:`build_scenes`, which checks that a scene listed twice is listed alike.
    """
    return {sid: _block_settings(block)[0] for sid, _, block in _points(config["sweep"])}


def fields_sources(config: Mapping) -> dict[str, str]:
    """Return ``{scene id: where its fields come from}``: ``dem`` (run and reduce the DEM) or
    ``data`` (the shipped reference fields, :mod:`pysegregate.data`), as its block's ``fields_from``.
    """
    return {sid: _block_settings(block)[2] for sid, _, block in _points(config["sweep"])}





def dem_runs(seeds: tuple[int, ...] | None) -> dict[str, int | None]:
    """Return ``{DEM run folder name: seed}`` of a scene whose block lists ``seeds``.

    No seeds or a single one: one run in ``dem`` (its seed is the scene's ``dem.seed``, which
    :func:`build_scenes` sets to the single seed, hence ``None`` here). Several: ``dem_seed<k>``
    per seed ``k``, which the reduction averages (fields ``<name>_sem`` hold the standard error).
    """
    if seeds is None or len(seeds) == 1:
        return {"dem": None}
    return {f"dem_seed{seed}": seed for seed in seeds}


def stage_settings(scene: Mapping, stage: str) -> dict:
    """Return the sections of ``scene`` that ``stage`` reads (see :data:`STAGE_SECTIONS`)."""
    return {key: scene[key] for key in STAGE_SECTIONS[stage] if key in scene}


def held_out_peers(config: Mapping) -> dict[str, list[str]]:
    """Return ``{scene id: ids of the other scenes with the same size ratio (or mixture name) and tag}``,
    in sweep order.

    A scene's held-out prediction uses parameters fitted jointly to these scenes only, so the
    model predicts a scene it was not fitted to; a scene alone in its group gets ``[]``. A
    block's ``tag`` keeps the variants of a study out of each other's fits.
    """
    groups: dict[str, tuple] = {}
    for sid, point, block in _points(config["sweep"]):
        groups.setdefault(sid, (_group(point), block.get("tag")))
    members: dict[tuple, list[str]] = {}
    for sid, group in groups.items():
        members.setdefault(group, []).append(sid)
    return {sid: [other for other in members[group] if other != sid] for sid, group in groups.items()}
