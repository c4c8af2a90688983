"""The dict form of a scene: JSON Schema validation with defaults filled in.

A scene file is checked against ``config/schema/scene.schema.yaml`` (package
``pysegregate.schema``). Closure sections (those with a ``model`` key) list their models under
the schema keyword ``x-models``; the chosen model's sub-schema is applied, so a parameter the
model does not use is an error. Messages name the key and its allowed range. This is the only
place that knows the schema's layout; :mod:`.sections` turns the validated dict into objects.
"""

from __future__ import annotations

import copy
import functools
from importlib import resources
from typing import Any, Mapping

import jsonschema
import yaml
from referencing import Registry, Resource

__all__ = ["SceneError", "SCHEMA_VERSION", "validated", "section_schema", "merge", "dump"]

#: The version of the scene schema this package reads (the scene key ``schema_version``).
SCHEMA_VERSION = 1


class SceneError(ValueError):
    """A scene (or config) value is invalid; the message names the key and the allowed range."""


@functools.cache
def _schemas() -> dict[str, dict]:
    folder = resources.files("pysegregate.schema")
    return {
        entry.name: yaml.safe_load(entry.read_text())
        for entry in folder.iterdir()
        if entry.name.endswith(".schema.yaml")
    }


@functools.cache
def _registry() -> Registry:
    return Registry().with_resources(
        (name, Resource.from_contents(schema)) for name, schema in _schemas().items()
    )


def section_schema(name: str, root: str = "scene.schema.yaml") -> dict:
    """Return the schema of one top-level section, with ``$ref`` resolved."""
    return _resolve(_schemas()[root]["properties"][name])


def _resolve(schema: dict) -> dict:
    if "$ref" in schema:
        return _schemas()[schema["$ref"]]
    return schema


_BOUNDS = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=", "exclusiveMaximum": "<"}


def _describe_error(error: jsonschema.ValidationError, where: str) -> str:
    parts = [where] if where else []
    path = ".".join(parts + [str(p) for p in error.absolute_path])
    key = f"'{path}'" if path else "the scene"
    value, kind, bound = error.instance, error.validator, error.validator_value
    if kind in _BOUNDS:
        rule = f"must be {_BOUNDS[kind]} {bound}"
    elif kind == "enum":
        rule = f"must be one of {bound}"
    elif kind == "type":
        rule = f"must be of type {bound}"
    elif kind == "required":
        return f"{key}: missing required key(s) {[k for k in bound if k not in value]}"
    elif kind == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        return f"{key}: unknown key(s) {sorted(set(value) - set(allowed))} (allowed: {allowed})"
    elif kind == "oneOf":
        rule = f"must be one of {[s.get('enum', s.get('type')) for s in bound]}"
    else:
        rule = error.message
    return f"{key} = {value!r}: {rule}"


def _validate(instance: Any, schema: dict, where: str) -> None:
    validator = jsonschema.Draft202012Validator(schema, registry=_registry())
    errors = sorted(validator.iter_errors(instance), key=lambda e: list(e.absolute_path))
    if errors:
        raise SceneError("; ".join(_describe_error(e, where) for e in errors))


def _model_schema(section: dict, schema: dict, where: str) -> dict:
    models = schema["x-models"]
    name = section.get("model", schema["x-default-model"])
    if name not in models:
        raise SceneError(f"'{where}.model' = {name!r}: unknown model (allowed: {sorted(models)})")
    chosen = models[name]
    return {
        "type": "object",
        "additionalProperties": False,
        "required": chosen.get("required", []),
        "properties": {"model": {"const": name}, **chosen.get("properties", {})},
    }


def _fill_defaults(instance: dict, schema: dict, where: str) -> dict:
    """Return a copy of ``instance`` with schema defaults filled in, validated section-wise."""
    schema = _resolve(schema)
    if "x-models" in schema:
        choices = schema["x-models"].get(instance.get("model", schema["x-default-model"]), {}).get("x-one-of")
        given = [k for k in choices or () if instance.get(k) is not None]
        if choices and len(given) != 1:
            model = instance.get("model", schema["x-default-model"])
            raise SceneError(f"'{where}': model {model!r} needs exactly one of {list(choices)} "
                             f"({'both' if given else 'none'} given)")
        schema = _model_schema(instance, schema, where)
        instance = {"model": schema["properties"]["model"]["const"], **instance}
    out = dict(instance)
    for key, sub in schema.get("properties", {}).items():
        sub = _resolve(sub)
        if key not in out and "default" in sub:
            out[key] = copy.deepcopy(sub["default"])
        if isinstance(out.get(key), dict) and (sub.get("properties") or "x-models" in sub):
            out[key] = _fill_defaults(out[key], sub, f"{where}.{key}" if where else key)
    _validate(out, schema, where)
    return _integers_as_int(out, schema)


def _integers_as_int(instance: dict, schema: dict) -> dict:
    """Make integer-valued floats of ``integer`` keys ints (JSON Schema accepts 40.0 as an integer)."""
    for key, sub in schema.get("properties", {}).items():
        value = instance.get(key)
        types = _resolve(sub).get("type", ())
        if isinstance(value, float) and "integer" in ([types] if isinstance(types, str) else types):
            instance[key] = int(value)
    return instance


def _check_version(scene: Mapping) -> None:
    """Refuse a scene written for a newer schema before its keys are judged by this one."""
    version = scene.get("schema_version", SCHEMA_VERSION)
    if isinstance(version, int) and not isinstance(version, bool) and version > SCHEMA_VERSION:
        from pysegregate import __version__

        raise SceneError(
            f"'schema_version' = {version}: this pysegregate ({__version__}) reads scene schema "
            f"version {SCHEMA_VERSION}; the scene was written for a newer one (upgrade pysegregate)")


def validated(scene: Any) -> dict:
    """Validate the dict form of a scene; return a new dict with every default filled in.

    Raises
    ------
    SceneError
        Naming the offending key and its allowed range.
    """
    if not isinstance(scene, Mapping):
        raise SceneError(f"a scene must be a mapping of sections, got {type(scene).__name__}")
    _check_version(scene)
    return _fill_defaults(copy.deepcopy(dict(scene)), _schemas()["scene.schema.yaml"], "")


def merge(base: Mapping, update: Mapping) -> dict:
    """Return a deep copy of ``base`` with ``update`` merged in (mappings merge key by key, other
    values replace), e.g. a sweep block's scene sections over the shared ones."""
    out = copy.deepcopy(dict(base))
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def dump(scene: Mapping) -> str:
    """Serialise the dict form of a scene to YAML text."""
    return yaml.safe_dump(dict(scene), sort_keys=False)
