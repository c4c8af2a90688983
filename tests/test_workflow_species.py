"""The whole workflow with the real ``snakemake`` on a tiny ternary config (config/test-species.yaml):
species through the DEM, the reduction, the fits, the held-out predictions and the summary."""

import csv
import json
import subprocess

import numpy as np
import pytest
import xarray as xr

from test_workflow import ROOT

SCENES = ("ternary_mixed_th25", "ternary_large-medium-small_th25")
NAMES = ["small", "medium", "large"]


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    work = tmp_path_factory.mktemp("species-workflow")
    cmd = ["snakemake", "-s", str(ROOT / "Snakefile"), "--directory", str(work),
           "--configfile", str(ROOT / "config" / "test-species.yaml"), "--cores", "2"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    return work


@pytest.mark.parametrize("sid", SCENES)
def test_fields_have_every_species_with_fractions_summing_to_one(work, sid):
    meta = json.loads((work / "results" / sid / "dem" / "metadata.json").read_text())
    assert meta["species"] == {"1": "small", "2": "medium", "3": "large"} and meta["densities"]["2"] == 2.0
    assert set(meta["contact"]["restitution_per_pair"]) == {
        "small-small", "small-medium", "small-large", "medium-medium", "medium-large", "large-large",
        "small-base", "medium-base", "large-base"}
    with xr.open_dataset(work / "results" / sid / "fields.nc") as fields:
        assert list(fields.species.values) == NAMES and "f_L" not in fields
        total = fields.f.sum("species").values
        occupied = fields.phi.values > 0.05
        np.testing.assert_allclose(total[occupied], 1.0, rtol=1e-12)
    with xr.open_dataset(work / "results" / sid / "prediction.nc") as prediction:
        np.testing.assert_allclose(prediction.f.sum("species").values, 1.0, atol=1e-13)


def test_metrics_fits_and_summary_are_per_species(work):
    for sid in SCENES:
        metrics = json.loads((work / "results" / sid / "metrics.json").read_text())
        assert sorted(metrics["rms_y_com"]) == sorted(NAMES)
        held = json.loads((work / "results" / sid / "heldout" / "metrics.json").read_text())
        assert held["scene"]["name"] == sid and sorted(held["rms_y_com"]) == sorted(NAMES)
    with open(work / "results" / "summary" / "summary.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["name"] for r in rows] == list(SCENES)
    for name in NAMES:
        assert all(float(r[f"rms_y_com_{name}"]) >= 0 and r[f"heldout_rms_y_com_{name}"] for r in rows)
    assert (work / "results" / "summary" / "summary.png").is_file()
