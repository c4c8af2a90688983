"""Scene loading, defaults and validation messages."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from pysegregate import Scene, SceneError, load_scene, solve, validate_scene
from pysegregate.cli import main
from pysegregate.scene import SCHEMA_VERSION, Closure, section_schema

BASE = {"mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"}}
ROOT = Path(__file__).resolve().parents[1]


def with_(section, **values):
    scene = {k: dict(v) for k, v in BASE.items()}
    scene.setdefault(section, {}).update(values)
    return scene


def test_defaults_are_filled_and_closure_models_named():
    scene = load_scene(BASE)
    assert scene.flow.to_dict() == {"angle_deg": 25.0, "height": 30.0, "phi": 0.58}
    assert scene.segregation.model == "particle_force"
    assert scene.diffusion.to_dict() == {"model": "shear_rate", "b": 0.04}
    assert scene.diffusion.b == 0.04
    assert scene.continuum.cells == 200


@pytest.mark.parametrize(
    "scene, message",
    [
        (with_("mixture", size_ratio=0.5), "'mixture.size_ratio' = 0.5: must be >= 1"),
        (with_("mixture", f_large=1.0), "'mixture.f_large' = 1.0: must be < 1"),
        (with_("mixture", f_large=0.0), "'mixture.f_large' = 0.0: must be > 0"),
        (with_("flow", height=-1.0), "'flow.height' = -1.0: must be > 0"),
        (with_("continuum", cells=2), "'continuum.cells' = 2: must be >= 4"),
        (with_("mixture", initial="layered"), "'mixture.initial' = 'layered'"),
        (with_("mixture", colour="red"), "unknown key(s) ['colour']"),
        (with_("segregation", model="magic"), "'segregation.model' = 'magic': unknown model"),
        (with_("segregation", q=1.0), "'segregation': unknown key(s) ['q'] (allowed: ['alpha0', 'c', 'k', 'model'])"),
        (with_("segregation", model="constant"), "'segregation': model 'constant' needs exactly one of ['q', 'velocity'] (none given)"),
        (with_("diffusion", model="constant", b=0.1), "'diffusion': unknown key(s) ['b']"),
        (with_("flow", angle_deg=float("nan")), "'flow.angle_deg' = nan: must be a finite number"),
        ({"flow": {}}, "missing required key(s) ['mixture']"),
    ],
)
def test_bad_values_name_the_key_and_the_range(scene, message):
    with pytest.raises(SceneError) as info:
        load_scene(scene)
    assert message in str(info.value)


def test_scene_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(SceneError, match="does not exist"):
        load_scene(missing)
    broken = tmp_path / "broken.yaml"
    broken.write_text("mixture: {size_ratio: 1.5, f_large: 2}\n")
    with pytest.raises(SceneError, match=r"broken.yaml: 'mixture.f_large' = 2"):
        load_scene(broken)


def test_validate_command_prints_the_full_scene(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text("mixture: {size_ratio: 2, f_large: 0.25}\n")
    assert main(["validate", str(path), "--show"]) == 0
    out = capsys.readouterr().out
    assert "angle_deg: 25.0" in out and "model: particle_force" in out
    path.write_text("mixture: {size_ratio: 2, f_large: 1.25}\n")
    assert main(["validate", str(path)]) == 2
    assert "'mixture.f_large' = 1.25: must be < 1" in capsys.readouterr().err


def test_stage_checks_apply_only_to_the_stages_asked_for():
    # A 1 d continuum layer at r = 3 cannot be built in the DEM (fewer than 2 large diameters),
    # but it is a perfectly good continuum scene.
    thin = {"mixture": {"size_ratio": 3.0, "f_large": 0.5}, "flow": {"height": 1.0}}
    assert load_scene(thin, stages=("continuum",)).flow.height == 1.0
    with pytest.raises(SceneError, match="for the DEM layer"):
        validate_scene(thin)
    with pytest.raises(SceneError, match="for the DEM layer"):
        load_scene(thin, stages=("dem",))
    steep = {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "flow": {"angle_deg": 40.0}}
    assert load_scene(steep, stages=("dem",)).flow.angle_deg == 40.0
    with pytest.raises(SceneError, match="no steady flow"):
        load_scene(steep, stages=("continuum",))
    with pytest.raises(SceneError, match="must be a finite number"):
        load_scene({**thin, "flow": {"height": float("inf")}}, stages=())
    with pytest.raises(ValueError, match="unknown stage"):
        load_scene(thin, stages=("reduce",))


def test_load_scene_then_solve_accepts_what_the_solve_command_accepts(tmp_path):
    # load_scene(path) applies no stage's checks by default; solve applies the continuum's.
    path = tmp_path / "thin.yaml"
    path.write_text("mixture: {size_ratio: 3.0, f_large: 0.5}\nflow: {height: 1.0}\n"
                    "continuum: {cells: 8, t_end: 10.0, n_out: 2}\n")
    scene = load_scene(path)
    assert scene.flow.height == 1.0
    ds = solve(scene)
    np.testing.assert_allclose(ds.f_L.mean("y").values, 0.5, rtol=0, atol=1e-12)  # conserved
    assert main(["solve", str(path), "-o", str(tmp_path / "p.nc")]) == 0
    with pytest.raises(SceneError, match="for the DEM layer"):
        load_scene(path, stages=("dem",))


def test_base_module_knows_no_stage():
    # scene.py is imported by every stage; it must not import one: a stage's check module is
    # imported by name when that stage is checked
    code = ("import sys, pysegregate.scene as s; scene = {'mixture': {'size_ratio': 2, 'f_large': 0.5}}\n"
            "def stages(): return sorted({m.split('.')[1] for m in sys.modules if m.count('.') and m.startswith('pysegregate.')})\n"
            "s.load_scene(scene); print(stages())\n"
            "s.load_scene(scene, stages=('dem',)); print(stages())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == ["['io', 'scene', 'schema']", "['dem', 'io', 'scene', 'schema']"]


def write(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_numbers_in_exponent_notation_are_numbers(tmp_path):
    # YAML 1.1 reads 1e5 (no decimal point) as a string; YAML 1.2 and the user read a number
    path = write(tmp_path, "mixture: {size_ratio: 1.5, f_large: 5e-1}\ncontinuum: {t_end: 1e5, rtol: 1E-6}\n"
                           "flow: {height: +3.0e1}\n")
    scene = load_scene(path)
    assert scene.continuum.t_end == 1e5 and isinstance(scene.continuum.t_end, float)
    assert scene.continuum.rtol == 1e-6 and scene.mixture.f_large == 0.5
    assert scene.flow.height == 30.0
    # integers stay integers, strings stay strings
    path = write(tmp_path, "mixture: {size_ratio: 2, f_large: 0.5, initial: snb}\ncontinuum: {cells: 40}\n")
    scene = load_scene(path)
    assert scene.continuum.cells == 40 and isinstance(scene.continuum.cells, int)
    assert scene.mixture.start == "snb" and scene.mixture.layers == ("small", "large")


def test_integer_valued_floats_of_integer_keys_become_ints(tmp_path):
    path = write(tmp_path, "mixture: {size_ratio: 1.5, f_large: 0.5}\ncontinuum: {cells: 40.0, n_out: 3.0, t_end: 1.0}\n")
    scene = load_scene(path)
    assert scene.continuum.cells == 40 and type(scene.continuum.cells) is int
    assert type(scene.continuum.n_out) is int
    assert solve(scene).f_L.shape == (3, 40)
    with pytest.raises(SceneError, match=r"'continuum.cells' = 40.5: must be of type integer"):
        load_scene(with_("continuum", cells=40.5))


def test_duplicated_keys_are_refused_with_their_line(tmp_path):
    path = write(tmp_path, "mixture: {size_ratio: 1.5, f_large: 0.5}\nflow: {height: 20.0}\n"
                           "mixture: {size_ratio: 2.0, f_large: 0.5}\n")
    with pytest.raises(SceneError, match=r"scene.yaml, line 3, column 1: .*duplicated key 'mixture' on line 3 \(first given on line 1\)"):
        load_scene(path)
    path = write(tmp_path, "mixture:\n  size_ratio: 1.5\n  f_large: 0.5\n  size_ratio: 2.0\n")
    with pytest.raises(SceneError, match=r"duplicated key 'size_ratio' on line 4 \(first given on line 2\)"):
        load_scene(path)
    # overriding a key merged in with << is not a duplicate
    merged = write(tmp_path, "mixture:\n  <<: {size_ratio: 1.5, f_large: 0.5}\n  f_large: 0.25\n", "merged.yaml")
    assert load_scene(merged).mixture.f_large == 0.25


def test_binary_scene_file_is_named(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_bytes(b"mixture: {size_ratio: 1.5, f_large: 0.5}\n\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(SceneError, match=r"scene file .*scene.yaml is not UTF-8 text \(byte 41"):
        load_scene(path)
    assert main(["validate", str(path)]) == 2
    with pytest.raises(SceneError, match=r"scene file .* is a directory"):
        load_scene(tmp_path)


def test_validate_command_checks_one_stage(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text("mixture: {size_ratio: 3, f_large: 0.5}\nflow: {height: 1.0}\n")
    assert main(["validate", str(path), "--stage", "continuum"]) == 0
    capsys.readouterr()
    assert main(["validate", str(path)]) == 2
    assert "for the DEM layer" in capsys.readouterr().err


# ---------------------------------------------------------------------------- the typed scene


FULL = {"name": "full", "mixture": {"size_ratio": 2.0, "f_large": 0.3, "initial": [0.1, 0.5]},
        "flow": {"height": 12.0}, "segregation": {"model": "constant", "q": 0.02},
        "momentum": {"model": "transient", "initial_velocity": [0.0, 1.0, 2.0]},
        "continuum": {"output_times": [0.0, 1.0]}, "dem": {"box": {"x": 9.0}}}


@pytest.mark.parametrize("raw", [BASE, FULL], ids=["defaults", "lists-and-closures"])
def test_the_scene_round_trips_through_its_dict_form_and_yaml(raw, tmp_path):
    scene = load_scene(raw)
    data = scene.to_dict()
    assert data == validate_scene(raw, stages=())  # the dict form with every default filled
    assert load_scene(data) == scene  # parsed again: the same sections
    path = tmp_path / "scene.yaml"
    path.write_text(scene.text())
    assert load_scene(path) == scene
    assert yaml.safe_load(scene.text()) == data
    assert data["schema_version"] == SCHEMA_VERSION


def test_sections_are_frozen_and_closures_read_their_parameters():
    scene = load_scene(FULL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.flow.height = 3.0
    assert isinstance(scene.momentum.initial_velocity, tuple) and scene.mixture.initial == (0.1, 0.5)
    assert scene.segregation.q == 0.02 and scene.segregation.with_parameters(q=0.5).q == 0.5
    with pytest.raises(AttributeError, match="model 'constant' has no parameter 'alpha0'"):
        scene.segregation.alpha0
    with pytest.raises(AttributeError, match=r"no parameter\(s\) \['b'\]"):
        scene.segregation.with_parameters(b=1.0)
    assert hash(scene) == hash(load_scene(FULL))
    changed = scene.replace(flow=dataclasses.replace(scene.flow, height=20.0))
    assert changed.flow.height == 20.0 and scene.flow.height == 12.0


def _schema_keys(schema):
    return list(schema.get("properties", {}))


@pytest.mark.parametrize("section", [name for name, kind in Scene.SECTIONS.items() if kind is not Closure
                                     and name != "mixture"])
def test_every_section_field_is_a_schema_key_and_the_reverse(section):
    """The dataclasses declare no defaults: the schema alone holds them, and the two cannot disagree."""
    kind, schema = Scene.SECTIONS[section], section_schema(section)
    assert [f.name for f in dataclasses.fields(kind)] == _schema_keys(schema)
    for name, nested in getattr(kind, "nested", {}).items():
        sub = schema["properties"][name]
        sub = sub if "properties" in sub else next(iter(sub["x-models"].values()))
        assert [f.name for f in dataclasses.fields(nested)] == ["model"] * ("x-models" in schema["properties"][name]) + _schema_keys(sub)
    root = yaml.safe_load((ROOT / "config" / "schema" / "scene.schema.yaml").read_text())
    assert set(Scene.SECTIONS) | {"name", "schema_version"} == set(_schema_keys(root))


def test_schema_version_one_is_read_and_newer_ones_refused_as_such(tmp_path):
    assert load_scene({**BASE, "schema_version": 1}).schema_version == 1
    path = tmp_path / "future.yaml"
    path.write_text("schema_version: 2\nmixture: {size_ratio: 1.5, f_large: 0.5}\nspecies_colours: [red]\n")
    with pytest.raises(SceneError, match=r"future.yaml: 'schema_version' = 2: this pysegregate .* reads scene schema "
                                         r"version 1; the scene was written for a newer one \(upgrade pysegregate\)"):
        load_scene(path)
    with pytest.raises(SceneError, match="'schema_version' = 0: must be >= 1"):
        load_scene({**BASE, "schema_version": 0})


def test_yaml_errors_name_the_file_line_and_column(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("mixture: {size_ratio: 1.5, f_large: 0.5\nflow: {height: 3}\n")
    with pytest.raises(SceneError, match=r"broken.yaml, line 2, column 5: not valid YAML"):
        load_scene(path)
    assert main(["validate", str(path)]) == 2
    assert "<unicode string>" not in capsys.readouterr().err


@pytest.mark.parametrize("encoding, hint", [("latin-1", "probably Latin-1 or another 8-bit encoding; save it as UTF-8"),
                                            ("utf-16", "is UTF-16 text .*save it as UTF-8")])
def test_text_in_another_encoding_is_reported_as_such(tmp_path, encoding, hint):
    path = tmp_path / "scene.yaml"
    path.write_bytes("name: Ã©coulement à 25°\nmixture: {size_ratio: 1.5, f_large: 0.5}\n".encode(encoding))
    with pytest.raises(SceneError, match=hint):
        load_scene(path)
