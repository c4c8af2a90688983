"""Helpers shared by calibration, comparison and figures: the bulk window and grid matching.

DEM fields and continuum predictions share the variable names of the design contract
(``f_L(time, y)``, ``y_com_L(time)``, ``y_com_S(time)`` for a binary mixture of equal densities;
``f(time, species, y)``, ``y_com(time, species)`` for every mixture) but not their grids: DEM
bins and model cells differ, and so may the output times. Everything here works on those names
only; :func:`with_species` gives files written before the species variables existed their
species form.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from pysegregate.scene import Scene, SceneError, scene_from_text

__all__ = [
    "Window", "REQUIRED", "SPECIES_REQUIRED", "KINEMATICS", "check_fields", "dataset_scene", "surface_height",
    "bulk_mask", "on_grid", "with_species", "com_seed_spread", "contract_names", "kinematic_fields", "check_pair",
    "HEIGHT_TOLERANCE",
]

#: Largest relative difference between the DEM's free-surface height and a prediction's layer
#: height for the two to describe the same scene (the settled DEM layer is within a few per cent
#: of its target height; a model is solved on the DEM's height).
HEIGHT_TOLERANCE = 0.1

# Variables every fields/prediction file of a binary mixture of equal densities holds ...
REQUIRED = ("f_L", "y_com_L", "y_com_S")
# ... and those of any mixture.
SPECIES_REQUIRED = ("f", "y_com")
# Kinematic profiles (time, y) compared when both files provide them (see kinematic_fields).
KINEMATICS = ("u_x", "shear_rate", "inertial_number", "phi")



@dataclass(frozen=True)
class Window:
    """The part of the data that the model is asked to match.

    Parameters
    ----------
    exclude_base : float
        Bins whose centre lies less than this distance (d) above the base are left out, because
        the solids fraction drops near the rough base.
    exclude_surface : float
        Bins whose centre lies less than this distance (d) below the free surface are left out.
    t_min, t_max : float or None
        Time range (sqrt(d/g)); ``None`` means the first or last output time.
    min_phi_fraction : float or None
        If given (and the file has ``phi``), bins whose time-median solids fraction is below this
        fraction of the largest one are left out too: the data-driven version of the two
        distances. Predictions (no ``phi``) are unaffected.
    """

    exclude_base: float = 2.0
    exclude_surface: float = 3.0
    t_min: float | None = None
    t_max: float | None = None
    min_phi_fraction: float | None = None

    def __post_init__(self):
        for key in ("exclude_base", "exclude_surface"):
            value = getattr(self, key)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"window '{key}' = {value}: must be a finite number >= 0 (in d)")
        if self.min_phi_fraction is not None and not 0 < self.min_phi_fraction <= 1:
            raise ValueError(f"window 'min_phi_fraction' = {self.min_phi_fraction}: must be in (0, 1]")
        if self.t_min is not None and self.t_max is not None and self.t_max <= self.t_min:
            raise ValueError(f"window 't_max' = {self.t_max}: must be > t_min = {self.t_min}")

    def to_dict(self) -> dict:
        """Return the window as a plain mapping (for YAML/JSON output)."""
        return asdict(self)

    def times(self, ds: xr.Dataset) -> np.ndarray:
        """Boolean mask over ``ds.time`` selecting the time range."""
        t = ds["time"].values
        lo = -np.inf if self.t_min is None else self.t_min
        hi = np.inf if self.t_max is None else self.t_max
        mask = (t >= lo) & (t <= hi)
        if not mask.any():
            raise ValueError(
                f"window t_min = {self.t_min}, t_max = {self.t_max} selects no output time "
                f"(the data cover {t[0]:g} to {t[-1]:g} sqrt(d/g))"
            )
        return mask


def check_fields(ds: xr.Dataset, what: str) -> None:
    """Raise ``ValueError`` if ``ds`` lacks a contract variable; ``what`` names the file."""
    names = REQUIRED if "f" not in ds.variables else SPECIES_REQUIRED
    missing = [name for name in (*names, "time", "y") if name not in ds.variables]
    if missing:
        raise ValueError(f"{what}: missing variable(s) {missing} (need f_L(time, y), y_com_L, y_com_S, or "
                         "f(time, species, y) and y_com(time, species))")


def contract_names(ds: xr.Dataset) -> tuple[str, ...]:
    """The contract variables of a file: :data:`REQUIRED` if it has ``f_L``, else :data:`SPECIES_REQUIRED`."""
    return REQUIRED if "f_L" in ds.variables else SPECIES_REQUIRED


def with_species(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with ``f(time, species, y)`` and ``y_com(time, species)``: as stored, or for a binary
    file without them made from ``f_L``, ``y_com_L``, ``y_com_S`` (species named as in its scene)."""
    if "f" in ds.variables:
        return ds
    mixture = dataset_scene(ds).mixture
    large = mixture.index(mixture.large.name)
    f = [ds["f_L"] if k == large else 1.0 - ds["f_L"] for k in range(2)]
    com = [ds["y_com_L"] if k == large else ds["y_com_S"] for k in range(2)]
    species = xr.DataArray(list(mixture.names), dims="species", attrs={"long_name": "species name"})
    return ds.assign(
        f=xr.concat(f, dim=species).transpose("time", "species", "y").assign_attrs(
            units="1", long_name="volume fraction of the species among the solids"),
        y_com=xr.concat(com, dim=species).transpose("time", "species").assign_attrs(
            units="d", long_name="centre of mass of the species above the base"),
    )


