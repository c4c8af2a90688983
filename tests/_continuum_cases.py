"""Scenes and invariants shared by the continuum tests."""

import numpy as np

from pysegregate.continuum.discretisation import BOUND_TOL

H = 30.0
Q = 0.01  # percolation speed of the constant model, sqrt(g d)


def constant_scene(pe, cells, initial, *, f_large=0.5, rtol=1e-6, atol=1e-8, **continuum):
    """A Gray-Thornton scene (v_seg = q (1 - f), constant D) with Peclet number q H / D = pe."""
    return {
        "mixture": {"size_ratio": 1.5, "f_large": f_large, "initial": initial},
        "flow": {"height": H},
        "segregation": {"model": "constant", "q": Q},
        "diffusion": {"model": "constant", "D": Q * H / pe},
        "continuum": {"cells": cells, "rtol": rtol, "atol": atol, **continuum},
    }


def paper_scene(size_ratio=1.5, f_large=0.5, initial="lnb", **continuum):
    """The paper's model (particle force, shear-rate diffusion, quasi-steady mu(I) flow)."""
    return {
        "mixture": {"size_ratio": size_ratio, "f_large": f_large, "initial": initial},
        "continuum": continuum,
    }


def assert_physical(ds, f_large, height=H):
    """Bounds, conservation and finiteness at every output time (a layer of ``height``)."""
    f = ds.f_L.values
    assert np.all(np.isfinite(f))
    assert f.min() >= -BOUND_TOL and f.max() <= 1.0 + BOUND_TOL, (f.min(), f.max())
    np.testing.assert_allclose(f.mean(axis=1), f_large, rtol=0, atol=1e-12)  # round-off
    assert np.all(np.isfinite(ds.y_com_L.values)) and np.all(np.isfinite(ds.y_com_S.values))
    # the two centres of mass average to the layer's (H / 2), weighted by the volume fractions
    np.testing.assert_allclose(
        f_large * ds.y_com_L.values + (1 - f_large) * ds.y_com_S.values, height / 2, rtol=1e-12
    )


def assert_exact_conservative_jacobian(system, y):
    """Check a coupled system's (9, n) banded Jacobian at ``y`` against central differences and
    its f rows for zero column sums (Newton updates conserve the large species); return it dense."""
    ab = system.jacobian(y)
    n = y.size
    dense = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - 4), min(n, j + 5)):
            dense[i, j] = ab[4 + i - j, j]
    step = 1e-6
    fd = np.column_stack([(system.rhs(y + step * e) - system.rhs(y - step * e)) / (2 * step) for e in np.eye(n)])
    np.testing.assert_allclose(dense, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
    np.testing.assert_allclose(dense[0::2].sum(axis=0), 0.0, atol=1e-12 * np.abs(dense).max())
    return dense
