"""Metrics of a continuum prediction against reduced DEM fields.

The prediction is interpolated (linearly, in time and height) onto the DEM output times and bins;
only the bulk bins of the :class:`~pysegregate.analysis.fields.Window` enter the profile metric.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from pysegregate.analysis.fields import (KINEMATICS, REQUIRED, SPECIES_REQUIRED, Window, bulk_mask, check_fields,
                                         check_pair, dataset_scene, kinematic_fields, on_grid, with_species)

__all__ = ["compare", "compare_kinematics", "time_to_fraction", "steady_value"]


def steady_value(time: np.ndarray, series: np.ndarray, fraction: float = 0.1) -> float:
    """Mean of ``series`` over the last ``fraction`` of the time range (at least one sample)."""
    if not 0 < fraction <= 1:
        raise ValueError(f"steady_fraction = {fraction}: must be in (0, 1]")
    start = time[-1] - fraction * (time[-1] - time[0])
    return float(np.mean(series[time >= start]))


def time_to_fraction(time: np.ndarray, series: np.ndarray, final: float, level: float = 0.9) -> float | None:
    """First time at which ``series`` has covered ``level`` of its change from ``series[0]`` to ``final``.

    Linear interpolation between the two samples that bracket the crossing. Returns ``None`` when
    the series does not change (``final == series[0]``) or never reaches the level.
    """
    change = final - series[0]
    if abs(change) <= 1e-12 * max(1.0, abs(final)):
        return None
    progress = (series - series[0]) / change
    reached = np.flatnonzero(progress >= level)
    if reached.size == 0:
        return None
    i = reached[0]
    if i == 0:
        return float(time[0])
    w = (level - progress[i - 1]) / (progress[i] - progress[i - 1])
    return float(time[i - 1] + w * (time[i] - time[i - 1]))


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _rms_rows(x: np.ndarray) -> list[float | None]:
    """RMS of each row over its finite entries (``None`` for a row with none)."""
    return [_rms(row[np.isfinite(row)]) if np.isfinite(row).any() else None for row in x]


def _scene_summary(ds: xr.Dataset) -> dict:
    scene = dataset_scene(ds)
    mixture = scene.mixture
    composition = ({"size_ratio": mixture.size_ratio, "f_large": mixture.f_large} if mixture.is_binary else
                   {"species": [{"name": s.name, "diameter": s.diameter, "density": s.density, "fraction": s.fraction}
                                for s in mixture.species]})
    return {
        "name": scene.name,
        **composition,
        "initial": mixture.start,
        "angle_deg": scene.flow.angle_deg,
        "momentum": scene.momentum.model,
    }


def compare(
    dem: xr.Dataset,
    model: xr.Dataset,
    window: Window = Window(),
    steady_fraction: float = 0.1,
    level: float = 0.9,
    force: bool = False,
) -> dict:
    """Compare a prediction with DEM fields.

    Parameters
    ----------
    dem : xarray.Dataset
        Reduced DEM fields (contract names).
    model : xarray.Dataset
        Continuum prediction covering the DEM times.
    window : Window
        Bulk bins and time range used.
    steady_fraction : float
        The steady value of a series is its mean over this last fraction of the time range.
    level : float
        Fraction of the final segregation that defines the segregation time (0.9: t90).
    force : bool
        Compare even when the two files describe different scenes (:func:`~.fields.check_pair`).

    Returns
    -------
    dict
        JSON-ready metrics: ``rms_y_com_L``, ``rms_y_com_S`` (d, over time), ``rms_f_L_bulk``
        (per DEM output time, and ``rms_f_L_bulk_overall``), ``steady_y_com_L``/``_S`` (DEM,
        model, model - DEM) (these for binary files); for every mixture, per species name,
        ``rms_y_com``, ``rms_f_bulk``, ``steady_y_com``, ``t90_y_com`` (the time at which the
        species' centre of mass has covered ``level`` of its change), ``rms_f_bulk_overall``
        over all species, and ``t90`` (DEM, model, model/DEM, and the species ``top`` and
        ``bottom``): the time at which the separation between the species the DEM ends with
        highest and lowest (y_com_L - y_com_S for two sizes) has covered ``level`` of its change
        from the window's first time to its steady value; plus the window and the scenes
        compared; plus the kinematic metrics
        of :func:`compare_kinematics` (``rms_u_x``, ``rms_shear_rate``, ``rms_inertial_number``,
        ``rms_phi``, ``rms_U``, ``U``).
    """
    check_fields(dem, "DEM fields")
    check_fields(model, "prediction")
    if not force:
        check_pair(dem, model)
    tmask = window.times(dem)
    ymask = bulk_mask(dem, window)
    d = with_species(dem.isel(time=np.flatnonzero(tmask)))
    time = d["time"].values
    m = on_grid(with_species(model), time, d["y"].values[ymask], SPECIES_REQUIRED)
    out = {
        "scene": _scene_summary(dem),
        "model": _scene_summary(model),
        "window": window.to_dict(),
        "bulk_y": [float(v) for v in d["y"].values[ymask][[0, -1]]],
    }
    if "f_L" in dem.variables and "f_L" in model.variables:
        binary = on_grid(model, time, d["y"].values[ymask], REQUIRED)
        out.update(_binary_metrics(d, binary, _series(d, model, binary), ymask, steady_fraction, level))
    out.update(_species_metrics(d, m, _series(d, with_species(model), m), ymask, steady_fraction, level))
    out.update(compare_kinematics(dem, model, window, steady_fraction))
    return out


def _series(d: xr.Dataset, model: xr.Dataset, on_dem_times: xr.Dataset) -> dict:
    """The series of steady values and segregation times: each on its own output times (the
    model's on the DEM times, ``on_dem_times``, if it has fewer of its own in the window)."""
    time = d["time"].values
    native = model.isel(time=np.flatnonzero((model["time"].values >= time[0]) & (model["time"].values <= time[-1])))
    return {"dem": d, "model": native if native["time"].size >= time.size else on_dem_times}


def _binary_metrics(d, m, series, ymask, steady_fraction, level) -> dict:
    """rms_y_com_L/_S, rms_f_L_bulk(_overall) and steady_y_com_L/_S of a binary pair of files
    (``m``: the prediction on the DEM times and bulk bins)."""
    time = d["time"].values
    df = m["f_L"].values - d["f_L"].values[:, ymask]
    out = {
        "rms_y_com_L": _rms(m["y_com_L"].values - d["y_com_L"].values),
        "rms_y_com_S": _rms(m["y_com_S"].values - d["y_com_S"].values),
        "rms_f_L_bulk": {"time": time.tolist(), "value": _rms_rows(df)},
        "rms_f_L_bulk_overall": _rms(df[np.isfinite(df)]),
    }
    for species in ("L", "S"):
        name = f"y_com_{species}"
        values = {k: steady_value(s["time"].values, s[name].values, steady_fraction) for k, s in series.items()}
        out[f"steady_{name}"] = {**values, "difference": values["model"] - values["dem"]}
    return out


def _time_ratio(times: dict) -> float | None:
    return times["model"] / times["dem"] if times["dem"] and times["model"] is not None else None


def _separation_time(series: dict, steady_fraction: float, level: float) -> dict:
    """t90 of the separation between the species the DEM ends with highest and lowest (y_com_L -
    y_com_S of a binary mixture): DEM, model, model/DEM, and the two species."""
    dem = series["dem"]
    steady = [steady_value(dem["time"].values, row, steady_fraction) for row in dem["y_com"].values.T]
    top, bottom = int(np.argmax(steady)), int(np.argmin(steady))
    t90 = {}
    for key, s in series.items():
        seg = s["y_com"].values[:, top] - s["y_com"].values[:, bottom]
        t90[key] = time_to_fraction(s["time"].values, seg, steady_value(s["time"].values, seg, steady_fraction), level)
    names = [str(n) for n in dem["species"].values]
    return {"level": level, **t90, "ratio": _time_ratio(t90), "top": names[top], "bottom": names[bottom]}


def _species_metrics(d, m, series, ymask, steady_fraction, level) -> dict:
    """Per species: RMS of y_com and of f in the bulk, steady y_com, t90 of its y_com; the RMS of f
    over all species and the t90 of the separation."""
    names = [str(n) for n in d["species"].values]
    df = m["f"].values - d["f"].values[:, :, ymask]
    out = {"rms_y_com": {}, "rms_f_bulk": {}, "rms_f_bulk_overall": _rms(df[np.isfinite(df)]),
           "steady_y_com": {}, "t90_y_com": {}}
    for k, name in enumerate(names):
        out["rms_y_com"][name] = _rms(m["y_com"].values[:, k] - d["y_com"].values[:, k])
        rows = df[:, k]
        out["rms_f_bulk"][name] = _rms(rows[np.isfinite(rows)])
        values = {key: steady_value(s["time"].values, s["y_com"].values[:, k], steady_fraction)
                  for key, s in series.items()}
        out["steady_y_com"][name] = {**values, "difference": values["model"] - values["dem"]}
        t90 = {key: time_to_fraction(s["time"].values, s["y_com"].values[:, k],
                                     steady_value(s["time"].values, s["y_com"].values[:, k], steady_fraction), level)
               for key, s in series.items()}
        out["t90_y_com"][name] = {"level": level, **t90, "ratio": _time_ratio(t90)}
    out["t90"] = _separation_time(series, steady_fraction, level)
    return out


def compare_kinematics(dem: xr.Dataset, model: xr.Dataset, window: Window = Window(),
                       steady_fraction: float = 0.1) -> dict:
    """Kinematic metrics of a prediction against DEM fields (:func:`~.fields.kinematic_fields`).

    Returns
    -------
    dict
        ``rms_<name>`` for ``u_x``, ``shear_rate``, ``inertial_number``, ``phi`` (over the window's
        times and bulk bins, finite DEM entries only; the model interpolated as for ``f_L``),
        ``rms_U`` (bulk mean velocity over the window's times) and ``U`` (``dem``/``model``:
        ``max`` and ``steady`` values, and ``difference`` of the steady ones). A metric is None
        when either file lacks what it needs (e.g. a prediction of the constant closures).
    """
    tmask = window.times(dem)
    ymask = bulk_mask(dem, window)
    time = dem["time"].values[tmask]
    kd, km = kinematic_fields(dem), kinematic_fields(model)
    out = {}
    for name in KINEMATICS:
        value = None
        if name in kd and name in km:
            m = on_grid(km, time, dem["y"].values[ymask], names=(name,))[name].values
            diff = m - kd[name].values[tmask][:, ymask]
            diff = diff[np.isfinite(diff)]
            value = _rms(diff) if diff.size else None
        out[f"rms_{name}"] = value
    out["rms_U"], out["U"] = None, None
    if "U" in kd and "U" in km:
        u_dem = kd["U"].values[tmask]
        u_model = on_grid(km, time, names=("U",))["U"].values
        out["rms_U"] = _rms(u_model - u_dem)
        summary = {k: {"max": float(np.max(u)), "steady": steady_value(time, u, steady_fraction)}
                   for k, u in (("dem", u_dem), ("model", u_model))}
        out["U"] = {**summary, "difference": summary["model"]["steady"] - summary["dem"]["steady"]}
    return out
