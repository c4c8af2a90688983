"""The finite-volume grid across the layer: equal cells, faces at the base and the surface."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["Grid"]


@dataclass(frozen=True)
class Grid:
    """``cells`` equal cells on 0 <= y <= ``height``.

    Cell j covers [j dy, (j + 1) dy]. Face i (i = 0 .. cells - 2) is the interior face between
    cells i and i + 1; the base (y = 0) and surface (y = H) faces carry no flux and are not stored.

    Parameters
    ----------
    height : float
        Layer height H in d.
    cells : int
        Number of cells, >= 2.
    """

    height: float
    cells: int

    def __post_init__(self):
        if self.cells < 2 or not self.height > 0:
            raise ValueError(f"Grid needs cells >= 2 and height > 0, got {self.cells}, {self.height}")

    @property
    def dy(self) -> float:
        """Cell width H / cells."""
        return self.height / self.cells

    @cached_property
    def centres(self) -> np.ndarray:
        """Cell centres, shape (cells,)."""
        return (np.arange(self.cells) + 0.5) * self.dy

    @cached_property
    def faces(self) -> np.ndarray:
        """Interior face positions, shape (cells - 1,)."""
        return np.arange(1, self.cells) * self.dy

    def centre_of_mass(self, f: np.ndarray) -> np.ndarray:
        """Height of the centre of mass of the species with cell fractions ``f`` (last axis = y).

        Midpoint rule; the species must be present (sum of ``f`` > 0).
        """
        return (f @ self.centres) / f.sum(axis=-1)
