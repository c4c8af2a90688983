"""Reduce a DEM output directory (or several seeds of it) to depth profiles over time.

Reads the DEM stage's ``metadata.json`` and its dump files (docs/dem.md, Output),
runs :class:`~pysegregate.reduce.analysis.ChuteProfiles` on each dump, averages over the time
window and over seeds, and returns one :class:`xarray.Dataset` with the names of the continuum
prediction.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import xarray as xr
import yaml

from pysegregate.reduce.analysis import ChuteProfiles, ForkserverBackend, sums_dataset
from pysegregate.reduce.binning import GRAIN_DENSITY, STRESS_COLUMNS
from pysegregate.reduce.dumpfile import ChuteDumpReader, DumpFileError, read_columns, read_types
from pysegregate.reduce.fields import average_seeds, derive_fields, time_average
from pysegregate.scene import Reduce, Scene, SceneError, merge, parse_scene

__all__ = ["reduce_run", "read_metadata", "reduction_settings", "bin_edges"]

log = logging.getLogger(__name__)

METADATA = "metadata.json"
_METADATA_KEYS = ("scene", "dump_files", "base_top", "tilt_step", "dt", "layer_height")
#: Per-atom columns every dump needs, and where they come from.
_BASE_COLUMNS = ("id", "type", "radius", "x", "y", "z", "vx", "vy", "vz")
_BASE_SOURCE = "the DEM stage's dump command (dump custom ... id type radius x y z vx vy vz); re-run `pysegregate dem`"
_STRESS_SOURCE = "the scene setting dem.stress: true (LAMMPS compute stress/atom)"


def read_metadata(dem_dir: str | Path) -> dict:
    """Read and check ``metadata.json`` of a DEM output directory.

    Raises
    ------
    FileNotFoundError
        If the directory, its metadata or a listed dump file is missing.
    ValueError
        If the metadata is not JSON or lacks a key the reduction needs.
    """
    path = Path(dem_dir) / METADATA
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: {dem_dir} is not a DEM output directory (run `pysegregate dem` first)")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from None
    missing = [key for key in _METADATA_KEYS if key not in meta]
    if missing:
        raise ValueError(f"{path} lacks the key(s) {missing} that the reduction needs")
    if not meta["dump_files"]:
        raise ValueError(f"{path}: 'dump_files' is empty (no frames after the tilt)")
    for name in meta["dump_files"]:
        if not (Path(dem_dir) / name).is_file():
            raise FileNotFoundError(f"dump file {Path(dem_dir) / name} listed in {path} does not exist")
    return meta


def reduction_settings(scene: Mapping, overrides: Mapping | None = None) -> Scene:
    """The scene (dict form, as in ``metadata.json``) with ``overrides`` of its ``reduce`` section.

    Raises
    ------
    SceneError
        Naming the offending key and its allowed range.
    """
    return parse_scene(merge(scene, {"reduce": dict(overrides or {})}))


def bin_edges(settings: Reduce, layer_height: float) -> np.ndarray:
    """Bin edges as heights above the base top: from ``y_min`` in steps of ``bin_width``.

    The range ends at ``y_max`` (or ``layer_height + y_margin``), rounded up to whole bins.
    """
    width, y_min = settings.bin_width, settings.y_min
    y_max = settings.y_max if settings.y_max is not None else layer_height + settings.y_margin
    n = math.ceil((y_max - y_min) / width - 1e-9)
    if n < 2:
        raise SceneError(f"'reduce.y_max' = {y_max}: must exceed y_min = {y_min} by at least two bins of width {width}")
    return y_min + width * np.arange(n + 1)


def _check_columns(path: Path, columns: list[str], stress: bool | str) -> bool:
    """Check the dump's columns; return whether stress is reduced."""
    for col in _BASE_COLUMNS:
        if col not in columns:
            raise ValueError(f"dump file {path} lacks the column '{col}' (has {columns}); it is written by {_BASE_SOURCE}")
    has_stress = all(col in columns for col in STRESS_COLUMNS.values())
    if stress is True and not has_stress:
        col = next(c for c in STRESS_COLUMNS.values() if c not in columns)
        raise ValueError(f"dump file {path} lacks the column '{col}' needed for the stress fields; it is written with {_STRESS_SOURCE}")
    return has_stress and stress is not False


