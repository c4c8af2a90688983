"""Per-frame extensive bin sums: volume, mass, momentum and stress of the grains in each bin.

Each grain is split among the bins by its exact sphere-slab volumes, so a quantity carried by a
grain is shared in proportion to the part of the grain inside each bin. Sums are extensive (they
add over frames, seeds and workers); intensive fields are derived from them in ``fields``.
Nothing here reads files.
"""

from __future__ import annotations

import numpy as np

from pysegregate.reduce.geometry import slab_pieces

__all__ = ["GRAIN_DENSITY", "SUMS", "STRESS_SUMS", "STRESS_COLUMNS", "bin_frame"]

#: Grain density in m / d^3 (m_small = 1 for d = 1).
GRAIN_DENSITY = 6.0 / np.pi

#: Sums always formed, in the order of the rows returned by :func:`bin_frame`.
SUMS = ("volume_S", "volume_L", "volume_diameter", "momentum_x", "momentum_z")
#: Stress sums (Cauchy stress times volume, tension positive, as LAMMPS stress/atom).
STRESS_SUMS = ("stress_xx", "stress_yy", "stress_zz", "stress_xz")
#: Dump column of each stress sum (LAMMPS compute stress/atom order xx yy zz xy xz yz).
STRESS_COLUMNS = {"stress_xx": "c_stress[1]", "stress_yy": "c_stress[2]", "stress_zz": "c_stress[3]", "stress_xz": "c_stress[5]"}


def bin_frame(z, radius, large, vx, vz, edges, stress=None, remove_streaming=True):
    """Extensive sums of one frame in the extended bins (below, ``nb`` bins, above).

    Parameters
    ----------
    z, radius : numpy.ndarray, shape (n,)
        Grain centre heights and radii (same frame as ``edges``).
    large : numpy.ndarray of bool, shape (n,)
        True for the large species.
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
    numpy.ndarray, shape (len(SUMS) [+ len(STRESS_SUMS)], nb + 2)
        Rows in the order of :data:`SUMS` then :data:`STRESS_SUMS`.
    """
    index, piece = slab_pieces(z, radius, edges)
    share = piece / (4.0 / 3.0 * np.pi * radius**3)[:, None]  # fraction of each grain in each piece
    nbins = edges.size + 1
    small = ~large
    weights = [piece * small[:, None], piece * large[:, None], piece * (2.0 * radius)[:, None],
               GRAIN_DENSITY * piece * vx[:, None], GRAIN_DENSITY * piece * vz[:, None]]
    if stress is not None:
        weights += [share * stress[key][:, None] for key in STRESS_SUMS]
    flat = index.ravel()
    out = np.stack([np.bincount(flat, weights=w.ravel(), minlength=nbins) for w in weights])
    if stress is not None and remove_streaming:
        mass = GRAIN_DENSITY * (out[0] + out[1])
        px, pz = out[3], out[4]
        inv = np.divide(1.0, mass, out=np.zeros_like(mass), where=mass > 0)
        out[len(SUMS) + STRESS_SUMS.index("stress_xx")] += px * px * inv
        out[len(SUMS) + STRESS_SUMS.index("stress_xz")] += px * pz * inv
    return out
