"""Scenes: read once, validated against the schema, parsed into typed, frozen sections.

:func:`load_scene` takes a YAML file or a mapping and returns a :class:`Scene` whose sections
(``scene.mixture``, ``scene.flow``, ``scene.dem``, ...) every stage reads; the dict form (the
YAML a user writes, the ``scene`` attribute of every netCDF file) exists only at the edges:
:func:`validate_scene` and :meth:`Scene.to_dict`. Cross-field checks live beside the stage that
needs them and register themselves with :func:`scene_check` under that stage's name; this package
imports a stage's check module (named in :data:`STAGE_CHECKS`) only when that stage is checked,
so that it depends on no stage and a continuum-only scene is not refused for a DEM box it will
never build.

Scene files are read by :func:`pysegregate.io.read_yaml`: YAML 1.2 numbers (``1e5`` is a float,
as a user means it), duplicated keys refused, errors naming the file, line and column.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from typing import Any, Callable, Mapping

from pysegregate.io import read_yaml
from pysegregate.scene.schema import SCHEMA_VERSION, SceneError, dump, merge, section_schema, validated
from pysegregate.scene.sections import (
    Box, Closure, Contact, Continuum, Dem, Flow, Mixture, Outcome, Reduce, Rheology, Scene, Settle, Species, Start,
)

__all__ = [
    "Scene", "SceneError", "SCHEMA_VERSION", "load_scene", "parse_scene", "validate_scene", "scene_from_text",
    "scene_check", "check_scene",
    "section_schema", "merge", "dump_scene", "STAGES",
    "Species", "Mixture", "Flow", "Rheology", "Closure", "Continuum", "Box", "Contact", "Settle", "Start",
    "Outcome", "Dem", "Reduce",
]

#: Module that registers each stage's cross-field checks; imported when that stage is checked.
STAGE_CHECKS = {"continuum": "pysegregate.continuum.checks", "dem": "pysegregate.dem.checks"}
#: Stages whose cross-field checks exist; ``None`` marks the checks every scene must pass.
STAGES = tuple(STAGE_CHECKS)

_CHECKS: list[tuple[str | None, Callable[[Scene], None]]] = []


def scene_check(stage: str | None) -> Callable[[Callable[[Scene], None]], Callable[[Scene], None]]:
    """Register a cross-field check ``func(scene)`` (raising :class:`SceneError`) for a stage.

    Parameters
    ----------
    stage : str or None
        One of :data:`STAGES`, or ``None`` for a check that applies to every scene.
    """
    if stage is not None and stage not in STAGES:
        raise ValueError(f"unknown stage {stage!r} (allowed: {STAGES})")

    def register(func: Callable[[Scene], None]) -> Callable[[Scene], None]:
        _CHECKS.append((stage, func))
        return func

    return register


def check_scene(scene: Scene, stages: tuple[str, ...] = STAGES) -> Scene:
    """Apply the cross-field checks of ``stages`` (and those of every scene) to a parsed scene."""
    unknown = set(stages) - set(STAGES)
    if unknown:
        raise ValueError(f"unknown stage(s) {sorted(unknown)} (allowed: {STAGES})")
    for stage in stages:
        importlib.import_module(STAGE_CHECKS[stage])  # registers the stage's checks
    for stage, check in _CHECKS:
        if stage is None or stage in stages:
            check(scene)
    return scene


def validate_scene(scene: Mapping, stages: tuple[str, ...] = STAGES) -> dict:
    """Validate the dict form of a scene and return it with every default filled in.

    The checks are those of :func:`parse_scene`; the result is the dict form (for files).
    """
    return parse_scene(scene, stages).to_dict()


def parse_scene(scene: Mapping, stages: tuple[str, ...] = ()) -> Scene:
    """Validate the dict form of a scene (defaults filled) and parse it into a :class:`Scene`.

    Parameters
    ----------
    scene : mapping
        The scene as read from YAML.
    stages : tuple of str
        The stages whose cross-field checks apply (besides the checks every scene must pass).

    Raises
    ------
    SceneError
        Naming the offending key and its allowed range.
    """
    return check_scene(Scene.from_dict(validated(scene)), stages)


def load_scene(source: str | Path | Mapping | Scene, stages: tuple[str, ...] = ()) -> Scene:
    """Read a scene YAML file (or take a mapping), fill in the defaults, validate and parse it.

    Parameters
    ----------
    source : str, Path, mapping or Scene
        Path of a YAML file, the dict form, or a scene (only checked for ``stages``).
    stages : tuple of str
        The stages whose cross-field checks apply (see :func:`parse_scene`). The default
        applies only the checks every scene must pass: each stage's entry point
        (:func:`pysegregate.solve`, :func:`pysegregate.dem.run_dem`) applies its own stage's
        checks when it runs, so ``solve(load_scene(path))`` accepts exactly the scenes that
        ``pysegregate solve`` accepts. ``pysegregate validate`` checks every stage.

    Raises
    ------
    SceneError
        Naming the file (if any), the offending key and its allowed range; or the file, line and
        column of a YAML error (a duplicated key, a file that is not UTF-8 text).
    """
    if isinstance(source, Scene):
        return check_scene(source, stages)
    if isinstance(source, Mapping):
        return parse_scene(source, stages)
    try:
        data = read_yaml(source)
    except (FileNotFoundError, ValueError) as exc:
        raise SceneError(f"scene file {exc}") from None
    try:
        return parse_scene({} if data is None else data, stages)
    except SceneError as exc:
        raise SceneError(f"{source}: {exc}") from None


def scene_from_text(text: str) -> Scene:
    """The scene of a YAML text (the ``scene`` attribute of the package's netCDF files)."""
    import yaml

    data = yaml.safe_load(text) if text else None
    if not data:
        raise SceneError("no scene: the text is empty")
    return parse_scene(data)


def dump_scene(scene: Mapping | Scene) -> str:
    """Serialise a scene (or its dict form) to YAML text."""
    return scene.text() if isinstance(scene, Scene) else dump(scene)


@scene_check(None)
def _finite_numbers(scene: Scene) -> None:
    def walk(node: Any, where: str) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                walk(value, f"{where}.{key}" if where else key)
        elif isinstance(node, list):
            for i, value in enumerate(node):
                walk(value, f"{where}[{i}]")
        elif isinstance(node, float) and not math.isfinite(node):
            raise SceneError(f"'{where}' = {node}: must be a finite number")

    walk(scene.to_dict(), "")