def _reduce_dump(path: Path, species: np.ndarray, densities, edges: np.ndarray, meta: Mapping, settings: Reduce, stress: bool,
                 n_workers: int, stop=None):
    """Per-frame sums of one dump file (frames ``[0, stop)``; with ``stop`` a truncated tail is accepted)."""
    _check_columns(path, read_columns(path)[1], stress)
    extra = ["z", "radius"] + (list(STRESS_COLUMNS.values()) if stress else [])
    reader = ChuteDumpReader(str(path), allow_truncated=stop is not None, additional_columns=extra, dt=float(meta["dt"]))
    try:
        if reader.n_atoms != species.size:
            raise ValueError(f"dump file {path} has {reader.n_atoms} atoms, the first dump {species.size}; the atom count must not change")
        analysis = ChuteProfiles(reader, meta["base_top"] + edges, species, densities, meta["base_top"], meta["tilt_step"],
                                 meta["dt"], stress=stress, remove_streaming=settings.remove_streaming_stress,
                                 columns=settings.lateral_columns)
        if n_workers > 1:
            analysis.run(stop=stop, backend=ForkserverBackend(n_workers), unsupported_backend=True)
        else:
            analysis.run(stop=stop)
    finally:
        reader.close()
    return analysis.results


def _map(func, items: list, n_workers: int):
    """``map(func, items)``, over a pool of forkserver processes when ``n_workers > 1``; results in order."""
    if n_workers > 1:
        with ProcessPoolExecutor(n_workers, mp_context=multiprocessing.get_context("forkserver")) as pool:
            yield from pool.map(func, items)
    else:
        yield from map(func, items)


def _frame_sums(dem_dir: Path, meta: Mapping, mixture, edges: np.ndarray, settings: Reduce, n_workers: int):
    """Per-frame sums of all dumps of one run, the species counts and a note on dropped frames.

    With several workers, one dump file is split by frames; several files are shared out whole.
    Atom type k + 1 is species k of ``mixture``.
    """
    paths = [dem_dir / name for name in meta["dump_files"]]
    n_atoms, columns = read_columns(paths[0])
    stress = _check_columns(paths[0], columns, settings.stress)
    types = read_types(paths[0], n_atoms, columns)
    n = len(mixture.species)
    if not np.isin(types, np.arange(1, n + 1)).all():
        legend = ", ".join(f"{k} {name}" for k, name in enumerate(mixture.names, start=1))
        raise ValueError(f"dump file {paths[0]} holds atom types {sorted(set(types.tolist()) - set(range(1, n + 1)))}: "
                         f"only flowing grains (types {legend}) may be dumped")
    counts = {f"n_{name}": int(np.sum(types == k)) for k, name in enumerate(mixture.names, start=1)}
    listed = meta.get("counts", {})
    for k, name in enumerate(mixture.names, start=1):
        if str(k) in listed and int(listed[str(k)]) != counts[f"n_{name}"]:
            raise ValueError(f"dump file {paths[0]} holds {counts[f'n_{name}']} grains of type {k}, metadata.json "
                             f"'counts' says {listed[str(k)]}")
    one_file = len(paths) == 1
    reduce_one = functools.partial(_reduce_dump, species=types - 1, densities=mixture.densities, edges=edges, meta=meta,
                                   settings=settings, stress=stress, n_workers=n_workers if one_file else 1)
    parts, incomplete = [], ""
    results = _map(reduce_one, paths, 1 if one_file else n_workers)
    for k, path in enumerate(paths):
        try:
            parts.append(next(results))
        except DumpFileError as exc:
            read = sum(len(p["step"]) for p in parts) + exc.frame
            lost = [str(p) for p in paths[k + 1:]]
            if not settings.keep_good_frames:
                raise DumpFileError(exc.path, exc.frame, exc.last_good_step, exc.reason,
                                    hint=f"{read} good frame(s) of this run come before it; set reduce.keep_good_frames "
                                         f"(CLI --keep-good-frames) to reduce them, leaving out this file from frame {exc.frame} on"
                                         + (f" and the later file(s) {lost}" if lost else "")) from None
            if exc.frame:
                parts.append(reduce_one(path, stop=exc.frame))
            incomplete = f"{exc}; left out: {path.name} from frame {exc.frame} on" + (f" and {lost}" if lost else "")
            log.warning("%s", incomplete)
            results.close()
            break
    if not parts:
        raise DumpFileError(paths[0], 0, None, "no readable frame in the run")
    return sums_dataset(parts), counts, incomplete


