"""Several DEM seeds per scene and per-block scene sections, in the sweep and in the real workflow.

The workflow is run with the real ``snakemake`` command in a temporary working directory; only the
scene-file jobs run for real (no DEM), the rest is a dry run.
"""

import copy
import re

import pytest
import yaml

from pysegregate.scene import SceneError
from pysegregate.sweep import build_scenes, dem_runs, scene_seeds

from test_workflow import job_counts, read_config, snakemake, valid

MIXED = "r1.25_fL0.5_mixed_th25"


def seeded_config(seeds):
    config = read_config("test.yaml")
    config["sweep"] = [{"size_ratios": [1.25], "initial": ["lnb", "mixed"], "f_large": [0.5],
                        "angles_deg": [25.0], "seeds": seeds}]
    return config


def test_several_seeds_give_one_dem_run_per_seed_and_keep_the_scene_ids():
    config = valid(seeded_config([3, 1, 2]))
    scenes = build_scenes(config)
    assert list(scenes) == ["r1.25_fL0.5_lnb_th25", MIXED]
    seeds = scene_seeds(config)
    assert seeds[MIXED] == (3, 1, 2)
    assert dem_runs(seeds[MIXED]) == {"dem_seed3": 3, "dem_seed1": 1, "dem_seed2": 2}
    # the scene itself is unchanged: each run's own dem.seed is set by the workflow
    assert scenes[MIXED]["dem"] == read_config("test.yaml")["scene"]["dem"]


def test_no_seeds_or_one_seed_keep_the_single_dem_folder():
    assert dem_runs(None) == {"dem": None}
    assert dem_runs((7,)) == {"dem": None}
    scenes = build_scenes(valid(seeded_config([7])))
    assert {scene["dem"]["seed"] for scene in scenes.values()} == {7}
    default = build_scenes(valid(read_config("test.yaml")))
    assert all("seed" not in scene["dem"] for scene in default.values())


def test_a_scene_listed_twice_with_other_seeds_is_rejected():
    config = seeded_config([1, 2])
    config["sweep"].append({**copy.deepcopy(config["sweep"][0]), "seeds": [1, 2, 3]})
    with pytest.raises(SceneError, match="both give scene id .* different values, seeds, scene sections or fields_from"):
        build_scenes(valid(config))
    config["sweep"][1]["seeds"] = [1, 2]
    assert len(build_scenes(valid(config))) == 2


def test_block_scene_sections_merge_key_by_key_over_the_shared_ones():
    config = valid(read_config("reference.yaml"))
    scenes = build_scenes(config)
    shared = config["scene"]["dem"]
    # what a block of the reference config sets (box and seed asserted below)
    own = ("run_time", "start", "base_diameter", "outcome", "box", "seed")
    boxes = {f"r{r}_fL0.5_lnb_th25_{tag}": box for r in ("2", "1.25")
             for tag, box in (("paper-box", ({"x": 20.0, "y": 20.0}, 30.0)), ("tall", (shared["box"], 30.0)))}
    for sid, scene in scenes.items():
        dem = scene["dem"]
        box, height = boxes.get(sid, (shared["box"], config["scene"]["flow"]["height"]))
        assert (dem["box"], scene["flow"]["height"]) == (box, height)
        assert dem.get("seed") == (1 if sid in boxes else None)  # one run each, of seed 1
        assert {k: v for k, v in dem.items() if k not in own} == {k: v for k, v in shared.items() if k not in own}
    run_time = {sid: scene["dem"]["run_time"] for sid, scene in scenes.items() if sid not in boxes}
    # in the reference box, r = 1.25 from LNB segregates slowest and runs longest, at f_L = 0.25
    # longest of all (its few large grains cross the whole layer); r = 2 is the fastest
    assert run_time["r1.25_fL0.25_lnb_th25"] == max(run_time.values())
    assert run_time["r1.25_fL0.5_lnb_th25"] > run_time["r1.5_fL0.5_lnb_th25"] > run_time["r2_fL0.5_lnb_th25"]
    assert run_time["r2_fL0.5_lnb_th25"] == min(run_time.values())
    # a layer twice as deep segregates for longer: each box variant outlasts its reference-box scene
    for sid in boxes:
        assert scenes[sid]["dem"]["run_time"] > run_time[sid.rsplit("_", 1)[0]], sid
    # the paper's protocol (tilt from rest) but where a bed jams, and in the ramp variants
    start = {sid: scene["dem"]["start"] for sid, scene in scenes.items()}
    ramped = {sid for sid, s in start.items() if s["method"] == "ramp"}
    assert ramped == {"r2_fL0.5_lnb_th25_ramp", "r1.5_fL0.5_lnb_th25_ramp", "r2_fL0.5_snb_th25", "r2_fL0.5_mixed_th25"}
    assert start["r2_fL0.5_snb_th25"] == {"method": "ramp", "surface_velocity": 0.25}
    assert {sid for sid, scene in scenes.items() if "base_diameter" in scene["dem"]} == {"r2_fL0.5_lnb_th25_base-large"}


