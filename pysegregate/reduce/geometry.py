"""Exact volumes of spheres cut by horizontal planes (sphere-slab intersections).

Pure geometry: nothing here knows about dumps or physics. A sphere of radius ``R`` centred at
height ``zc`` is cut by the bin edges; the piece between two edges is the difference of two
spherical caps, ``V(h) = pi h^2 (3 R - h) / 3`` with ``h`` the height of the cap below a plane.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cap_volume", "slab_pieces"]


def cap_volume(plane, zc, radius):
    """Volume of each sphere lying below a horizontal plane.

    Parameters
    ----------
    plane : array_like
        Height of the plane (may be ``-inf`` or ``+inf``); broadcast against ``zc``.
    zc, radius : array_like
        Sphere centres and radii.

    Returns
    -------
    numpy.ndarray
        ``pi h^2 (3 R - h) / 3`` with ``h = clip(plane - (zc - R), 0, 2 R)``.
    """
    radius = np.asarray(radius, dtype=float)
    h = np.clip(np.asarray(plane, dtype=float) - (np.asarray(zc, dtype=float) - radius), 0.0, 2.0 * radius)
    return np.pi / 3.0 * h * h * (3.0 * radius - h)


def slab_pieces(zc, radius, edges):
    """Split every sphere exactly among the bins between increasing ``edges``.

    Bins are numbered in an extended range: 0 holds the part below ``edges[0]``, ``1 .. nb`` the
    ``nb = len(edges) - 1`` bins, ``nb + 1`` the part above ``edges[-1]``. Each sphere is visited
    only at the edges it straddles, so the cost is linear in the number of spheres.

    Parameters
    ----------
    zc, radius : array_like, shape (n,)
        Sphere centres and radii (radii > 0).
    edges : array_like, shape (nb + 1,)
        Strictly increasing bin edges.

    Returns
    -------
    index : numpy.ndarray of int, shape (n, k)
        Extended bin index of each piece.
    volume : numpy.ndarray, shape (n, k)
        Volume of each piece; each row sums to ``4/3 pi R^3`` up to round-off.
    """
    zc = np.asarray(zc, dtype=float)
    radius = np.asarray(radius, dtype=float)
    edges = np.asarray(edges, dtype=float)
    nb = edges.size - 1
    first = np.searchsorted(edges, zc - radius, side="right")  # first edge above the bottom
    last = np.searchsorted(edges, zc + radius, side="left")  # first edge at or above the top
    k = int(np.max(last - first, initial=0)) + 1  # pieces per sphere
    j = first[:, None] + np.arange(k)  # edge index closing each piece (nb + 1: no edge)
    plane = np.where(j <= nb, edges[np.minimum(j, nb)], np.inf)
    below = cap_volume(plane, zc[:, None], radius[:, None])
    volume = np.diff(below, axis=1, prepend=0.0)
    return np.minimum(j, nb + 1), volume
