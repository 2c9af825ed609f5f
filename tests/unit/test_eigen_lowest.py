# SPDX-License-Identifier: MIT
"""The lowest-modes eigen path (eigen.lowest: shift-invert Arnoldi) against the dense solve,
and the stability scan built on it."""

from pathlib import Path

import numpy as np
import pytest
from ancfpipe import analyses as an
from ancfpipe import eigen
from ancfpipe.scene import load_scene

SCENES = Path(__file__).resolve().parents[2] / "runtime" / "scenes"
#: Relative agreement asked of the two paths. Their own round-off is 1e-12..2e-10 at 12
#: elements, and mostly the dense solve's: at u = 3 the lowest eigenvalue differs by 1.7e-10,
#: and the dense one has 37 times the backward residual sigma_min / sigma_max of
#: lambda^2 M + lambda C + K (6e-17 against 1.7e-18); a 1e-14 change of the equilibrium
#: moved the difference from 8e-12 to that.
AGREE = 1e-9


def _model(name: str):
    scene = load_scene(SCENES / name)
    return scene, scene.model()


def _compare(model, q_free, count: int) -> None:
    dense = eigen.spectrum(model, q_free)
    fast = eigen.spectrum(model, q_free, count=count)
    ref = dense.lam[np.argsort(np.abs(dense.lam))]
    assert fast.lam.size >= 2 * count
    # the same set: the fast eigenvalues are the dense solve's of smallest |lambda| ...
    for lam in fast.lam:
        assert np.min(np.abs(ref - lam)) <= AGREE * abs(lam)
    # ... and none of those is missing
    for lam in ref[:2 * count]:
        assert np.min(np.abs(fast.lam - lam)) <= AGREE * abs(lam)
    np.testing.assert_allclose(fast.w[:count], dense.w[:count], rtol=AGREE)


@pytest.mark.parametrize("u", [0.0, 3.0, 7.2919, 8.0, 12.0])
def test_lowest_equals_dense_l_pipe(u):
    scene, model = _model("l_pipe.toml")
    q = an.common.equilibrium(scene, model, u, None)
    model = model.at(u=u)
    _compare(model, q[model.free], 6)


@pytest.mark.parametrize("u", [0.0, 2.0, 5.5914, 6.5])  # u_cr = 5.5914 (benchmarks.toml)
def test_lowest_equals_dense_straight_cantilever(u):
    scene, model = _model("fig7a_straight_u3p6.toml")
    q = an.common.equilibrium(scene, model, u, None)
    model = model.at(u=u)
    _compare(model, q[model.free], 4)


def test_lowest_falls_back_to_dense_when_k_is_singular():
    scene, model = _model("l_pipe.toml")
    M, C, K = model.linearised(model.q0[model.free])
    assert eigen.lowest(M, C, np.zeros_like(K), 4) is None
    assert eigen.lowest(M, C, K, M.shape[0] * 2) is None  # nothing to gain: dense


def test_stability_scan_l_pipe():
    """u_cr = 7.2919 (the dense bisection gave 7.291901 with tol 1e-4), flutter of mode 2 at
    omega_cr = 11.6576 (tol 1e-4 in u moves omega_cr by about 1e-4 * d omega / du)."""
    _, model = _model("l_pipe.toml")
    st = eigen.stability(model, 12.0)
    assert st.kind == "flutter" and st.mode == 2
    assert abs(st.u_cr - 7.2919) <= 1e-4
    assert abs(st.omega_cr - 11.6576) <= 1e-3
    # the tracked branches are the dense solve's lowest modes at every grid point
    for u, q, w in zip(st.u[::12], st.q[::12], st.w[::12]):
        model = model.at(u=float(u))
        dense = eigen.spectrum(model, q[model.free])
        for x in w:
            assert np.min(np.abs(dense.w - x)) <= AGREE * abs(x)
