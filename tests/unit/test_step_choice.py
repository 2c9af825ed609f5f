# SPDX-License-Identifier: MIT
"""The step choice: implicit methods from the lowest modes only (no dense eigen analysis),
RK4 from every eigenvalue (rk4_step_limit, vectorised bisection)."""

import math
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import analyses as an
from ancfpipe import eigen, timestep
from ancfpipe.defaults import STEPS_PER_PERIOD
from ancfpipe.scene import load_scene

SCENES = Path(__file__).resolve().parents[2] / "runtime" / "scenes"


@pytest.fixture(scope="module")
def l_pipe():
    scene = load_scene(SCENES / "l_pipe.toml")
    return scene, scene.model()


@pytest.mark.parametrize("u", [0.0, 5.0, 8.0])
@pytest.mark.parametrize("period", [None, 2 * math.pi / 17.5])
def test_implicit_step_is_the_dense_rule(l_pipe, u, period):
    """dt = 2 pi / (40 omega_fast), omega_fast the 4th lowest |w| (or twice the forcing), as
    from the dense spectrum (to its round-off), and |lambda|max estimated within 5 %."""
    scene, model = l_pipe
    q = an.common.equilibrium(scene, model, u, None)[model.free]
    model = model.at(u=u)
    dense = eigen.spectrum(model, q)
    fast = float(np.sort(np.abs(dense.w))[3])
    if period is not None:
        fast = max(fast, 2.0 * 2 * math.pi / period)
    want = 2 * math.pi / (STEPS_PER_PERIOD * fast)
    if period is not None:
        want = period / math.ceil(period / want - 1e-9)
    for method in ("hht", "genalpha"):
        s = timestep.choose_step(model, q, period=period, integrator=method)
        assert s.dt == pytest.approx(want, rel=1e-10)
        assert s.dt_max == math.inf
        rho = float(np.abs(dense.lam).max())
        assert s.rho == pytest.approx(rho, rel=0.05)
        assert "RK4 limit would be about" in s.note


def test_rk4_step_limit_is_the_stability_boundary(l_pipe):
    """At the returned h every stiff eigenvalue has |R(h lambda)| <= 1; 1e-6 above it one
    has |R| > 1 (the bisection's 60 halvings resolve h to far better than that)."""
    scene, model = l_pipe
    q = an.common.equilibrium(scene, model, 5.0, None)[model.free]
    model = model.at(u=5.0)
    lam = eigen.spectrum(model, q).lam
    h = timestep.rk4_step_limit(lam)
    stiff = lam[np.abs(lam) >= 0.05 * np.abs(lam).max()]
    stable = stiff[stiff.real < 0]
    assert np.all(timestep.rk4_amplification(h * stable) <= 1.0 + 1e-12)
    assert np.any(timestep.rk4_amplification(h * (1 + 1e-6) * stable) > 1.0 + 1e-12)
    assert 2.3e-4 < h < 2.7e-4  # test_runtime.py, docs/model.md, "Stiffness and the RK4 step"
