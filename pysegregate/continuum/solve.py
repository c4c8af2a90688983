"""Scene in, prediction out: ``solve(scene) -> xarray.Dataset``.

The dataset follows the project's netCDF contract: dims ``time``, ``y``; ``f_L(time, y)`` (cell
averages), ``y_com_L(time)``, ``y_com_S(time)`` (heights above the base), every variable with
``units`` and ``long_name``; global attributes ``scene`` (YAML text) and solver statistics.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Mapping

import numpy as np
import xarray as xr

from pysegregate.continuum.discretisation import SegregationOperator, SegregationSystem
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.model import Model
from pysegregate.continuum.timestep import SolverError, StepLimitError, integrate
from pysegregate.io import write_netcdf
from pysegregate.scene import SceneError, validate_scene

__all__ = ["solve", "write_prediction", "build_system", "output_times", "reference_time"]


def build_system(model: Model) -> SegregationSystem:
    """The quasi-steady semi-discrete system of a model (the flow only if a closure reads it)."""
    operator = SegregationOperator(model.grid, model.segregation, model.diffusion)
    return SegregationSystem(operator, model.flow if model.needs_flow else None)


def output_times(settings: dict) -> np.ndarray:
    """The requested output times: ``output_times`` if given, else ``n_out`` from 0 to t_end."""
    if settings["output_times"] is not None:
        return np.asarray(settings["output_times"], dtype=float)
    return np.linspace(0.0, settings["t_end"], settings["n_out"])


def reference_time(grid: Grid, system: SegregationSystem, f: np.ndarray) -> float:
    """t_ref = 1 / max(max w / H, max D / H^2) at the interior faces for the composition ``f``.

    w = v_seg / (1 - f) is the segregation mobility, so H / max w is the segregation time and
    H^2 / max D the diffusion time; the steady-state criterion is max |df/dt| t_ref < steady_tol.
    """
    with np.errstate(under="ignore"):  # a vanishing mobility underflows to 0: harmless
        state = system.flow_state(f)
        mean = 0.5 * (f[1:] + f[:-1])
        w = system.operator.segregation(mean, state)[0]
        d = system.operator.diffusion(mean, state)[0]
        return 1.0 / max(np.max(w) / grid.height, np.max(d) / grid.height**2)


def solve(scene: Mapping) -> xr.Dataset:
    """Solve the continuum segregation model of a scene.

    Parameters
    ----------
    scene : mapping
        A scene (validated here; defaults filled in).

    Returns
    -------
    xarray.Dataset
        ``f_L(time, y)``, ``y_com_L(time)``, ``y_com_S(time)``; attributes ``scene`` and the
        solver statistics (``steps``, ``jacobian_evaluations``, ...; ``steady_time`` when the
        steady criterion was met) and ``backend`` (``numpy`` or ``numba``, the path that ran; see
        ``continuum.backend``).
    """
    scene = validate_scene(scene, stages=("continuum",))
    model = Model.from_scene(scene)
    if model.momentum_model == "dem":  # the DEM's own kinematics
        from pysegregate.continuum.kinematics import solve_dem

        return solve_dem(model)
    if model.momentum_model != "quasi_steady":  # transient or auto: the coupled momentum balance
        from pysegregate.continuum.coupled import solve_coupled

        return solve_coupled(model)
    return solve_quasi_steady(model)


def solve_quasi_steady(model: Model) -> xr.Dataset:
    """Solve a model with the quasi-steady flow (:func:`solve` of ``momentum: quasi_steady``)."""
    from pysegregate.continuum.kinematics import quasi_steady_kinematics, kinematics_variables

    settings, system, f0 = model.settings, build_system(model), model.initial_profile()
    settle_rate = settings["steady_tol"] / reference_time(model.grid, system, f0)
    steady_rate = settle_rate if settings["stop_at_steady"] else None
    try:
        run, backend = run_system(system, f0, output_times(settings), settings, steady_rate,
                                  settle_rate)
    except StepLimitError:
        raise
    except SolverError as exc:
        raise SolverError(f"{exc}. {time_scales(model, system, f0)}") from None
    ds = to_dataset(model, run, backend)
    flow = quasi_steady_kinematics(model, run.states)
    return ds if flow is None else ds.assign(kinematics_variables(flow["u_x"], flow["shear_rate"], "quasi-steady"))


def time_scales(model: Model, system: SegregationSystem, f: np.ndarray) -> str:
    """The scene's segregation and diffusion times and Peclet number, and the keys that set them.

    For the message of a failed solve: a huge Peclet number (a shock thinner than a cell) or
    time scales far from t_end are what make a valid scene degenerate for the solver.
    """
    grid = model.grid
    with np.errstate(under="ignore", divide="ignore"):
        state = system.flow_state(f)
        mean = 0.5 * (f[1:] + f[:-1])
        w = float(np.max(system.operator.segregation(mean, state)[0]))
        d = float(np.max(system.operator.diffusion(mean, state)[0]))
    keys = list(model.closure_keys)
    if system.flow is not None:
        keys += ["flow.angle_deg", "flow.phi", "rheology.mu_s", "rheology.mu_m", "rheology.I0",
                 "mixture.size_ratio"]
    peclet = w * grid.height / d
    t_seg = grid.height / w if w > 0.0 else float("inf")
    return (f"The scene's time scales: segregation H / max(w) = {t_seg:.3g}, diffusion "
            f"H^2 / max(D) = {grid.height**2 / d:.3g} (continuum.t_end = "
            f"{model.settings['t_end']:.3g}); Peclet number max(w) H / max(D) = {peclet:.3g}, "
            f"{peclet / grid.cells:.3g} per cell (solves are tested up to 1e3 and 5 per cell). "
            f"They are set by {', '.join(keys + ['flow.height'])}")


def run_system(system: SegregationSystem, f0, times, settings: dict, steady_rate, settle_rate=None):
    """Integrate with the backend ``settings["backend"]`` asks for; return (trajectory, backend).

    ``auto`` takes the compiled path (:mod:`~.fast`) when it supports the system's closures and
    flow model, the numpy reference path otherwise; ``numba`` insists on the compiled path.
    """
    args = (f0, times, settings["rtol"], settings["atol"], steady_rate)
    limits = dict(settle_rate=settle_rate, max_steps=settings["max_steps"])
    with step_limit(settings):
        if settings["backend"] != "numpy":
            from pysegregate.continuum.fast import fast_model, integrate_fast

            model = fast_model(system)
            if model is not None:
                return integrate_fast(model, *args, **limits), "numba"
            if settings["backend"] == "numba":
                raise SceneError(
                    "'continuum.backend' = numba supports only the built-in closures and the "
                    "quasi-steady flow; use auto or numpy for this scene")
        return integrate(system, *args, **limits), "numpy"


@contextmanager
def step_limit(settings: dict):
    """Re-raise a :class:`~.timestep.StepLimitError` naming the scene setting."""
    try:
        yield
    except StepLimitError as exc:
        raise SolverError(
            f"'continuum.max_steps' = {settings['max_steps']}: {exc}; raise continuum.max_steps, "
            "loosen continuum.rtol/atol, or shorten continuum.t_end") from None


def to_dataset(model: Model, run, backend: str = "numpy") -> xr.Dataset:
    """Pack a :class:`~.timestep.Trajectory` of a model into the netCDF-contract dataset."""
    grid, f = model.grid, run.states
    attrs = {"scene": model.scene_text, "solver": "finite volume (kappa = 1/3 face values, smooth "
             "limiter, Gray-Thornton splitting) + TR-BDF2 with error control", "backend": backend, **run.stats}
    if run.steady_time is not None:
        attrs["steady_time"] = run.steady_time
    return xr.Dataset(
        {
            "f_L": (("time", "y"), f, {"units": "1", "long_name": "large-species volume fraction among the solids (cell average)"}),
            "y_com_L": ("time", grid.centre_of_mass(f), {"units": "d", "long_name": "centre of mass of the large species above the base"}),
            "y_com_S": ("time", grid.centre_of_mass(1.0 - f), {"units": "d", "long_name": "centre of mass of the small species above the base"}),
        },
        coords={
            "time": ("time", run.times, {"units": "sqrt(d/g)", "long_name": "time since the tilt"}),
            "y": ("y", grid.centres, {"units": "d", "long_name": "height above the base (cell centre)"}),
        },
        attrs=attrs,
    )


def write_prediction(scene: Mapping, path: str | Path) -> Path:
    """Solve ``scene`` and write the prediction netCDF atomically to ``path``."""
    return write_netcdf(solve(scene), path, title="pysegregate continuum prediction of a bidisperse chute flow")
