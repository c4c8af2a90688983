"""The least-squares problem of a calibration: what is fitted to what, and the residuals.

Only the parameters that the chosen closures use are free (:data:`FREE_PARAMETERS`): ``alpha0``
for ``particle_force`` segregation (``c`` stays fixed, since only alpha0/c enters, unless the
densities differ, see :func:`free_parameters`; a null alpha0 starts from its size-ratio form), ``C_S`` for ``linear_shear``, the scaling constant ``B`` for
``asymmetric`` (its offset C and asymmetry E keep their published values), ``q`` for ``constant``
segregation, ``b`` for ``shear_rate`` diffusion and ``D`` for ``constant`` diffusion. The
residuals are the model minus the DEM, inside the bulk window, each block divided by a model-free
estimate of its noise (the scatter of successive output times).

The rheology is taken from the DEM where the fields allow: the quasi-steady model's uniform
inertial number I = I0 (tan(theta) - mu_s)/(mu_m - tan(theta)) is matched to the DEM's bulk
median I by setting I0 (mu_s and mu_m keep their scene values, since only I enters the
quasi-steady model). The DEM's I is the stored ``inertial_number`` (from the stresses), or, for
dumps without stresses, the one built from ``shear_rate``, ``d_mix`` and the hydrostatic
(overburden) pressure of the ``phi`` profile. With neither, the scene's rheology is used.

Every scene is validated once, when a target is built; a forward solve only replaces the fitted
parameters of its sections.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import xarray as xr

from pysegregate.analysis.fields import Window, bulk_mask, check_fields, dataset_scene, on_grid, surface_height
from pysegregate.scene import Closure, Rheology, Scene, load_scene, section_schema

__all__ = ["FREE_PARAMETERS", "MODEL_SECTIONS", "PARAMETER_SECTIONS", "TARGETS", "DEFAULT_TARGET", "free_parameters",
           "model_scene", "oracle_kinematics", "dem_bulk_median", "hydrostatic_inertial_number", "dem_inertial_number",
           "rheology_matching", "mixture_key", "Target", "Problem"]

# Parameters each closure model exposes to calibration (all others stay at their scene value).
FREE_PARAMETERS = {
    "segregation": {"particle_force": ("alpha0",), "linear_shear": ("C_S",), "asymmetric": ("B",),
                    "constant": ("q",)},
    "diffusion": {"shear_rate": ("b",), "constant": ("D",)},
}
# Scene sections that describe the model (as opposed to the scene's mixture and flow).
MODEL_SECTIONS = ("segregation", "diffusion", "rheology", "momentum", "continuum")
# The sections a calibration sets: its ``parameters`` output, to be merged into a scene.
PARAMETER_SECTIONS = ("segregation", "diffusion", "rheology")
# What the model is fitted to: the quantities each choice includes.
TARGETS = {"f_L": ("f_L",), "y_com": ("y_com",), "both": ("f_L", "y_com")}
DEFAULT_TARGET = "y_com"
"""The default calibration target: held out, it predicted the DEM scenes of the project's first
campaign best (pairwise held-out fits, r = 1.5 and 2, three starts, three closures: mean RMS of
y_com_L 0.30 d, against 0.79 d for ``f_L`` and 0.52 d for ``both``; docs/calibration.md)."""

_NOISE_FLOOR = {"f_L": 1e-4, "y_com": 1e-4}  # (1, d): below DEM resolution


def mixture_key(mixture) -> dict:
    """What a fit group is for: ``{"size_ratio": r}`` for a binary mixture of equal densities, else
    ``{"species": [{name, diameter, density}, ...]}`` (the fractions and the start may differ)."""
    if mixture.is_binary:
        return {"size_ratio": float(mixture.size_ratio)}
    return {"species": [{"name": s.name, "diameter": s.diameter, "density": s.density} for s in mixture.species]}


def free_parameters(scene: Scene) -> list[str]:
    """Names (``section.key``) of the parameters the scene's closures use.

    For a mixture that is not a binary one of equal densities, ``particle_force`` frees alpha0
    only if the sizes differ (the size force) and ``c`` only if the densities differ (it sets the
    buoyancy drift; with both, alpha0 / c sets the size drift and 1 / c the density drift).
    """
    names = [
        f"{section}.{key}"
        for section, models in FREE_PARAMETERS.items()
        for key in models.get(getattr(scene, section).model, ())
    ]
    mixture = scene.mixture
    if mixture.is_binary or scene.segregation.model != "particle_force":
        if not mixture.is_binary and scene.segregation.model == "constant":
            raise ValueError("the constant segregation of a mixture of N species (a velocity per species) is not "
                             "calibrated; use particle_force")
        return names
    sizes, densities = len(set(mixture.diameters)) > 1, len(set(mixture.densities)) > 1
    names = [n for n in names if n != "segregation.alpha0" or sizes]
    return (["segregation.c"] if densities else []) + names


def oracle_kinematics(path, template: Scene | None = None) -> Closure:
    """``momentum: dem`` driven by the fields file ``path`` itself (the DEM's own kinematics: an
    oracle of the flow, not a prediction of it); the smoothing of ``template``'s ``dem`` section
    if it has one, else the schema's defaults."""
    defaults = section_schema("momentum")["x-models"]["dem"]["properties"]
    values = {k: v["default"] for k, v in defaults.items() if "default" in v}
    if template is not None and template.momentum.model == "dem":
        values.update(template.momentum.parameters)
    return Closure("dem", {**values, "fields": str(path)})