@pytest.mark.parametrize("seeds, words", [([0, 1], "0 is less than the minimum of 1"), ([1, 1], "non-unique"),
                                          ([], "should be non-empty")])
def test_bad_seeds_are_refused_naming_the_key(seeds, words):
    with pytest.raises(Exception, match="Error validating config file") as err:
        valid(seeded_config(seeds))
    assert words in str(err.value) and "seeds" in str(err.value)


def test_reference_campaign_dag_runs_three_seeds_of_every_scene_and_averages_them(tmp_path):
    proc = snakemake(tmp_path, "-n", "-p", "--cores", "2", configfile="reference.yaml")
    counts = job_counts(proc.stdout)
    # the 11 scenes and 3 protocol variants, 3 seeds each; the two box variants at r = 2 and 1.25,
    # one run each
    assert (counts["scene_file"], counts.get("dem", 0), counts["dem_seed"], counts["reduce"]) == (18, 4, 42, 18)
    reduce_cmd = re.search(rf"pysegregate reduce (.*?) --settings results/{MIXED}/", proc.stdout).group(1)
    assert reduce_cmd.split() == [f"results/{MIXED}/dem_seed{k}" for k in (1, 2, 3)]
    # the DEM runs start in sweep order: the protocol study (r = 2, then 1.5, from LNB) first
    priority = {}
    for block in re.findall(r"rule dem(?:_seed)?:\n(.*?)\n\n", proc.stdout, flags=re.S):
        scene = re.search(r"scene=([^,\s]+)", block).group(1)
        priority[scene] = int(re.search(r"priority: (\d+)", block).group(1))
    order = sorted(priority, key=priority.get, reverse=True)
    assert order[:5] == ["r2_fL0.5_lnb_th25", "r2_fL0.5_lnb_th25_ramp", "r1.5_fL0.5_lnb_th25",
                         "r1.5_fL0.5_lnb_th25_ramp", "r2_fL0.5_lnb_th25_base-large"]


def test_each_seed_gets_its_own_dem_scene_file(tmp_path):
    (tmp_path / "seeds.yaml").write_text(yaml.safe_dump(seeded_config([4, 9])))
    targets = [f"results/{MIXED}/dem_seed{k}.yaml" for k in (4, 9)]
    snakemake(tmp_path, *targets, "--cores", "1", "--configfile", str(tmp_path / "seeds.yaml"), configfile=None)
    dem = [yaml.safe_load((tmp_path / target).read_text()) for target in targets]
    assert [scene["dem"]["seed"] for scene in dem] == [4, 9]
    # apart from the seed, the two runs are the same scene
    for scene in dem:
        del scene["dem"]["seed"]
    assert dem[0] == dem[1] and dem[0]["name"] == MIXED
