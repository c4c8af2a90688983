"""Two-grain collisions with the contact model a scene renders (real LAMMPS, no gravity)."""

import math

import numpy as np
import pytest

from pysegregate.dem.checks import MIN_STEPS_PER_CONTACT
from pysegregate.dem.bed import base_type
from pysegregate.dem.contact import contact_time, damping_rate, hooke_restitution, pair_commands, pair_masses, type_pairs
from pysegregate.dem.datafile import DENSITY
from pysegregate.dem.driver import working_directory
from pysegregate.dem.engine import open_lammps
from pysegregate.dem.inputs import model_values, render
from pysegregate.dem.runner import apply_preset
from pysegregate.scene import load_scene

MIXTURE = {"size_ratio": 2.0, "f_large": 0.5}
#: Three species differing in size and density (every pair has another effective mass).
TERNARY = {"species": [{"name": "small", "diameter": 1.0, "density": 1.0, "fraction": 0.3},
                       {"name": "heavy", "diameter": 1.5, "density": 2.5, "fraction": 0.3},
                       {"name": "large", "diameter": 2.0, "density": 0.8, "fraction": 0.4}]}
#: Models that give every pair the same restitution.
EQUAL_RESTITUTION = ["granular", "hooke_pairwise"]
PAIRS = list(type_pairs(load_scene({"mixture": MIXTURE}).mixture))
TERNARY_PAIRS = list(type_pairs(load_scene({"mixture": TERNARY}).mixture))


def grain(scene, atom_type):
    """(diameter, relative density) of a grain of ``atom_type``."""
    species = scene.mixture.species
    if atom_type > len(species):
        return scene.dem.base_diameter, 1.0
    return species[atom_type - 1].diameter, species[atom_type - 1].density


def _two_grains(tmp_path, scene, type_a, type_b, x_b, z_b=0.0):
    """A LAMMPS instance holding grain 1 (``type_a``) at the origin and grain 2 at (x_b, 0, z_b)."""
    (tmp_path / "in.model").write_text(render("model.in", model_values(scene)))
    (d_a, rho_a), (d_b, rho_b) = grain(scene, type_a), grain(scene, type_b)
    pair_style = pair_commands(scene.dem.contact, scene.mixture)[0]
    base = base_type(len(scene.mixture.species))
    flowing = " ".join(str(t) for t in range(1, base))
    with working_directory(tmp_path):
        lmp = open_lammps(None)
        lmp.commands_string(f"""
            units lj
            atom_style sphere
            boundary p p p
            newton off
            region box block -10 10 -10 10 -10 10
            create_box {base} box
            create_atoms {type_a} single 0 0 0
            create_atoms {type_b} single {x_b} 0 {z_b}
            set atom 1 diameter {d_a} density {DENSITY * rho_a}
            set atom 2 diameter {d_b} density {DENSITY * rho_b}
            group flowing type {flowing}
            group base type {base}
            group a id 1
            group b id 2
            {pair_style}
            include in.model
        """)
    return lmp


def _per_atom(lmp, name):
    ids = lmp.numpy.extract_atom("id")
    return {int(i): [float(c) for c in row] for i, row in zip(ids, lmp.numpy.extract_atom(name))}


def collide(tmp_path, scene, pair, angle_deg=0.0, speed=1.0):
    """Velocities and spins after a collision of the grains of ``pair``, approaching along x at ``speed``.

    Two moving grains meet in their centre-of-mass frame; a grain hits a frozen base grain at rest.
    They touch when the line of centres makes ``angle_deg`` with x (0: head-on).

    Returns
    -------
    (dict, dict)
        Velocity and angular velocity of grain 1 and grain 2, keyed by atom id.
    """
    type_a, type_b = type_pairs(scene.mixture)[pair]
    (d_a, rho_a), (d_b, rho_b) = grain(scene, type_a), grain(scene, type_b)
    gap, reach, angle = 0.01, (d_a + d_b) / 2, math.radians(angle_deg)
    lmp = _two_grains(tmp_path, scene, type_a, type_b, reach * math.cos(angle) + gap, reach * math.sin(angle))
    try:
        m_a, m_b = rho_a * d_a**3, rho_b * d_b**3
        share_a = 1.0 if type_b == base_type(len(scene.mixture.species)) else m_b / (m_a + m_b)
        lmp.command(f"velocity a set {speed * share_a} 0 0")
        lmp.command(f"velocity b set {-speed * (1 - share_a)} 0 0")
        dt = scene.dem.dt
        t_c = contact_time(scene.dem.contact.kn, pair_masses(scene.mixture)[pair], 0.88)
        lmp.command(f"run {math.ceil((gap / speed + 3 * t_c) / dt)}")
        return _per_atom(lmp, "v"), _per_atom(lmp, "omega")
    finally:
        lmp.close()


def restitution(tmp_path, scene, pair, speed=1.0):
    """Restitution of a head-on collision of the grains of ``pair``."""
    v, _ = collide(tmp_path, scene, pair, speed=speed)
    return (v[2][0] - v[1][0]) / speed


def scene_with(name, model):
    raw = SCENES[name]
    return load_scene({**raw, "dem": {**raw.get("dem", {}), "contact": {**raw.get("dem", {}).get("contact", {}), "model": model}}})