def com_seed_spread(ds: xr.Dataset, name: str) -> np.ndarray | None:
    """The seed-to-seed standard deviation of the centre of mass of species ``name`` over time.

    From the standard error ``y_com_sem`` (a binary file: ``y_com_L_sem``, ``y_com_S_sem``) times
    sqrt(``n_seeds``); None for a single run or a file without standard errors.
    """
    seeds = int(ds.attrs.get("n_seeds", 1))
    if seeds < 2:
        return None
    if "y_com_sem" in ds:
        return ds["y_com_sem"].sel(species=name).values * np.sqrt(seeds)
    mixture = dataset_scene(ds).mixture
    if not mixture.is_binary:
        return None
    legacy = "y_com_L_sem" if name == mixture.large.name else "y_com_S_sem"
    return ds[legacy].values * np.sqrt(seeds) if legacy in ds else None


@functools.lru_cache(maxsize=64)
def _parsed(text: str) -> Scene:
    return scene_from_text(text)


def dataset_scene(ds: xr.Dataset) -> Scene:
    """The scene stored in the global attribute ``scene`` of a fields file or prediction.

    Parsed once per distinct text (the files of one analysis share a few scenes).

    Raises
    ------
    ValueError
        If the dataset has no ``scene`` attribute (files the package writes always have one).
    """
    text = ds.attrs.get("scene")
    if not text:
        raise ValueError("the dataset has no 'scene' attribute (pysegregate reduce and solve write it)")
    try:
        return _parsed(text)
    except SceneError as exc:
        raise ValueError(f"the dataset's 'scene' attribute is not a valid scene: {exc}") from None


def _describe(mixture) -> str:
    if mixture.species[0].name == "small" and len(mixture.species) == 2:
        return f"r = {mixture.size_ratio:g}, f_L = {mixture.f_large:g}"
    return ", ".join(f"{s.name} (d = {s.diameter:g}, density {s.density:g}, fraction {s.fraction:g})"
                     for s in mixture.species)


def check_pair(dem: xr.Dataset, prediction: xr.Dataset, what: str = "the prediction") -> None:
    """Refuse to compare DEM fields with a prediction of another scene (mixture, start or height).

    Raises
    ------
    ValueError
        Naming both values of what differs; callers offer a ``force`` to compare anyway.
    """
    a, b = dataset_scene(dem), dataset_scene(prediction)
    problems = []
    same = len(a.mixture.species) == len(b.mixture.species) and all(
        x.name == y.name and np.allclose([x.diameter, x.density, x.fraction], [y.diameter, y.density, y.fraction],
                                         rtol=1e-6, atol=1e-9)
        for x, y in zip(a.mixture.species, b.mixture.species))
    if not same:
        problems.append(f"mixture {_describe(a.mixture)} (DEM) against {_describe(b.mixture)} ({what})")
    if a.mixture.initial != b.mixture.initial:
        problems.append(f"start {a.mixture.start} (DEM) against {b.mixture.start} ({what})")
    height, model_height = surface_height(dem), float(b.flow.height)
    if abs(model_height - height) > HEIGHT_TOLERANCE * height:
        problems.append(f"height H = {height:.4g} d (DEM free surface) against {model_height:.4g} d ({what}; "
                        f"more than {100 * HEIGHT_TOLERANCE:g} % apart)")
    if problems:
        raise ValueError("the DEM fields and " + what + " describe different scenes: " + "; ".join(problems)
                         + " (force the comparison to make it anyway)")


def surface_height(ds: xr.Dataset) -> float:
    """Height of the free surface above the base (d).

    The median of the ``free_surface(time)`` series of reduced DEM fields over the times it is
    defined (it is not where a dilated layer reaches the top bin), else the scene's ``flow.height``.
    """
    if "free_surface" in ds.data_vars and np.isfinite(ds["free_surface"].values).any():
        return float(np.nanmedian(ds["free_surface"].values))
    return float(dataset_scene(ds).flow.height)


