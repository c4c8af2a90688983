"""The flow outcome of the DEM stage (pysegregate.dem.outcome): the classifier on velocity
histories with a known answer, the history across a resume, and a run ended by the monitor.

The real LAMMPS layers at 12 and 40 degrees (stopped, accelerating) are in test_study_extremes.py."""

import numpy as np
import pytest

from pysegregate.dem.driver import execute, working_directory
from pysegregate.dem.engine import open_lammps
from pysegregate.dem.outcome import FlowMonitor, classify, read_history, summary, truncate_history
from pysegregate.scene import Outcome, load_scene

T = np.arange(1.0, 101.0)  # progress reports every 1 sqrt(d/g) up to t = 100


def test_steady_flow_after_a_start_up_is_flowing():
    u = 2.0 * (1.0 - np.exp(-T / 10.0))  # relaxes to 2 sqrt(g d); the first half is start-up
    assert classify(T, u) == "flowing"


def test_layer_that_comes_to_rest_is_stopped():
    u = 0.5 * np.exp(-T / 5.0)
    assert classify(T, u) == "stopped"
    assert classify(T, u + 0.06) == "flowing"  # creeping at 0.06 > stopped_velocity = 0.05


@pytest.mark.parametrize("rate, state", [(0.12, "accelerating"), (0.08, "flowing")])
def test_growth_threshold_separates_accelerating_from_flowing(rate, state):
    # linear growth u = u0 (1 + rate (t - 62.5)/25): mean over the last quarter / mean over the third
    # quarter = (1 + rate) / 1 up to the sampling, against growth = 0.1
    u = 1.0 + rate * (T - 62.5) / 25.0
    assert classify(T, u) == state


def test_steady_acceleration_is_accelerating_and_a_jammed_start_is_stopped():
    assert classify(T, 0.01 * T) == "accelerating"  # u = a t, gravity not balanced by friction
    assert classify(T, np.zeros_like(T)) == "stopped"  # tilted from rest and never started


def test_too_short_or_too_sparse_history_is_undetermined():
    assert classify([], []) == "undetermined"
    assert classify(T[:9], np.ones(9)) == "undetermined"  # t_end = 9 < startup_time = 10
    assert classify([10.0], [0.0]) == "undetermined"  # no sample in (t_end/2, 3/4 t_end]
    assert classify(T[:9], np.zeros(9), startup_time=5.0) == "stopped"


def test_summary_gives_quarter_means_and_the_end():
    settings = load_scene({"mixture": {"size_ratio": 1.5, "f_large": 0.5}}, stages=("dem",)).dem.outcome
    u = 0.01 * T
    record = summary({"step": list(range(100)), "time": list(T), "u_x": list(u), "ke_per": list(u**2)}, settings, 200.0)
    assert record["state"] == "accelerating" and record["samples"] == 100
    assert record["ended_early"] and record["end_time"] == 100.0 and record["u_x_end"] == pytest.approx(1.0)
    means = [q["u_x"] for q in record["u_x_quarters"]]
    np.testing.assert_allclose(means, [0.13, 0.38, 0.63, 0.88])  # mean of 0.01 t over t = 1..25, 26..50, ...
    assert [q["t_end"] for q in record["u_x_quarters"]] == [25.0, 50.0, 75.0, 100.0]


def _ramp_script(path, ux):
    """A one-atom LAMMPS script whose 'bulk velocity' is the expression ``ux`` of the step."""
    path.write_text(
        "units lj\natom_style sphere\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
        f"variable ke_per equal 0\nvariable ux equal {ux}\nrun 1000 upto\n"
    )


def test_monitor_ends_a_stopped_run_and_the_history_survives_a_resume(tmp_path):
    # u = 1 - step/400 for step < 400, then 0, sampled every 50 steps: the mean over (3/4 t, t] is
    # (0.125 + 0) / 2 = 0.0625 at t = 400 (samples 350, 400), (0.125 + 0 + 0) / 3 = 0.042 < 0.05 at
    # t = 450 (samples 350, 400, 450)
    _ramp_script(tmp_path / "in.flow", "(step<400)*(1-step/400)")
    settings = Outcome(stopped_velocity=0.05, growth=0.1, startup_time=100.0, end_when_stopped=True)
    with working_directory(tmp_path):
        lmp = open_lammps(None)
        try:
            execute(lmp, "in.flow", progress_steps=50, dt=1.0, report=False, on_progress=FlowMonitor(tmp_path, 1.0, settings))
            end = int(lmp.get_thermo("step"))
        finally:
            lmp.close()
    assert end == 450
    history = read_history(tmp_path)
    assert history["step"] == list(range(50, 451, 50)) and history["u_x"][-1] == 0.0
    assert summary(history, settings, 1000.0)["state"] == "stopped"
    truncate_history(tmp_path, 300)  # resumed from the checkpoint at step 300
    assert read_history(tmp_path)["step"] == [50, 100, 150, 200, 250, 300]
    monitor = FlowMonitor(tmp_path, 1.0, settings)
    assert monitor(None, 300, "flow") is False  # a sample already recorded is not repeated
    assert monitor(None, 100, "settle") is False and len(monitor.history["step"]) == 6
    truncate_history(tmp_path, None)
    assert read_history(tmp_path)["step"] == []


def test_without_end_when_stopped_the_run_goes_to_its_end(tmp_path):
    _ramp_script(tmp_path / "in.flow", "0")
    settings = Outcome(stopped_velocity=0.05, growth=0.1, startup_time=100.0, end_when_stopped=False)
    with working_directory(tmp_path):
        lmp = open_lammps(None)
        try:
            execute(lmp, "in.flow", progress_steps=100, dt=1.0, report=False, on_progress=FlowMonitor(tmp_path, 1.0, settings))
            assert lmp.get_thermo("step") == 1000
        finally:
            lmp.close()
    assert summary(read_history(tmp_path), settings, 1000.0)["state"] == "stopped"
