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
