"""The Snakemake workflow without running stages: config schema, sweep, dry runs, lint.

The workflow is run with the real ``snakemake`` command in a temporary working directory
(``--directory``), so nothing is written into the repository.
"""

import copy
import re
import subprocess
from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate

from pysegregate.scene import SceneError
from pysegregate.sweep import STAGE_SECTIONS, build_scenes, held_out_peers, scene_id, stage_settings

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "config" / "schema" / "config.schema.yaml"


def read_config(name):
    return yaml.safe_load((ROOT / "config" / name).read_text())


def snakemake(workdir, *args, configfile="config.yaml", check=True):
    """Run the repository's workflow in ``workdir``; return the finished process."""
    cmd = ["snakemake", "-s", str(ROOT / "Snakefile"), "--directory", str(workdir)]
    if configfile:
        cmd += ["--configfile", str(ROOT / "config" / configfile)]
    proc = subprocess.run(cmd + list(args), capture_output=True, text=True, timeout=120)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd + list(args))} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc


def job_counts(output):
    """Parse the 'Job stats' table of a dry run into {rule: count}."""
    table = output.split("Job stats:", 1)[1].splitlines()[3:]
    counts = {}
    for line in table:
        fields = line.split()
        if len(fields) != 2 or fields[0] == "total":
            break
        counts[fields[0]] = int(fields[1])
    return counts


def valid(config):
    config = copy.deepcopy(config)
    validate(config, str(SCHEMA))
    return config


# ------------------------------------------------------------------------------------- sweep


def test_scene_ids_are_explicit_strings_without_float_noise():
    assert scene_id(1.25, 0.5, "lnb", 25.0) == "r1.25_fL0.5_lnb_th25"
    assert scene_id(2, 0.75, "mixed", 22.5) == "r2_fL0.75_mixed_th22.5"
    assert scene_id(0.1 + 0.2 + 1, 0.5, "snb", 25) == "r1.3_fL0.5_snb_th25"


def test_sweep_blocks_are_products_and_a_repeated_point_runs_once():
    config = valid(read_config("paper.yaml"))
    scenes = build_scenes(config)
    assert len(scenes) == 11
    # block 1: 3 size ratios x 3 initial configurations at f_L = 0.5; block 2: two compositions
    assert {s["mixture"]["size_ratio"] for s in scenes.values()} == {1.25, 1.5, 2.0}
    assert sorted(sid for sid in scenes if "_fL0.5_" not in sid) == [
        "r1.25_fL0.25_lnb_th25",
        "r1.25_fL0.75_lnb_th25",
    ]
    config["sweep"].append(copy.deepcopy(config["sweep"][0]))
    assert list(build_scenes(config)) == list(scenes)


def test_each_scene_is_the_shared_sections_plus_its_sweep_point():
    config = valid(read_config("config.yaml"))
    scenes = build_scenes(config)
    for sid, scene in scenes.items():
        assert scene["name"] == sid
        m = scene["mixture"]
        assert sid == scene_id(m["size_ratio"], m["f_large"], m["initial"], scene["flow"]["angle_deg"])
        block = next(b for b in config["sweep"] if m["size_ratio"] in b["size_ratios"])
        for section, shared in config["scene"].items():
            if section != "flow":  # a block's own scene sections win key by key
                assert scene[section] == {**shared, **block.get("scene", {}).get(section, {})}
    assert {s["mixture"]["initial"] for s in scenes.values()} == {"lnb", "snb", "mixed"}
    assert {s["dem"]["run_time"] for s in scenes.values()} == {600.0, 1500.0}


def test_stage_settings_hold_only_the_sections_the_stage_reads():
    scene = next(iter(build_scenes(valid(read_config("config.yaml"))).values()))
    dem = stage_settings(scene, "dem")
    assert set(dem) == set(STAGE_SECTIONS["dem"]) & set(scene) == {"mixture", "flow", "dem"}
    assert dem["dem"] == scene["dem"]
    scene["reduce"] = {"bin_width": 0.5}
    assert stage_settings(scene, "reduce") == {"reduce": {"bin_width": 0.5}}


