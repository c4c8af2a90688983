"""Shared test settings: floating-point warnings are errors, every random choice is seeded."""

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _strict_floating_point():
    with np.errstate(all="raise"):
        yield


@pytest.fixture
def rng():
    """A seeded generator; tests that draw random numbers take it from here."""
    return np.random.default_rng(20261214)


def _robustness_defaults():
    """A robustness sweep of the suite: PYSEGREGATE_TEST_RTOL_FACTOR scales the continuum's default
    rtol and atol, PYSEGREGATE_TEST_BACKEND replaces its default backend (e.g. 10, 0.1, numba), so
    that the assertions which depend on the tolerance or the backend show themselves
    (docs/numerics.md). Unset, nothing changes."""
    import os

    factor, backend = os.environ.get("PYSEGREGATE_TEST_RTOL_FACTOR"), os.environ.get("PYSEGREGATE_TEST_BACKEND")
    if not (factor or backend):
        return
    from pysegregate.scene.schema import _schemas

    keys = _schemas()["scene.schema.yaml"]["properties"]["continuum"]["properties"]
    if factor:
        for name in ("rtol", "atol"):
            keys[name]["default"] *= float(factor)
    if backend:
        keys["backend"]["default"] = backend


_robustness_defaults()