def bulk_mask(ds: xr.Dataset, window: Window) -> np.ndarray:
    """Boolean mask over ``ds.y``: bins inside the bulk of the layer."""
    y = ds["y"].values
    top = surface_height(ds) - window.exclude_surface
    mask = (y >= window.exclude_base) & (y <= top)
    if window.min_phi_fraction is not None and "phi" in ds.data_vars:
        phi = ds["phi"].fillna(0.0).median("time").values
        mask &= phi >= window.min_phi_fraction * phi.max()
    if not mask.any():
        raise ValueError(
            f"the bulk window y in [{window.exclude_base:g}, {top:g}] d (min_phi_fraction = "
            f"{window.min_phi_fraction}) contains no bin (bins from {y[0]:g} to {y[-1]:g} d): "
            f"reduce exclude_base/exclude_surface"
        )
    return mask


def on_grid(model: xr.Dataset, time: np.ndarray, y: np.ndarray | None = None,
            names: tuple[str, ...] | None = None) -> xr.Dataset:
    """Interpolate a prediction linearly onto other output times (and heights).

    Parameters
    ----------
    model : xarray.Dataset
        Prediction (or fields) with the contract variables.
    time : array
        Target times; they must lie within ``model.time``.
    y : array, optional
        Target heights for ``f_L`` (``f``); they must lie within the model's cell centres.
    names : tuple of str, optional
        Variables to interpolate (default the file's contract variables, :func:`contract_names`).

    Returns
    -------
    xarray.Dataset
        ``names`` on the target grid.
    """
    t = model["time"].values
    outside = (time < t[0] - 1e-9 * max(1.0, abs(t[0]))) | (time > t[-1] * (1 + 1e-9))
    if outside.any():
        raise ValueError(
            f"the prediction covers t = {t[0]:g} to {t[-1]:g} sqrt(d/g) but the data need "
            f"t = {time.min():g} to {time.max():g}: extend continuum.t_end"
        )
    time = np.clip(time, t[0], t[-1])
    coords = {"time": time}
    if y is not None:
        ym = model["y"].values
        if y.min() < ym[0] or y.max() > ym[-1]:
            raise ValueError(
                f"the prediction's cells span y = {ym[0]:g} to {ym[-1]:g} d but the data need "
                f"y = {y.min():g} to {y.max():g} d: narrow the bulk window"
            )
        coords["y"] = y
    return model[list(names or contract_names(model))].interp(coords, method="linear", assume_sorted=True)


def kinematic_fields(ds: xr.Dataset) -> xr.Dataset:
    """The kinematics of DEM fields or a prediction: :data:`KINEMATICS` on (time, y) and ``U(time)``.

    Stored variables are used as they are; the others are derived where possible, the same way
    for both kinds of file:

    * ``phi``: the scene's ``flow.phi`` (uniform, the continuum model's) when not stored;
    * ``inertial_number``: |shear_rate| d_mix / sqrt(P / rho) with the overburden
      P / rho = g cos(theta) int_y^top phi dy' (hydrostatic, the continuum model's P, for
      species of equal density) and d_mix = sum_i f_i d_i when not stored;
    * ``U``: the bulk mean velocity sum(phi u_x) / sum(phi) over all heights (mass weighted; empty
      bins count as phi = 0).

    Variables that cannot be had (no ``u_x``, no ``shear_rate``) are absent from the result.
    """
    scene = dataset_scene(ds)
    out = xr.Dataset(coords={"time": ds["time"], "y": ds["y"]})
    shape = (ds.sizes["time"], ds.sizes["y"])
    phi = ds["phi"].fillna(0.0).values if "phi" in ds.data_vars else np.full(shape, scene.flow.phi)
    out["phi"] = (("time", "y"), phi)
    if "u_x" in ds.data_vars:
        out["u_x"] = ds["u_x"]
        u = np.nan_to_num(ds["u_x"].values)
        weight = np.where(np.isfinite(ds["u_x"].values), phi, 0.0)
        out["U"] = ("time", np.sum(weight * u, axis=1) / np.maximum(np.sum(weight, axis=1), 1e-300))
    if "shear_rate" in ds.data_vars:
        out["shear_rate"] = ds["shear_rate"]
    if "inertial_number" in ds.data_vars:
        out["inertial_number"] = ds["inertial_number"]
    elif "shear_rate" in ds.data_vars:
        if "d_mix" in ds.data_vars:
            diameter = ds["d_mix"].values
        else:
            diameter = np.einsum("tky,k->ty", with_species(ds)["f"].values, np.asarray(scene.mixture.diameters))
        y = ds["y"].values
        edges = np.concatenate([[0.0], 0.5 * (y[1:] + y[:-1]), [y[-1] + 0.5 * (y[-1] - y[-2])]])
        column = phi * np.diff(edges)
        above = np.cumsum(column[:, ::-1], axis=1)[:, ::-1] - 0.5 * column
        p_over_rho = np.cos(scene.flow.angle) * above
        with np.errstate(invalid="ignore", divide="ignore"):
            inertial = np.where(p_over_rho > 0, np.abs(ds["shear_rate"].values) * diameter / np.sqrt(p_over_rho), np.nan)
        out["inertial_number"] = (("time", "y"), inertial)
    return out