def test_held_out_peers_are_the_other_scenes_of_the_same_size_ratio():
    peers = held_out_peers(valid(read_config("paper.yaml")))
    assert len(peers) == 11
    # r = 1.25: three initial configurations and two more compositions; r = 1.5 and 2: three each
    assert sorted(peers["r1.25_fL0.5_lnb_th25"]) == ["r1.25_fL0.25_lnb_th25", "r1.25_fL0.5_mixed_th25",
                                                     "r1.25_fL0.5_snb_th25", "r1.25_fL0.75_lnb_th25"]
    assert peers["r2_fL0.5_mixed_th25"] == ["r2_fL0.5_lnb_th25", "r2_fL0.5_snb_th25"]
    for sid, others in peers.items():
        assert sid not in others and others
        assert {o.split("_")[0] for o in others} == {sid.split("_")[0]}
    config = valid(read_config("test.yaml"))
    config["sweep"].append({"size_ratios": [1.5], "initial": ["lnb"], "f_large": [0.5], "angles_deg": [25.0]})
    assert held_out_peers(config)["r1.5_fL0.5_lnb_th25"] == []


def test_a_tagged_block_is_a_variant_with_its_own_ids_and_held_out_group():
    config = valid(read_config("test.yaml"))
    variant = {**copy.deepcopy(config["sweep"][0]), "tag": "ramp", "scene": {"dem": {"start": {"method": "ramp"}}}}
    config["sweep"].append(variant)
    scenes = build_scenes(valid(config))
    assert list(scenes) == ["r2_fL0.5_lnb_th25", "r2_fL0.5_mixed_th25", "r2_fL0.5_lnb_th25_ramp", "r2_fL0.5_mixed_th25_ramp"]
    assert scenes["r2_fL0.5_lnb_th25_ramp"]["dem"]["start"] == {"method": "ramp"}
    assert "start" not in scenes["r2_fL0.5_lnb_th25"]["dem"]
    peers = held_out_peers(config)
    assert peers["r2_fL0.5_lnb_th25"] == ["r2_fL0.5_mixed_th25"]
    assert peers["r2_fL0.5_lnb_th25_ramp"] == ["r2_fL0.5_mixed_th25_ramp"]
    config["sweep"][-1]["tag"] = "Ramp!"
    with pytest.raises(Exception, match="Ramp!"):
        valid(config)


def test_two_sweep_points_with_the_same_id_are_rejected():
    config = valid(read_config("config.yaml"))
    config["sweep"][0]["size_ratios"] = [2.0, 2.0000001]
    with pytest.raises(SceneError, match="both give scene id 'r2_"):
        build_scenes(config)


# ------------------------------------------------------------------------------------ schema

# (where to change the default config, bad value, words the message must contain)
BAD_CONFIGS = [
    (("sweep",), [], "'sweep'"),
    (("sweep", 0, "size_ratios"), [0.5], "size_ratios"),
    (("sweep", 0, "size_ratios"), "2", "size_ratios"),
    (("sweep", 0, "initial"), ["top"], "initial"),
    (("sweep", 0, "f_large"), [1.0], "f_large"),
    (("sweep", 0, "angles_deg"), [95.0], "angles_deg"),
    (("sweep", 0, "angles_deg"), [25.0, 25.0], "angles_deg"),
    (("sweep", 0, "colour"), ["red"], "colour"),
    (("scene", "flow", "angle_deg"), 20.0, "angle_deg"),
    (("scene", "flow", "height"), -1.0, "height"),
    (("scene", "mixture"), {"size_ratio": 2}, "mixture"),
    (("analysis", "calibrate", "free"), ["alpha0"], "free"),
    (("analysis", "compare", "level"), 1.0, "level"),
    (("resources", "dem_ranks"), 0, "dem_ranks"),
    (("resources", "cores"), 2, "cores"),
]

# invalid only in the full scene check of pysegregate.load_scene (closure models, ranges)
BAD_SCENES = [
    (("scene", "segregation"), {"model": "magic"}, "segregation.model"),
    (("scene", "diffusion"), {"model": "constant", "D": -1.0}, "diffusion.D"),
    (("scene", "rheology", "mu_s"), -0.3, "rheology.mu_s"),
    (("scene", "continuum", "cells"), 2, "continuum.cells"),
]


def set_key(config, path, value):
    node = config
    for key in path[:-1]:
        node = node.setdefault(key, {}) if isinstance(node, dict) else node[key]
    node[path[-1]] = value
    return config


@pytest.mark.parametrize("path, value, words", BAD_CONFIGS, ids=lambda x: str(x))
def test_config_schema_names_the_bad_key(path, value, words):
    config = set_key(read_config("config.yaml"), path, value)
    with pytest.raises(Exception, match="Error validating config file") as err:
        validate(config, str(SCHEMA))
    assert words in str(err.value)


