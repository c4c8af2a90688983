"""Calibrations across scenes: one fit per size ratio, and leave-one-out predictions."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

import xarray as xr

from pysegregate.analysis.calibration.fit import _default_solver, as_datasets, calibrate
from pysegregate.analysis.calibration.problem import mixture_key, model_scene
from pysegregate.analysis.fields import Window, dataset_scene
from pysegregate.analysis.metrics import compare

__all__ = ["calibrate_by_size_ratio", "leave_one_out"]


def calibrate_by_size_ratio(fields: Sequence[xr.Dataset | str | Path], scene=None, **kwargs) -> dict:
    """Joint fits with one parameter set per size ratio (per set of species, for other mixtures).

    Returns ``{"groups": [{**mixture_key, **FitResult.to_dict()}, ...]}``, the form
    :func:`~.fit.apply_fit` understands.
    """
    groups: dict[str, tuple[dict, list[xr.Dataset]]] = {}
    for name, ds in as_datasets(fields):
        key = mixture_key(dataset_scene(ds).mixture)
        groups.setdefault(repr(sorted(key.items())), (key, []))[1].append(ds.assign_attrs(name=name))
    return {"groups": [{**key, **calibrate(group, scene, **kwargs).to_dict()} for key, group in
                       sorted(groups.values(), key=lambda item: repr(sorted(item[0].items())))]}


def leave_one_out(fields: Sequence[xr.Dataset | str | Path], scene=None, *, window: Window = Window(),
                  solver: Callable | None = None, **kwargs) -> list[dict]:
    """Fit on all files but one, predict the one left out, and compare; for each file in turn.

    Returns a list of ``{"held_out": name, "fit": FitResult.to_dict(), "metrics": compare(...)}``;
    the prediction is made with the held-out file's own mixture, flow and height.
    """
    datasets = as_datasets(fields)
    if len(datasets) < 2:
        raise ValueError("leave-one-out needs at least two fields files")
    solver = solver or _default_solver
    out = []
    for i, (name, held) in enumerate(datasets):
        rest = [ds.assign_attrs(name=n) for j, (n, ds) in enumerate(datasets) if j != i]
        fit = calibrate(rest, scene, window=window, solver=solver, **kwargs)
        prediction = solver(model_scene(held, fit.template))
        out.append({"held_out": name, "fit": fit.to_dict(), "metrics": compare(held, prediction, window)})
    return out

