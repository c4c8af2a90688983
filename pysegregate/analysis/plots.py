"""Paper-style figures: DEM as symbols, models as lines (matplotlib, no pyplot state).

* :func:`profile_figure`: f_L(y) at several times, DEM symbols and model lines of the same
  colour (the paper's Fig. 1a); for other mixtures one panel per species;
* :func:`com_figure`: y_com of the large (blue) and small (green) species against time (one
  colour and marker per species for other mixtures), DEM symbols and model lines, one line style
  per model (Fig. 1b), so that several models overlay;
* :func:`kinematics_figure`: the bulk mean velocity U(t) and the profiles u_x(y), shear rate, I
  and phi at a few times, DEM symbols and model lines (one figure per scene);
* :func:`summary_figure`: one metric per size ratio and initial configuration over many scenes.

:func:`save_figure` writes PNG and PDF atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from pysegregate.analysis.fields import (KINEMATICS, SPECIES_REQUIRED, com_seed_spread, kinematic_fields, on_grid,
                                         with_species)
from pysegregate.io import atomic_path

__all__ = ["profile_figure", "com_figure", "kinematics_figure", "summary_figure", "save_figure", "metric_value"]

LARGE, SMALL = "tab:blue", "tab:green"
SPECIES_STYLES = tuple(zip(("tab:green", "tab:blue", "tab:orange", "tab:red", "tab:purple", "tab:brown", "tab:pink",
                            "tab:olive"), ("s", "o", "^", "v", "D", "P", "X", "*")))
"""(colour, DEM marker) of each species of a figure, in the species order: at most this many species."""
LINESTYLES = ("-", "--", ":", "-.", (0, (6, 2, 1, 2, 1, 2)), (0, (1, 4)))
"""One line style per model of a figure: at most this many models."""
MARKERS = {"lnb": "o", "snb": "s", "mixed": "^"}
Y_LABEL = r"$y/d$"
T_LABEL = r"$t/\sqrt{d/g}$"


def _models(models: xr.Dataset | Mapping[str, xr.Dataset] | None) -> dict[str, xr.Dataset]:
    """Label -> prediction; refuses more models than line styles (none is left out silently)."""
    if models is None:
        return {}
    if isinstance(models, xr.Dataset):
        return {"model": models}
    if len(models) > len(LINESTYLES):
        raise ValueError(f"{len(models)} models for one figure: at most {len(LINESTYLES)} (one line style each)")
    return dict(models)


def _species_styles(ds: xr.Dataset) -> dict[str, tuple[str, str]]:
    """Species name -> (colour, marker): blue circles for the large and green squares for the small
    species of a binary file, :data:`SPECIES_STYLES` otherwise (refusing more species than styles)."""
    names = [str(n) for n in with_species(ds)["species"].values]
    if "f_L" in ds.variables:  # the large species first
        large = names[names.index("large") if "large" in names else 1]
        small = next(n for n in names if n != large)
        return {large: (LARGE, "o"), small: (SMALL, "s")}
    if len(names) > len(SPECIES_STYLES):
        raise ValueError(f"{len(names)} species for one figure: at most {len(SPECIES_STYLES)} (one colour and "
                         "marker each)")
    return dict(zip(names, SPECIES_STYLES))


def _pick_times(dem: xr.Dataset, times: Sequence[float] | None, n_times: int) -> np.ndarray:
    t = dem["time"].values
    wanted = np.linspace(t[0], t[-1], n_times) if times is None else np.asarray(times, float)
    return t[np.unique([np.argmin(np.abs(t - w)) for w in wanted])]


def profile_figure(
    dem: xr.Dataset,
    models: xr.Dataset | Mapping[str, xr.Dataset] | None = None,
    times: Sequence[float] | None = None,
    n_times: int = 5,
) -> Figure:
    """Large-species fraction profiles f_L(y) at several times (one panel per species' f(y) for
    mixtures that are not binary ones of equal densities).

    Parameters
    ----------
    dem : xarray.Dataset
        DEM fields (symbols).
    models : Dataset or mapping label -> Dataset, optional
        Predictions (lines, one line style per model), interpolated to the DEM times shown.
    times : sequence of float, optional
        Times to show (the nearest DEM output times are used); default ``n_times`` evenly spaced.
    n_times : int
        Number of times when ``times`` is not given.
    """
    models = _models(models)
    binary = "f_L" in dem.variables
    panels = ["f_L"] if binary else [str(n) for n in dem["species"].values]
    if not binary:
        _species_styles(dem)  # (refuses too many species)
    fig = Figure(figsize=(6.0 if binary else 3.2 * len(panels) + 1.5, 4.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True))
    shown = _pick_times(dem, times, n_times)
    colours = [f"C{i % 10}" for i in range(shown.size)]
    for ax, panel in zip(axes, panels):
        def profile(ds):
            return ds["f_L"] if binary else ds["f"].sel(species=panel)

        for t, colour in zip(shown, colours):
            ax.plot(profile(dem).sel(time=t).values, dem["y"].values, ls="none", marker="o", mfc="none", color=colour)
            for style, (label, model) in zip(LINESTYLES, models.items()):
                m = on_grid(model if binary else with_species(model), np.array([t]),
                            names=None if binary else SPECIES_REQUIRED)
                ax.plot(profile(m).values[0], model["y"].values, ls=style, color=colour)
        ax.set_xlabel(r"$f_L$" if binary else f"$f$ ({panel})")
        ax.set_xlim(-0.02, 1.02)
    axes[0].set_ylabel(Y_LABEL)
    handles = [Line2D([], [], color=c, marker="o", mfc="none", ls="none", label=f"{T_LABEL} = {t:.4g}")
               for t, c in zip(shown, colours)]
    handles.append(Line2D([], [], color="k", marker="o", mfc="none", ls="none", label="DEM"))
    handles += [Line2D([], [], color="k", ls=s, label=label) for s, label in zip(LINESTYLES, models)]
    axes[-1].legend(handles=handles, fontsize="small", frameon=False, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig


def com_figure(dem: xr.Dataset | None, models: xr.Dataset | Mapping[str, xr.Dataset] | None = None) -> Figure:
    """Centres of mass of the species against time: the large (blue) and small (green) species of a
    binary mixture, one colour and marker per species (:data:`SPECIES_STYLES`) of any other.

    Parameters
    ----------
    dem : xarray.Dataset or None
        DEM fields (symbols; for fields averaged over seeds, the band of one seed-to-seed standard
        deviation around the mean, from the standard errors ``y_com_sem`` (``y_com_L_sem``,
        ``y_com_S_sem``) and ``n_seeds``).
    models : Dataset or mapping label -> Dataset, optional
        Predictions (lines, one line style per model: e.g. quasi-steady and transient).
    """
    models = _models(models)
    reference = dem if dem is not None else next(iter(models.values()), None)
    styles = _species_styles(reference) if reference is not None else {}
    fig = Figure(figsize=(6.5, 3.8), layout="constrained")
    ax = fig.add_subplot()
    if dem is not None:
        seeds = int(dem.attrs.get("n_seeds", 1))
        d = with_species(dem)
        for name, (colour, _) in styles.items():
            spread = com_seed_spread(dem, name)
            if spread is not None:
                com = d["y_com"].sel(species=name).values
                ax.fill_between(d["time"].values, com - spread, com + spread, color=colour, alpha=0.2, lw=0,
                                label=f"{name}, DEM seed spread ({seeds} seeds)")
        every = max(1, d["time"].size // 40)
        sparse = d.isel(time=slice(None, None, every))
        for name, (colour, marker) in styles.items():
            ax.plot(sparse["time"].values, sparse["y_com"].sel(species=name).values, ls="none", marker=marker,
                    mfc="none", color=colour, label=f"{name}, DEM")
    for style, (label, model) in zip(LINESTYLES, models.items()):
        m = with_species(model)
        for name, (colour, _) in styles.items():
            ax.plot(m["time"].values, m["y_com"].sel(species=name).values, ls=style, color=colour, label=f"{name}, {label}")
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(r"$y_{\mathrm{com}}/d$")
    ax.legend(fontsize="small", frameon=False, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig


_KINEMATIC_LABELS = {
    "u_x": r"$u_x/\sqrt{gd}$",
    "shear_rate": r"$\dot\gamma\,\sqrt{d/g}$",
    "inertial_number": r"$I$",
    "phi": r"$\phi$",
}


def kinematics_figure(
    dem: xr.Dataset,
    models: xr.Dataset | Mapping[str, xr.Dataset] | None = None,
    times: Sequence[float] | None = None,
    n_times: int = 3,
) -> Figure:
    """Bulk mean velocity U(t) and the kinematic profiles, DEM symbols and model lines.

    Panels: U(t) = sum(phi u_x) / sum(phi); u_x(y), shear rate, I and phi at ``n_times`` times
    (or ``times``), one colour per time, one line style per model. Quantities a file cannot
    provide (:func:`~.fields.kinematic_fields`) are left out of its panels. The I axis is scaled
    on the DEM bins with at least half the largest phi (I diverges above the free surface).

    Parameters
    ----------
    dem : xarray.Dataset
        DEM fields (symbols).
    models : Dataset or mapping label -> Dataset, optional
        Predictions (lines), interpolated to the DEM times shown.
    times : sequence of float, optional
        Times of the profiles (nearest DEM output times).
    n_times : int
        Number of profile times when ``times`` is not given.
    """
    models = {label: kinematic_fields(m) for label, m in _models(models).items()}
    kd = kinematic_fields(dem)
    fig = Figure(figsize=(11.0, 6.5), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    ax = axes[0]
    if "U" in kd:
        ax.plot(kd["time"].values, kd["U"].values, ls="none", marker="o", mfc="none", ms=3, color="k", label="DEM")
    for style, (label, m) in zip(LINESTYLES, models.items()):
        if "U" in m:
            ax.plot(m["time"].values, m["U"].values, ls=style, color="k", label=label)
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(r"$U/\sqrt{gd}$ (bulk mean)")
    ax.legend(fontsize="small", frameon=False)
    shown = _pick_times(dem, times, n_times)
    colours = [f"C{i % 10}" for i in range(shown.size)]
    for ax, name in zip(axes[1:], KINEMATICS):
        for t, colour in zip(shown, colours):
            if name in kd:
                ax.plot(kd[name].sel(time=t).values, kd["y"].values, ls="none", marker="o", mfc="none", ms=4, color=colour)
            for style, m in zip(LINESTYLES, models.values()):
                if name in m:
                    ax.plot(on_grid(m, np.array([t]), names=(name,))[name].values[0], m["y"].values, ls=style, color=colour)
        ax.set_xlabel(_KINEMATIC_LABELS[name])
        ax.set_ylabel(Y_LABEL)
        if name == "inertial_number" and name in kd and "phi" in kd:
            # I diverges where P -> 0 above the free surface: scale the axis on the dense bins
            dense = kd["phi"].values >= 0.5 * kd["phi"].values.max()
            values = kd[name].values[dense]
            if np.isfinite(values).any():
                ax.set_xlim(0.0, 1.5 * float(np.nanmax(values)))
    axes[-1].axis("off")
    handles = [Line2D([], [], color=c, lw=3, label=f"{T_LABEL} = {t:.4g}") for t, c in zip(shown, colours)]
    handles.append(Line2D([], [], color="k", marker="o", mfc="none", ls="none", label="DEM"))
    handles += [Line2D([], [], color="k", ls=s, label=label) for s, label in zip(LINESTYLES, models)]
    axes[-1].legend(handles=handles, frameon=False, loc="center")
    return fig


def metric_value(metrics: Mapping, key: str) -> float | None:
    """Look up a dotted key (``"t90.ratio"``, ``"steady_y_com_L.difference"``) in a metrics mapping."""
    value = metrics
    for part in key.split("."):
        if not isinstance(value, Mapping) or part not in value:
            raise ValueError(f"metric {key!r} not found (top-level keys: {sorted(metrics)})")
        value = value[part]
    if value is not None and not isinstance(value, (int, float)):
        raise ValueError(f"metric {key!r} is not a number (got {type(value).__name__})")
    return value


_METRIC_LABELS = {
    "rms_y_com_L": r"RMS $\Delta y_{\mathrm{com},L}/d$",
    "rms_y_com_S": r"RMS $\Delta y_{\mathrm{com},S}/d$",
    "rms_f_L_bulk_overall": r"RMS $\Delta f_L$ (bulk)",
    "steady_y_com_L.difference": r"$\Delta y_{\mathrm{com},L}/d$ at steady state",
    "t90.ratio": r"$t_{90}$ model / DEM",
    "rms_U": r"RMS $\Delta U/\sqrt{gd}$",
    "rms_u_x": r"RMS $\Delta u_x/\sqrt{gd}$ (bulk)",
}


def summary_figure(metrics: Sequence[Mapping], metric: str = "rms_y_com_L") -> Figure:
    """One metric per size ratio, one series per initial configuration (and model); mixtures of N
    species at their largest size ratio, one series per mixture and start.

    Parameters
    ----------
    metrics : sequence of mapping
        Outputs of :func:`~pysegregate.analysis.compare.compare`, one per scene.
    metric : str
        Dotted key of the metric to show.
    """
    series: dict[tuple, list[tuple[float, float]]] = {}
    for m in metrics:
        value = metric_value(m, metric)
        if value is None:
            continue
        summary = m["scene"]  # the scene summary of a metrics file (compare)
        if "size_ratio" in summary:
            ratio, initial = summary["size_ratio"], summary.get("initial") or "?"
        else:  # a mixture of N species: its largest size ratio; its species name the series
            diameters = [s["diameter"] for s in summary["species"]]
            ratio = max(diameters) / min(diameters)
            initial = f"{'/'.join(s['name'] for s in summary['species'])}: {summary.get('initial') or '?'}"
        key = (initial, summary.get("f_large"), m.get("model", {}).get("momentum") or "model")
        series.setdefault(key, []).append((ratio, value))
    if not series:
        raise ValueError(f"no scene has a value of {metric!r}")
    fig = Figure(figsize=(5.5, 3.5), layout="constrained")
    ax = fig.add_subplot()
    configurations = sorted({k[:2] for k in series}, key=str)
    models = sorted({k[2] for k in series})
    several_f = len({k[1] for k in series}) > 1
    for (initial, f_large, model), points in sorted(series.items(), key=str):
        r, v = np.array(sorted(points)).T
        label = initial + (f", f_L = {f_large:g}" if several_f else "") + (f", {model}" if len(models) > 1 else "")
        ax.plot(r, v, marker=MARKERS.get(initial, "D"), ls=LINESTYLES[models.index(model) % len(LINESTYLES)],
                color=f"C{configurations.index((initial, f_large)) % 10}", label=label)
    ax.set_xlabel(r"size ratio $r = d_L/d$")
    ax.set_ylabel(_METRIC_LABELS.get(metric, metric))
    ax.legend(fontsize="small", frameon=False, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig


def save_figure(fig: Figure, stem: str | Path, formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    """Write ``fig`` to ``stem.png`` and ``stem.pdf`` (atomically); return the paths."""
    stem = Path(stem)
    if stem.suffix.lower() in (".png", ".pdf"):
        stem = stem.with_suffix("")
    paths = []
    for fmt in formats:
        path = stem.with_name(f"{stem.name}.{fmt}")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=200)
        paths.append(path)
    return paths
