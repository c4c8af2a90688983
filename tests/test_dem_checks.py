"""Scenes the DEM refuses before LAMMPS starts, LAMMPS errors as exceptions, templates, the bed."""

import numpy as np
import pytest

from pysegregate.cli import main
from pysegregate.dem import LammpsError, apply_preset, run_dem
from pysegregate.dem.bed import BASE_SPACING, build_bed, rough_base, species_counts
from pysegregate.scene import Mixture
from pysegregate.dem.contact import contact_time
from pysegregate.dem.driver import execute, read_commands, working_directory
from pysegregate.dem.engine import open_lammps
from pysegregate.dem.inputs import render
from pysegregate.scene import SceneError, load_scene

GOOD = {"mixture": {"size_ratio": 2.0, "f_large": 0.5, "initial": "lnb"}}


def scene_with(section, **values):
    scene = {"mixture": dict(GOOD["mixture"]), "dem": {}}
    scene.setdefault(section, {}).update(values)
    return scene


@pytest.mark.parametrize(
    "scene, key",
    [
        (scene_with("mixture", size_ratio=0.8), "mixture.size_ratio"),
        (scene_with("mixture", f_large=0.0), "mixture.f_large"),
        (scene_with("mixture", f_large=1.0), "mixture.f_large"),
        (scene_with("mixture", f_large=1e-4), "mixture.f_large"),  # no large grain fits the box
        (scene_with("dem", box={"x": 5.0}), "dem.box.x"),  # < 3 large diameters
        (scene_with("dem", box={"y": 4.0}), "dem.box.y"),
        (scene_with("dem", layer_height=3.0), "dem.layer_height"),
        (scene_with("flow", height=3.0), "flow.height"),
        (scene_with("dem", dt=5.0e-4), "dem.dt"),  # kn = 2e5: t_c / 20 = 2.5e-4
        (scene_with("dem", dump_interval=1e-6), "dem.dump_interval"),
        (scene_with("dem", contact={"model": "hertz"}), "dem.contact.model"),
        (scene_with("dem", settle={"ke_threshold": -1.0}), "dem.settle.ke_threshold"),
        (scene_with("mixture", initial=[0.2, 0.8]), "mixture.initial"),
    ],
)
def test_refused_scene_names_the_key_before_lammps_starts(tmp_path, scene, key):
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        run_dem(scene, tmp_path / "run")
    assert not list(tmp_path.glob("run/log.*"))


def test_time_step_limit_follows_the_contact_time():
    t_c = contact_time(2.0e4, 0.5, 0.88)
    assert t_c == pytest.approx(0.0157, abs=1e-4)
    load_scene(scene_with("dem", contact={"kn": 2.0e4}, dt=0.99 * t_c / 20))
    with pytest.raises(SceneError, match=r"dem\.dt"):
        load_scene(scene_with("dem", contact={"kn": 2.0e4}, dt=1.01 * t_c / 20), stages=("dem",))


