"""The fit: least squares of the closure parameters on one or more DEM fields files.

The fit runs in log-parameters (so every parameter stays positive) with
:func:`scipy.optimize.least_squares` on the residuals of :mod:`.problem`; the uncertainty comes
from :mod:`.uncertainty`. :func:`apply_fit` puts a fit's parameters into a scene.
"""

from __future__ import annotations

import copy
import math
import time as _time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr
from scipy.optimize import least_squares

from pysegregate.analysis.calibration.problem import (
    DEFAULT_TARGET, MODEL_SECTIONS, PARAMETER_SECTIONS, TARGETS, Problem, Target, dem_bulk_median,
    dem_inertial_number, free_parameters, mixture_key, oracle_kinematics, rheology_matching,
)
from pysegregate.analysis.calibration.uncertainty import (
    SEARCH_DECADES, bootstrap, check_identifiable, check_segregation, covariance, lag1_autocorrelation,
)
from pysegregate.analysis.fields import Window, dataset_scene
from pysegregate.continuum.closures import particle_force_alpha0
from pysegregate.continuum.species_closures import species_alpha0
from pysegregate.io import read_netcdf, read_yaml
from pysegregate.scene import Scene, load_scene, merge

__all__ = ["FitResult", "calibrate", "apply_fit", "read_dem_fields", "as_datasets"]


@dataclass
class FitResult:
    """A calibration: fitted values, their uncertainty, and how they were obtained.

    Attributes
    ----------
    names : list of str
        Free parameters, ``section.key``.
    values, standard_errors : ndarray
        Fitted values and their standard errors (from the Jacobian).
    correlation : ndarray
        Correlation matrix of the parameters.
    sections : dict
        The fitted model sections (:data:`~.problem.PARAMETER_SECTIONS`; the ``parameters`` output).
    template : Scene
        The model choice (its :data:`~.problem.MODEL_SECTIONS`) with the fitted sections put in.
    info : dict
        Cost, residual RMS, window, target, data files, rheology source, forward-solve count,
        wall time, optimizer status, bootstrap summary.
    """

    names: list[str]
    values: np.ndarray
    standard_errors: np.ndarray
    correlation: np.ndarray
    sections: dict
    template: Scene
    info: dict

    def to_dict(self) -> dict:
        """The YAML-ready output: ``parameters`` (merge into a scene) and ``fit`` (the record)."""
        names = self.names
        fit = {
            "free": list(names),
            "values": dict(zip(names, _floats(self.values))),
            "standard_errors": dict(zip(names, _floats(self.standard_errors))),
            "correlation": {a: dict(zip(names, _floats(row))) for a, row in zip(names, self.correlation)},
            **self.info,
        }
        return {"parameters": {k: self.sections[k].to_dict() for k in PARAMETER_SECTIONS}, "fit": fit}


def _floats(values: Iterable) -> list[float]:
    return [float(v) for v in values]


def apply_fit(scene: Scene, fit: Mapping) -> Scene:
    """Return ``scene`` with the fitted sections of ``fit`` (a calibration output) put in.

    ``fit`` is a calibration output (``{parameters: ...}``), or a per-size-ratio output
    (``{groups: [{size_ratio, parameters}, ...]}``; ``species`` instead of ``size_ratio`` for other
    mixtures), in which case the group matching the scene's mixture is used. Whole sections are
    replaced, so the fixed parameters a fit used (e.g. c) come with the fitted ones; the result is
    validated.
    """
    if "groups" in fit:
        key = mixture_key(scene.mixture)

        def matches_key(group):
            if "size_ratio" in key:
                return "size_ratio" in group and math.isclose(group["size_ratio"], key["size_ratio"], rel_tol=1e-9)
            return group.get("species") == key["species"]

        matches = [g for g in fit["groups"] if matches_key(g)]
        if not matches:
            have = [g.get("size_ratio", g.get("species")) for g in fit["groups"]]
            what = (f"size_ratio = {key['size_ratio']:g}" if "size_ratio" in key
                    else f"the species {[s['name'] for s in key['species']]} (diameters, densities)")
            raise ValueError(f"the fit has no parameters for {what} (it has {have})")
        fit = matches[0]
    if "parameters" not in fit:
        raise ValueError("not a calibration output: no 'parameters' mapping")
    return load_scene({**scene.to_dict(), **copy.deepcopy(dict(fit["parameters"]))})


def _default_solver(scene: Scene) -> xr.Dataset:
    from pysegregate import solve  # deferred: pysegregate imports its stages on import

    return solve(scene)


def least_squares_fit(problem: Problem, x0: np.ndarray, weights: np.ndarray | None = None):
    """The least-squares optimum of ``problem`` from ``x0`` (log-parameters), and the search bounds."""
    lo, hi = x0 - SEARCH_DECADES * math.log(10), x0 + SEARCH_DECADES * math.log(10)
    w = None if weights is None else np.sqrt(weights)

    def fun(x):
        r = problem.residuals(x)
        return r if w is None else r * w

    return least_squares(fun, x0, bounds=(lo, hi), method="trf", diff_step=1e-2,
                         x_scale=1.0, xtol=1e-5, ftol=1e-8, gtol=1e-8), (lo, hi)