def model_scene(fields: xr.Dataset, template: Scene | None = None, momentum: Closure | None = None) -> Scene:
    """The scene the continuum model runs for a DEM fields file.

    Mixture and flow come from the fields' ``scene`` attribute; the model sections
    (:data:`MODEL_SECTIONS`) from ``template`` where given, the momentum section from ``momentum``
    where given (e.g. :func:`oracle_kinematics`). The layer height is set to the DEM's free-surface
    height and the output times to the DEM times.
    """
    scene = dataset_scene(fields)
    if template is not None:
        scene = scene.replace(**{key: getattr(template, key) for key in MODEL_SECTIONS})
    if momentum is not None:
        scene = scene.replace(momentum=momentum)
    t = fields["time"].values
    numerics = dataclasses.replace(scene.continuum, t_end=float(t[-1]) if t[-1] > 0 else 1.0,
                                   output_times=tuple(float(v) for v in t), stop_at_steady=False)
    flow = dataclasses.replace(scene.flow, height=surface_height(fields))
    return load_scene(scene.replace(flow=flow, continuum=numerics), stages=("continuum",))


def dem_bulk_median(fields: xr.Dataset, name: str, window: Window) -> float | None:
    """Median of a DEM field (e.g. ``inertial_number``, ``phi``) over the bulk window, or ``None``."""
    if name not in fields.data_vars:
        return None
    values = fields[name].values[window.times(fields)][:, bulk_mask(fields, window)]
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else None


def hydrostatic_inertial_number(fields: xr.Dataset, angle_deg: float) -> xr.DataArray:
    """I = |du/dy| d_mix / sqrt(P/rho) with the overburden P = rho g cos(theta) int_y^top phi dy'.

    For DEM fields without stresses: in a fully developed chute flow the wall-normal stress is the
    weight of the grains above, so ``phi``, ``shear_rate`` and ``d_mix`` give the inertial number
    (rho cancels: P / rho = g cos(theta) int phi dy'). Bins are assumed equally wide.
    """
    phi = fields["phi"].fillna(0.0).values
    dy = float(np.diff(fields["y"].values).mean())
    above = np.cumsum(phi[:, ::-1], axis=1)[:, ::-1] * dy - 0.5 * phi * dy  # overburden at bin centres
    p_over_rho = math.cos(math.radians(angle_deg)) * above
    loaded = p_over_rho > 0
    inertial = np.full(phi.shape, np.nan)
    shear = np.abs(fields["shear_rate"].values) * fields["d_mix"].values
    inertial[loaded] = shear[loaded] / np.sqrt(p_over_rho[loaded])
    return xr.DataArray(inertial, dims=("time", "y"), coords={"time": fields["time"], "y": fields["y"]})


