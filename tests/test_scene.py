"""Scene loading, defaults and validation messages."""

import pytest

from pysegregate import SceneError, load_scene
from pysegregate.cli import main

BASE = {"mixture": {"size_ratio": 1.5, "f_large": 0.5, "initial": "lnb"}}


def with_(section, **values):
    scene = {k: dict(v) for k, v in BASE.items()}
    scene.setdefault(section, {}).update(values)
    return scene


def test_defaults_are_filled_and_closure_models_named():
    scene = load_scene(BASE)
    assert scene["flow"] == {"angle_deg": 25.0, "height": 30.0, "phi": 0.58}
    assert scene["segregation"]["model"] == "particle_force"
    assert scene["diffusion"] == {"model": "shear_rate", "b": 0.04}
    assert scene["continuum"]["cells"] == 200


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
        (with_("segregation", model="constant"), "'segregation': missing required key(s) ['q']"),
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
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "angle_deg: 25.0" in out and "model: particle_force" in out
    path.write_text("mixture: {size_ratio: 2, f_large: 1.25}\n")
    assert main(["validate", str(path)]) == 2
    assert "'mixture.f_large' = 1.25: must be < 1" in capsys.readouterr().err


def test_stage_checks_apply_only_to_the_stages_asked_for():
    # A 1 d continuum layer at r = 3 cannot be built in the DEM (fewer than 2 large diameters),
    # but it is a perfectly good continuum scene.
    thin = {"mixture": {"size_ratio": 3.0, "f_large": 0.5}, "flow": {"height": 1.0}}
    assert load_scene(thin, stages=("continuum",))["flow"]["height"] == 1.0
    with pytest.raises(SceneError, match="for the DEM layer"):
        load_scene(thin)
    with pytest.raises(SceneError, match="for the DEM layer"):
        load_scene(thin, stages=("dem",))
    steep = {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "flow": {"angle_deg": 40.0}}
    assert load_scene(steep, stages=("dem",))["flow"]["angle_deg"] == 40.0
    with pytest.raises(SceneError, match="no steady flow"):
        load_scene(steep, stages=("continuum",))
    with pytest.raises(SceneError, match="must be a finite number"):
        load_scene({**thin, "flow": {"height": float("inf")}}, stages=())
    with pytest.raises(ValueError, match="unknown stage"):
        load_scene(thin, stages=("reduce",))


def test_validate_command_checks_one_stage(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text("mixture: {size_ratio: 3, f_large: 0.5}\nflow: {height: 1.0}\n")
    assert main(["validate", str(path), "--stage", "continuum"]) == 0
    capsys.readouterr()
    assert main(["validate", str(path)]) == 2
    assert "for the DEM layer" in capsys.readouterr().err
