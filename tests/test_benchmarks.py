"""Every benchmark script runs in its ``--quick`` mode (tiny inputs) and prints its report, so none rots.

The scripts are run as a user runs them, ``python benchmarks/<script>.py --quick``, in a
temporary working folder; the numbers they print are not asserted (they are measurements), only
that each script runs to its end and reports what it is for.
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

# script -> (extra arguments, words its report must contain)
QUICK = {
    "accuracy_cole_hopf.py": ([], "max error"),
    "bench_calibrate.py": ([], "forward solves"),
    "bench_cli_startup.py": ([], "validate"),
    "bench_continuum.py": ([], "BDF/numba"),
    "bench_dem.py": (["--workdir", "{tmp}/dem"], "atom-steps/s"),
    "bench_momentum.py": ([], "cost ratio transient / quasi-steady"),
    "bench_reduce.py": ([], "frames per CPU second"),
    "bench_species.py": ([], "BDF / TR-BDF2"),
    "contact_equivalence.py": (["--workdir", "{tmp}/contact"], "RMS over time of the difference"),
    "kinematics_vs_dem.py": ([], "| scene | kinematics |"),
    "momentum_auto.py": ([], "max E/R"),
    "plumes.py": ([], "grain-number noise"),
    "protocol.py": ([], "| quantity |"),
    "start_from_rest.py": (["--workdir", "{tmp}/rest"], "outcome"),
    "steady_fixed_point.py": ([], "last two outputs"),
    "verdict.py": (["-o", "{tmp}/verdict"], "| scene | Delta (d) | sigma_seed (d) |"),
}


def test_every_script_has_a_quick_run_here():
    scripts = sorted(p.name for p in BENCHMARKS.glob("*.py") if not p.name.startswith("_"))
    assert scripts == sorted(QUICK)
    for name in scripts:
        text = (BENCHMARKS / name).read_text()
        assert "add_quick(" in text, f"{name} has no --quick mode"
        assert not any(f"import {other[:-3]}" in text or f"from {other[:-3]} import" in text
                       for other in scripts if other != name), f"{name} imports another script"


@pytest.mark.parametrize("script", sorted(QUICK))
def test_quick_mode_runs_and_reports(script, tmp_path):
    extra, words = QUICK[script]
    args = [a.format(tmp=tmp_path) for a in extra]
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), "--quick", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert words in done.stdout, done.stdout[-2000:]


def run_verdict(tmp_path, *args):
    return subprocess.run([sys.executable, str(BENCHMARKS / "verdict.py"), *args, "-o", str(tmp_path / "v")],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)


def test_verdict_predicts_only_the_named_scenes_from_the_others(tmp_path):
    from pysegregate import data

    files = [str(data.path(f"r2_fL0.5_{start}_th25", data.campaign_directory("v1"))) for start in ("snb", "mixed")]
    done = run_verdict(tmp_path, *files, "--predict", "r2_fL0.5_mixed_th25", "--kinematics", "quasi_steady",
                       "--cells", "20", "--no-literature")
    assert done.returncode == 0, done.stderr[-3000:]
    rows = (tmp_path / "v" / "verdict.csv").read_text().splitlines()[1:]
    assert len(rows) == 1 and rows[0].startswith("r2_fL0.5_mixed_th25,") and ",r2_fL0.5_snb_th25," in rows[0]
    wrong = run_verdict(tmp_path, *files, "--predict", "r2_fL0.5_lnb_th25")
    assert wrong.returncode != 0 and "--predict: no fields for r2_fL0.5_lnb_th25" in wrong.stderr


def benchmark_module(name):
    """Import a benchmark script (and its _common) as a module."""
    import importlib

    sys.path.insert(0, str(BENCHMARKS))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_verdict_until_judges_every_scene_over_the_same_times(tmp_path):
    import csv

    from pysegregate import data
    from pysegregate.io import read_netcdf

    files = [str(data.path(f"r2_fL0.5_{start}_th25", data.campaign_directory("v1"))) for start in ("snb", "mixed")]
    options = ("--predict", "r2_fL0.5_mixed_th25", "--kinematics", "quasi_steady", "--cells", "20", "--no-literature",
               "--own-fit")
    done = run_verdict(tmp_path, *files, *options, "--until", "700")
    assert done.returncode == 0, done.stderr[-3000:]
    for start in ("snb", "mixed"):
        assert float(read_netcdf(tmp_path / "v" / "until-700" / f"r2_fL0.5_{start}_th25.nc")["time"][-1]) == 700.0
    rows = list(csv.DictReader((tmp_path / "v" / "verdict.csv").read_text().splitlines()))
    assert [(r["target"], r["fitted_on"]) for r in rows] == [("y_com", "r2_fL0.5_snb_th25"),
                                                             ("y_com (own fit)", "r2_fL0.5_mixed_th25")]
    # the separation is read at the end of the cut (the last 10 % of t <= 700), not of the run (1200)
    mixed = read_netcdf(files[1])
    steady_ends = benchmark_module("verdict").steady_ends
    assert float(rows[0]["separation"]) == pytest.approx(steady_ends(mixed.sel(time=slice(None, 700.0)))[2], rel=1e-6)
    assert float(rows[0]["separation"]) < steady_ends(mixed)[2] - 0.05
    # the own fit matches its scene at least as well as the fit to the other start predicts it
    assert float(rows[1]["rms_y_com"]) <= float(rows[0]["rms_y_com"]) + 1e-6
    too_long = run_verdict(tmp_path, *files, "--until", "1e6")
    assert too_long.returncode != 0 and "--until 1e+06: r2_fL0.5_snb_th25 ends at t = " in too_long.stderr


def test_verdict_predicts_a_mixture_from_its_other_start_and_judges_the_species_on_top(tmp_path):
    import csv

    done = run_verdict(tmp_path, "--campaign", "mixtures", "--predict", "ternary_mixed_th25", "--kinematics",
                       "quasi_steady", "transient", "--cells", "20", "--no-literature")
    assert done.returncode == 0, done.stderr[-3000:]
    rows = list(csv.DictReader((tmp_path / "v" / "verdict.csv").read_text().splitlines()))
    assert [r["kinematics"] for r in rows] == ["quasi_steady", "transient"]
    for row in rows:
        assert (row["group"], row["top"], row["bottom"]) == ("1 : 1.5 : 2, density 1 : 1 : 1", "large", "small")
        assert row["fitted_on"] == "ternary_large-medium-small_th25" and int(row["n_seeds"]) == 3
    # held out, the large grains are predicted within the verdict's 10 % of the separation (docs/mixtures.md),
    # and the medium grains are the species missed most
    assert rows[0]["fails"] == "False"
    assert float(rows[0]["rms_y_com"]) < benchmark_module("verdict").FAIL_FRACTION * float(rows[0]["separation"])
    assert rows[0]["worst"] == "medium" and float(rows[0]["rms_y_com_worst"]) > float(rows[0]["rms_y_com"])
    assert float(rows[0]["rms_y_com_worst"]) == pytest.approx(float(rows[0]["rms_y_com_medium"]))
    # the transient momentum balance is binary-only: the row says so instead of a number
    assert "implemented for binary mixtures of equal density only" in rows[1]["error"]


def test_verdict_leaves_the_tagged_variants_out_of_the_reference_data():
    verdict = benchmark_module("verdict")
    from pysegregate import data
    from pysegregate.io import read_netcdf

    for sid in data.available():
        expected = sid.split("_th25")[1].lstrip("_") or None
        assert verdict.tag(sid, read_netcdf(data.path(sid))) == expected, sid
    args = verdict.argparse.Namespace(fields=[], data_dir=None, campaign=None, tags=False)
    assert all(verdict.tag(sid, read_netcdf(p)) is None for sid, p in verdict.reference_files(args).items())


def test_protocol_until_reads_each_run_up_to_that_time():
    protocol = benchmark_module("protocol")
    from pysegregate.dem.outcome import read_history

    run = benchmark_module("_common").tiny_lnb_results("until-") / "dem_seed1"
    history = read_history(run)
    t, u = (np.asarray(history[k]) for k in ("time", "u_x"))
    (whole, coms), (half, half_coms) = protocol.seed_row(run), protocol.seed_row(run, until=20.0)
    kept = u[t <= 20.0]
    assert half["t_peak"] <= 20.0 and half["U_peak"] == pytest.approx(kept.max())
    assert half["U_end"] == pytest.approx(kept[3 * len(kept) // 4:].mean())
    assert whole["U_end"] == pytest.approx(u[3 * len(u) // 4:].mean()) and whole["U_end"] != half["U_end"]
    assert float(half_coms.time[-1]) <= 20.0 < float(coms.time[-1])
    # the same run read to t = 20 is compared with its whole self over those 20 only: no difference
    assert protocol.com_rms_difference(coms, half_coms) == {"y_com_L": 0.0, "y_com_S": 0.0,
                                                            "t_end": float(half_coms.time[-1])}
    shifted = coms.assign(y_com_L=coms["y_com_L"] + 0.5)
    assert protocol.com_rms_difference(coms, shifted)["y_com_L"] == pytest.approx(0.5)
    line = protocol.com_differences({"whole": [coms], "half": [half_coms]})
    assert line == (f"half against whole over t <= {float(half_coms.time[-1]):g}: "
                    "RMS difference of y_com_L 0.00 d, of y_com_S 0.00 d")


def test_protocol_crossing_time_is_where_the_large_grains_pass_the_small_ones():
    protocol = benchmark_module("protocol")
    time = np.array([0.0, 10.0, 20.0, 30.0, 40.0])
    small = np.full(5, 5.0)
    assert protocol.crossing_time(time, small + np.array([-2.0, -1.0, 1.0, 0.5, 2.0]), small) == pytest.approx(15.0)
    assert protocol.crossing_time(time, small - np.array([2.0, 1.5, 1.0, 0.5, 0.1]), small) is None
    row, coms = protocol.seed_row(benchmark_module("_common").tiny_lnb_results("cross-") / "dem_seed1")
    gap = (coms["y_com_L"] - coms["y_com_S"]).values
    assert gap[0] < 0 and np.isnan(row["t_cross"]) == (gap < 0).all()  # a large-near-base start


def test_protocol_table_gives_the_seed_spread_only_where_there_are_seeds():
    protocol = benchmark_module("protocol")
    rows = [dict.fromkeys(protocol.QUANTITIES, math.nan) for _ in range(2)]
    rows[0]["U_peak"], rows[1]["U_peak"] = 6.0, 8.0
    lines = protocol.table({"one": rows[:1], "two": rows}).splitlines()
    assert lines[0] == "| quantity | one (1 seed) | two (2 seeds) |"
    assert f"| U_peak | 6 | 7 ± {math.sqrt(2):.2g} |" in lines
    assert "| t_peak | – | – |" in lines
