"""The continuum model is parsed once: the scene's factories run once per solve, the flow lazily."""

import dataclasses

import numpy as np
import pytest

from _continuum_cases import paper_scene
from pysegregate import SceneError, solve
from pysegregate.continuum import closures
from pysegregate.continuum.closures import JopRheology, ParticleForceSegregation, ShearRateDiffusion
from pysegregate.continuum.flow import QuasiSteadyFlow
from pysegregate.continuum.mixture_rheology import MixtureQuasiSteadyFlow
from pysegregate.continuum.model import Model
from pysegregate.scene import load_scene


def test_model_holds_what_the_factories_build(rng):
    scene = load_scene(paper_scene(2.0, cells=20))
    model = Model.from_scene(scene)
    args = (scene.mixture, scene.flow, model.grid)
    assert model.segregation == ParticleForceSegregation.build(scene.segregation, *args)
    assert model.diffusion == ShearRateDiffusion.build(scene.diffusion, *args)
    assert model.rheology == JopRheology.from_section(scene.rheology)
    assert (model.grid.height, model.grid.cells) == (scene.flow.height, 20)
    f = rng.random(20)
    expected = QuasiSteadyFlow.from_sections(model.grid, scene.flow, scene.rheology, scene.mixture).state(f)
    for name in ("gammadot", "tau", "dgammadot_df"):
        np.testing.assert_array_equal(getattr(model.flow.state(f), name), getattr(expected, name))
    assert model.flow is model.flow  # built once
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.grid = None


@pytest.mark.parametrize("momentum", ["quasi_steady", "transient", "auto"])
def test_a_solve_parses_the_rheology_and_closures_once(momentum, monkeypatch):
    calls = {"rheology": 0, "diffusion": 0}
    rheology_factory = JopRheology.from_section.__func__

    def count_rheology(cls, section):
        calls["rheology"] += 1
        return rheology_factory(cls, section)

    class Counted(ShearRateDiffusion):
        @classmethod
        def build(cls, *sections):
            calls["diffusion"] += 1
            return ShearRateDiffusion.build(*sections)

    monkeypatch.setattr(JopRheology, "from_section", classmethod(count_rheology))
    monkeypatch.setitem(closures.DIFFUSION_MODELS, "shear_rate", Counted)
    scene = paper_scene(1.5, cells=20, t_end=500.0, n_out=3)
    scene["momentum"] = {"model": momentum}
    solve(scene)
    assert calls == {"rheology": 1, "diffusion": 1}


def test_the_flow_is_built_only_when_used():
    # a stopped layer is a valid transient scene: no quasi-steady flow exists, and none is needed
    scene = paper_scene(1.5, cells=20)
    scene["flow"] = {"angle_deg": 15.0}
    scene["momentum"] = {"model": "transient"}
    model = Model.from_scene(load_scene(scene))
    with pytest.raises(SceneError, match="must lie strictly between rheology.mu_s"):
        model.flow
    mixture = paper_scene(1.5, cells=20)
    mixture["rheology"] = {"mu_s_large": 0.30}
    assert isinstance(Model.from_scene(load_scene(mixture)).flow, MixtureQuasiSteadyFlow)
