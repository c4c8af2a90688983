"""The particles of a chute run: the rough random base and the loose initial fill.

Geometry only (no LAMMPS, no files). Lengths are in small diameters d; the box is periodic in x
(flow) and y (span) and z is normal to the base. Atom types: 1 small, 2 large, 3 base.

* Base: random sequential addition (RSA) of base grains with centres in the plane z = 0, kept
  at least :func:`base_exclusion` apart and completed on a fine grid of candidate points visited in
  random order, so no gap is left through which a grain could sink or squeeze. A random base, not
  a lattice: a lattice can crystallise the flow into sliding layers.
* Fill: RSA of the flowing grains at a loose solids fraction in horizontal slabs above the base:
  for ``lnb`` the large grains fill the lower slab and the small grains the upper one, ``snb`` the
  reverse, ``mixed`` both species in one slab. The bed is then settled by LAMMPS under gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Bed", "base_exclusion", "species_counts", "rough_base", "loose_fill", "build_bed", "SMALL", "LARGE", "BASE"]

SMALL, LARGE, BASE = 1, 2, 3
#: Solids fraction of the loose fill before settling (low enough that random insertion rarely fails).
LOOSE_PHI = 0.15
#: Closest approach of base centres, as a fraction of min(d_base, (1 + d_base) / 2): the saturated
#: base then has no hole as wide as the contact distance of a small grain with a base grain, so no
#: grain can sink or squeeze through it.
BASE_SPACING = 0.9


def base_exclusion(diameter: float) -> float:
    """Smallest distance between base centres for base grains of ``diameter``."""
    return BASE_SPACING * min(diameter, 0.5 * (1.0 + diameter))
#: Clearance in d between a fill grain and the base grains or the next slab.
CLEARANCE = 0.05
_MAX_TRIES = 2000


@dataclass(frozen=True)
class Bed:
    """Positions, types and diameters of all grains, and the box.

    Attributes
    ----------
    positions : ndarray, shape (n, 3)
    types : ndarray of int, shape (n,)
    diameters : ndarray, shape (n,)
    box : tuple of 6 floats
        ``(xlo, xhi, ylo, yhi, zlo, zhi)``.
    base_top : float
        z of the top of the base grains.
    """

    positions: np.ndarray
    types: np.ndarray
    diameters: np.ndarray
    box: tuple
    base_top: float

    def counts(self) -> dict[str, int]:
        """Number of grains per atom type, keyed by the type as a string."""
        return {str(t): int(np.sum(self.types == t)) for t in (SMALL, LARGE, BASE)}


def species_counts(area: float, height: float, phi: float, size_ratio: float, f_large: float) -> tuple[int, int]:
    """Numbers of small and large grains filling ``area x height`` at solids fraction ``phi``.

    Parameters
    ----------
    area, height : float
        Base area in d^2 and layer height in d.
    phi : float
        Solids volume fraction of the settled layer.
    size_ratio, f_large : float
        Diameter ratio r and volume fraction of the large species among the solids.

    Returns
    -------
    (int, int)
        ``(n_small, n_large)``, rounded to the nearest integer.
    """
    solid = phi * area * height
    n_large = round(f_large * solid / (math.pi / 6 * size_ratio**3))
    n_small = round((1 - f_large) * solid / (math.pi / 6))
    return int(n_small), int(n_large)


def _periodic_gap(points: np.ndarray, p: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Distances from ``p`` to ``points``, minimum image in x and y."""
    delta = points - p
    delta[:, :2] -= lengths * np.round(delta[:, :2] / lengths)
    return np.sqrt(np.einsum("ij,ij->i", delta, delta))