SCENES = {
    "paper-default": {"mixture": MIXTURE},
    # the quick contacts, with a base coarser than the small grains
    "quick-preset": apply_preset({"mixture": MIXTURE, "dem": {"base_diameter": 1.5}}, "quick"),
    # the coarsest time step the scene checks accept (1/20 of the small-small contact time)
    "dt-limit": {
        "mixture": MIXTURE,
        "dem": {"contact": {"kn": 5.0e3}, "dt": 0.999 * contact_time(5.0e3, 0.5, 0.88) / MIN_STEPS_PER_CONTACT},
    },
}
#: Restitution tolerance: 0.005 at the paper's and the quick settings, 0.01 at the coarsest time step.
TOLERANCE = {"paper-default": 0.005, "quick-preset": 0.005, "dt-limit": 0.01}


@pytest.mark.parametrize("model", EQUAL_RESTITUTION)
@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("pair", PAIRS)
def test_restitution_is_088_for_every_pair(tmp_path, name, pair, model):
    scene = scene_with(name, model)
    assert restitution(tmp_path, scene, pair) == pytest.approx(0.88, abs=TOLERANCE[name])


@pytest.mark.parametrize("model", EQUAL_RESTITUTION)
@pytest.mark.parametrize("pair", TERNARY_PAIRS)
def test_restitution_is_088_for_every_pair_of_three_species_of_other_densities(tmp_path, pair, model):
    scene = load_scene({"mixture": TERNARY, "dem": {"contact": {"model": model}}})
    assert restitution(tmp_path, scene, pair) == pytest.approx(0.88, abs=0.005)


@pytest.mark.parametrize("pair", PAIRS)
def test_hooke_history_restitution_drifts_as_documented(tmp_path, pair):
    raw = apply_preset({"mixture": MIXTURE, "dem": {"contact": {"model": "hooke_history"}}}, "quick")
    scene = load_scene(raw)
    kn = scene.dem.contact.kn
    gamma = damping_rate(kn, 0.5, 0.88)
    expected = hooke_restitution(kn, gamma, pair_masses(scene.mixture)[pair])
    assert restitution(tmp_path, scene, pair) == pytest.approx(expected, abs=0.01)
    if pair == "large-large":
        assert expected < 0.75  # the documented error of the legacy model at r = 2


#: Largest differences granular - hooke_pairwise allowed after an oblique collision of unit speed:
#: velocity (in sqrt(g d)) and spin (relative). They come from where the models apply the tangential
#: force (below) and shrink with the overlap: measured 3e-4 and 8e-4 (paper), 3e-3 and 6e-3 (quick).
OBLIQUE_TOLERANCE = {"paper-default": (1e-3, 2e-3), "quick-preset": (5e-3, 1e-2)}


@pytest.mark.parametrize("name", OBLIQUE_TOLERANCE)
@pytest.mark.parametrize("angle", [15.0, 40.0, 70.0])
@pytest.mark.parametrize("pair", PAIRS)
def test_oblique_collision_is_the_same_with_both_models(tmp_path, pair, angle, name):
    # friction acts in every oblique collision: sticking then sliding at 15 and 40 degrees, sliding
    # most of the contact at 70
    results = {model: collide(tmp_path, scene_with(name, model), pair, angle) for model in EQUAL_RESTITUTION}
    (v_g, w_g), (v_h, w_h) = results["granular"], results["hooke_pairwise"]
    velocity_tolerance, spin_tolerance = OBLIQUE_TOLERANCE[name]
    for atom in (1, 2):
        np.testing.assert_allclose(v_h[atom], v_g[atom], atol=velocity_tolerance)
        # granular applies the tangential force at the contact point (radius - overlap / 2),
        # gran/hooke/history at the radius
        np.testing.assert_allclose(w_h[atom], w_g[atom], atol=spin_tolerance * np.abs(w_g[atom]).max())
    assert abs(w_g[1][1]) > 0.1  # the grain was spun up by friction


@pytest.mark.parametrize("model", EQUAL_RESTITUTION)
def test_glancing_impact_on_the_base_slides_with_the_coulomb_impulse(tmp_path, model):
    # at 80 degrees tan(80) = 5.7 > 7/2 mu (1 + e) = 3.3: the grain slides through the whole
    # contact, so the tangential impulse is friction times the normal one (Coulomb); components on
    # the normal at first touch, which turns by about v_t t_c / d = 0.005 rad during the contact
    # (a 3 % change of the small normal velocity), hence the tolerance
    scene = scene_with("paper-default", model)
    angle = math.radians(80.0)
    v, w = collide(tmp_path, scene, "small-base", 80.0)
    normal = np.array([math.cos(angle), 0.0, math.sin(angle)])
    tangent = np.array([math.sin(angle), 0.0, -math.cos(angle)])
    dv = np.array(v[1]) - np.array([1.0, 0.0, 0.0])
    dv_n, dv_t = -dv @ normal, -dv @ tangent
    assert dv_n == pytest.approx(1.88 * math.cos(angle), rel=0.03)  # (1 + e) v_n
    assert dv_t == pytest.approx(0.5 * dv_n, rel=0.03)
    # torque radius x tangential force on a solid sphere (I = m d^2 / 10): |d omega| = 5 dv_t / d
    assert abs(w[1][1]) == pytest.approx(5 * dv_t, rel=0.01)
