"""Two-grain collisions with the contact model a scene renders (real LAMMPS, no gravity)."""

import math

import pytest

from pysegregate.dem.checks import MIN_STEPS_PER_CONTACT
from pysegregate.dem.contact import contact_time, damping_rate, hooke_restitution, pair_masses
from pysegregate.dem.datafile import DENSITY
from pysegregate.dem.driver import working_directory
from pysegregate.dem.engine import open_lammps
from pysegregate.dem.inputs import model_values, render
from pysegregate.dem.runner import apply_preset
from pysegregate.scene import load_scene

PAIRS = {"small-small": (1.0, 1.0), "small-large": (1.0, 2.0), "large-large": (2.0, 2.0)}


def collide(tmp_path, scene, d1, d2, speed=1.0):
    """Restitution of a head-on collision of grains of diameters d1, d2 approaching at ``speed``."""
    (tmp_path / "in.model").write_text(render("model.in", model_values(scene)))
    gap = 0.01
    with working_directory(tmp_path):
        lmp = open_lammps(None)
        try:
            lmp.commands_string(f"""
                units lj
                atom_style sphere
                boundary p p p
                newton off
                region box block -10 10 -10 10 -10 10
                create_box 3 box
                create_atoms 1 single {-(d1 / 2 + gap / 2)} 0 0
                create_atoms 1 single {d2 / 2 + gap / 2} 0 0
                set atom 1 diameter {d1} density {DENSITY}
                set atom 2 diameter {d2} density {DENSITY}
                group flowing type 1 2
                group base type 3
                include in.model
            """)
            m1, m2 = d1**3, d2**3
            # centre-of-mass frame: relative speed `speed`
            lmp.command("group a id 1")
            lmp.command("group b id 2")
            lmp.command(f"velocity a set {speed * m2 / (m1 + m2)} 0 0")
            lmp.command(f"velocity b set {-speed * m1 / (m1 + m2)} 0 0")
            dt = scene["dem"]["dt"]
            t_c = contact_time(scene["dem"]["contact"]["kn"], m1 * m2 / (m1 + m2), 0.88)
            lmp.command(f"run {math.ceil((gap / speed + 3 * t_c) / dt)}")
            v = lmp.numpy.extract_atom("v")
            ids = lmp.numpy.extract_atom("id")
            vx = {int(i): float(vel[0]) for i, vel in zip(ids, v)}
        finally:
            lmp.close()
    return (vx[2] - vx[1]) / speed


SCENES = {
    "paper-default": {"mixture": {"size_ratio": 2.0, "f_large": 0.5}},
    "quick-preset": apply_preset({"mixture": {"size_ratio": 2.0, "f_large": 0.5}}, "quick"),
    # the coarsest time step the scene checks accept (1/20 of the small-small contact time)
    "dt-limit": {
        "mixture": {"size_ratio": 2.0, "f_large": 0.5},
        "dem": {"contact": {"kn": 5.0e3}, "dt": 0.999 * contact_time(5.0e3, 0.5, 0.88) / MIN_STEPS_PER_CONTACT},
    },
}


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("pair", PAIRS)
def test_granular_restitution_is_088_for_every_pair(tmp_path, name, pair):
    scene = load_scene(SCENES[name])
    assert collide(tmp_path, scene, *PAIRS[pair]) == pytest.approx(0.88, abs=0.01)


@pytest.mark.parametrize("pair", PAIRS)
def test_hooke_history_restitution_drifts_as_documented(tmp_path, pair):
    raw = apply_preset({"mixture": {"size_ratio": 2.0, "f_large": 0.5}, "dem": {"contact": {"model": "hooke_history"}}}, "quick")
    scene = load_scene(raw)
    kn = scene["dem"]["contact"]["kn"]
    gamma = damping_rate(kn, 0.5, 0.88)
    expected = hooke_restitution(kn, gamma, pair_masses(2.0)[pair])
    assert collide(tmp_path, scene, *PAIRS[pair]) == pytest.approx(expected, abs=0.01)
    if pair == "large-large":
        assert expected < 0.75  # the documented error of the legacy model at r = 2
