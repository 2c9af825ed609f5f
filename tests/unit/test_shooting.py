# SPDX-License-Identifier: MIT
"""Shooting and Floquet multipliers: the u = 8 flutter limit cycle of the paper's L-pipe
against a long RK4 run, the equilibrium's stability near u_cr against the eigen analysis,
and the reading of critical multipliers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import eigen
from ancfpipe.dynamics import simulate, tip_perturbation
from ancfpipe.errors import InputError
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.shooting import floquet, orbit_tip, period_map, shoot
from ancfpipe.statics import continuation
from ancfpipe.stepping import Options
from ancfpipe.supports import Support
from ancfpipe.timestep import choose_step

TIP_X0 = 0.5455399241225271  # the reference tip's X (docs: tip X is relative to it)


def _l_pipe(u: float, **kw) -> Model:
    return Model(paper_l_pipe(4), (Support(0, "clamped"),),
                 Parameters(u=u, beta=0.5, Pi0=1e4, **kw), flow=True,
                 base=kw.get("d0", 0.0) != 0.0)


def test_floquet_reads_the_kind_of_loss():
    inside = [0.5, -0.3, 0.2 + 0.1j, 0.2 - 0.1j]
    assert floquet(inside, False) == {"max_modulus": 0.5, "leading": [0.5, 0.0],
                                      "stable": True, "kind": None, "critical": []}
    assert floquet([1.2] + inside, False)["kind"] == "fold"
    assert floquet([-1.1] + inside, False)["kind"] == "period-doubling"
    ns = floquet([0.6 + 0.9j, 0.6 - 0.9j] + inside, False)
    assert ns["kind"] == "neimark-sacker" and ns["angle"] == pytest.approx(math.atan2(0.9, 0.6))
    auto = floquet([1.0 + 1e-9, 0.9] + inside, True)  # the trivial multiplier set aside
    assert auto["stable"] and auto["trivial_error"] == pytest.approx(1e-9)
    assert auto["max_modulus"] == pytest.approx(0.9)


@pytest.mark.slow
def test_u8_limit_cycle_by_shooting_agrees_with_the_long_run():
    """From the state of a tau = 60 RK4 run (0.001 tip push, l_pipe.toml's response) and
    the period of its zero crossings: the trivial multiplier is 1 to 1e-6, the others
    inside the unit circle; period within 1e-6 of the run's, and the tip-X range of the
    orbit -1.3176..-1.0188 (relative to the reference tip, the long run's values) within
    1e-3; Newton converges in a few iterations (the monodromy is the exact derivative)."""
    m = _l_pipe(8.0)
    q = continuation(m, [8.0]).q[0][m.free]
    y0 = np.r_[tip_perturbation(m, q, (0.0, 0.001)), np.zeros(m.n_free)]
    run = simulate(m, y0, 60.0, Options(record_from=40.0))
    x = run.tip[:, 0] - TIP_X0
    xm = x - 0.5 * (x.min() + x.max())
    i = np.flatnonzero((xm[:-1] < 0) & (xm[1:] >= 0))
    tc = run.t[i] - xm[i] / (xm[i + 1] - xm[i]) * (run.t[i + 1] - run.t[i])
    T_run = float(np.diff(tc).mean())
    orbit = shoot(m, run.y, t0=run.t_final, period=T_run)
    assert orbit.iterations <= 4
    assert orbit.floquet["trivial_error"] < 1e-6
    assert orbit.stable and orbit.floquet["max_modulus"] < 0.5  # measured 0.201
    assert abs(orbit.period - T_run) < 1e-6
    _, tip = orbit_tip(m, orbit)
    assert abs(tip[:, 0].min() - TIP_X0 - (-1.3176)) < 1e-3
    assert abs(tip[:, 0].max() - TIP_X0 - (-1.0188)) < 1e-3
    assert abs(x.min() - (tip[:, 0].min() - TIP_X0)) < 1e-4  # the run's own range
    assert abs(x.max() - (tip[:, 0].max() - TIP_X0)) < 1e-4


def test_equilibrium_stability_near_u_cr_from_floquet_and_eigen():
    """The static state is a fixed point of the period map over T = 2 pi / omega_cr: just
    below u_cr (u_cr - 0.005) both say stable, just above (u_cr + 0.005) both unstable, the
    loss a complex pair (Neimark-Sacker of the map, the Hopf of the flow), and
    max |mu| = exp(T max Re lambda) to 1e-6 (RK4 at 0.8 of its limit, dt^4 error)."""
    m = _l_pipe(0.0)
    st = eigen.stability(m, u_max=8.0, tol=1e-4)
    assert st.kind == "flutter" and st.u_cr == pytest.approx(7.29, abs=0.01)
    T = 2 * math.pi / st.omega_cr
    for du, stable in ((-0.005, True), (0.005, False)):
        u = st.u_cr + du
        q = continuation(m, [u]).q[0][m.free]
        at_u = m.at(u=u)
        growth = eigen.spectrum(at_u, q).growth
        assert (growth < 0) == stable
        y = np.r_[q, np.zeros(m.n_free)]
        steps = math.ceil(T / choose_step(at_u, q).dt)
        yT, Phi = period_map(at_u, y, 0.0, T, steps)
        assert np.abs(yT - y).max() < 1e-9  # a fixed point
        verdict = floquet(np.linalg.eigvals(Phi), autonomous=False)
        assert verdict["stable"] == stable
        assert verdict["max_modulus"] == pytest.approx(math.exp(T * growth), abs=1e-6)
        if not stable:
            assert verdict["kind"] == "neimark-sacker"


def test_shooting_needs_a_period_guess_without_forcing():
    m = _l_pipe(2.0)
    q = continuation(m, [2.0]).q[0][m.free]
    with pytest.raises(InputError, match="shooting.period"):
        shoot(m, np.r_[q, np.zeros(m.n_free)])