def rough_base(lx: float, ly: float, diameter: float, rng: np.random.Generator, grid: float = 0.1) -> np.ndarray:
    """Centres of a saturated random monolayer of base grains in the plane z = 0.

    Parameters
    ----------
    lx, ly : float
        Periodic base lengths in d.
    diameter : float
        Base grain diameter in d.
    rng : numpy.random.Generator
    grid : float
        Spacing of the completion grid, in units of ``diameter``.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    lengths = np.array([lx, ly])
    gx, gy = np.meshgrid(np.arange(0, lx, grid * diameter), np.arange(0, ly, grid * diameter))
    random_tries = rng.uniform(0, 1, (int(4 * lx * ly / diameter**2), 2)) * lengths
    grid_points = np.column_stack([gx.ravel(), gy.ravel()])[rng.permutation(gx.size)]
    exclusion = base_exclusion(diameter)
    placed = np.empty((int(2 * lx * ly / exclusion**2) + 1, 3))
    n = 0
    for xy in np.concatenate([random_tries, grid_points]):
        p = np.array([xy[0], xy[1], 0.0])
        if n == 0 or _periodic_gap(placed[:n], p, lengths).min() >= exclusion:
            placed[n] = p
            n += 1
    return placed[:n]


class _Layers:
    """Grains binned in horizontal layers of thickness ``width``, for neighbour look-ups."""

    def __init__(self, width: float):
        self.width = width
        self.members: dict[int, list[int]] = {}

    def near(self, z: float) -> list[int]:
        k = int(z // self.width)
        return [i for j in (k - 1, k, k + 1) for i in self.members.get(j, ())]

    def add(self, i: int, z: float) -> None:
        self.members.setdefault(int(z // self.width), []).append(i)


def _rsa_slab(
    diameter: float,
    count: int,
    lengths: np.ndarray,
    z_range: tuple[float, float],
    centres: np.ndarray,
    diameters: np.ndarray,
    n: int,
    layers: _Layers,
    rng: np.random.Generator,
) -> int:
    """Add ``count`` grains of ``diameter`` by RSA into ``z_range`` (centre bounds).

    ``centres[:n]`` and ``diameters[:n]`` hold the grains placed so far (binned in ``layers``); the
    new ones are written after them. Returns the new number of grains.
    """
    for _ in range(count):
        for _ in range(_MAX_TRIES):
            p = np.array([rng.uniform(0, lengths[0]), rng.uniform(0, lengths[1]), rng.uniform(*z_range)])
            near = layers.near(p[2])
            if not near:
                break
            gap = _periodic_gap(centres[near], p, lengths) - 0.5 * (diameters[near] + diameter)
            if gap.min() >= CLEARANCE:
                break
        else:
            raise RuntimeError(f"could not place a grain of diameter {diameter} in the loose fill")
        centres[n], diameters[n] = p, diameter
        layers.add(n, p[2])
        n += 1
    return n


def loose_fill(
    n_small: int,
    n_large: int,
    size_ratio: float,
    initial: str,
    lx: float,
    ly: float,
    z0: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Loose RSA fill of the flowing grains above height ``z0``.

    Parameters
    ----------
    n_small, n_large : int
    size_ratio : float
    initial : {"lnb", "snb", "mixed"}
    lx, ly : float
    z0 : float
        Lowest allowed grain surface (top of the base plus clearance).
    rng : numpy.random.Generator

    Returns
    -------
    positions : ndarray, shape (n_small + n_large, 3)
    types : ndarray of int
    """
    lengths = np.array([lx, ly])
    groups = {"lnb": [[LARGE], [SMALL]], "snb": [[SMALL], [LARGE]], "mixed": [[LARGE, SMALL]]}[initial]
    number = {SMALL: n_small, LARGE: n_large}
    diameter = {SMALL: 1.0, LARGE: size_ratio}
    total = n_small + n_large
    centres, diameters = np.empty((total, 3)), np.empty(total)
    types: list[int] = []
    layers = _Layers(size_ratio + CLEARANCE)
    n = 0
    bottom = z0
    for slab in groups:
        volume = sum(number[t] * math.pi / 6 * diameter[t] ** 3 for t in slab)
        top = bottom + volume / (LOOSE_PHI * lx * ly) + max(diameter[t] for t in slab)
        for t in slab:
            r = 0.5 * diameter[t]
            n = _rsa_slab(diameter[t], number[t], lengths, (bottom + r, top - r), centres, diameters, n, layers, rng)
            types += [t] * number[t]
        bottom = top + CLEARANCE
    return centres, np.asarray(types, dtype=int)


def build_bed(
    lx: float,
    ly: float,
    height: float,
    phi: float,
    size_ratio: float,
    f_large: float,
    initial: str,
    base_diameter: float,
    seed: int,
) -> Bed:
    """Rough base plus loose fill for a layer of ``height`` at solids fraction ``phi``.

    Returns
    -------
    Bed
        With the box spanning the base grains (below) and the fill (above).
    """
    rng = np.random.default_rng(seed)
    base = rough_base(lx, ly, base_diameter, rng)
    base_top = 0.5 * base_diameter
    n_small, n_large = species_counts(lx * ly, height, phi, size_ratio, f_large)
    fill, fill_types = loose_fill(n_small, n_large, size_ratio, initial, lx, ly, base_top + CLEARANCE, rng)
    positions = np.concatenate([fill, base])
    types = np.concatenate([fill_types, np.full(len(base), BASE)])
    diameters = np.where(types == LARGE, size_ratio, np.where(types == BASE, base_diameter, 1.0))
    ztop = float(positions[:, 2].max() + size_ratio)
    box = (0.0, lx, 0.0, ly, -base_diameter, ztop)
    return Bed(positions, types, diameters, box, base_top)