def read_dem_fields(path: str | Path) -> xr.Dataset:
    """Read a fields file written by ``pysegregate reduce`` (it carries the ``reduction`` attribute)."""
    ds = read_netcdf(path)
    if "reduction" not in ds.attrs:
        kind = "a continuum prediction" if "steps" in ds.attrs else "not written by `pysegregate reduce`"
        raise ValueError(f"{path} is not DEM fields ({kind}: it lacks the 'reduction' attribute of reduced DEM "
                         "fields); calibrate fits the model to DEM fields")
    return ds


def as_datasets(fields: Sequence[xr.Dataset | str | Path]) -> list[tuple[str, xr.Dataset]]:
    """``(name, dataset)`` of every fields file or dataset (a dataset's ``name`` attribute, or its scene's)."""
    out = []
    for i, item in enumerate(fields):
        if isinstance(item, xr.Dataset):
            out.append((item.attrs.get("name") or dataset_scene(item).name or f"fields[{i}]", item))
        else:
            out.append((str(item), read_dem_fields(item)))
    if not out:
        raise ValueError("calibrate needs at least one fields file")
    return out


def _template(datasets: list[tuple[str, xr.Dataset]], scene: Mapping | Scene | str | Path | None) -> Scene:
    """The model choice: ``scene`` (a scene, a path or a mapping, which may omit ``mixture``), or
    the first file's scene; defaults filled, continuum checks applied once."""
    data_scene = dataset_scene(datasets[0][1])
    if isinstance(scene, Scene):
        return load_scene(scene, stages=("continuum",))
    if scene is None:
        return load_scene(data_scene, stages=("continuum",))
    if not isinstance(scene, Mapping):
        path = Path(scene)
        if not path.is_file():
            raise FileNotFoundError(f"scene file {path} does not exist")
        scene = read_yaml(path) or {}
    base = {k: v for k, v in data_scene.to_dict().items() if k not in MODEL_SECTIONS}
    return load_scene(merge(base, {k: v for k, v in scene.items() if k in MODEL_SECTIONS}), stages=("continuum",))


def _start_value(template: Scene, name: str) -> float:
    """Start value of ``section.key``: the template's value; a null alpha0 its size-ratio form."""
    section, key = name.split(".")
    value = getattr(getattr(template, section), key)
    if value is None and name == "segregation.alpha0":
        mixture = template.mixture
        if mixture.is_binary:
            return particle_force_alpha0(template.segregation, mixture)
        return float(species_alpha0(template.segregation, mixture).max())
    return value


def _matched_rheology(template: Scene, targets: list[Target], datasets, window: Window, use_dem: bool):
    """The rheology section (I0 matched to the DEM where it can be), its source, the bulk medians."""
    angles = [t.scene.flow.angle_deg for t in targets]
    inertial = [dem_inertial_number(ds, window, angle) for (_, ds), angle in zip(datasets, angles)]
    rheology, source = template.rheology, "scene"
    if use_dem and all(i is not None and i[0] is not None for i in inertial):
        rheology = rheology_matching(rheology, angles, [i[0] for i in inertial])
        source = (f"I0 matched to the DEM bulk median {inertial[0][1]} (mean over files "
                  f"{np.mean([i[0] for i in inertial]):.4g}); mu_s, mu_m from the scene")
    bulk = {"inertial_number": [None if i is None else i[0] for i in inertial],
            "phi": [dem_bulk_median(ds, "phi", window) for _, ds in datasets]}
    return rheology, source, bulk