def test_cli_exits_2_on_a_refused_scene(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text("mixture: {size_ratio: 2.0, f_large: 0.5}\ndem: {dt: 0.01}\n")
    assert main(["dem", str(path), "-o", str(tmp_path / "out")]) == 2
    assert "dem.dt" in capsys.readouterr().err


def test_lammps_error_carries_message_and_log(tmp_path):
    (tmp_path / "in.bad").write_text("units lj\natom_style sphere\nregion b block 0 1 0 1 0 1\n"
                                     "create_box 1 b\npair_style granular\npair_coeff * * hooke -5 0.88\n")
    with working_directory(tmp_path):
        lmp = open_lammps("log.bad")
        try:
            with pytest.raises(LammpsError) as info:
                execute(lmp, "in.bad", progress_steps=10, dt=1.0, log_path=tmp_path / "log.bad")
        finally:
            lmp.close()
    assert info.value.lammps_message.startswith("ERROR") and "pair_coeff * * hooke -5" in info.value.lammps_message
    assert info.value.log_path == tmp_path / "log.bad" and str(tmp_path / "log.bad") in str(info.value)
    assert "ERROR" in (tmp_path / "log.bad").read_text()


def test_preset_sits_under_the_scene_values():
    scene = load_scene(apply_preset({"mixture": GOOD["mixture"], "dem": {"box": {"y": 10.0}, "seed": 3}}, "quick"))
    assert scene.dem.box.to_dict() == {"x": 8.0, "y": 10.0}
    assert scene.dem.seed == 3 and scene.dem.contact.kn == 2.0e4
    with pytest.raises(SceneError, match="unknown DEM preset"):
        apply_preset(GOOD, "huge")


def test_render_refuses_missing_and_unused_values():
    with pytest.raises(KeyError, match="missing values"):
        render("resume.in", {"angle_deg": 25})
    values = {"angle_deg": 25, "model_file": "in.model", "flow_file": "in.flow", "restart_file": "r", "pair_style": "pair_style granular"}
    assert "read_restart    r" in render("resume.in", values)
    with pytest.raises(KeyError, match="unused values"):
        render("resume.in", dict(values, extra=1))


def test_read_commands_strips_comments_but_not_quoted_hashes(tmp_path):
    (tmp_path / "in.inc").write_text("variable a equal 1  # comment\n")
    (tmp_path / "in.main").write_text('include in.inc\nprint "a # b" # c\nrun 10 &\n  upto\n\n# only\n')
    with working_directory(tmp_path):
        commands = [" ".join(c.split()) for c in read_commands("in.main")]
    assert commands == ["variable a equal 1", 'print "a # b"', "run 10 upto"]


def test_random_base_is_saturated_and_not_a_lattice(rng):
    base = rough_base(8.0, 8.0, 1.0, rng)
    assert np.all(base[:, 2] == 0.0)
    xy = base[:, :2]
    delta = xy[:, None] - xy[None]
    delta -= 8.0 * np.round(delta / 8.0)
    dist = np.hypot(delta[..., 0], delta[..., 1]) + np.eye(len(xy)) * 99
    assert dist.min() >= BASE_SPACING - 1e-12
    # saturated: no point of a fine probe grid is farther than BASE_SPACING from every base grain
    g = np.stack(np.meshgrid(np.linspace(0, 8, 80, endpoint=False), np.linspace(0, 8, 80, endpoint=False)), -1)
    gd = g.reshape(-1, 1, 2) - xy[None]
    gd -= 8.0 * np.round(gd / 8.0)
    assert np.hypot(gd[..., 0], gd[..., 1]).min(axis=1).max() < BASE_SPACING
    # random: the nearest-neighbour distances spread (a lattice has one value)
    assert dist.min(axis=1).std() > 0.02


@pytest.mark.parametrize("initial", ["lnb", "snb", "mixed"])
def test_loose_fill_has_the_counts_and_arrangement(initial):
    bed = build_bed(8.0, 8.0, 10.0, 0.58, Mixture.binary(2.0, 0.5, initial), 1.0, seed=5)
    n_small, n_large = species_counts(64.0, 10.0, 0.58, [1.0, 2.0], [0.5, 0.5])
    assert bed.counts() == {"1": n_small, "2": n_large, "3": int(np.sum(bed.types == 3))}
    z = bed.positions[:, 2]
    z_small, z_large = z[bed.types == 1], z[bed.types == 2]
    if initial == "lnb":
        assert z_large.max() < z_small.min()
    elif initial == "snb":
        assert z_small.max() < z_large.min()
    else:
        assert abs(np.median(z_large) - np.median(z_small)) < 0.1 * (z.max() - z.min())
    flowing = bed.types != 3
    assert z[flowing].min() - 0.5 * bed.diameters[flowing][np.argmin(z[flowing])] > bed.base_top


TERNARY = Mixture.from_dict({"species": [
    {"name": "a", "diameter": 1.0, "density": 1.0, "fraction": 0.3},
    {"name": "b", "diameter": 1.6, "density": 3.0, "fraction": 0.3},
    {"name": "c", "diameter": 1.3, "density": 0.5, "fraction": 0.4}], "initial": "mixed"})


@pytest.mark.parametrize("layers", [["b", "c", "a"], ["a", "b", "c"], ["c", "a", "b"]])
def test_stratified_fill_of_three_species_in_any_order(layers):
    mixture = Mixture.from_dict({**TERNARY.to_dict(), "initial": layers})
    bed = build_bed(8.0, 8.0, 10.0, 0.58, mixture, 1.0, seed=3)
    counts = species_counts(64.0, 10.0, 0.58, mixture.diameters, mixture.fractions)
    assert [bed.counts()[str(k)] for k in (1, 2, 3)] == counts
    z = bed.positions[:, 2]
    for lower, upper in zip(layers, layers[1:]):
        below, above = (z[bed.types == mixture.index(name) + 1] for name in (lower, upper))
        assert below.max() < above.min()
    # each type has its species' diameter and density; the base is type 4
    for k, species in enumerate(mixture.species, start=1):
        assert np.all(bed.diameters[bed.types == k] == species.diameter)
        assert np.all(bed.densities[bed.types == k] == species.density)
    assert np.all(bed.types[bed.types > 3] == 4)


def test_species_counts_give_the_volume_fractions():
    counts = species_counts(400.0, 30.0, 0.58, TERNARY.diameters, TERNARY.fractions)
    volumes = np.array(counts) * np.array(TERNARY.diameters) ** 3
    np.testing.assert_allclose(volumes / volumes.sum(), TERNARY.fractions, atol=2e-3)


@pytest.mark.parametrize("halt_step", [300, 350])
def test_driver_stops_where_fix_halt_stops_lmp(tmp_path, halt_step):
    # a halt on a piece boundary (300, with pieces of 100 steps) is not visible in the step count
    (tmp_path / "in.halt").write_text(
        "units lj\natom_style sphere\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
        f"variable ke_per equal 0\nvariable now equal step>={halt_step}\n"
        "fix h all halt 50 v_now == 1 error continue\nrun 1000\n"
    )
    with working_directory(tmp_path):
        lmp = open_lammps(None)
        try:
            execute(lmp, "in.halt", progress_steps=100, dt=1.0, report=False)
            assert lmp.get_thermo("step") == halt_step
        finally:
            lmp.close()
