"""The particles of a chute run: the rough random base and the loose initial fill.

Geometry only (no LAMMPS, no files). Lengths are in small diameters d; the box is periodic in x
(flow) and y (span) and z is normal to the base. Atom types: species k of the mixture (in the
order of ``mixture.species``) is type k + 1, the base is type N + 1 (:func:`base_type`); for a
binary mixture 1 small, 2 large, 3 base.

* Base: random sequential addition (RSA) of base grains with centres in the plane z = 0, kept
  at least :func:`base_exclusion` apart and completed on a fine grid of candidate points visited in
  random order, so no gap is left through which a grain could sink or squeeze. A random base, not
  a lattice: a lattice can crystallise the flow into sliding layers.
* Fill: RSA of the flowing grains at a loose solids fraction in horizontal slabs above the base:
  a stratified start fills one slab per species, from the base up in the order of
  ``mixture.layers`` (``lnb``: large, then small), a ``mixed`` start puts every species in one
  slab (the larger grains placed first). The bed is then settled by LAMMPS under gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Bed", "base_exclusion", "base_type", "species_counts", "rough_base", "loose_fill", "build_bed"]


def base_type(n_species: int) -> int:
    """The LAMMPS atom type of the base grains, after the N species' types 1 .. N."""
    return n_species + 1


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
    """Positions, types, diameters and densities of all grains, and the box.

    Attributes
    ----------
    positions : ndarray, shape (n, 3)
    types : ndarray of int, shape (n,)
        Species k is type k + 1, the base type N + 1.
    diameters : ndarray, shape (n,)
    densities : ndarray, shape (n,)
        Material density relative to the first species' (the base grains: 1).
    box : tuple of 6 floats
        ``(xlo, xhi, ylo, yhi, zlo, zhi)``.
    base_top : float
        z of the top of the base grains.
    """

    positions: np.ndarray
    types: np.ndarray
    diameters: np.ndarray
    densities: np.ndarray
    box: tuple
    base_top: float

    @property
    def n_types(self) -> int:
        """Number of atom types (the species and the base)."""
        return int(self.types.max())

    def counts(self) -> dict[str, int]:
        """Number of grains per atom type, keyed by the type as a string."""
        return {str(t): int(np.sum(self.types == t)) for t in range(1, self.n_types + 1)}


def species_counts(area: float, height: float, phi: float, diameters, fractions) -> list[int]:
    """Numbers of grains of each species filling ``area x height`` at solids fraction ``phi``.

    Parameters
    ----------
    area, height : float
        Base area in d^2 and layer height in d.
    phi : float
        Solids volume fraction of the settled layer.
    diameters, fractions : sequence of float
        Diameter and volume fraction among the solids of every species.

    Returns
    -------
    list of int
        Per species, rounded to the nearest integer.
    """
    solid = phi * area * height
    return [int(round(f * solid / (math.pi / 6 * d**3))) for d, f in zip(diameters, fractions)]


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
    counts,
    diameters,
    slabs,
    lx: float,
    ly: float,
    z0: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Loose RSA fill of the flowing grains above height ``z0``.

    Parameters
    ----------
    counts, diameters : sequence
        Number and diameter of the grains of every species (species k gets type k + 1).
    slabs : sequence of sequences of int
        Species indices of each slab from the base up, each slab filled in the order given.
    lx, ly : float
    z0 : float
        Lowest allowed grain surface (top of the base plus clearance).
    rng : numpy.random.Generator

    Returns
    -------
    positions : ndarray, shape (sum(counts), 3)
    types : ndarray of int
    """
    lengths = np.array([lx, ly])
    total = int(sum(counts))
    centres, placed = np.empty((total, 3)), np.empty(total)
    types: list[int] = []
    layers = _Layers(max(diameters) + CLEARANCE)
    n = 0
    bottom = z0
    for slab in slabs:
        volume = sum(counts[k] * math.pi / 6 * diameters[k] ** 3 for k in slab)
        top = bottom + volume / (LOOSE_PHI * lx * ly) + max(diameters[k] for k in slab)
        for k in slab:
            r = 0.5 * diameters[k]
            n = _rsa_slab(diameters[k], counts[k], lengths, (bottom + r, top - r), centres, placed, n, layers, rng)
            types += [k + 1] * counts[k]
        bottom = top + CLEARANCE
    return centres, np.asarray(types, dtype=int)


def fill_slabs(mixture) -> list[list[int]]:
    """The slabs of :func:`loose_fill` for a mixture's start: one per layer, or one slab of every
    species from the largest down (stable in the species order)."""
    if mixture.layers is not None:
        return [[mixture.index(name)] for name in mixture.layers]
    order = sorted(range(len(mixture.species)), key=lambda k: -mixture.species[k].diameter)
    return [order]


def build_bed(lx: float, ly: float, height: float, phi: float, mixture, base_diameter: float, seed: int) -> Bed:
    """Rough base plus loose fill of the species of ``mixture`` for a layer of ``height`` at ``phi``.

    Parameters
    ----------
    lx, ly, height, phi : float
    mixture : Mixture
        The species (diameters, densities, fractions) and the start (``mixed`` or layers).
    base_diameter : float
    seed : int

    Returns
    -------
    Bed
        With the box spanning the base grains (below) and the fill (above).
    """
    rng = np.random.default_rng(seed)
    base = rough_base(lx, ly, base_diameter, rng)
    base_top = 0.5 * base_diameter
    diameters = list(mixture.diameters)
    counts = species_counts(lx * ly, height, phi, diameters, mixture.fractions)
    fill, fill_types = loose_fill(counts, diameters, fill_slabs(mixture), lx, ly, base_top + CLEARANCE, rng)
    positions = np.concatenate([fill, base])
    base_kind = base_type(len(diameters))
    types = np.concatenate([fill_types, np.full(len(base), base_kind)])
    per_type = np.array([*diameters, base_diameter])
    density = np.array([*mixture.densities, 1.0])
    ztop = float(positions[:, 2].max() + max(diameters))
    box = (0.0, lx, 0.0, ly, -base_diameter, ztop)
    return Bed(positions, types, per_type[types - 1], density[types - 1], box, base_top)
