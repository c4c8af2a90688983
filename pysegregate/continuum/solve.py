"""Scene in, prediction out: ``solve(scene) -> xarray.Dataset``.

:func:`solve` validates the scene, builds its :class:`~.model.Model`, resolves ``momentum: auto``
(:mod:`.auto`) and hands the model to the runner of its kinematics (:data:`~.runners.RUNNERS`); a
mixture of N species goes to :func:`~.species_model.run_species` instead.
The dataset follows the output contract of :mod:`.output`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import xarray as xr

from pysegregate.continuum.auto import choose_model
from pysegregate.continuum.model import Model
from pysegregate.continuum.runners import RUNNERS
from pysegregate.continuum.species_model import SpeciesModel, run_species, uses_species_solver
from pysegregate.io import check_output, write_netcdf
from pysegregate.scene import Scene, SceneError, load_scene

__all__ = ["solve", "write_prediction"]


def solve(scene: Mapping | Scene) -> xr.Dataset:
    """Solve the continuum segregation model of a scene.

    Parameters
    ----------
    scene : Scene or mapping
        A scene, or its dict form (validated here, defaults filled in); the continuum's
        cross-field checks apply either way.

    Returns
    -------
    xarray.Dataset
        ``f(time, species, y)``, ``y_com(time, species)``; for a binary mixture of equal densities
        ``f_L(time, y)``, ``y_com_L(time)``, ``y_com_S(time)`` too; attributes ``scene`` and the
        solver statistics (``steps``, ``jacobian_evaluations``, ...; ``steady_time`` when the
        steady criterion was met) and ``backend`` (``numpy`` or ``numba``, the path that ran; see
        ``continuum.backend``); ``u_x``, ``shear_rate`` and ``momentum_*`` attributes from the
        kinematics.

    Raises
    ------
    SceneError
        For an invalid scene, or a momentum model no runner implements (naming it).
    """
    scene = load_scene(scene, stages=("continuum",))
    if uses_species_solver(scene):
        ds = run_species(SpeciesModel.from_scene(scene))
        ds.attrs.update(momentum_model="quasi_steady")
        return ds
    model = Model.from_scene(scene)
    name, attrs = model.momentum.model, {}
    if name == "auto":
        name, info = choose_model(model)
        attrs = {f"momentum_{k}" if k != "bound" else "momentum_error_bound": v for k, v in info.items()}
        attrs["momentum_model"] = name
    if name not in RUNNERS:
        raise SceneError(f"'momentum.model' = {name!r}: no runner implements it (implemented: "
                         f"{sorted(RUNNERS)} and auto)")
    ds = RUNNERS[name](model)
    ds.attrs.update(attrs)
    return ds


def write_prediction(scene: Mapping | Scene, path: str | Path) -> Path:
    """Solve ``scene`` and write the prediction netCDF atomically to ``path`` (checked first)."""
    check_output(path)
    return write_netcdf(solve(scene), path, title="pysegregate continuum prediction of a segregating chute flow")