def dem_inertial_number(fields: xr.Dataset, window: Window, angle_deg: float) -> tuple[float, str] | None:
    """Bulk median inertial number of the DEM and where it came from, or ``None`` if it cannot tell.

    The stored ``inertial_number`` (from the DEM stresses) when there is one, else the hydrostatic
    estimate of :func:`hydrostatic_inertial_number` when ``phi``, ``shear_rate``, ``d_mix`` are there.
    """
    if "inertial_number" in fields.data_vars:
        return dem_bulk_median(fields, "inertial_number", window), "inertial_number (DEM stresses)"
    if {"phi", "shear_rate", "d_mix"} <= set(fields.data_vars):
        hydro = fields.assign(inertial_number=hydrostatic_inertial_number(fields, angle_deg))
        return dem_bulk_median(hydro, "inertial_number", window), "inertial number with the hydrostatic pressure of the DEM phi"
    return None


def rheology_matching(rheology: Rheology, angles: Sequence[float], inertial: Sequence[float]) -> Rheology:
    """Rheology whose quasi-steady I at each file's angle is the DEM's (I0 averaged over files)."""
    i0 = []
    for angle, value in zip(angles, inertial):
        tan = math.tan(math.radians(angle))
        i0.append(value * (rheology.mu_m - tan) / (tan - rheology.mu_s))
    return dataclasses.replace(rheology, I0=float(np.mean(i0)))


def _model_block(model: xr.Dataset, kind: str, ymask: np.ndarray | None = None) -> np.ndarray:
    """The fitted quantity ``kind`` as a (time, k) array: for a binary file f_L over heights, or
    y_com_L, y_com_S; for any other mixture f of every species over heights, or y_com of every
    species (``ymask`` selects the heights)."""
    mask = slice(None) if ymask is None else ymask
    binary = "f_L" in model.variables
    if kind == "f_L":
        if binary:
            return model["f_L"].values[:, mask]
        f = model["f"].values[:, :, mask]
        return f.reshape(f.shape[0], -1)
    if binary:
        return np.stack([model["y_com_L"].values, model["y_com_S"].values], axis=1)
    return model["y_com"].values


def _noise(values: np.ndarray, kind: str) -> float:
    """Model-free noise scale: sqrt(1/2) times the scatter of differences of successive output times."""
    diffs = np.diff(values, axis=0)
    diffs = diffs[np.isfinite(diffs)]
    scale = float(np.std(diffs) / math.sqrt(2.0)) if diffs.size else 0.0
    return max(scale, _NOISE_FLOOR[kind])


