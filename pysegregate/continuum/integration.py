"""What every runner does around the time integration: the steady rate, the step limit, errors.

:func:`integrate_model` runs :func:`~.timestep.integrate` (or the compiled path) on a system with
the scene's tolerances and ``max_steps``, and turns a step-limit or solver failure into an error
that names the scene setting and the scene's time scales.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from pysegregate.continuum.discretisation import SegregationSystem
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.timestep import SolverError, StepLimitError, Trajectory, integrate
from pysegregate.scene import Continuum

__all__ = ["reference_time", "steady_rates", "integrate_model", "time_scales_message"]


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


def steady_rates(numerics: Continuum, t_ref: float | None) -> tuple[float | None, float | None]:
    """(steady_rate, settle_rate) of :func:`~.timestep.integrate`: steady_tol / t_ref, the first
    only with ``stop_at_steady``; both None without a reference time."""
    if t_ref is None:
        return None, None
    settle = numerics.steady_tol / t_ref
    return (settle if numerics.stop_at_steady else None), settle


def integrate_model(system, y0: np.ndarray, times: np.ndarray, numerics: Continuum, t_ref: float | None = None,
                    integrator: Callable = integrate, explain: Callable[[], str] | None = None) -> Trajectory:
    """Integrate ``system`` from ``y0`` to the output ``times`` with the scene's numerics.

    Parameters
    ----------
    system
        What ``integrator`` advances (a system object, or the compiled path's model).
    t_ref : float, optional
        Reference time of the steady criterion (:func:`reference_time`); None: no steady stop.
    integrator : callable
        :func:`~.timestep.integrate` or :func:`~.fast.integrate_fast` (same signature).
    explain : callable, optional
        Text appended to the message of a failure (the scene's time scales).

    Raises
    ------
    SolverError
        The step limit (naming ``continuum.max_steps``) or another failure of the integration.
    """
    steady_rate, settle_rate = steady_rates(numerics, t_ref)
    try:
        return integrator(system, y0, times, numerics.rtol, numerics.atol, steady_rate,
                          settle_rate=settle_rate, max_steps=numerics.max_steps)
    except StepLimitError as exc:
        message = (f"'continuum.max_steps' = {numerics.max_steps}: {exc}; raise continuum.max_steps, "
                   "loosen continuum.rtol/atol, or shorten continuum.t_end")
    except SolverError as exc:
        message = str(exc)
    raise SolverError(message + (f". {explain()}" if explain is not None else "")) from None


def time_scales_message(model, system: SegregationSystem, f: np.ndarray) -> str:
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
            f"{model.numerics.t_end:.3g}); Peclet number max(w) H / max(D) = {peclet:.3g}, "
            f"{peclet / grid.cells:.3g} per cell (solves are tested up to 1e3 and 5 per cell). "
            f"They are set by {', '.join(keys + ['flow.height'])}")