def reduce_run(dem_dirs: str | Path | Sequence[str | Path], settings: Mapping | None = None, n_workers: int = 1) -> xr.Dataset:
    """Reduce one DEM run, or several seeds of one scene, to depth profiles over time.

    Parameters
    ----------
    dem_dirs : path or sequence of paths
        DEM output directories (``results/<scene-id>/dem/``); several are averaged as seeds.
    settings : mapping, optional
        Overrides of the scene's ``reduce`` section (keys of ``config/schema/reduce.schema.yaml``).
    n_workers : int
        Processes over which the frames of each dump are split.

    Returns
    -------
    xarray.Dataset
        ``f(time, species, y)``, ``y_com(time, species)``; ``phi``, ``u_x``, ``shear_rate`` (and
        stress fields when the dumps carry them) on ``(time, y)``; ``free_surface`` on ``time``;
        for a binary mixture of equal densities ``f_L``, ``y_com_L``, ``y_com_S``; with several seeds,
        the seed means and ``<name>_sem`` standard errors. Attributes ``scene`` and ``reduction``
        (YAML) record what was done.

    Raises
    ------
    FileNotFoundError, ValueError, SceneError
        Missing or bad inputs, named with the file, frame, column or key.
    """
    dirs = [Path(dem_dirs)] if isinstance(dem_dirs, (str, Path)) else [Path(d) for d in dem_dirs]
    if not dirs:
        raise ValueError("reduce_run needs at least one DEM output directory")
    metas = [read_metadata(d) for d in dirs]
    try:
        scene = reduction_settings(metas[0]["scene"], settings)
    except SceneError as exc:
        raise SceneError(f"{dirs[0] / METADATA}: 'scene' (with the reduce settings given): {exc}") from None
    resolved = scene.reduce
    edges = bin_edges(resolved, max(float(m["layer_height"]) for m in metas))
    runs, notes = [], []
    mixture = scene.mixture
    large = mixture.index(mixture.large.name) if mixture.is_binary else None
    for d, meta in zip(dirs, metas):
        sums, counts, incomplete = _frame_sums(d, meta, mixture, edges, resolved, n_workers)
        ds = derive_fields(time_average(sums, resolved.time_window), edges, resolved.free_surface_fraction,
                           mixture.names, mixture.densities, large)
        first = sums.isel(time=0)
        ds.attrs.update(counts, mass_total=float(GRAIN_DENSITY * sum(rho * first[f"volume_{k}"].sum()
                                                                    for k, rho in enumerate(mixture.densities))))
        runs.append(ds)
        notes += [f"{d}: {incomplete}"] if incomplete else []
    out = average_seeds(runs)
    out.attrs.update(
        scene=scene.text(),
        reduction=yaml.safe_dump({**resolved.to_dict(), "bin_range": [float(edges[0]), float(edges[-1])]}, sort_keys=False),
        pressure_convention="pressure = wall-normal stress -sigma_zz (as the continuum model's P); mu, inertial_number and the "
                            "model comparison use it; pressure_trace = -trace(sigma)/3 is used by mu_trace and inertial_number_trace",
        dem_dirs="\n".join(str(d) for d in dirs),
        n_seeds=len(dirs),
        lammps_version=str(metas[0].get("lammps_version", "unknown")),
    )
    if notes:
        out.attrs["incomplete"] = "\n".join(notes)
    return out