@pytest.mark.parametrize("path, value, words", BAD_SCENES, ids=lambda x: str(x))
def test_scene_check_names_the_bad_key(path, value, words):
    config = set_key(valid(read_config("config.yaml")), path, value)
    with pytest.raises(SceneError, match=re.escape(f"'{words}'")):
        build_scenes(config)


def test_every_schema_key_has_a_description_and_a_type():
    def walk(node, where):
        if isinstance(node, dict):
            if "properties" in node:
                for key, sub in node["properties"].items():
                    assert "description" in sub or "$ref" in sub, f"{where}.{key}"
                    assert {"type", "$ref", "enum", "allOf"} & set(sub), f"{where}.{key}"
            for key, sub in node.items():
                walk(sub, f"{where}.{key}")
        elif isinstance(node, list):
            for sub in node:
                walk(sub, where)

    walk(yaml.safe_load(SCHEMA.read_text()), "config")


def test_the_workflow_reports_a_bad_config_by_key(tmp_path):
    config = set_key(read_config("config.yaml"), ("sweep", 0, "f_large"), [1.5])
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(config))
    proc = snakemake(tmp_path, "-n", "--configfile", str(tmp_path / "bad.yaml"), configfile=None,
                     check=False)
    assert proc.returncode != 0
    assert "f_large" in proc.stderr + proc.stdout


# ---------------------------------------------------------------------------------- dry runs


PER_SCENE = ("scene_file", "dem_scene", "reduce_settings", "dem", "reduce", "calibrate", "model_scene",
             "solve", "compare", "figures")
# the held-out chain of each scene that shares its size ratio with another scene
HELDOUT = ("heldout_calibrate", "heldout_model_scene", "heldout_solve", "heldout_compare", "heldout_figure")
PER_SWEEP = ("summary_table", "summary_figure", "all")


@pytest.mark.parametrize("configfile, scenes", [("config.yaml", 5), ("paper.yaml", 11), ("test.yaml", 2)])
def test_dry_run_job_counts_per_rule(tmp_path, configfile, scenes):
    proc = snakemake(tmp_path, "-n", "--cores", "2", configfile=configfile)
    expected = {**{rule: scenes for rule in PER_SCENE + HELDOUT}, **{rule: 1 for rule in PER_SWEEP}}
    assert job_counts(proc.stdout) == expected


def test_a_scene_alone_at_its_size_ratio_has_no_held_out_chain_and_says_why(tmp_path):
    config = read_config("test.yaml")
    config["sweep"].append({"size_ratios": [1.5], "initial": ["lnb"], "f_large": [0.5], "angles_deg": [25.0]})
    (tmp_path / "one.yaml").write_text(yaml.safe_dump(config))
    proc = snakemake(tmp_path, "-n", "--cores", "2", "--configfile", str(tmp_path / "one.yaml"), configfile=None)
    expected = {**{r: 3 for r in PER_SCENE}, **{r: 2 for r in HELDOUT}, **{r: 1 for r in PER_SWEEP}}
    assert job_counts(proc.stdout) == expected
    assert "no held-out prediction for r1.5_fL0.5_lnb_th25: it is the only scene with size_ratio = 1.5" in proc.stdout + proc.stderr
    # asked for explicitly, its held-out fit is refused with the reason
    proc = snakemake(tmp_path, "results/r1.5_fL0.5_lnb_th25/heldout/fit.yaml", "-n", "--configfile",
                     str(tmp_path / "one.yaml"), configfile=None, check=False)
    assert proc.returncode != 0
    assert "no other scene shares its size ratio" in proc.stdout + proc.stderr


def test_slurm_profile_gives_the_dem_its_mpi_ranks(tmp_path):
    # The SLURM executor plugin is not installed here: the dry-run executor replaces it, and the
    # profile's resources still apply.
    proc = snakemake(tmp_path, "-n", "--profile", str(ROOT / "profiles" / "slurm"), "--executor", "dryrun",
                     configfile="paper.yaml")
    assert job_counts(proc.stdout)["dem"] == 11
    dem_jobs = re.findall(r"rule dem:.*?resources: ([^\n]*)", proc.stdout, flags=re.S)
    assert len(dem_jobs) == 11
    for resources in dem_jobs:
        assert "tasks=16" in resources and "runtime=2880" in resources and "slurm_partition=" in resources


def test_lint_is_clean(tmp_path):
    proc = snakemake(tmp_path, "--lint")
    assert "Congratulations, your workflow is in a good condition!" in proc.stdout + proc.stderr
