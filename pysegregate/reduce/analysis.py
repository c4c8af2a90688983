"""MDAnalysis analysis of a chute dump: per-frame bin sums and species centres of mass.

:class:`ChuteProfiles` follows MDAnalysis' AnalysisBase pattern: ``_prepare`` allocates one row
per analysed frame, ``_single_frame`` fills it from the current frame only, ``_conclude`` gathers
the rows into an :class:`xarray.Dataset`. Memory is flat in the number of frames beyond these
output rows, and frames can be split across workers (``run(backend=ForkserverBackend(n),
unsupported_backend=True)``).
"""

from __future__ import annotations

import multiprocessing

import numpy as np
import xarray as xr
from MDAnalysis.analysis.backends import BackendMultiprocessing
from MDAnalysis.analysis.base import AnalysisBase
from MDAnalysis.analysis.results import ResultsGroup

from pysegregate.reduce.binning import STRESS_COLUMNS, bin_frame, sum_names

__all__ = ["ChuteProfiles", "ForkserverBackend", "sums_dataset"]


class ForkserverBackend(BackendMultiprocessing):
    """MDAnalysis' multiprocessing backend with workers started by a fork server.

    The built-in backend forks the calling process, which may run threads (BLAS, numba, a
    progress thread); a fork then copies locks held by those threads, and Python >= 3.12 warns
    that it may deadlock. A fork server is a fresh single-threaded process that forks the
    workers (the default start method from Python 3.14).
    """

    def apply(self, func, computations: list) -> list:
        """Apply ``func`` to each of ``computations`` in a pool of ``n_workers`` processes."""
        with multiprocessing.get_context("forkserver").Pool(processes=self.n_workers) as pool:
            return pool.map(func, computations)


