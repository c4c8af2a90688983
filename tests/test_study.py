"""The speed-accuracy study: its small preset end to end (table, figure, resume), the error
measures on fields with known differences, case expansion and config errors."""

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pysegregate.cli import main
from pysegregate.io import read_netcdf, read_yaml
from pysegregate.scene import SceneError
from pysegregate.study import case_errors, load_study, run_study, set_path, stage_cases, write_synthetic_run
from pysegregate.study.cases import expand_cases

SMALL = Path(__file__).resolve().parents[1] / "config" / "study-small.yaml"


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """The CI preset, run once for the module."""
    folder = tmp_path_factory.mktemp("study")
    with np.errstate(all="raise"):
        table = run_study(SMALL, folder)
    return folder, table


def test_small_preset_table_has_every_knob_positive_costs_finite_errors(small_study):
    folder, table = small_study
    config = read_yaml(SMALL)
    for stage, settings in config["stages"].items():
        knobs = set(table.knob.values[table.stage.values == stage])
        assert set(settings["knobs"]) | {"reference", "preset"} == knobs, stage
        expected_rows = 1 + sum(len(v) for v in settings["knobs"].values()) + 1
        assert int(np.sum(table.stage.values == stage)) == expected_rows
    assert np.all(table.wall_time_s.values > 0) and np.all(table.cost_count.values > 0)
    for name in ("err_y_com_L_max", "err_y_com_L_rms", "err_f_L_rms", "err_f_L_max", "noise_y_com_L", "noise_f_L"):
        assert np.all(np.isfinite(table[name].values)), name
    ref = table.is_reference.values.astype(bool)
    assert int(ref.sum()) == len(config["stages"])  # one reference per stage, no knob value repeats it here
    for name in ("err_y_com_L_max", "err_f_L_rms", "err_f_L_max"):
        assert np.all(table[name].values[ref] == 0.0)
    assert np.all(table.err_f_L_rms.values[~ref] > 0.0)
    assert np.all(table.err_y_com_L_max.values[~ref & (table.stage.values == "continuum")] > 0.0)
    for stage in config["stages"]:
        assert f"reference_{stage}" in table.attrs


def test_small_preset_numbers_behave_as_the_numerics_say(small_study):
    _, table = small_study
    rows = table.to_dataframe().set_index(["stage", "knob", "value"])
    cont = rows.loc["continuum"]
    # first-order-ish convergence in cells: halving the cell size cuts the f_L error by at least 2
    assert cont.loc[("continuum.cells", "25"), "err_f_L_rms"] > 2 * cont.loc[("continuum.cells", "50"), "err_f_L_rms"]
    # the quasi-steady model is cheaper than the transient reference
    assert cont.loc[("momentum.model", "quasi_steady"), "cost_count"] < cont.loc[("reference", "reference"), "cost_count"]
    red = rows.loc["reduction"]
    # centres of mass come from grain centres: the bin width cannot change them
    assert red.loc[("reduce.bin_width", "2"), "err_y_com_L_max"] == 0.0
    # two seeds: a seed-to-seed noise is measured, and it is the same data for every bin width
    assert red.loc[("reference", "reference"), "noise_y_com_L"] > 0
    assert red.loc[("reduce.bin_width", "2"), "noise_y_com_L"] == red.loc[("reference", "reference"), "noise_y_com_L"]
    # wider bins average more grains: less noise in f_L
    assert red.loc[("reduce.bin_width", "2"), "noise_f_L"] < red.loc[("reference", "reference"), "noise_f_L"]
    assert np.isfinite(red["truth_err_f_L_rms"]).all() and np.isnan(cont["truth_err_f_L_rms"]).all()


def test_outputs_round_trip_and_a_rerun_reuses_every_case(small_study):
    folder, table = small_study
    assert read_netcdf(folder / "study.nc").equals(table)
    lines = (folder / "study.csv").read_text().splitlines()
    assert any(line.startswith("# reference_continuum:") for line in lines)
    header = next(line for line in lines if not line.startswith("#")).split(",")
    assert header[:3] == ["stage", "knob", "value"] and len(lines) == sum(1 for l in lines if l.startswith("#")) + 1 + table.sizes["case"]
    assert (folder / "cost_error.png").stat().st_size > 10000
    costs = sorted(folder.glob("cases/*/*/*/cost.json"))
    stamps = [p.stat().st_mtime_ns for p in costs]
    again = run_study(SMALL, folder)
    assert [p.stat().st_mtime_ns for p in costs] == stamps  # nothing re-run
    np.testing.assert_array_equal(again.wall_time_s.values, table.wall_time_s.values)


def _fields(offset_com=0.0, offset_f=0.0, y=np.arange(0.5, 10.0), t=np.linspace(0.0, 100.0, 11)):
    f = 0.5 + 0.04 * (y[None, :] - 5.0) + 0.0 * t[:, None] + offset_f
    return xr.Dataset({"f_L": (("time", "y"), f), "y_com_L": ("time", 5.0 + 0.01 * t + offset_com)},
                      coords={"time": t, "y": y})


