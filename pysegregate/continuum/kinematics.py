"""Prescribed kinematics: the segregation equation driven by a measured flow (``momentum: dem``).

The quasi-steady and the transient models *predict* the flow; this module takes it from reduced
DEM fields instead, so that a misfit left with it is the segregation closure's and not the
kinematics'. From the fields' ``shear_rate``, ``pressure`` and ``shear_stress`` (time, y):

1. **Smoothing** (noise of a small DEM box): a centred running mean over ``time_window``
   sqrt(d/g) (boxcar, frames inside [t - W/2, t + W/2]), then a Gaussian in height of standard
   deviation ``height_smoothing`` d (cut at 3 standard deviations); both skip bins without data (above the free surface) and
   renormalise their weights. The signed shear rate and stress are smoothed, then their magnitude
   is taken.
2. **Interpolation** onto the solver's interior faces: linear in height (constant beyond the
   first and last bins with data) at every DEM frame, then linear in time between frames
   (the state at time t is the linear interpolant of its two bracketing frames; before the first
   and after the last frame the end frames hold).
3. **Floors**: gammadot >= ``shear_rate_floor`` and |tau| >= ``stress_floor`` (the particle-force
   mobility is gammadot / |tau|, i.e. 1 / eta, with eta = |tau| / gammadot).

Time dependence: the integrator (:func:`~.timestep.integrate`) advances autonomous systems, so
:class:`KinematicSystem` carries the clock as one more unknown (dt/dt = 1, appended after the
cells). Its Jacobian column is left out of the banded Jacobian (the clock is advanced exactly by
the first Newton update, after which the iteration is Newton's for f), so the bands stay (2, 2)
and mass is conserved as in the quasi-steady solver.

Dilation (``dilation: true``): the model's fixed-height, fixed-phi layer is read as a mass
coordinate. Model height y corresponds, at time t, to the DEM height Y(y, t) below which the same
fraction y / H of the DEM's solids lies (from its ``phi(y, t)``, smoothed like the stresses). The
kinematics are sampled at Y and the centres of mass are reported at Y, so that the prediction's
y_com follows the DEM layer's swelling as it starts to flow and its compaction later.

The runner is :func:`~.runners.run_dem_kinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from pysegregate.continuum.discretisation import BANDS, SegregationOperator, SegregationSystem
from pysegregate.continuum.flow import FlowState
from pysegregate.continuum.grid import Grid
from pysegregate.scene import SceneError

__all__ = ["KINEMATIC_VARIABLES", "DemFlowState", "DemKinematics", "KinematicSystem", "smooth_fields"]

KINEMATIC_VARIABLES = ("shear_rate", "pressure", "shear_stress")
"""Fields variables the ``dem`` kinematics need (signed shear rate, wall-normal stress, sigma_xy)."""

_TIME_SLACK = 1e-9  # relative slack of t_end against the last DEM time


@dataclass(frozen=True)
class DemFlowState(FlowState):
    """A :class:`~.flow.FlowState` with the measured pressure at the faces (m g / d^2)."""

    pressure: np.ndarray | None = None


def smooth_fields(values: np.ndarray, time: np.ndarray, y: np.ndarray, time_window: float,
                  height_smoothing: float) -> np.ndarray:
    """Running mean in time and Gaussian smoothing in height of a (time, y) field; NaN = no data.

    Parameters
    ----------
    values : ndarray, shape (time, y)
        Field with NaN where a bin holds no data.
    time, y : ndarray
        Frame times and bin centres.
    time_window : float
        Full width W of the centred boxcar in time (0: no time smoothing).
    height_smoothing : float
        Standard deviation of the Gaussian in height, in d, cut at 3 of them (0: no height smoothing).

    Returns
    -------
    ndarray
        The smoothed field; NaN where no data lie within reach.
    """
    valid = np.isfinite(values)
    data = np.where(valid, values, 0.0)
    weight = valid.astype(float)
    if time_window > 0:
        kernel = (np.abs(time[:, None] - time[None, :]) <= 0.5 * time_window + 1e-12).astype(float)
        data, weight = kernel @ data, kernel @ weight
    if height_smoothing > 0:
        z = (y[:, None] - y[None, :]) / height_smoothing
        kernel = np.where(np.abs(z) <= 3.0, np.exp(-0.5 * z**2), 0.0)
        data, weight = data @ kernel, weight @ kernel
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(weight > 1e-12, data / np.where(weight > 0, weight, 1.0), np.nan)


def _profile_at(values: np.ndarray, y: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation in height of one frame over its bins with data."""
    ok = np.isfinite(values)
    if not ok.any():
        raise ValueError("a DEM frame has no bin with data")
    return np.interp(at, y[ok], values[ok])


