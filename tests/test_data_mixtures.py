"""Physics of the shipped mixtures campaign (config/mixtures.yaml, data/mixtures/), scene by scene.

Every shipped file is a scene of the campaign with its three seeds, listed in
docs/reference-data.md; every species' centre of mass has levelled off (unless the docs row says
"not steady") in a flow that kept flowing, with the bulk solids fraction and effective friction of
a steady chute flow; the species end in the order the known DEM results give (sizes: the largest
on top, Deng et al. 2018 for three sizes; densities: the lightest on top, Tripathi & Khakhar
2013); and the two starts of one mixture reach the same steady state, species by species, within
the seed-to-seed noise.
"""

import math

import numpy as np
import pytest

from pysegregate import data
from pysegregate.analysis import Window
from pysegregate.analysis.fields import bulk_mask, dataset_scene
from pysegregate.sweep import build_scenes, held_out_peers, scene_seeds

from test_data_reference import DOCS, MU_TOLERANCE, NOT_STEADY, PHI_RANGE, last_quarter, steady_value
from test_workflow import read_config, valid

CONFIG = valid(read_config("mixtures.yaml"))
SCENES = build_scenes(CONFIG)
SEEDS = scene_seeds(CONFIG)
PEERS = held_out_peers(CONFIG)
FOLDER = data.campaign_directory("mixtures")
SHIPPED = sorted(data.available(FOLDER))
FINISHED = [sid for sid in SHIPPED if sid not in NOT_STEADY]
PAIRS = sorted({tuple(sorted((sid, *PEERS[sid]))) for sid in FINISHED if set(PEERS[sid]) <= set(FINISHED)})


def species_of(ds) -> list[str]:
    return [str(n) for n in ds["species"].values]


def test_every_shipped_file_is_a_scene_of_the_campaign_with_its_seeds_and_documented():
    docs = DOCS.read_text()
    for sid in SHIPPED:
        assert sid in SCENES, f"data/mixtures/{sid}.nc is not a scene of config/mixtures.yaml"
        assert f"`{sid}`" in docs, f"docs/reference-data.md does not list the shipped scene {sid}"
        ds = data.load(sid, FOLDER)
        assert int(ds.attrs["n_seeds"]) == len(SEEDS[sid]) >= 3, sid
        assert dataset_scene(ds).mixture.names == tuple(s["name"] for s in SCENES[sid]["mixture"]["species"])


@pytest.mark.parametrize("sid", SHIPPED)
def test_every_species_levelled_off_in_a_flowing_layer(sid):
    ds = data.load(sid, FOLDER)
    if float(ds["time"][-1]) < SCENES[sid]["dem"]["run_time"]:
        assert sid in NOT_STEADY, f"{sid} ends before its run_time; its docs row must say 'not steady'"
    states = {name: data.steady_state(ds, "y_com", species=name) for name in species_of(ds)}
    if sid in NOT_STEADY:
        assert not all(s.steady for s in states.values()), f"{sid} is steady: its docs row must not say 'not steady'"
        return
    for name, state in states.items():
        assert state.flowing, f"{sid}: the flow did not keep flowing"
        assert state.levelled, f"{sid}: y_com of {name} still drifts by {state.drift:.3f} d"


@pytest.mark.parametrize("sid", FINISHED)
def test_bulk_solids_fraction_and_friction_of_a_steady_chute_flow(sid):
    ds = data.load(sid, FOLDER)
    end, bulk = last_quarter(ds), bulk_mask(ds, Window())
    phi = float(end["phi"].values[:, bulk].mean())
    assert PHI_RANGE[0] < phi < PHI_RANGE[1], f"{sid}: bulk phi = {phi:.3f}"
    tau = np.abs(end["shear_stress"].values[:, bulk]).mean()
    tan_theta = math.tan(dataset_scene(ds).flow.angle)  # the opposed mixture flows at 23 deg
    assert tau / end["pressure"].values[:, bulk].mean() == pytest.approx(tan_theta, abs=MU_TOLERANCE)


@pytest.mark.parametrize("sid", FINISHED)
def test_larger_and_lighter_species_end_higher(sid):
    """Of one density the larger species ends above the smaller; of one size the lighter above the heavier
    (a pair that differs in both, as in the opposed mixture, is not judged)."""
    ds = data.load(sid, FOLDER)
    mixture = dataset_scene(ds).mixture
    com = last_quarter(ds)["y_com"]
    for a in mixture.species:
        for b in mixture.species:
            higher = (a.density == b.density and a.diameter > b.diameter) or (
                a.diameter == b.diameter and a.density < b.density)
            if higher:
                gap = com.sel(species=a.name) - com.sel(species=b.name)
                assert float(gap.min()) > 0.0, f"{sid}: {a.name} not above {b.name} in every frame of the last quarter"


@pytest.mark.parametrize("pair", PAIRS, ids=["/".join(p) for p in PAIRS])
def test_the_starts_of_a_mixture_reach_the_same_steady_state_within_the_seed_noise(pair):
    runs = [data.load(sid, FOLDER) for sid in pair]
    for name in species_of(runs[0]):
        values = [steady_value(ds["y_com"].sel(species=name)) for ds in runs]
        # one run's steady value scatters by sem sqrt(n) from seed to seed; the means of n seeds by sem
        seed_sems = [float(last_quarter(ds)["y_com_sem"].sel(species=name).mean()) for ds in runs]
        noise = math.sqrt(sum(s**2 for s in seed_sems) + sum(sem**2 for _, sem in values))
        (a, _), (b, _) = values
        assert abs(a - b) <= 3 * noise, f"{pair}: steady y_com of {name} {a:.3f} vs {b:.3f} d, noise {noise:.3f} d"
