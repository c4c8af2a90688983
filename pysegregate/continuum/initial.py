"""Initial composition profiles as exact cell averages.

* ``lnb``: large near base, f = 1 on y < f_large H, 0 above;
* ``snb``: small near base, f = 0 on y < (1 - f_large) H, 1 above;
* ``mixed``: f = f_large everywhere;
* a list of values: f at equally spaced heights from the base (first) to the surface (last),
  linear in between; its mean (trapezoidal rule) must equal f_large (a scene check);

and for a mixture of N species (:func:`initial_fractions`), mixed or stratified in any order, each
layer as thick as its species' share of the solids.

Cell averages are exact integrals of these functions, so the mean of the discrete profile is the
mean of the continuous one.
"""

from __future__ import annotations

import numpy as np

from pysegregate.continuum.grid import Grid

__all__ = ["initial_profile", "initial_fractions", "profile_mean"]


def _step_average(edges: np.ndarray, jump: float, below: float) -> np.ndarray:
    """Cell averages of a step from ``below`` (y < jump) to ``1 - below`` (y > jump)."""
    below_part = np.clip(jump - edges[:-1], 0.0, np.diff(edges)) / np.diff(edges)
    return below * below_part + (1.0 - below) * (1.0 - below_part)


def _linear_average(edges: np.ndarray, nodes: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Cell averages of the piecewise linear interpolant of (nodes, values)."""
    grid = np.union1d(edges, nodes)
    v = np.interp(grid, nodes, values)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(grid))])
    at_edges = np.interp(edges, grid, cumulative)
    return np.diff(at_edges) / np.diff(edges)


def profile_mean(values) -> float:
    """Mean of a user profile (trapezoidal rule over equally spaced heights)."""
    v = np.asarray(values, dtype=float)
    return float((v[1:] + v[:-1]).sum() / (2 * (v.size - 1)))


def initial_profile(grid: Grid, initial, f_large: float) -> np.ndarray:
    """Cell averages of the initial large-species fraction.

    Parameters
    ----------
    grid : Grid
    initial : {"lnb", "snb", "mixed"} or sequence of float
    f_large : float
        Mean large fraction.

    Returns
    -------
    ndarray, shape (cells,)
    """
    edges = np.arange(grid.cells + 1) * grid.dy
    edges[-1] = grid.height
    if isinstance(initial, str):
        if initial == "mixed":
            return np.full(grid.cells, float(f_large))
        if initial == "lnb":
            return _step_average(edges, f_large * grid.height, 1.0)
        if initial == "snb":
            return _step_average(edges, (1.0 - f_large) * grid.height, 0.0)
        raise ValueError(f"unknown initial profile {initial!r} (allowed: lnb, snb, mixed, a list)")
    values = np.asarray(initial, dtype=float)
    nodes = np.linspace(0.0, grid.height, values.size)
    return _linear_average(edges, nodes, values)


def initial_fractions(grid: Grid, mixture) -> np.ndarray:
    """Cell averages of every species' volume fraction, shape (cells, species).

    ``mixture.initial`` is ``"mixed"`` (the mean fractions everywhere) or the species names from
    the base up (each species fills a layer of height fraction H, stacked in that order).
    """
    fractions = np.asarray(mixture.fractions, dtype=float)
    if mixture.layers is None:
        if mixture.initial != "mixed":
            raise ValueError(f"initial_fractions: a profile start is for the binary solver ({mixture.initial!r})")
        return np.tile(fractions, (grid.cells, 1))
    edges = np.arange(grid.cells + 1) * grid.dy
    edges[-1] = grid.height
    out = np.zeros((grid.cells, fractions.size))
    bottom = 0.0
    for name in mixture.layers:
        k = mixture.index(name)
        top = bottom + fractions[k] * grid.height
        out[:, k] = (np.clip(top, edges[:-1], edges[1:]) - np.clip(bottom, edges[:-1], edges[1:])) / np.diff(edges)
        bottom = top
    return out
