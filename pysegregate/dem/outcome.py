"""The flow outcome of a DEM run: ``flowing``, ``stopped`` or ``accelerating``.

At every progress report of the flow the runner samples the bulk down-slope velocity
U(t) = vcm(flowing, x) (LAMMPS variable ``ux`` of ``model.in``: the mass-weighted mean u_x of the
flowing grains, in sqrt(g d)) and the kinetic energy per grain, and keeps them in
``flow_history.json``. With t_end the time of the latest sample, :func:`classify` compares the mean
U over the last quarter of the run so far, (3/4 t_end, t_end], with the mean U over the quarter
before it, (t_end/2, 3/4 t_end] (the first half is the start-up, left out), once t_end is at
least ``dem.outcome.startup_time`` (default 10 sqrt(d/g)):

* ``stopped``: the last-quarter mean is below ``dem.outcome.stopped_velocity`` (default 0.05);
* ``accelerating``: it exceeds the quarter before by more than the fraction
  ``dem.outcome.growth`` (default 0.1, i.e. 10 %);
* ``flowing``: otherwise;
* ``undetermined``: t_end is below the start-up time, or either quarter holds no sample (too few
  progress reports).

Both ends log a WARNING as soon as the state is reached; with ``dem.outcome.end_when_stopped`` a
stopped layer ends the run at that report (the dumps then end there). ``metadata.json`` records
the result under ``flow_outcome`` (:func:`summary`).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from pysegregate.io import write_json

__all__ = ["classify", "summary", "FlowMonitor", "read_history", "truncate_history", "HISTORY", "VELOCITY"]

log = logging.getLogger("pysegregate.dem")

HISTORY = "flow_history.json"
#: LAMMPS equal-style variable holding the bulk down-slope velocity (defined in ``model.in``).
VELOCITY = "ux"
_FIELDS = ("step", "time", "u_x", "ke_per")


def _quarter_means(time: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """Mean ``u`` over (t_end/2, 3/4 t_end] and over (3/4 t_end, t_end]; NaN for an empty quarter."""
    t_end = time[-1]
    before = u[(time > t_end / 2) & (time <= 0.75 * t_end)]
    late = u[time > 0.75 * t_end]
    return (float(before.mean()) if before.size else np.nan), (float(late.mean()) if late.size else np.nan)


def classify(time, u, stopped_velocity: float = 0.05, growth: float = 0.1, startup_time: float = 10.0) -> str:
    """The state of the flow from the bulk velocity history (module docstring).

    Parameters
    ----------
    time : array_like
        Sample times since the tilt, increasing, in sqrt(d/g).
    u : array_like
        Bulk mean down-slope velocity at those times, in sqrt(g d).
    stopped_velocity : float
        Below this last-quarter mean the layer has ``stopped``.
    growth : float
        Relative growth from the third to the last quarter above which it is ``accelerating``.
    startup_time : float
        Before t_end reaches this (sqrt(d/g)) the state is ``undetermined``.

    Returns
    -------
    str
        ``flowing``, ``stopped``, ``accelerating`` or ``undetermined``.
    """
    time, u = np.asarray(time, dtype=float), np.asarray(u, dtype=float)
    if time.size == 0 or time[-1] < startup_time or time[-1] <= 0:
        return "undetermined"
    before, late = _quarter_means(time, u)
    if np.isnan(before) or np.isnan(late):
        return "undetermined"
    if late < stopped_velocity:
        return "stopped"
    return "accelerating" if late > (1.0 + growth) * before else "flowing"


def _criteria(settings) -> dict:
    """The thresholds of ``dem.outcome`` as keyword arguments of :func:`classify`."""
    return {name: getattr(settings, name) for name in ("stopped_velocity", "growth", "startup_time")}


def read_history(outdir: str | Path) -> dict[str, list]:
    """The samples of ``flow_history.json`` in ``outdir`` (empty lists if there is none)."""
    path = Path(outdir) / HISTORY
    return json.loads(path.read_text()) if path.is_file() else {name: [] for name in _FIELDS}


def truncate_history(outdir: str | Path, step: int | None) -> None:
    """Keep the samples up to ``step`` (a resumed checkpoint); ``None`` deletes the history (fresh run)."""
    path = Path(outdir) / HISTORY
    if step is None:
        path.unlink(missing_ok=True)
        return
    history = read_history(outdir)
    keep = sum(s <= step for s in history["step"])
    write_json({name: values[:keep] for name, values in history.items()}, path)


def summary(history: dict[str, list], settings, run_time: float) -> dict:
    """The ``flow_outcome`` record of ``metadata.json``.

    Keys: ``state``; ``criteria`` (the ``dem.outcome`` thresholds); ``end_time`` (time of the
    last sample, the end of the run) and ``ended_early`` (stopped before ``dem.run_time``);
    ``u_x_quarters`` (mean U over each quarter of the run, with its time interval); ``u_x_end``
    and ``ke_per_end`` (the last sample); ``samples`` and ``history_file``.
    """
    time, u = np.asarray(history["time"], dtype=float), np.asarray(history["u_x"], dtype=float)
    state = classify(time, u, **_criteria(settings))
    record = {"state": state, "criteria": settings.to_dict(), "samples": int(time.size), "history_file": HISTORY}
    if time.size:
        edges = np.linspace(0.0, time[-1], 5)
        quarters = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            inside = u[(time > lo) & (time <= hi)]
            quarters.append({"t_start": float(lo), "t_end": float(hi), "u_x": float(inside.mean()) if inside.size else None})
        record.update(end_time=float(time[-1]), ended_early=bool(time[-1] < run_time * (1 - 1e-9)),
                      u_x_quarters=quarters, u_x_end=float(u[-1]), ke_per_end=float(history["ke_per"][-1]))
    return record


class FlowMonitor:
    """``on_progress`` callback of the flow: samples U and the kinetic energy, classifies, warns.

    Parameters
    ----------
    outdir : path
        Run folder (``flow_history.json`` is read, extended and rewritten there).
    dt : float
        Time step in sqrt(d/g).
    settings : Outcome
        The scene's ``dem.outcome``.
    write : bool
        Write the history and log (only rank 0 should; every rank must sample, the LAMMPS
        variables are collective under MPI).
    """

    def __init__(self, outdir: str | Path, dt: float, settings, write: bool = True):
        self.path, self.dt, self.settings, self.write = Path(outdir) / HISTORY, dt, settings, write
        self.history = read_history(outdir)
        self.state = classify(self.history["time"], self.history["u_x"], **_criteria(settings))

    def __call__(self, lmp, step: int, label: str) -> bool:
        """Record one sample of the ``flow`` run; True when the run should end (stopped, if asked)."""
        if label != "flow" or (self.history["step"] and step <= self.history["step"][-1]):
            return False
        sample = (step, step * self.dt, float(lmp.extract_variable(VELOCITY)), float(lmp.extract_variable("ke_per")))
        for name, value in zip(_FIELDS, sample):
            self.history[name].append(value)
        state = classify(self.history["time"], self.history["u_x"], **_criteria(self.settings))
        if self.write:
            write_json(self.history, self.path)
            if state != self.state and state in ("stopped", "accelerating"):
                log.warning("flow: the layer is %s at t = %.6g sqrt(d/g) (bulk u_x = %.3g sqrt(g d); criteria in "
                            "pysegregate.dem.outcome, thresholds dem.outcome)", state, sample[1], sample[2])
        self.state = state
        return state == "stopped" and self.settings.end_when_stopped
