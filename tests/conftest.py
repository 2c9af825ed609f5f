# SPDX-License-Identifier: MIT
"""Shared fixtures: a seeded random generator and the default quadrature rule."""

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20211115)


@pytest.fixture(scope="session")
def rule() -> tuple[np.ndarray, np.ndarray]:
    """5-point Gauss-Legendre rule on [0, 1] (the runtime default)."""
    x, w = np.polynomial.legendre.leggauss(5)
    return (x + 1) / 2, w / 2
