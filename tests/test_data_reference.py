"""Physics of the shipped reference DEM data (data/, data/v1/), scene by scene.

Two campaigns are shipped: the first (config/reference-v1.yaml, data/v1/) is complete, and a
missing file is a failure; the current one (config/reference.yaml, data/) ships its scenes as they
finish, and every shipped file must be a scene of its config, listed in docs/reference-data.md.
Every scene must be steady (pysegregate.data.steady_state) - except one that the docs mark "not
steady" (a run shipped as far as it went, which every file that ends before its config's run_time
is, or one that did not level off in its run) -,
segregated the right way, with a bulk solids fraction and an effective friction that a steady
chute flow at 25 degrees must have; the three starts of a size ratio, where all three are
shipped, must reach the same steady state within the seed-to-seed noise measured on the mixed
start's seeds.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from pysegregate import data
from pysegregate.analysis import Window
from pysegregate.analysis.fields import bulk_mask
from pysegregate.sweep import build_scenes, scene_seeds

from test_workflow import read_config, valid

DOCS = Path(__file__).resolve().parents[1] / "docs" / "reference-data.md"
#: config file -> shipped folder of each campaign
CAMPAIGNS = {"reference.yaml": data.campaign_directory(), "reference-v1.yaml": data.campaign_directory("v1")}
SCENES = {config: build_scenes(valid(read_config(config))) for config in CAMPAIGNS}
SEEDS = scene_seeds(valid(read_config("reference.yaml")))
LISTED = {folder: data.available(folder) for folder in CAMPAIGNS.values()}  # each listing opens every file
SHIPPED = [(folder, sid) for folder, ids in LISTED.items() for sid in ids]
SHIPPED_IDS = [f"{folder.name}/{sid}" for folder, sid in SHIPPED]


#: current-campaign scenes whose docs row says "not steady" (a run shipped as far as it went, or
#: one that did not level off in its run_time; one run of a costly box variant, say)
NOT_STEADY = {line.split("`")[1] for line in DOCS.read_text().splitlines()
              if line.startswith("| `") and "not steady" in line.split("|")[2]}


def documented_not_steady(folder, sid) -> bool:
    return folder == CAMPAIGNS["reference.yaml"] and sid in NOT_STEADY


FINISHED = [(folder, sid) for folder, sid in SHIPPED if not documented_not_steady(folder, sid)]
FINISHED_IDS = [f"{folder.name}/{sid}" for folder, sid in FINISHED]
COMPLETE_STARTS = [(folder, ratio) for folder, ids in LISTED.items()
                   for ratio in sorted({sid.split("_")[0] for sid in ids})
                   if all(f"{ratio}_fL0.5_{start}_th25" in ids for start in ("lnb", "snb", "mixed"))]
TAN_THETA = math.tan(math.radians(25.0))
# bulk solids fraction of a dense flow of frictional spheres at 25 deg, I ~ 0.1 to 0.4: 0.55 to
# 0.60 for stiff grains (GDR MiDi 2004, Eur. Phys. J. E 14, 341; Jop et al. 2006); soft contacts
# (kn = 2e4 m g/d) overlap by up to ~1e-3 d under the 15 d overburden, which raises phi by < 0.01
PHI_RANGE = (0.54, 0.62)
# tau / P_zz = tan(theta) exactly in a steady, uniform layer (the x and y momentum balances of
# the periodic box); what is left is the bin-level error of the per-grain stress (a grain's
# stress is put in the bin of its centre) and the noise of the last quarter: 0.03 is 6 %
MU_TOLERANCE = 0.03


def test_every_scene_of_the_first_campaign_is_shipped():
    assert sorted(LISTED[CAMPAIGNS["reference-v1.yaml"]]) == sorted(SCENES["reference-v1.yaml"])


def test_every_shipped_scene_of_the_current_campaign_is_one_of_its_scenes_and_documented():
    shipped = LISTED[CAMPAIGNS["reference.yaml"]]
    assert set(shipped) <= set(SCENES["reference.yaml"])
    docs = DOCS.read_text()
    for sid in shipped:
        assert f"`{sid}`" in docs, f"docs/reference-data.md does not list the shipped scene {sid}"
        n_seeds = int(data.load(sid).attrs["n_seeds"])
        assert n_seeds == len(SEEDS[sid]), f"{sid}: the config runs {len(SEEDS[sid])} seeds, the file has {n_seeds}"


def test_the_current_campaign_runs_three_seeds_per_scene_of_the_standard_box():
    """Only the box-size variants (tags paper-box, tall: one run each, hours of CPU) have fewer."""
    for sid, seeds in SEEDS.items():
        assert len(seeds) >= 3 or sid.endswith(("_paper-box", "_tall")), f"{sid}: seeds {seeds}"


def last_quarter(ds):
    return ds.isel(time=slice(3 * ds.sizes["time"] // 4, None))


@pytest.mark.parametrize(("folder", "sid"), SHIPPED, ids=SHIPPED_IDS)
def test_each_scene_ran_until_steady(folder, sid):
    ds = data.load(sid, folder)
    state = data.steady_state(ds)
    if folder == CAMPAIGNS["reference.yaml"] and float(ds["time"][-1]) < SCENES["reference.yaml"][sid]["dem"]["run_time"]:
        assert documented_not_steady(folder, sid), f"{sid} ends before its run_time; its docs row must say 'not steady'"
    if documented_not_steady(folder, sid):
        assert not state.steady, f"{sid} is steady: its docs row must not say 'not steady'"
        return
    assert state.flowing, f"{sid}: the flow did not keep flowing"
    assert state.levelled, (f"{sid}: y_com_L still drifts by {state.drift:.3f} d between the last two quarters "
                            f"(2 sem = {2 * state.drift_sem:.3f} d, 5 % of the change = {0.05 * abs(state.total_change):.3f} d)")


@pytest.mark.parametrize(("folder", "sid"), FINISHED, ids=FINISHED_IDS)
def test_large_grains_end_above_small_ones(folder, sid):
    end = last_quarter(data.load(sid, folder))
    gap = end["y_com_L"] - end["y_com_S"]
    # every frame of the last quarter, not only the mean
    assert float(gap.min()) > 0.0
    assert float(gap.mean()) > 10 * float(gap.std()) / math.sqrt(gap.size)


@pytest.mark.parametrize(("folder", "sid"), FINISHED, ids=FINISHED_IDS)
def test_bulk_solids_fraction_and_friction_of_a_steady_chute_flow(folder, sid):
    ds = data.load(sid, folder)
    end = last_quarter(ds)
    bulk = bulk_mask(ds, Window())
    phi = float(end["phi"].values[:, bulk].mean())
    assert PHI_RANGE[0] < phi < PHI_RANGE[1], f"{sid}: bulk phi = {phi:.3f}"
    assert "shear_stress" in ds, f"{sid}: the campaign dumps stresses, the fields have none"
    tau = np.abs(end["shear_stress"].values[:, bulk]).mean()
    pressure = end["pressure"].values[:, bulk].mean()
    assert tau / pressure == pytest.approx(TAN_THETA, abs=MU_TOLERANCE), f"{sid}: tau/P_zz = {tau / pressure:.3f}"


def steady_value(series):
    """Mean of a time series over its last quarter and its standard error (5 blocks of the quarter)."""
    blocks = [b.mean() for b in np.array_split(last_quarter(series).values, 5)]
    return float(np.mean(blocks)), float(np.std(blocks, ddof=1) / math.sqrt(5))


@pytest.mark.parametrize(("folder", "ratio"), COMPLETE_STARTS, ids=[f"{f.name}/{r}" for f, r in COMPLETE_STARTS])
def test_the_three_starts_reach_the_same_steady_state_within_the_seed_noise(folder, ratio):
    ids = {start: f"{ratio}_fL0.5_{start}_th25" for start in ("lnb", "snb", "mixed")}
    runs = {start: data.load(sid, folder) for start, sid in ids.items()}
    mixed = runs["mixed"]
    n_seeds = int(mixed.attrs["n_seeds"])
    assert n_seeds >= 3 and "y_com_L_sem" in mixed
    # one run's steady value scatters by sem * sqrt(n) from seed to seed (measured on the mixed starts)
    seed_sem = float(last_quarter(mixed)["y_com_L_sem"].mean())
    one_run = seed_sem * math.sqrt(n_seeds)
    values = {start: steady_value(ds["y_com_L"]) for start, ds in runs.items()}
    for start in ("lnb", "snb"):
        (value, sem), (ref, ref_sem) = values[start], values["mixed"]
        noise = math.sqrt(one_run**2 + seed_sem**2 + sem**2 + ref_sem**2)
        assert abs(value - ref) <= 3 * noise, (
            f"{ratio}: steady y_com_L from {start} {value:.3f} d, mixed {ref:.3f} d, noise {noise:.3f} d")
    # and the steady state is the same scene: the scene attributes agree apart from the start
    scenes = [yaml.safe_load(ds.attrs["scene"]) for ds in runs.values()]
    assert len({s["dem"]["box"]["x"] for s in scenes}) == 1 and len({s["flow"]["height"] for s in scenes}) == 1


@pytest.mark.parametrize(("folder", "sid"), SHIPPED, ids=SHIPPED_IDS)
def test_shipped_coordinates_carry_no_fill_value(folder, sid):
    import netCDF4

    with netCDF4.Dataset(data.path(sid, folder)) as raw:
        for name in ("time", "y"):
            assert not hasattr(raw[name], "_FillValue"), f"{sid}: coordinate {name} has a _FillValue"