def _mass_coordinate_heights(phi: np.ndarray, y: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """Heights below which the given fractions of one frame's solids lie (phi on equal bins)."""
    dy = float(np.mean(np.diff(y)))
    edges = np.append(y - 0.5 * dy, y[-1] + 0.5 * dy)
    cumulative = np.concatenate([[0.0], np.cumsum(np.nan_to_num(np.clip(phi, 0.0, None)))])
    return np.interp(fractions * cumulative[-1], cumulative, edges)


class DemKinematics:
    """Shear rate, stress and pressure of DEM fields at a grid's faces, as functions of time.

    Parameters
    ----------
    fields : xarray.Dataset
        Reduced DEM fields with :data:`KINEMATIC_VARIABLES` (and ``phi`` for ``dilation``).
    grid : Grid
        The solver's grid (its height H is the model layer height).
    time_window, height_smoothing : float
        Smoothing widths, see :func:`smooth_fields`.
    shear_rate_floor, stress_floor : float
        Lower bounds of gammadot (sqrt(g/d)) and |tau| (m g / d^2) at the faces.
    dilation : bool
        Sample at the DEM heights of the same solids fraction (see the module docstring).
    source : str
        Name of the fields file, for error messages.
    """

    def __init__(self, fields: xr.Dataset, grid: Grid, time_window: float, height_smoothing: float,
                 shear_rate_floor: float, stress_floor: float, dilation: bool = False,
                 source: str = "the fields"):
        needed = KINEMATIC_VARIABLES + (("phi",) if dilation else ())
        missing = [v for v in needed if v not in fields.data_vars]
        if missing:
            raise SceneError(
                f"momentum.fields = {source}: missing variable(s) {missing}; the dem kinematics need "
                f"{list(needed)} (reduce a DEM run made with dem.stress: true)")
        self.grid = grid
        self.times = fields["time"].values.astype(float)
        y = fields["y"].values.astype(float)
        smooth = {name: smooth_fields(fields[name].values.astype(float), self.times, y, time_window,
                                      height_smoothing) for name in dict.fromkeys(needed + ("u_x", "phi")) if name in fields}
        if dilation:
            cells = (np.arange(grid.cells) + 0.5) / grid.cells
            faces = grid.faces / grid.height
            self.cell_heights = np.array([_mass_coordinate_heights(p, y, cells) for p in smooth["phi"]])
            face_heights = np.array([_mass_coordinate_heights(p, y, faces) for p in smooth["phi"]])
        else:
            self.cell_heights = np.broadcast_to(grid.centres, (self.times.size, grid.cells))
            face_heights = np.broadcast_to(grid.faces, (self.times.size, grid.faces.size))

        def at(name, heights):
            return np.array([_profile_at(v, y, h) for v, h in zip(smooth[name], heights)])

        self.gammadot = np.maximum(np.abs(at("shear_rate", face_heights)), shear_rate_floor)
        self.tau = np.maximum(np.abs(at("shear_stress", face_heights)), stress_floor)
        self.pressure = np.maximum(at("pressure", face_heights), stress_floor)
        self.cell_shear_rate = np.abs(at("shear_rate", self.cell_heights))
        self.cell_u = at("u_x", self.cell_heights) if "u_x" in smooth else None
        self.cell_phi = at("phi", self.cell_heights) if "phi" in smooth else None

    def _weights(self, t: float) -> tuple[int, float]:
        """Index k and weight w of the bracketing frames: value = (1 - w) x[k] + w x[k + 1]."""
        if self.times.size == 1 or t <= self.times[0]:
            return 0, 0.0
        if t >= self.times[-1]:
            return self.times.size - 2, 1.0
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        return k, (t - self.times[k]) / (self.times[k + 1] - self.times[k])

    def at(self, x: np.ndarray, t: float) -> np.ndarray:
        """Frame array ``x`` (first axis = frames) interpolated linearly to time ``t``."""
        k, w = self._weights(t)
        return x[k] if w == 0.0 else (1.0 - w) * x[k] + w * x[k + 1]

    def state(self, t: float) -> DemFlowState:
        """The flow at the faces at time ``t``."""
        return DemFlowState(self.at(self.gammadot, t), self.at(self.tau, t), None, self.at(self.pressure, t))

    def heights(self, t: float) -> np.ndarray:
        """Physical heights of the cell centres at time ``t`` (the centres without dilation)."""
        return self.at(self.cell_heights, t)

    @classmethod
    def from_section(cls, momentum, grid: Grid, t_end: float) -> "DemKinematics":
        """Read the fields file of the scene's ``momentum`` section (``model: dem``) for a run to ``t_end``."""
        from pysegregate.io import read_netcdf

        path = Path(momentum.fields)
        if not path.is_file():
            raise SceneError(f"momentum.fields = {str(path)!r}: no such file (reduced DEM fields netCDF)")
        fields = read_netcdf(path)
        t_last = float(fields["time"].values[-1])
        if t_end > t_last * (1.0 + _TIME_SLACK) + _TIME_SLACK:
            raise SceneError(
                f"continuum.t_end = {t_end:g} is beyond the last time of momentum.fields = {str(path)!r} "
                f"({t_last:g} sqrt(d/g)): the dem kinematics are known only up to it")
        return cls(fields, grid, momentum.time_window, momentum.height_smoothing, momentum.shear_rate_floor,
                   momentum.stress_floor, momentum.dilation, source=repr(str(path)))


class KinematicSystem:
    """df/dt = R(f; kinematics.state(t)) for :func:`~.timestep.integrate`, the clock appended.

    The state is ``[f_0, ..., f_{n-1}, t]``.
    """

    bands = BANDS

    def __init__(self, operator: SegregationOperator, kinematics: DemKinematics):
        self.operator, self.kinematics = operator, kinematics

    def rhs(self, y: np.ndarray) -> np.ndarray:
        """d/dt of (f, t)."""
        f, t = y[:-1], y[-1]
        return np.append(self.operator.rhs(f, self.kinematics.state(t)), 1.0)

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        """Banded d(df/dt)/df with a zero clock column (see the module docstring)."""
        f, t = y[:-1], y[-1]
        ab = np.zeros((sum(BANDS) + 1, y.size))
        ab[:, :-1] = self.operator.jacobian(f, self.kinematics.state(t))
        return ab

    @staticmethod
    def check(y: np.ndarray) -> bool:
        """The bounds of f (:meth:`~.discretisation.SegregationSystem.check`)."""
        return SegregationSystem.check(y[:-1])