@dataclass
class Target:
    """One DEM fields file prepared for fitting.

    ``data[kind]`` is the DEM quantity on (window time, k), ``valid[kind]`` marks its finite
    entries (bins the free surface left empty are skipped) and ``sigma[kind]`` its noise scale.
    """

    name: str
    scene: Scene
    time: np.ndarray
    y: np.ndarray
    kinds: tuple[str, ...]
    data: dict = field(default_factory=dict)
    valid: dict = field(default_factory=dict)
    sigma: dict = field(default_factory=dict)

    @classmethod
    def build(cls, name: str, fields: xr.Dataset, template: Scene | None, window: Window, kinds,
              momentum: Closure | None = None) -> "Target":
        check_fields(fields, name)
        d = fields.isel(time=np.flatnonzero(window.times(fields)))
        if d["time"].size < 3:
            raise ValueError(f"{name}: the window keeps {d['time'].size} output times; need at least 3")
        ymask = bulk_mask(fields, window)
        target = cls(name=name, scene=model_scene(d, template, momentum), time=d["time"].values,
                     y=d["y"].values[ymask], kinds=tuple(kinds))
        for kind in ("f_L", "y_com"):
            values = _model_block(d, kind, ymask)
            target.data[kind] = values
            target.valid[kind] = np.isfinite(values)
            target.sigma[kind] = _noise(values, kind)
        return target

    def residuals(self, model: xr.Dataset) -> list[tuple[str, np.ndarray]]:
        """``(kind, (model - DEM) / noise)`` over the valid entries, in the order of :meth:`time_index`."""
        m = on_grid(model, self.time, self.y)
        return [(k, ((_model_block(m, k) - self.data[k]) / self.sigma[k])[self.valid[k]]) for k in self.kinds]

    def time_index(self) -> np.ndarray:
        """Index of the output time of every residual (for bootstrap over time windows)."""
        return np.concatenate([np.nonzero(self.valid[k])[0] for k in self.kinds])

    def extent(self) -> dict:
        """The part of the file that was fitted: heights and times (for the record)."""
        return {"y": [float(self.y[0]), float(self.y[-1])], "time": [float(self.time[0]), float(self.time[-1])],
                "n_bins": int(self.y.size), "n_times": int(self.time.size),
                "height": float(self.scene.flow.height)}

    def segregation(self) -> np.ndarray:
        """DEM segregation over the window (d): y_com_L - y_com_S of a binary mixture, the spread
        max - min of the species' centres of mass of any other."""
        com = self.data["y_com"]
        if self.scene.mixture.is_binary:
            return com[:, 0] - com[:, 1]
        return com.max(axis=1) - com.min(axis=1)

    def replicate_key(self) -> tuple:
        """Scenes with equal keys are replicates (seeds) of one another."""
        m = self.scene.mixture
        return (m.species, m.initial, self.scene.flow.angle_deg)


class Problem:
    """The residual function of one calibration, with a cache and a count of forward solves.

    Parameters
    ----------
    targets : list of Target
    names : list of str
        The free parameters, ``section.key``.
    sections : dict
        The model sections (:data:`PARAMETER_SECTIONS`) in which ``names`` are set.
    solver : callable
        ``solver(scene) -> Dataset``.
    """

    def __init__(self, targets: list[Target], names: list[str], sections: dict, solver: Callable):
        self.targets, self.names, self.sections, self.solver = targets, names, sections, solver
        self.n_solves = 0
        self._cache: dict[tuple, np.ndarray] = {}
        self.layout: list[tuple[Target, str, int]] = []  # (file, kind, size) of each residual block

    def with_values(self, values: Sequence[float]) -> dict:
        """The model sections with ``values`` put in."""
        sections = dict(self.sections)
        for name, value in zip(self.names, values):
            section, key = name.split(".")
            sections[section] = sections[section].with_parameters(**{key: float(value)})
        return sections

    def solve(self, target: Target, sections: dict) -> xr.Dataset:
        self.n_solves += 1
        return self.solver(target.scene.replace(**sections))

    def residuals(self, logp: np.ndarray) -> np.ndarray:
        key = tuple(np.round(logp, 14))
        if key not in self._cache:
            sections = self.with_values(np.exp(logp))
            blocks = [(t, kind, b) for t in self.targets for kind, b in t.residuals(self.solve(t, sections))]
            self.layout = [(t, kind, b.size) for t, kind, b in blocks]
            r = np.concatenate([b for _, _, b in blocks])
            if not np.all(np.isfinite(r)):
                raise RuntimeError(f"the forward solve gave non-finite values at {dict(zip(self.names, np.exp(logp)))}")
            self._cache[key] = r
        return self._cache[key]

    def time_index(self) -> list[np.ndarray]:
        return [t.time_index() for t in self.targets]

    def block_rms(self, x: np.ndarray) -> dict:
        """Unweighted RMS of (model - DEM) per fitted quantity over all files."""
        r = self.residuals(x)
        sums: dict[str, list] = {}
        offset = 0
        for t, kind, size in self.layout:
            block = r[offset:offset + size] * t.sigma[kind]
            offset += size
            total = sums.setdefault(kind, [0.0, 0])
            total[0] += float(block @ block)
            total[1] += size
        return {k: math.sqrt(s / n) for k, (s, n) in sums.items()}
