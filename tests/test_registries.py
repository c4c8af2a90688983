"""The schema and the code name the same models, and a model without code is refused by name."""

import numpy as np
import pytest

from _continuum_cases import constant_scene, paper_scene
from pysegregate import SceneError, load_scene, solve
from pysegregate.continuum import closures
from pysegregate.continuum.discretisation import SegregationOperator, SegregationSystem
from pysegregate.continuum.fast import fast_model
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.runners import RUNNERS
from pysegregate.dem.contact import pair_commands
from pysegregate.scene import Contact, Mixture, section_schema


def schema_models(section):
    return set(section_schema(section)["x-models"])


def test_every_closure_the_schema_names_has_code_and_the_reverse():
    assert schema_models("segregation") == set(closures.SEGREGATION_MODELS)
    assert schema_models("diffusion") == set(closures.DIFFUSION_MODELS)
    for registry in (closures.SEGREGATION_MODELS, closures.DIFFUSION_MODELS):
        for name, kind in registry.items():
            assert isinstance(kind.needs_flow, bool), name  # what the fast path and the checks read


def test_every_momentum_model_has_a_runner_and_the_reverse():
    # auto is resolved to one of the runners before any runs
    assert schema_models("momentum") == set(RUNNERS) | {"auto"}


def test_every_contact_model_renders_lammps_commands():
    models = set(section_schema("dem")["properties"]["contact"]["x-models"])
    assert models == {"granular", "hooke_pairwise", "hooke_history"}
    for model in models:
        contact = Contact(model, 2e4, 2 / 7, 0.88, 0.5, 0.0)
        style, coeffs = pair_commands(contact, Mixture.binary(2.0, 0.5))
        assert style.startswith("pair_style") and "pair_coeff" in coeffs


def test_a_momentum_model_without_a_runner_is_refused_by_name(monkeypatch):
    # as a newcomer adds a kinematics to the schema first: it is not solved by another runner
    monkeypatch.delitem(RUNNERS, "transient")
    with pytest.raises(SceneError, match=r"'momentum.model' = 'transient': no runner implements it"):
        solve({**paper_scene(cells=10, t_end=10.0, n_out=2), "momentum": {"model": "transient"}})


@pytest.mark.parametrize("kind, model", [("segregation", "linear_shear"), ("diffusion", "constant")])
def test_a_closure_without_code_is_refused_by_name(monkeypatch, kind, model):
    registry = closures.SEGREGATION_MODELS if kind == "segregation" else closures.DIFFUSION_MODELS
    monkeypatch.delitem(registry, model)
    scene = constant_scene(10.0, 10, "lnb", t_end=10.0, n_out=2)
    scene[kind] = {"model": model, **({"D": 0.1} if model == "constant" else {})}
    with pytest.raises(SceneError, match=rf"'{kind}.model' = '{model}': no closure implements it"):
        solve(scene)


def test_the_fast_path_asks_the_closures_whether_they_need_the_flow():
    grid = Grid(10.0, 10)
    constant = SegregationOperator(grid, closures.ConstantSegregation(0.01), closures.ConstantDiffusion(0.1))
    assert fast_model(SegregationSystem(constant)) is not None  # flow-free closures need no flow model

    class FlowFreeParticleForce(closures.ParticleForceSegregation):
        needs_flow = False  # a kernel closure declaring it reads no flow runs without one

    flow_free = SegregationOperator(grid, FlowFreeParticleForce(0.1, 1.5), closures.ConstantDiffusion(0.1))
    assert fast_model(SegregationSystem(flow_free)) is None  # not a kernel class: the numpy path
    shear = SegregationOperator(grid, closures.ParticleForceSegregation(0.1, 1.5), closures.ConstantDiffusion(0.1))
    assert fast_model(SegregationSystem(shear)) is None  # it needs a flow and has none
    f = np.linspace(0.1, 0.9, 10)
    assert np.all(np.isfinite(constant.rhs(f, None)))


def test_scene_checks_ask_the_closures_whether_they_need_the_flow():
    # constant closures read no flow: a steep chute is a valid quasi-steady scene for them
    steep = {**constant_scene(10.0, 10, "lnb", t_end=10.0, n_out=2), "flow": {"angle_deg": 40.0, "height": 30.0}}
    assert load_scene(steep, stages=("continuum",)).flow.angle_deg == 40.0
    with pytest.raises(SceneError, match="no steady flow"):
        load_scene({**paper_scene(), "flow": {"angle_deg": 40.0}}, stages=("continuum",))