class ChuteProfiles(AnalysisBase):
    """Extensive per-bin sums and species centres of mass, frame by frame.

    Parameters
    ----------
    reader : MDAnalysis.coordinates.LAMMPS.DumpReader
        Opened with ``additional_columns`` holding ``z``, ``radius`` and, if ``stress``, the
        columns of :data:`~pysegregate.reduce.binning.STRESS_COLUMNS`.
    edges : array_like
        Bin edges in the LAMMPS z coordinate (fixed for the whole run).
    species : array_like of int
        Species index (0 .. N - 1) of each atom in reader order (atom id order).
    densities : array_like of float
        Relative material density of each of the N species.
    base_top : float
        LAMMPS z of the base top; heights are reported from it.
    tilt_step : int
        Step of the tilt; ``time = (step - tilt_step) * dt``.
    dt : float
        LAMMPS timestep in sqrt(d/g).
    stress : bool
        Bin the stress columns.
    remove_streaming : bool
        See :func:`~pysegregate.reduce.binning.bin_frame`.
    columns : int
        Number of equal columns along x (the flow direction) in which the species' centres of
        mass are also taken; 0 for none.

    Attributes
    ----------
    results.sums : numpy.ndarray, shape (n_frames, n_sums, n_bins + 2)
        Per-frame sums (rows as :func:`~pysegregate.reduce.binning.sum_names`; bins extended by the
        parts below and above the bin range).
    results.com : numpy.ndarray, shape (n_frames, N)
        Mean centre height of the grains of each species above ``base_top``.
    results.com_x : numpy.ndarray, shape (n_frames, N, columns)
        The same in each column along x (NaN where a column holds no grain of the species);
        only with ``columns`` > 0.
    results.lx : numpy.ndarray, shape (n_frames,)
        Box length along x of each frame.
    results.step, results.area : numpy.ndarray, shape (n_frames,)
        LAMMPS step and box cross-section Lx * Ly of each frame.
    results.time : numpy.ndarray, shape (n_frames,)
        Time since the tilt (after :meth:`run`).
    results.names : tuple of str
        Names of the rows of ``results.sums``.
    """

    _analysis_algorithm_is_parallelizable = True

    @classmethod
    def get_supported_backends(cls):
        return ("serial", "multiprocessing", "dask")

    def __init__(self, reader, edges, species, densities, base_top, tilt_step, dt, stress=False, remove_streaming=True,
                 columns=0, **kwargs):
        super().__init__(reader, **kwargs)
        self._edges = np.asarray(edges, dtype=float)
        self._species = np.asarray(species, dtype=int)
        self._densities = np.asarray(densities, dtype=float)
        self._base_top = float(base_top)
        self._tilt_step = int(tilt_step)
        self._dt = float(dt)
        self._stress = bool(stress)
        self._remove_streaming = bool(remove_streaming)
        self._columns = int(columns)
        self._names = sum_names(self._densities.size, self._stress)
        needed = ["z", "radius"] + (list(STRESS_COLUMNS.values()) if self._stress else [])
        missing = [col for col in needed if col not in reader.ts.data]
        if missing:
            raise ValueError(f"ChuteProfiles needs the reader opened with additional_columns={needed}; missing {missing}")

    def _prepare(self):
        n = self.n_frames
        self.results.sums = np.zeros((n, len(self._names), self._edges.size + 1))
        self.results.com = np.zeros((n, self._densities.size))
        self.results.step = np.zeros(n, dtype=np.int64)
        self.results.area = np.zeros(n)
        self.results.lx = np.zeros(n)
        if self._columns:
            self.results.com_x = np.zeros((n, self._densities.size, self._columns))

    def _single_frame(self):
        ts = self._ts
        i = self._frame_index
        z, radius = ts.data["z"], ts.data["radius"]
        stress = {key: ts.data[col] for key, col in STRESS_COLUMNS.items()} if self._stress else None
        self.results.sums[i] = bin_frame(
            z, radius, self._species, self._densities, ts.velocities[:, 0].astype(float),
            ts.velocities[:, 2].astype(float), self._edges, stress=stress, remove_streaming=self._remove_streaming,
        )
        for j in range(self._densities.size):
            members = self._species == j
            count = np.count_nonzero(members)
            self.results.com[i, j] = np.sum(z[members]) / count - self._base_top if count else np.nan
        if self._columns:
            self.results.com_x[i] = self._column_heights(ts.positions[:, 0].astype(float), z, ts.dimensions[0])
        self.results.step[i] = ts.data["step"]
        self.results.area[i] = ts.dimensions[0] * ts.dimensions[1]
        self.results.lx[i] = ts.dimensions[0]

    def _column_heights(self, x: np.ndarray, z: np.ndarray, lx: float) -> np.ndarray:
        """Mean centre height above the base of each species in each column along x, (N, columns)."""
        column = np.minimum((np.mod(x, lx) / lx * self._columns).astype(int), self._columns - 1)
        index = self._species * self._columns + column
        size = self._densities.size * self._columns
        count = np.bincount(index, minlength=size).reshape(-1, self._columns)
        total = np.bincount(index, weights=z - self._base_top, minlength=size).reshape(-1, self._columns)
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)

    def _get_aggregator(self):
        stack = ResultsGroup.ndarray_vstack
        return ResultsGroup(lookup={"sums": stack, "com": stack, "com_x": stack, "step": ResultsGroup.ndarray_hstack,
                                    "area": ResultsGroup.ndarray_hstack, "lx": ResultsGroup.ndarray_hstack})

    def _conclude(self):
        self.results.time = (self.results.step - self._tilt_step) * self._dt
        self.results.names = self._names


def sums_dataset(parts) -> xr.Dataset:
    """Join the results of :class:`ChuteProfiles` runs (in time order) into one dataset of sums.

    Frames whose step does not exceed an earlier one (a frame written again at the start of
    the next dump file) are dropped.
    """
    def join(key):
        return np.concatenate([part[key] for part in parts])

    step = join("step")
    keep = np.r_[True, np.diff(np.maximum.accumulate(step)) > 0]
    sums, com = join("sums")[keep], join("com")[keep]
    data = {name: (("time", "bin"), sums[:, k]) for k, name in enumerate(parts[0]["names"])}
    data.update(y_com=(("time", "species"), com), area=("time", join("area")[keep]), lx=("time", join("lx")[keep]),
                step=("time", step[keep]))
    if "com_x" in parts[0]:
        data["y_com_x"] = (("time", "species", "x"), join("com_x")[keep])
    return xr.Dataset(data, coords={"time": join("time")[keep]})
