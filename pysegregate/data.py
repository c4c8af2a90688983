"""Reference DEM data shipped with the package: the reduced fields of the reference campaign.

The campaign (``config/reference.yaml``) runs the paper's eleven scenes in a 10 d x 10 d x 15 d
box with the paper's protocol and three seeds each, plus variants that test the protocol; its
scenes are shipped as they finish. The first campaign (``config/reference-v1.yaml``: a velocity
ramp at the tilt, looser settling, one seed per stratified start) is shipped complete in
``data/v1/``; the campaign of mixtures of N species (``config/mixtures.yaml``) in ``data/mixtures/``
(:func:`campaign_directory`). Each scene's reduced fields (``fields.nc``, seeds averaged with ``<name>_sem``) are packed
into ``data/<scene-id>.nc``: compressed, stored as float32, with the scene, the LAMMPS version,
the DEM timings and flow outcome as attributes. ``data/`` installs as the package data of
``pysegregate.reference_data``, so :func:`load` works the same from a source tree and from an
installed wheel. Usage::

    import pysegregate.data
    pysegregate.data.available()            # {scene id: short description}
    ds = pysegregate.data.load("r2_fL0.5_lnb_th25")
    v1 = pysegregate.data.campaign_directory("v1")
    pysegregate.data.load("r1.25_fL0.5_lnb_th25", v1)
    pysegregate.data.steady_state(ds)       # has y_com_L levelled off?
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import json
from pathlib import Path
from typing import Sequence

import numpy as np
import xarray as xr

from pysegregate.io import read_netcdf, write_netcdf
from pysegregate.scene import Scene, scene_from_text

__all__ = ["available", "campaign_directory", "load", "path", "pack", "steady_state", "SteadyState", "STEADY_DRIFT_FRACTION"]

DATA_PACKAGE = "pysegregate.reference_data"
#: Earlier campaigns shipped beside the current one, by name (sub-folders of data/).
CAMPAIGNS = ("v1", "mixtures")
SUFFIX = ".nc"
# relative to the total change of y_com_L: the drift between the last two quarters below which a
# run counts as steady even when its noise is smaller still (see steady_state)
STEADY_DRIFT_FRACTION = 0.05


def campaign_directory(campaign: str | None = None) -> Path:
    """Return the installed folder of a shipped campaign: the current one (None) or one of ``CAMPAIGNS``.

    Raises
    ------
    ValueError
        If ``campaign`` is not None and not one of ``CAMPAIGNS``.
    """
    root = Path(str(importlib.resources.files(DATA_PACKAGE)))
    if campaign is None:
        return root
    if campaign not in CAMPAIGNS:
        raise ValueError(f"campaign: {campaign!r} is not shipped; choose None (the current one) or one of {list(CAMPAIGNS)}")
    return root / campaign


def _directory(directory: str | Path | None) -> Path:
    return campaign_directory() if directory is None else Path(directory)


def available(directory: str | Path | None = None) -> dict[str, str]:
    """Return ``{scene id: short description}`` of the reference data, sorted by id.

    Parameters
    ----------
    directory : path, optional
        A folder of packed files instead of the shipped ``data/``.
    """
    out = {}
    for file in sorted(_directory(directory).glob(f"*{SUFFIX}")):
        with xr.open_dataset(file, engine="netcdf4") as ds:
            out[file.stem] = str(ds.attrs.get("description", ""))
    return out


def path(scene_id: str, directory: str | Path | None = None) -> Path:
    """Return the file of ``scene_id``'s reference data.

    Raises
    ------
    KeyError
        If there is none; the message lists the scene ids that are available.
    """
    file = _directory(directory) / f"{scene_id}{SUFFIX}"
    if not file.is_file():
        ids = ", ".join(available(directory)) or "none"
        raise KeyError(f"no reference data for scene {scene_id!r} in {file.parent}; available: {ids}")
    return file


def load(scene_id: str, directory: str | Path | None = None) -> xr.Dataset:
    """Return the reduced DEM fields of ``scene_id`` (as ``pysegregate reduce`` writes them).

    Variables are float32 (the DEM's noise is far above their 1e-7 relative precision); the
    attributes hold the scene (``scene``, YAML), ``lammps_version``, ``dem_timings`` and
    ``flow_outcome`` (JSON, one entry per seed) and ``description``.

    Raises
    ------
    KeyError
        If ``scene_id`` has no reference data; the message lists the available ids.
    """
    return read_netcdf(path(scene_id, directory))


def _mixture_description(m) -> str:
    if m.is_binary:
        return f"r = {m.size_ratio:g}, f_L = {m.f_large:g}"
    return ", ".join(f"{s.name} (d = {s.diameter:g}, density {s.density:g}, f = {s.fraction:.3g})" for s in m.species)


def _description(scene: Scene, n_seeds: int, t_end: float) -> str:
    m, dem = scene.mixture, scene.dem
    return (
        f"{_mixture_description(m)}, {m.start} start, {scene.flow.angle_deg:g} deg; "
        f"{dem.box.x:g} d x {dem.box.y:g} d base, H = {scene.flow.height:g} d, "
        f"kn = {dem.contact.kn:g}; {n_seeds} seed{'s' * (n_seeds > 1)}, t = 0 to {t_end:g} sqrt(d/g)"
    )


def pack(fields: str | Path, dem_dirs: Sequence[str | Path], output: str | Path,
         campaign: str = "config/reference.yaml") -> Path:
    """Write the reduced ``fields`` of one scene as a shipped reference file, atomically.

    Data variables become float32 (integer counts stay integers) and the file is written by
    :func:`pysegregate.io.write_netcdf` with compression (CF attributes, LAMMPS in ``source``); the
    DEM runs' ``metadata.json`` add ``lammps_version``, ``dem_timings`` and ``flow_outcome`` (JSON
    lists, one entry per seed) and ``description``. Local paths (``dem_dirs``) are replaced by the
    run folder names.

    Parameters
    ----------
    fields : path
        ``fields.nc`` written by ``pysegregate reduce`` from ``dem_dirs``.
    dem_dirs : sequence of paths
        The DEM output folders that were reduced (one per seed).
    output : path
        The file to write, ``data/<scene-id>.nc``.
    campaign : str
        The campaign's config file, named in the file's ``title``.
    """
    ds = read_netcdf(fields)
    metas = [json.loads((Path(d) / "metadata.json").read_text()) for d in dem_dirs]
    scene = scene_from_text(ds.attrs["scene"])
    for name, var in ds.data_vars.items():
        if np.issubdtype(var.dtype, np.floating):
            ds[name] = var.astype(np.float32)
    lammps_version = str(metas[0].get("lammps_version", "unknown"))
    ds.attrs.update(
        description=_description(scene, len(metas), float(ds.time.values[-1])),
        dem_dirs="\n".join(Path(d).name for d in dem_dirs),
        lammps_version=lammps_version,
        dem_timings=json.dumps([m.get("timings", {}) for m in metas]),
        flow_outcome=json.dumps([m.get("flow_outcome", {}) for m in metas]),
    )
    return write_netcdf(ds, output, title=f"pysegregate reference DEM fields ({campaign})",
                        source=f"LAMMPS {lammps_version}", compress=True)


@dataclasses.dataclass(frozen=True)
class SteadyState:
    """Whether y_com_L has levelled off: the last quarter of the run against the quarter before.

    Attributes
    ----------
    steady : bool
        ``flowing`` and ``levelled``.
    flowing : bool
        Every seed's flow outcome is ``flowing`` (True when the data carry no outcome).
    levelled : bool
        ``|drift| <= max(2 drift_sem, STEADY_DRIFT_FRACTION |total_change|)``.
    drift : float
        Mean of the last quarter minus the mean of the third, in d.
    drift_sem : float
        Standard error of ``drift`` from block means (see :func:`steady_state`), in d.
    total_change : float
        Mean of the last quarter minus the first frame, in d.
    steady_value : float
        Mean of the last quarter, in d.
    """

    steady: bool
    flowing: bool
    levelled: bool
    drift: float
    drift_sem: float
    total_change: float
    steady_value: float


def _quarter_mean_sem(values: np.ndarray, n_blocks: int) -> tuple[float, float]:
    blocks = np.array([b.mean() for b in np.array_split(values, n_blocks)])
    return float(blocks.mean()), float(blocks.std(ddof=1) / np.sqrt(n_blocks))


def steady_state(ds: xr.Dataset, name: str = "y_com_L", n_blocks: int = 5, species: str | None = None) -> SteadyState:
    """Judge whether ``name`` (default y_com_L; of one ``species``, ``y_com`` of a mixture) has levelled off.

    The criterion: the mean over the last quarter of the frames differs from the mean over the
    quarter before by at most twice the standard error of that difference, or by at most
    ``STEADY_DRIFT_FRACTION`` (5 %) of the total change from the first frame (a drift that small
    changes no model comparison: t90 is read at 90 % of the change). Each quarter's standard error
    comes from the means of ``n_blocks`` consecutive blocks, which for a 1000 to 3000 sqrt(d/g)
    run are 50 to 150 sqrt(d/g) long, longer than the correlation time of y_com in the DEM, so
    the blocks are close to independent. The flow must also be ``flowing`` for every seed (the
    attribute ``flow_outcome`` of packed files).

    Raises
    ------
    ValueError
        If the series has fewer than ``4 n_blocks`` frames.
    """
    series = ds[name] if species is None else ds[name].sel(species=species)
    values = np.asarray(series.values, dtype=float)
    if values.size < 4 * n_blocks:
        raise ValueError(f"steady_state: {name} has {values.size} frames; needs at least {4 * n_blocks}")
    quarters = np.array_split(values, 4)
    third, third_sem = _quarter_mean_sem(quarters[2], n_blocks)
    last, last_sem = _quarter_mean_sem(quarters[3], n_blocks)
    drift, drift_sem = last - third, float(np.hypot(third_sem, last_sem))
    total = float(last - values[0])
    levelled = bool(abs(drift) <= max(2.0 * drift_sem, STEADY_DRIFT_FRACTION * abs(total)))
    outcomes = json.loads(ds.attrs.get("flow_outcome", "[]"))
    flowing = all(o.get("state") == "flowing" for o in outcomes)
    return SteadyState(flowing and levelled, flowing, levelled, drift, drift_sem, total, last)