def calibrate(
    fields: Sequence[xr.Dataset | str | Path],
    scene: Mapping | Scene | str | Path | None = None,
    *,
    target: str = DEFAULT_TARGET,
    window: Window = Window(),
    free: Sequence[str] | None = None,
    rheology_from_dem: bool = True,
    bootstrap: int = 0,
    bootstrap_by: str = "auto",
    seed: int = 0,
    max_rel_se: float = 0.5,
    solver: Callable[[Scene], xr.Dataset] | None = None,
    oracle: bool = False,
) -> FitResult:
    """Fit one parameter set of the chosen closures to one or more DEM fields files.

    Parameters
    ----------
    fields : sequence of Dataset or path
        Reduced DEM fields (contract names, ``scene`` attribute). Several files give a joint fit.
    scene : Scene, mapping or path, optional
        The model choice and the start values: its sections ``segregation``, ``diffusion``,
        ``rheology``, ``momentum``, ``continuum`` apply to every file (mixture and flow always come
        from each file, so ``mixture`` may be left out). Default: those of the first file's scene.
    target : {"f_L", "y_com", "both"}
        Fit the centres of mass y_com_L(t), y_com_S(t) (default, :data:`~.problem.DEFAULT_TARGET`),
        the bulk profiles f_L(y, t), or both (each block scaled by its noise).
    window : Window
        Bins near the base and the free surface, and times, left out.
    free : sequence of str, optional
        Subset of :func:`~.problem.free_parameters` to fit; the others stay at their start values.
    rheology_from_dem : bool
        Match the model's inertial number to the DEM's ``inertial_number`` (pooled median over the
        files) when the fields have it.
    bootstrap : int
        Number of bootstrap refits (0: none).
    bootstrap_by : {"auto", "seeds", "time"}
        Resample replicate files (seeds) or blocks of output times; ``auto`` uses seeds when every
        file has a replicate of the same scene, else time windows.
    seed : int
        Seed of the bootstrap draws.
    max_rel_se : float
        A relative standard error above this (default 50 %) means the parameter is not
        determined (error).
    solver : callable, optional
        ``solver(scene) -> Dataset``; default :func:`pysegregate.solve`.
    oracle : bool
        Drive the model of every file with that file's own DEM kinematics
        (:func:`~.problem.oracle_kinematics`; ``fields`` must then be paths): a fit of the closures
        under the measured flow, whatever the template's momentum model.

    Returns
    -------
    FitResult

    Raises
    ------
    IdentifiabilityError
        When the data cannot determine a parameter (no segregation, singular Jacobian, a parameter
        running to the end of its search range, or a huge relative error); names the parameter.
    """
    _check_options(target, bootstrap, bootstrap_by)
    start = _time.perf_counter()
    datasets = as_datasets(fields)
    template = _template(datasets, scene)
    names = _free_names(template, free)
    if oracle and not all(isinstance(item, (str, Path)) for item in fields):
        raise ValueError("oracle: the fields must be given as paths (the DEM kinematics are read from them)")
    targets = [Target.build(name, ds, template, window, TARGETS[target],
                            oracle_kinematics(name, template) if oracle else None) for name, ds in datasets]
    rheology, rheology_source, bulk = _matched_rheology(template, targets, datasets, window, rheology_from_dem)
    check_segregation(targets, names)
    sections = {"segregation": template.segregation, "diffusion": template.diffusion, "rheology": rheology}
    problem = Problem(targets, names, sections, solver or _default_solver)
    start_values = np.array([_start_value(template, n) for n in names], dtype=float)
    if not np.all(start_values > 0):
        raise ValueError(f"start values {dict(zip(names, start_values))}: must be > 0 to fit them (the fit is in log)")
    sol, bounds = least_squares_fit(problem, np.log(start_values))
    values = np.exp(sol.x)
    rho = min(max(lag1_autocorrelation(problem, problem.residuals(sol.x)), 0.0), 0.99)
    inflation = (1.0 + rho) / (1.0 - rho)
    cov_log = covariance(sol.jac, sol.fun, len(names), inflation)
    check_identifiable(names, values, sol.x, bounds, sol.jac, cov_log, max_rel_se)
    sd_log = np.sqrt(np.diag(cov_log))
    info = {
        "target": target,
        "model": {"momentum": "dem (oracle: each file's own kinematics)" if oracle else template.momentum.model,
                  "cells": template.continuum.cells},
        "window": window.to_dict(),
        "fields": [t.name for t in targets],
        "data_used": [t.extent() for t in targets],
        "rheology_source": rheology_source,
        "dem_bulk_median": {k: [None if v is None else float(v) for v in vals] for k, vals in bulk.items()},
        "cost": float(sol.cost),
        "residual_lag1_autocorrelation": rho,
        "variance_inflation": inflation,
        "rms_residual": problem.block_rms(sol.x),
        "n_residuals": int(sol.fun.size),
        "optimizer": {"status": int(sol.status), "message": str(sol.message), "nfev": int(sol.nfev)},
    }
    if bootstrap:
        info["bootstrap"] = _bootstrap(problem, sol.x, bootstrap, bootstrap_by, seed)
    info["n_forward_solves"] = problem.n_solves
    info["wall_time_s"] = round(_time.perf_counter() - start, 3)
    fitted = problem.with_values(values)
    return FitResult(names=names, values=values, standard_errors=values * sd_log,
                     correlation=cov_log / np.outer(sd_log, sd_log), sections=fitted,
                     template=template.replace(**fitted), info=info)


def _bootstrap(problem: Problem, x: np.ndarray, n: int, by: str, seed: int) -> dict:
    return bootstrap(problem, x, n, by, seed, least_squares_fit)


def _check_options(target: str, n_bootstrap: int, bootstrap_by: str) -> None:
    if target not in TARGETS:
        raise ValueError(f"target = {target!r}: must be one of {list(TARGETS)}")
    if bootstrap_by not in ("auto", "seeds", "time"):
        raise ValueError(f"bootstrap_by = {bootstrap_by!r}: must be one of ['auto', 'seeds', 'time']")
    if n_bootstrap < 0:
        raise ValueError(f"bootstrap = {n_bootstrap}: must be >= 0")


def _free_names(template: Scene, free: Sequence[str] | None) -> list[str]:
    available = free_parameters(template)
    names = list(available if free is None else free)
    unknown = sorted(set(names) - set(available))
    if unknown or not names:
        raise ValueError(f"free parameters {unknown or names}: the chosen closures use {available}")
    return names
