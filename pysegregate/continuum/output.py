"""The output contract of a prediction: output times, and the dataset every runner returns.

Dims ``time``, ``species``, ``y``; ``f(time, species, y)`` (cell averages of every species),
``y_com(time, species)`` (heights above the base); for a binary mixture of equal densities also
``f_L(time, y)``, ``y_com_L(time)``, ``y_com_S(time)``; every variable with ``units`` and
``long_name``; global attributes
``scene`` (YAML text) and the solver statistics; ``u_x`` and ``shear_rate`` where the kinematics
give them. Nothing here integrates: the runners (:mod:`.runners`) fill it.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from pysegregate.scene import Continuum

__all__ = ["SOLVER", "output_times", "to_dataset", "species_variables", "kinematics_variables"]

SOLVER = ("finite volume (kappa = 1/3 face values, smooth limiter, Gray-Thornton splitting) + TR-BDF2 "
          "with error control")


def output_times(numerics: Continuum) -> np.ndarray:
    """The requested output times: ``output_times`` if given, else ``n_out`` from 0 to t_end."""
    if numerics.output_times is not None:
        return np.asarray(numerics.output_times, dtype=float)
    return np.linspace(0.0, numerics.t_end, numerics.n_out)


def to_dataset(model, run, states: np.ndarray | None = None, backend: str = "numpy") -> xr.Dataset:
    """Pack a :class:`~.timestep.Trajectory` of a model into the netCDF-contract dataset.

    ``states`` are the f_L rows (time, y) of a binary mixture of equal densities (default: all
    states of the trajectory); the species variables are added here for such a mixture, by the
    caller (:func:`species_variables`) for the others, which pass ``states = None``.
    """
    grid, mixture = model.grid, model.scene.mixture
    attrs = {"scene": model.scene.text(), "solver": SOLVER, "backend": backend, **run.stats}
    if run.steady_time is not None:
        attrs["steady_time"] = run.steady_time
    coords = {
        "time": ("time", run.times, {"units": "sqrt(d/g)", "long_name": "time since the tilt"}),
        "y": ("y", grid.centres, {"units": "d", "long_name": "height above the base (cell centre)"}),
    }
    if not mixture.is_binary:
        return xr.Dataset(coords=coords, attrs=attrs)
    f = run.states if states is None else states
    large = mixture.index(mixture.large.name)
    fractions = np.stack([f if i == large else 1.0 - f for i in range(2)], axis=-1)
    return xr.Dataset(
        {
            "f_L": (("time", "y"), f, {"units": "1", "long_name": "large-species volume fraction among the solids (cell average)"}),
            "y_com_L": ("time", grid.centre_of_mass(f), {"units": "d", "long_name": "centre of mass of the large species above the base"}),
            "y_com_S": ("time", grid.centre_of_mass(1.0 - f), {"units": "d", "long_name": "centre of mass of the small species above the base"}),
        },
        coords=coords,
        attrs=attrs,
    ).assign(species_variables(grid, mixture.names, fractions))


def species_variables(grid, names, fractions: np.ndarray) -> dict:
    """``f(time, species, y)``, ``y_com(time, species)`` and the ``species`` coordinate, from the
    cell fractions (time, y, species)."""
    f = np.moveaxis(fractions, -1, 1)
    return {
        "species": ("species", list(names), {"long_name": "species name"}),
        "f": (("time", "species", "y"), f, {"units": "1", "long_name": "volume fraction of the species among the solids (cell average)"}),
        "y_com": (("time", "species"), grid.centre_of_mass(f), {"units": "d", "long_name": "centre of mass of the species above the base"}),
    }


def kinematics_variables(u: np.ndarray | None, rate: np.ndarray, what: str) -> dict:
    """The ``u_x`` and ``shear_rate`` variables (time, y) of a prediction, with attributes."""
    out = {"shear_rate": (("time", "y"), rate, {"units": "sqrt(g/d)", "long_name": f"shear rate du/dy (cell centre, {what})"})}
    if u is not None:
        out["u_x"] = (("time", "y"), u, {"units": "sqrt(g*d)", "long_name": f"down-slope velocity (cell centre, {what})"})
    return out
