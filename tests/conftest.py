# SPDX-License-Identifier: MIT
"""Shared fixtures: a seeded random generator and the default quadrature rule."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as ancfpipe/__init__.py, before NumPy

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng() -> np.random.Generator:
    """A NumPy generator with a fixed seed: every run draws the same states."""
    return np.random.default_rng(20211115)


@pytest.fixture(scope="session")
def rule() -> tuple[np.ndarray, np.ndarray]:
    """5-point Gauss-Legendre rule on [0, 1] (the runtime default)."""
    x, w = np.polynomial.legendre.leggauss(5)
    return (x + 1) / 2, w / 2
