"""Per-frame extensive bin sums: volume, mass, momentum and stress of the grains in each bin.

Each grain is split among the bins by its exact sphere-slab volumes, so a quantity carried by a
grain is shared in proportion to the part of the grain inside each bin. Sums are extensive (they
add over frames, seeds and workers); intensive fields are derived from them in ``fields``.
Nothing here reads files.
"""

from __future__ import annotations

import numpy as np

from pysegregate.reduce.geometry import slab_pieces

__all__ = ["GRAIN_DENSITY", "SUMS", "STRESS_SUMS", "STRESS_COLUMNS", "sum_names", "bin_frame"]

#: Material density in m / d^3 of the first species (a grain of it with d = 1 has unit mass).
GRAIN_DENSITY = 6.0 / np.pi

#: Sums formed after the per-species volumes ``volume_<k>``, in the order of :func:`bin_frame`.
SUMS = ("volume_diameter", "momentum_x", "momentum_z")
#: Stress sums (Cauchy stress times volume, tension positive, as LAMMPS stress/atom).
STRESS_SUMS = ("stress_xx", "stress_yy", "stress_zz", "stress_xz")
#: Dump column of each stress sum (LAMMPS compute stress/atom order xx yy zz xy xz yz).
STRESS_COLUMNS = {"stress_xx": "c_stress[1]", "stress_yy": "c_stress[2]", "stress_zz": "c_stress[3]", "stress_xz": "c_stress[5]"}


def sum_names(n_species: int, stress: bool) -> tuple[str, ...]:
    """Names of the rows of :func:`bin_frame`: ``volume_0`` .. ``volume_<N-1>``, :data:`SUMS`, the stress sums."""
    return tuple(f"volume_{k}" for k in range(n_species)) + SUMS + (STRESS_SUMS if stress else ())


def bin_frame(z, radius, species, densities, vx, vz, edges, stress=None, remove_streaming=True):
    """Extensive sums of one frame in the extended bins (below, ``nb`` bins, above).

    Parameters
    ----------
    z, radius : numpy.ndarray, shape (n,)
        Grain centre heights and radii (same frame as ``edges``).
    species : numpy.ndarray of int, shape (n,)
        Species index 0 .. N - 1 of each grain.
    densities : numpy.ndarray, shape (N,)
        Material density of each species relative to :data:`GRAIN_DENSITY`.
    vx, vz : numpy.ndarray, shape (n,)
        Flow-direction and wall-normal velocities.
    edges : numpy.ndarray, shape (nb + 1,)
        Bin edges.
    stress : mapping of str to numpy.ndarray, optional
        Per-grain stress times volume for the keys of :data:`STRESS_SUMS`.
    remove_streaming : bool
        Remove the mean-flow part of the kinetic stress (LAMMPS stress/atom uses the full
        velocity, so ``xx`` carries ``-m u_x^2`` and ``xz`` ``-m u_x u_z`` of the bin's mean flow).

    Returns
    -------
    numpy.ndarray, shape (len(sum_names(N, stress)), nb + 2)
        Rows in the order of :func:`sum_names`.
    """
    index, piece = slab_pieces(z, radius, edges)
    share = piece / (4.0 / 3.0 * np.pi * radius**3)[:, None]  # fraction of each grain in each piece
    nbins = edges.size + 1
    densities = np.asarray(densities, dtype=float)
    weighed = piece * densities[species][:, None]
    weights = [piece * (species == k)[:, None] for k in range(densities.size)]
    weights += [piece * (2.0 * radius)[:, None], GRAIN_DENSITY * weighed * vx[:, None], GRAIN_DENSITY * weighed * vz[:, None]]
    if stress is not None:
        weights += [share * stress[key][:, None] for key in STRESS_SUMS]
    flat = index.ravel()
    out = np.stack([np.bincount(flat, weights=w.ravel(), minlength=nbins) for w in weights])
    if stress is not None and remove_streaming:
        n = densities.size
        mass = GRAIN_DENSITY * (densities @ out[:n])
        px, pz = out[n + 1], out[n + 2]
        inv = np.divide(1.0, mass, out=np.zeros_like(mass), where=mass > 0)
        out[n + len(SUMS) + STRESS_SUMS.index("stress_xx")] += px * px * inv
        out[n + len(SUMS) + STRESS_SUMS.index("stress_xz")] += px * pz * inv
    return out
