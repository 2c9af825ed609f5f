# SPDX-License-Identifier: MIT
"""The compiled band factorisations (runtime/_band.pxi) against LAPACK through SciPy: LU with
partial pivoting, its condition estimate, and the mass matrix's Cholesky factor."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from ancfpipe import _core, statics
from ancfpipe.model import band_width, to_band
from ancfpipe.scene import load_scene

SCENES = Path(__file__).resolve().parents[2] / "runtime" / "scenes"


def _banded(n: int, kl: int, ku: int, seed: int) -> np.ndarray:
    A = np.random.default_rng(seed).standard_normal((n, n))
    i, j = np.indices((n, n))
    A[(i - j > kl) | (j - i > ku)] = 0.0
    return A


@pytest.mark.parametrize("n, kl, ku", [(1, 0, 0), (5, 1, 2), (48, 7, 7), (60, 3, 9),
                                       (30, 29, 29), (200, 7, 7)])
def test_band_lu_solves_and_estimates_as_lapack(n, kl, ku):
    A = _banded(n, kl, ku, seed=n)
    lu = _core.BandLU(A)
    assert (lu.kl, lu.ku) == (kl, ku) or n == 1
    b = np.random.default_rng(7).standard_normal((n, 3))
    np.testing.assert_allclose(lu.solve(b), np.linalg.solve(A, b), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(lu.solve(b, trans=True), np.linalg.solve(A.T, b), rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(lu.solve(b[:, 0]), np.linalg.solve(A, b[:, 0]), rtol=1e-9,
                               atol=1e-12)
    lapack = sla.lapack.dgecon(sla.lu_factor(A)[0], np.abs(A).sum(axis=0).max(), norm="1")[0]
    true = 1.0 / (np.linalg.norm(A, 1) * np.linalg.norm(np.linalg.inv(A), 1))
    assert lu.rcond() == pytest.approx(lapack, rel=1e-6)
    assert true <= lu.rcond() * (1 + 1e-9) <= 3.0 * true  # an estimate from above, within 3


def test_band_lu_pivots_where_the_diagonal_vanishes():
    A = np.array([[0.0, 1.0, 0.0], [2.0, 0.0, 1.0], [0.0, 3.0, 4.0]])
    b = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(_core.BandLU(A).solve(b), [1.0, 1.0, 0.0], rtol=1e-14, atol=1e-15)


def test_singular_tangents_are_refused():
    zero = np.diag([1.0, 2.0, 0.0, 3.0])
    assert _core.BandLU(zero).zero_pivot == 3 and _core.BandLU(zero).rcond() == 0.0
    with pytest.raises(statics.SingularTangent, match="exactly zero pivot in column 3"):
        statics.factorise(zero)
    with pytest.raises(statics.SingularTangent, match="machine precision"):
        statics.factorise(np.diag([1.0, 2.0, 1e-18, 3.0]))
    with pytest.raises(statics.SingularTangent, match="non-finite"):
        statics.factorise(np.diag([1.0, np.nan]))


def test_band_cholesky_equals_lapack_on_the_mass_matrix():
    model = (load_scene(SCENES / "l_pipe.toml")).model()
    f = model.free
    M = model.linearised(model.q0[f])[0]
    ub = to_band(M, band_width(model.pipe, f), upper=True)
    np.testing.assert_allclose(_core.band_cholesky(ub), sla.cholesky_banded(ub), rtol=1e-12,
                               atol=1e-15)
    with pytest.raises(ValueError, match="not positive definite \\(pivot 2\\)"):
        _core.band_cholesky(to_band(np.diag([1.0, -1.0, 1.0]), 0, upper=True))
