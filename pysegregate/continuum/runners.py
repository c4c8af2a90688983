"""One runner per kinematics: a :class:`~.model.Model` in, the prediction dataset out.

* :func:`run_quasi_steady`: the paper's model, the steady flow at every instant, on the numpy
  reference path or the compiled one (``continuum.backend``);
* :func:`run_transient`: segregation coupled both ways with the transient momentum balance
  (:mod:`.coupled`); outside the steady flowing range of mu(I) it warns
  (:class:`~.momentum.FlowRegimeWarning`), runs to ``t_end`` and records in the attribute
  ``momentum_outcome`` whether the layer stopped, reached its steady flow or kept accelerating;
* :func:`run_dem_kinematics`: the segregation equation driven by the DEM's own measured kinematics
  (:mod:`.kinematics`), an oracle of the flow rather than a prediction of it.

All three integrate through :func:`~.integration.integrate_model` (tolerances, ``max_steps``,
the steady stop) and pack their result with :func:`~.output.to_dataset`. :data:`RUNNERS` maps
each ``momentum.model`` to its runner; ``auto`` is resolved by the dispatcher first.
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

from pysegregate.continuum.coupled import build_coupled
from pysegregate.continuum.discretisation import SegregationOperator, SegregationSystem
from pysegregate.continuum.integration import integrate_model, reference_time, time_scales_message
from pysegregate.continuum.kinematics import KinematicSystem
from pysegregate.continuum.momentum import classify, warn_if_not_flowing
from pysegregate.continuum.output import kinematics_variables, output_times, to_dataset
from pysegregate.continuum.timestep import integrate
from pysegregate.scene import SceneError

__all__ = ["RUNNERS", "build_system", "run_quasi_steady", "run_transient", "run_dem_kinematics"]

log = logging.getLogger(__name__)


def build_system(model) -> SegregationSystem:
    """The quasi-steady semi-discrete system of a model (the flow only if a closure reads it)."""
    operator = SegregationOperator(model.grid, model.segregation, model.diffusion)
    return SegregationSystem(operator, model.flow if model.needs_flow else None)


def _integrator(system: SegregationSystem, backend: str):
    """(what to integrate, integrator, backend name) for ``continuum.backend``.

    ``auto`` takes the compiled path (:mod:`~.fast`) when it supports the system's closures and
    flow model, the numpy reference path otherwise; ``numba`` insists on the compiled path.
    """
    if backend != "numpy":
        from pysegregate.continuum.fast import fast_model, integrate_fast

        compiled = fast_model(system)
        if compiled is not None:
            return compiled, integrate_fast, "numba"
        if backend == "numba":
            raise SceneError(
                "'continuum.backend' = numba supports only the built-in closures and the "
                "quasi-steady flow; use auto or numpy for this scene")
    return system, integrate, "numpy"


def run_quasi_steady(model) -> xr.Dataset:
    """The quasi-steady model (``momentum: quasi_steady``); with ``u_x``, ``shear_rate`` where a
    steady flow exists."""
    numerics, system, f0 = model.numerics, build_system(model), model.initial_profile()
    target, integrator, backend = _integrator(system, numerics.backend)
    run = integrate_model(target, f0, output_times(numerics), numerics, reference_time(model.grid, system, f0),
                          integrator, explain=lambda: time_scales_message(model, system, f0))
    ds = to_dataset(model, run, backend=backend)
    rheology = model.rheology
    if not rheology.mu_s < np.tan(model.angle) < rheology.mu_m:
        return ds  # no steady flow to report
    u, rate = model.flow.kinematics(run.states)
    return ds.assign(kinematics_variables(u, rate, "quasi-steady"))


def run_transient(model) -> xr.Dataset:
    """The transient momentum balance coupled with segregation (``momentum: transient``); adds
    ``u_x``, ``shear_rate`` and the attributes ``momentum_model``, ``momentum_outcome``."""
    numerics, grid = model.numerics, model.grid
    system, y0 = build_coupled(model)
    regime = warn_if_not_flowing(system.momentum.rheology, system.momentum.angle)
    t_ref = None
    if regime == "flowing":
        t_ref = reference_time(grid, SegregationSystem(system.operator, model.flow), system.split(y0)[0])
    run = integrate_model(system, y0, output_times(numerics), numerics, t_ref)
    f, u = system.split(run.states)
    ds = to_dataset(model, run, f)
    rate = np.array([system.cell_shear_rate(v, c) for v, c in zip(u, f)])
    ds = ds.assign(kinematics_variables(u, rate, "transient momentum"))
    outcome = classify(system.momentum, u[-1], system.d_mix(f[-1]), f=f[-1])
    ds.attrs.update(momentum_model="transient", momentum_outcome=outcome)
    log.info("momentum transient: the layer is %s at t = %.6g", outcome, run.times[-1])
    return ds


def run_dem_kinematics(model) -> xr.Dataset:
    """The segregation equation under the DEM's own kinematics (``momentum: dem``).

    Returns the prediction (it runs to ``t_end``) plus the DEM kinematics at the cell centres:
    ``u_x``, ``shear_rate``, ``phi`` (when the fields have them), ``height`` (the physical height
    of the cell centres: the centres themselves unless ``dilation``) and the attribute
    ``momentum_model = dem``. With ``dilation``, ``y_com_L`` and ``y_com_S`` are centres of mass
    at the physical heights and ``f_L`` is interpolated from the physical heights of the cells
    back to the fixed cell centres (the heights of the DEM bins; constant beyond the first and
    last cell).
    """
    numerics, grid, kinematics = model.numerics, model.grid, model.kinematics
    system = KinematicSystem(SegregationOperator(grid, model.segregation, model.diffusion), kinematics)
    run = integrate_model(system, np.append(model.initial_profile(), 0.0), output_times(numerics), numerics)
    f = run.states[:, :-1]
    ds = to_dataset(model, run, f)
    heights = np.array([kinematics.heights(t) for t in run.times])
    for name, weights in (("y_com_L", f), ("y_com_S", 1.0 - f)):
        ds[name].values[:] = np.sum(weights * heights, axis=1) / np.sum(weights, axis=1)
    if model.momentum.dilation:  # f_L at the fixed heights of the cell centres
        ds["f_L"].values[:] = [np.interp(grid.centres, h, row) for h, row in zip(heights, f)]

    def cells(x):
        return np.array([kinematics.at(x, t) for t in run.times])

    u = None if kinematics.cell_u is None else cells(kinematics.cell_u)
    ds = ds.assign(kinematics_variables(u, cells(kinematics.cell_shear_rate), "DEM, smoothed"))
    if kinematics.cell_phi is not None:
        ds["phi"] = (("time", "y"), cells(kinematics.cell_phi), {"units": "1", "long_name": "solids volume fraction (DEM, smoothed)"})
    ds["height"] = (("time", "y"), heights, {"units": "d", "long_name": "physical height of the cell centre above the base"})
    ds.attrs.update(momentum_model="dem")
    return ds


#: The runner of each ``momentum.model`` (``auto`` is resolved to one of them first).
RUNNERS = {"quasi_steady": run_quasi_steady, "transient": run_transient, "dem": run_dem_kinematics}
