# SPDX-License-Identifier: MIT
"""Runtime behaviour: statics path, convergence in mesh and quadrature, RK4, supports, errors."""

from __future__ import annotations

from functools import lru_cache

import cases
import numpy as np
import pytest
from ancfpipe import dynamics, eigen, statics, timestep
from ancfpipe.errors import ComputationError, InputError
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.stepping import Options
from ancfpipe.supports import Support


@lru_cache(maxsize=None)
def l_path():
    m = cases.l_cantilever(0.5)
    u = np.arange(0.0, 12.0001, 0.5)
    return m, statics.continuation(m, u, u_step=0.25)


def test_static_path_reaches_u12_and_satisfies_eq7():
    m, path = l_path()
    assert path.u[-1] == 12.0
    assert np.all(path.residual <= 1e-10)
    for u, q in zip(path.u, path.q):  # re-evaluate the residual independently of Newton
        m = m.at(u=float(u))
        assert np.abs(m.static_residual(q[m.free])).max() <= 1e-10


def test_free_end_moves_up_left_then_down_right():
    """Section 3.2: the tip first goes to the upper left, then, past a turning point, to the
    lower right. Measured from u = 0 to the turning point (smallest X) and on to u = 12."""
    m, path = l_path()
    d = m.tip(path.q) - m.tip(m.q0)
    turn = int(np.argmin(d[:, 0]))
    assert 4.0 <= path.u[turn] <= 7.0
    assert np.all(np.diff(d[: turn + 1, 0]) < 0) and np.all(np.diff(d[turn:, 0]) > 0)
    assert d[turn, 1] > 0  # up-left of the start
    assert d[-1, 0] > d[turn, 0] and d[-1, 1] < d[turn, 1]  # then down-right


def test_continuation_needs_small_steps_and_adapts():
    """A single jump of 1 in u fails near u = 9..11 (docs/model.md, "Static continuation");
    the adaptive continuation gets there from a coarse requested step by halving."""
    m, path = l_path()
    m = m.at(u=11.0)
    with pytest.raises(ComputationError, match="Newton did not converge"):
        statics.newton(m, path.q[np.searchsorted(path.u, 9.0)][m.free], max_iter=8)
    fine = statics.continuation(m, [12.0], u_step=2.0)
    np.testing.assert_allclose(fine.q[0], path.q[-1], atol=1e-8)


def test_straight_cantilever_does_not_deflect_under_flow():
    """The clamp's fixed slope (the unit tangent, not 0) leaves a load that balances the flow
    terms exactly (docs/model.md, "Fixed coordinates"): the straight pipe stays straight."""
    m = cases.straight_cantilever(0.2)
    path = statics.continuation(m, [5.0])
    np.testing.assert_allclose(path.q[0], m.q0, atol=1e-12)


def test_mesh_convergence_of_l_pipe_ucr():
    """u_cr for 6, 9, 12, 15 and 24 elements converges (Appendix B: 12 suffice)."""
    u = {}
    for per in (2, 3, 4, 5, 8):
        s = eigen.stability(cases.l_cantilever(0.5, per), 8.0, u_min=6.5, u_step=0.25, tol=1e-4)
        assert s.kind == "flutter" and s.mode == 2
        u[3 * per] = s.u_cr
    err = {n: abs(u[n] - u[24]) for n in (6, 9, 12, 15)}
    assert err[6] > err[9] > err[12] > err[15]
    assert err[12] < 2e-3 * u[24]
    assert u[12] == pytest.approx(7.28, rel=5e-3)


def test_gauss_quadrature_converges():
    """The default 5 Gauss points: complex frequencies at u = 7 change < 1e-6 relative at 7."""
    w = {}
    for n in (3, 4, 5, 7):
        m = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
                  flow=True, gauss_points=n)
        q = statics.continuation(m, [7.0]).q[0][m.free]
        w[n] = eigen.spectrum(m, q, u=7.0).w[:6]
    d = {n: np.abs(w[n] - w[7]).max() / np.abs(w[7]).max() for n in (3, 4, 5)}
    assert d[3] > d[4] > d[5]
    assert d[5] < 1e-6


def _flutter_run(u: float, t_end: float):
    m = cases.l_cantilever(0.5, u=u)
    q = statics.continuation(m, [u]).q[0][m.free]
    y0 = np.r_[dynamics.tip_perturbation(m, q, (0.0, 1e-3)), np.zeros(m.n_free)]
    step = timestep.choose_step(m, y0[:m.n_free])
    r = dynamics.simulate(m, y0, t_end, Options(step=step, every=50 * step.dt))
    return m, q, r