def test_errors_are_exact_on_known_differences():
    ref = _fields()
    assert case_errors([ref], [ref])["err_f_L_max"] == 0.0
    out = case_errors([_fields(offset_com=0.3, offset_f=0.01)], [ref])
    assert out["err_y_com_L_max"] == pytest.approx(0.3) and out["err_y_com_L_rms"] == pytest.approx(0.3)
    assert out["err_f_L_rms"] == pytest.approx(0.01) and out["err_f_L_max"] == pytest.approx(0.01)
    # a linear field on a coarser grid interpolates exactly; only the shared heights are compared
    coarse = _fields(y=np.arange(1.0, 10.0, 2.0), t=np.linspace(0.0, 100.0, 5))
    out = case_errors([coarse], [ref], y_window=(2.0, 8.0))
    assert out["err_f_L_max"] == pytest.approx(0.0, abs=1e-14) and out["n_heights"] == 6 and out["n_times"] == 11
    # seeds +-0.1 about the reference: no bias, noise = sample std
    seeds = case_errors([_fields(offset_com=0.1), _fields(offset_com=-0.1)], [ref])
    assert seeds["err_y_com_L_max"] == pytest.approx(0.0, abs=1e-14)
    assert seeds["noise_y_com_L"] == pytest.approx(0.1 * np.sqrt(2.0))
    with pytest.raises(ValueError, match="share no output time"):
        case_errors([_fields(t=np.linspace(200.0, 300.0, 3))], [ref])


def test_cases_are_one_knob_at_a_time_and_model_switch_drops_parameters():
    base = {"mixture": {"size_ratio": 1.5, "f_large": 0.5}, "momentum": {"model": "transient", "slip_velocity": 0.2}}
    cases = expand_cases("continuum", base, {"continuum.cells": 400},
                         {"continuum.cells": [100], "momentum.model": ["quasi_steady"],
                          "stiff": [{"label": "soft", "set": {"continuum.cells": 50, "continuum.rtol": 1e-3}}]})
    assert [c.knob for c in cases] == ["reference", "continuum.cells", "momentum.model", "stiff"]
    assert cases[1].scene["continuum"] == {"cells": 100}
    assert cases[2].scene["momentum"] == {"model": "quasi_steady"} and cases[2].scene["continuum"]["cells"] == 400
    assert cases[3].scene["continuum"] == {"cells": 50, "rtol": 1e-3} and cases[3].label == "soft"
    assert len({c.case_id for c in cases}) == 4
    same = expand_cases("continuum", base, {"continuum.cells": 400}, {"continuum.cells": [400]})
    assert same[0].case_id == same[1].case_id  # a knob value equal to the reference is the reference
    assert set_path(base, "momentum.slip_velocity", 0.5)["momentum"] == {"model": "transient", "slip_velocity": 0.5}
    assert base["momentum"]["slip_velocity"] == 0.2  # copies, never in place


@pytest.mark.parametrize("config, message", [
    ({"stages": {"solver": {}}}, "stages.solver is not a stage"),
    ({"stages": {"continuum": {"knob": {}}}}, r"unknown key\(s\) \['knob'\]"),
    ({"stages": {"reduction": {}}}, "needs 'synthetic'"),
    ({"colour": 1}, r"unknown key\(s\) \['colour'\]"),
    ({"presets": {"fast": {"settings": {"flow.height": 10}}}}, "presets.fast.settings.flow.height belongs to no stage"),
])
def test_bad_study_configs_name_the_key(config, message):
    with pytest.raises(SceneError, match=message):
        load_study(config)


def test_bad_knob_values_name_the_knob():
    with pytest.raises(SceneError, match="knob 'stiff': scalar values need a dotted scene path"):
        stage_cases({"stages": {"continuum": {"knobs": {"stiff": [1]}}}}, "continuum")
    with pytest.raises(SceneError, match="knob 'continuum.cells': needs a non-empty list"):
        stage_cases({"stages": {"continuum": {"knobs": {"continuum.cells": 100}}}}, "continuum")


def test_cli_bad_config_exits_2_and_names_the_key(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("stages: {continuum: {knobs: {continuum.cells: [3]}}}\nscene: {mixture: {size_ratio: 1.5, f_large: 0.5}}\n")
    assert main(["study", str(bad), "-o", str(tmp_path / "out")]) == 2
    assert "continuum.cells" in capsys.readouterr().err


def test_synthetic_grains_follow_the_field(tmp_path):
    """Large-grain heights drawn from f_L: their mean is the field's y_com_L (to sampling error)."""
    y = np.arange(0.25, 20.0, 0.5)
    f = np.clip((y - 5.0) / 10.0, 0.0, 1.0)
    f = f * 0.5 / f.mean()
    field = xr.Dataset({"f_L": (("time", "y"), np.vstack([f, f]))}, coords={"time": [0.0, 10.0], "y": y},
                       attrs={"scene": "mixture: {size_ratio: 1.5, f_large: 0.5}\nflow: {height: 20.0, phi: 0.58}\n"})
    folder = write_synthetic_run(field, tmp_path / "syn", 12.0, np.array([0.0, 5.0, 10.0]), seed=3)
    meta = json.loads((folder / "metadata.json").read_text())
    from pysegregate.reduce import reduce_run

    ds = reduce_run(folder, {"bin_width": 1.0})
    exact = float(np.sum(y * f) / np.sum(f))
    n_large = meta["counts"]["2"]
    spread = float(np.sqrt(np.sum((y - exact) ** 2 * f) / np.sum(f)))
    assert ds.y_com_L.values == pytest.approx(exact, abs=4 * spread / np.sqrt(n_large))
    assert np.all(ds.f_L.sel(y=slice(0.0, 4.0)).values < 0.05)  # no large grain centre below y = 5 - r/2
