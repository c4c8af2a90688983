"""Depth profiles from per-frame bin sums: time windows, intensive fields, seed averages.

The per-frame sums of :class:`~pysegregate.reduce.analysis.ChuteProfiles` are extensive, so a
time window averages the sums first and derives the fields after (``u_x`` is mass weighted over
the bin and the window). Nothing here reads dumps.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from pysegregate.reduce.binning import GRAIN_DENSITY

__all__ = ["VARIABLES", "time_average", "derive_fields", "free_surface", "average_seeds"]

#: units and long_name of every output variable.
VARIABLES = {
    "time": ("sqrt(d/g)", "time since the tilt"),
    "y": ("d", "height above the base top (bin centre)"),
    "species": (None, "species name"),
    "f": ("1", "volume fraction of the species among the solids"),
    "y_com": ("d", "centre of mass of the species above the base top"),
    "f_L": ("1", "large-species volume fraction among the solids"),
    "phi": ("1", "solids volume fraction"),
    "u_x": ("sqrt(g*d)", "mass-weighted downslope velocity"),
    "d_mix": ("d", "volume-weighted mean grain diameter"),
    "pressure": ("m*g/d^2", "wall-normal pressure -sigma_zz (used for mu, I and the model comparison)"),
    "pressure_trace": ("m*g/d^2", "mean pressure -trace(sigma)/3"),
    "shear_stress": ("m*g/d^2", "shear stress sigma_xz"),
    "shear_rate": ("sqrt(g/d)", "shear rate du_x/dy"),
    "inertial_number": ("1", "inertial number |du_x/dy| d_mix / sqrt(pressure/rho)"),
    "inertial_number_trace": ("1", "inertial number with the mean pressure -trace(sigma)/3"),
    "mu": ("1", "effective friction |sigma_xz| / pressure"),
    "mu_trace": ("1", "effective friction |sigma_xz| / (-trace(sigma)/3)"),
    "y_com_L": ("d", "centre of mass of the large species above the base top"),
    "y_com_S": ("d", "centre of mass of the small species above the base top"),
    "x": ("d", "down-slope position of the column centre"),
    "y_com_x": ("d", "centre of mass of the species above the base top in each column along x"),
    "y_com_spread": ("d", "standard deviation over the columns along x of the species' centre of mass"),
    "free_surface": ("d", "free-surface height above the base top"),
    "mass_below": ("m", "grain mass below the bin range"),
    "mass_above": ("m", "grain mass above the bin range"),
    "n_frames": ("1", "number of dump frames averaged"),
}


def time_average(sums: xr.Dataset, window: float) -> xr.Dataset:
    """Average per-frame sums over consecutive windows ``[k w, (k + 1) w)`` of time.

    Parameters
    ----------
    sums : xarray.Dataset
        Per-frame sums on a sorted ``time`` axis.
    window : float
        Window length in sqrt(d/g); 0 keeps every frame.

    Returns
    -------
    xarray.Dataset
        Window means, with ``time`` the mean frame time of each window and ``n_frames`` the
        number of frames in it.
    """
    sums = sums.drop_vars("step", errors="ignore")
    if window <= 0:
        return sums.assign(n_frames=("time", np.ones(sums.sizes["time"], dtype=np.int64)))
    label = np.floor(sums.time.values / window)
    starts = np.flatnonzero(np.r_[True, label[1:] != label[:-1]])
    counts = np.diff(np.r_[starts, label.size])

    def mean(values):
        shape = (-1,) + (1,) * (values.ndim - 1)
        return np.add.reduceat(values, starts, axis=0) / counts.reshape(shape)

    data = {name: (var.dims, mean(var.values)) for name, var in sums.data_vars.items()}
    data["n_frames"] = ("time", counts)
    return xr.Dataset(data, coords={"time": mean(sums.time.values)})


def _column_spread(heights: np.ndarray) -> np.ndarray:
    """Standard deviation over the last axis (columns), NaN unless every column is occupied."""
    out = np.full(heights.shape[:-1], np.nan)
    full = np.isfinite(heights).all(axis=-1)
    out[full] = heights[full].std(axis=-1)
    return out


def _ratio(num, den):
    """``num / den`` where ``den > 0``, NaN elsewhere (no floating-point warning)."""
    return np.divide(num, den, out=np.full(np.broadcast(num, den).shape, np.nan), where=den > 0)


def _derivative(u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """d u / d y on equally spaced ``y`` (axis 1): central differences, one-sided next to NaN or an end."""
    step = (u[:, 1:] - u[:, :-1]) / (y[1] - y[0])
    pad = np.full((u.shape[0], 1), np.nan)
    sides = np.stack([np.hstack([pad, step]), np.hstack([step, pad])])  # backward, forward
    good = np.isfinite(sides)
    return _ratio(np.where(good, sides, 0.0).sum(axis=0), good.sum(axis=0).astype(float))


def free_surface(phi: np.ndarray, y: np.ndarray, fraction: float) -> np.ndarray:
    """Height where the solids fraction falls to ``fraction`` of its bulk value.

    The bulk value is the mean ``phi`` of the bins between 1/4 and 3/4 of ``h0``, twice the
    solids' mean height. The surface is where ``phi``, interpolated linearly between the centres
    of the highest bin at or above the threshold and the bin above it, crosses the threshold
    (for a uniform block filling whole bins: exactly its top).

    Parameters
    ----------
    phi : numpy.ndarray, shape (n_time, n_y)
        Solids fraction.
    y : numpy.ndarray, shape (n_y,)
        Equally spaced bin centres.
    fraction : float
        Threshold as a fraction of the bulk solids fraction, in (0, 1).

    Returns
    -------
    numpy.ndarray, shape (n_time,)
        Surface height; NaN where the layer reaches the top bin (bin range too short).
    """
    height = np.full(phi.shape[0], np.nan)
    for t, profile in enumerate(phi):
        if not np.sum(profile) > 0:
            continue
        h0 = 2.0 * np.sum(profile * y) / np.sum(profile)
        core = profile[(y >= 0.25 * h0) & (y <= 0.75 * h0)]
        bulk = np.mean(core) if core.size else np.max(profile)
        k = np.flatnonzero(profile >= fraction * bulk)[-1]
        if k + 1 < y.size:
            slope = (profile[k] - fraction * bulk) / (profile[k] - profile[k + 1])
            height[t] = y[k] + slope * (y[k + 1] - y[k])
    return height


def derive_fields(sums: xr.Dataset, y_edges: np.ndarray, free_surface_fraction: float = 0.5, names=("small", "large"),
                  densities=(1.0, 1.0), large: int | None = 1) -> xr.Dataset:
    """Intensive depth profiles from (window-averaged) bin sums.

    Parameters
    ----------
    sums : xarray.Dataset
        Output of :func:`time_average`: sums on ``(time, bin)`` over the extended bins, the
        species volumes as ``volume_<k>``.
    y_edges : numpy.ndarray
        Bin edges as heights above the base top.
    free_surface_fraction : float
        See :func:`free_surface`.
    names, densities : sequence
        The species' names and relative material densities, in the order of the sums.
    large : int or None
        The index of the large species of a binary mixture of equal densities (then ``f_L``,
        ``y_com_L`` and ``y_com_S`` are added), None otherwise.

    Returns
    -------
    xarray.Dataset
        ``f(time, species, y)``, ``y_com(time, species)``; ``phi``, ``u_x``, ``d_mix``,
        ``shear_rate`` (and with stress sums ``pressure``, ``pressure_trace``, ``shear_stress``,
        ``inertial_number``, ``mu`` and their ``_trace`` variants) on ``(time, y)``;
        ``free_surface``, ``mass_below``, ``mass_above``, ``n_frames`` on ``time``. The inertial
        number uses the local mixture density. With column sums (``reduce.lateral_columns``)
        also ``y_com_x(time, species, x)`` and ``y_com_spread(time, species)``, its standard
        deviation over the columns.
    """
    inner = slice(1, -1)
    s = {name: var.values for name, var in sums.data_vars.items()}
    y = 0.5 * (y_edges[1:] + y_edges[:-1])
    bin_volume = s["area"][:, None] * np.diff(y_edges)[None, :]
    volumes = np.stack([s[f"volume_{k}"] for k in range(len(names))], axis=1)  # (time, species, bin)
    solid = volumes.sum(axis=1)
    densities = np.asarray(densities, dtype=float)
    mass = GRAIN_DENSITY * np.einsum("k,tkb->tb", densities, volumes)
    volume = solid[:, inner]
    fractions = _ratio(volumes[:, :, inner], volume[:, None, :])
    out = {
        "phi": volume / bin_volume,
        "u_x": _ratio(s["momentum_x"][:, inner], mass[:, inner]),
        "d_mix": _ratio(s["volume_diameter"][:, inner], volume),
    }
    if large is not None:
        out["f_L"] = fractions[:, large]
    out["shear_rate"] = _derivative(out["u_x"], y)
    if "stress_zz" in s:
        stress = {k: s[f"stress_{k}"][:, inner] / bin_volume for k in ("xx", "yy", "zz", "xz")}
        out["pressure"] = -stress["zz"]
        out["pressure_trace"] = -(stress["xx"] + stress["yy"] + stress["zz"]) / 3.0
        out["shear_stress"] = stress["xz"]
        rho = GRAIN_DENSITY if np.all(densities == densities[0]) else _ratio(mass[:, inner], volume)
        for suffix, p in (("", out["pressure"]), ("_trace", out["pressure_trace"])):
            root = np.sqrt(np.where(p > 0, p, np.nan) / rho)
            out[f"inertial_number{suffix}"] = _ratio(np.abs(out["shear_rate"]) * out["d_mix"], root)
            out[f"mu{suffix}"] = _ratio(np.abs(stress["xz"]), p)
    data = {name: (("time", "y"), values) for name, values in out.items()}
    data.update(
        f=(("time", "species", "y"), fractions),
        y_com=(("time", "species"), s["y_com"]),
        free_surface=("time", free_surface(out["phi"], y, free_surface_fraction)),
        mass_below=("time", mass[:, 0]),
        mass_above=("time", mass[:, -1]),
        n_frames=("time", s["n_frames"]),
    )
    if large is not None:
        data.update(y_com_L=("time", s["y_com"][:, large]), y_com_S=("time", s["y_com"][:, 1 - large]))
    coords = {"time": sums.time.values, "y": y, "species": list(names)}
    if "y_com_x" in s:
        columns = s["y_com_x"].shape[-1]
        coords["x"] = (np.arange(columns) + 0.5) * float(np.mean(s["lx"])) / columns
        data.update(y_com_x=(("time", "species", "x"), s["y_com_x"]),
                    y_com_spread=(("time", "species"), _column_spread(s["y_com_x"])))
    ds = xr.Dataset(data, coords=coords)
    for name, var in ds.variables.items():
        units, long_name = VARIABLES[name]
        var.attrs.update(long_name=long_name, **({} if units is None else {"units": units}))
    return ds


def average_seeds(runs: list[xr.Dataset]) -> xr.Dataset:
    """Mean over repeated runs (seeds), with the standard error of the mean as ``<name>_sem``.

    Runs are cut to their common frames (the shortest run); their times must agree there.
    NaN entries (e.g. empty bins) are left out of the mean and the standard error.

    Raises
    ------
    ValueError
        If the runs' times or bins differ.
    """
    if len(runs) == 1:
        return runs[0]
    n = min(ds.sizes["time"] for ds in runs)
    runs = [ds.isel(time=slice(0, n)) for ds in runs]
    for k, ds in enumerate(runs[1:], start=1):
        if not np.allclose(ds.time.values, runs[0].time.values) or not np.array_equal(ds.y.values, runs[0].y.values):
            raise ValueError(f"seed run {k} has other frame times or bins than run 0; reduce them with the same settings and dump interval")
    first = runs[0]
    out = {}
    for name, var in first.data_vars.items():
        if name == "n_frames":
            out[name] = (var.dims, sum(ds[name].values for ds in runs), var.attrs)
            continue
        stack = np.stack([ds[name].values.astype(float) for ds in runs])
        good = np.isfinite(stack)
        count = good.sum(axis=0)
        mean = _ratio(np.where(good, stack, 0.0).sum(axis=0), count)
        dev2 = np.where(good, (stack - np.where(good, mean, 0.0)) ** 2, 0.0).sum(axis=0)
        sem = np.sqrt(_ratio(dev2, count * (count - 1.0)))
        out[name] = (var.dims, mean, var.attrs)
        out[f"{name}_sem"] = (var.dims, sem, {"units": var.attrs["units"],
                                               "long_name": f"standard error over seeds of: {var.attrs['long_name']}"})
    return xr.Dataset(out, coords=first.coords, attrs={**first.attrs, "n_seeds": len(runs)})