def test_rk4_below_critical_decays_to_the_static_state():
    """Fig. 6 at u = 7.1 < u_cr: the perturbation dies out."""
    m, q, r = _flutter_run(7.1, 40.0)
    d = np.abs(r.tip - m.tip(m.full(q)))
    assert d[r.t < 2.0].max() > 5e-4
    assert d[r.t > 30.0].max() < 1e-7


def test_rk4_above_critical_settles_on_a_limit_cycle():
    """Fig. 6 at u = 8 > u_cr: growth to a finite cycle about the deformed static state."""
    m, q, r = _flutter_run(8.0, 60.0)
    static_tip = m.tip(m.full(q))
    late = r.tip[r.t > 40.0]
    amp_late = late.max(0) - late.min(0)
    mid = r.tip[(r.t > 20.0) & (r.t < 40.0)]
    amp_mid = mid.max(0) - mid.min(0)
    assert amp_late[0] > 0.1 and amp_late[1] > 0.1
    np.testing.assert_allclose(amp_late, amp_mid, rtol=0.02)  # saturated: a cycle
    centre = 0.5 * (late.max(0) + late.min(0))
    assert np.linalg.norm(centre - static_tip) < np.linalg.norm(centre - m.tip(m.q0))


def test_rk4_step_limit_and_refusal():
    m = cases.l_cantilever(0.5)
    m = m.at(u=5.0)
    q = m.q0[m.free]
    s = timestep.choose_step(m, q)
    # docs/model.md, "Stiffness and the RK4 step"
    assert s.dt_max == pytest.approx(2.83 / s.rho, rel=0.02)
    assert 2.3e-4 < s.dt_max < 2.7e-4 and "stiff" in s.note
    with pytest.raises(InputError, match="above the RK4 stability limit"):
        timestep.choose_step(m, q, dt=1.05 * s.dt_max)
    assert timestep.choose_step(m, q, dt=0.9 * s.dt_max).dt == 0.9 * s.dt_max


def test_blow_up_is_reported():
    m = cases.l_cantilever(0.5)
    m = m.at(u=5.0)
    q = m.q0[m.free]
    s = timestep.choose_step(m, q)
    bad = timestep.StepChoice(1.5 * s.dt_max, s.dt_max, s.rho, s.stiffness, "forced")
    with pytest.raises(ComputationError, match="blew up"):
        dynamics.simulate(m, np.r_[q, np.zeros(m.n_free)], 5.0, Options(step=bad))


def test_forced_step_divides_the_period():
    m = cases.l_cantilever(0.5, d0=1e-3, omega=17.5)
    m = m.at(u=5.0)
    period = 2 * np.pi / 17.5
    s = timestep.choose_step(m, m.q0[m.free], period=period)
    assert abs(period / s.dt - round(period / s.dt)) < 1e-9 and s.dt <= s.dt_max


def test_pinned_pinned_free_l_pipe():
    """An intermediate support (the paper's pinned-pinned-free case) holds its node."""
    pipe = paper_l_pipe(4)
    m = Model(pipe, (Support(0, "pinned"), Support(4, "pinned")), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    path = statics.continuation(m, [3.0])
    q = path.q[0].reshape(-1, 4)
    np.testing.assert_allclose(q[[0, 4], :2], pipe.nodes[[0, 4], :2], atol=0)
    assert np.abs(q[-1, :2] - pipe.nodes[-1, :2]).max() > 1e-3  # the free arm deflects


def test_tip_perturbation_is_small_where_the_tip_compliance_is_nearly_singular():
    """Near u = 10 the L-pipe's 2x2 tip compliance is nearly singular (follower stiffness): a
    single load along perturb_tip still gives a start close to the equilibrium."""
    m = cases.l_cantilever(0.5, u=10.0)
    q = statics.continuation(m, [10.0]).q[0][m.free]
    moved = dynamics.tip_perturbation(m, q, (0.0, 1e-3))
    i = np.searchsorted(m.free, 4 * m.pipe.tip_node)
    d_tip = moved[i:i + 2] - q[i:i + 2]
    assert d_tip[1] == pytest.approx(1e-3, rel=0.05)  # along dtip, to first order
    assert np.abs(moved - q).max() < 0.05
    assert np.abs(m.static_residual(moved)).max() < 1.0
