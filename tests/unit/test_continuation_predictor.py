# SPDX-License-Identifier: MIT
"""The pseudo-arclength predictors of both branches (issue 19, planted bugs 3 and 4).

A predictor that steps the wrong way still ends on the branch (the corrector's arclength
condition fixes the point), so a branch's points alone do not show it: the corrector works
harder, and on the limit-cycle branch it fails more often and the halved steps land on
other points. These tests check what the predictor does: how far the corrected point is
from the prediction, how many Newton iterations the corrector needs, and whether the step
had to be halved.

Forced branch: map_continuation.continue_map on a hardening Duffing oscillator written here
(pure Python RK4 and its exact tangent; independent of the pipe code, as in
tests/unit/test_forced_continuation.py). Limit-cycle branch: the reduced 2 + 2 + 2 L-pipe from
its Hopf point, one point checked against autonomous shooting at its u.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import continuation, map_continuation

# x'' + c x' + k x + a x^3 = F cos(omega t), the Duffing oscillator of
# tests/unit/test_forced_continuation.py: two folds between omega = 1.05 and 1.07
C, K, A, F = 0.05, 1.0, 0.05, 0.1
N = 200  # RK4 steps per forcing period


def _duffing_period(x: float, v: float, w: float, tangent: bool):
    """(P(y), dP/dy) of the RK4 map over one forcing period at omega = w; the tangent is the
    exact derivative of the discrete map (the RK4 stages of the variational equation)."""
    h = 2 * math.pi / w / N
    a, b, c, d = 1.0, 0.0, 0.0, 1.0  # dP/dy = [[a, b], [c, d]]

    def acc(t, x, v):
        return F * math.cos(w * t) - C * v - K * x - A * x * x * x

    def tan(xs, pa, pb, pc, pd):  # J(xs) [[pa, pb], [pc, pd]], J = [[0, 1], [s, -c]]
        s = -K - 3 * A * xs * xs
        return pc, pd, s * pa - C * pc, s * pb - C * pd

    for i in range(N):
        t = i * h
        x1, v1 = x, v
        a1 = acc(t, x1, v1)
        x2, v2 = x + h / 2 * v1, v + h / 2 * a1
        a2 = acc(t + h / 2, x2, v2)
        x3, v3 = x + h / 2 * v2, v + h / 2 * a2
        a3 = acc(t + h / 2, x3, v3)
        x4, v4 = x + h * v3, v + h * a3
        a4 = acc(t + h, x4, v4)
        if tangent:
            k1 = tan(x1, a, b, c, d)
            k2 = tan(x2, *(p + h / 2 * q for p, q in zip((a, b, c, d), k1)))
            k3 = tan(x3, *(p + h / 2 * q for p, q in zip((a, b, c, d), k2)))
            k4 = tan(x4, *(p + h * q for p, q in zip((a, b, c, d), k3)))
            a, b, c, d = (p + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4)
                          for p, q1, q2, q3, q4 in zip((a, b, c, d), k1, k2, k3, k4))
        x = x + h / 6 * (v1 + 2 * v2 + 2 * v3 + v4)
        v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return np.array([x, v]), np.array([[a, b], [c, d]])


def duffing_map(y: np.ndarray, w: float):
    """map_continuation.PeriodMap of the Duffing oscillator: P, dP/dy, dP/domega (central
    differences, relative step 1e-6)."""
    P, Phi = _duffing_period(y[0], y[1], w, True)
    dw = 1e-6 * w
    dp = (_duffing_period(y[0], y[1], w + dw, False)[0]
          - _duffing_period(y[0], y[1], w - dw, False)[0]) / (2 * dw)
    return P, Phi, dp


WY = 1 / math.sqrt(2)  # continue_map's arclength is in (RMS of y, p): y scaled by 1/sqrt(2)


def _scaled(p) -> np.ndarray:
    return np.r_[p.y0 * WY, p.p]


def _tangent(p, previous: np.ndarray) -> np.ndarray:
    """Unit tangent of the branch at point p in the scaled unknowns: the null vector of
    [Phi - I, dP/dp] of duffing_map (computed here, not by continuation), oriented along
    ``previous``."""
    _P, Phi, dp = duffing_map(p.y0, p.p)
    J = np.column_stack([Phi - np.eye(2), dp * WY])  # d(P - y)/d(y / WY, p), up to WY
    t = np.linalg.svd(J)[2][-1]
    return t if t @ previous >= 0 else -t


def _steps(branch, step: float):
    """For every arclength step of the branch (the last point, landed on p_stop by the natural
    parameter, left out): (arclength along the tangent at the earlier point, distance of the
    corrected point from the tangent prediction), both in the scaled unknowns."""
    landed = branch.stop_reason.startswith("omega = ")
    pts = branch.points[:-1] if landed else branch.points
    t = np.r_[0.0, 0.0, 1.0]  # towards p_stop
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        t = _tangent(a, t)
        d = _scaled(b) - _scaled(a)
        out.append((float(t @ d), float(np.linalg.norm(d - step * t))))
    return np.array(out)


def test_duffing_arclength_points_are_reached_from_the_tangent_in_two_iterations():
    """At a small step (1e-3) the tangent predictor is within O(h^2) of the branch: the
    corrected points lie within 1e-5 of it (measured 5.2e-7 at both, 0.52 h^2) at
    arclength h exactly, and Newton needs 2 iterations per point. With the
    prediction on the wrong side (2 h away) it needs 3."""
    step = 1e-3
    branch = map_continuation.continue_map(duffing_map, np.zeros(2), 0.6, 1.5, step, max_points=3)
    s = _steps(branch, step)
    assert len(branch.points) == 3 and s.shape == (2, 2)
    np.testing.assert_allclose(s[:, 0], step, rtol=1e-6, err_msg="arclength of the steps")
    assert s[:, 1].max() <= 1e-5, f"corrected points {s[:, 1]} from the tangent prediction"
    its = [p.iterations for p in branch.points[1:]]
    assert its == [2, 2], f"corrector iterations {its} from the tangent predictor at h = 1e-3"


def test_duffing_branch_corrector_iterations_stay_at_their_clean_count():
    """The whole branch 0.6 .. 1.5 at step 0.05 (the two folds near 1.058 and 1.067): every
    step at arclength 0.05 along the tangent (no halving), the corrected point within
    0.3 h of the tangent prediction (measured at most 0.098 h), and the corrector's iterations
    at most 4 per point and 3.5 on average (measured: 3.09, nine points at 4; with the
    predictor's sign flipped 4.47, 45 points at 5). About 5 s (pure Python RK4)."""
    step = 0.05
    branch = map_continuation.continue_map(duffing_map, np.zeros(2), 0.6, 1.5, step,
                                       max_points=400)
    assert branch.stop_reason == "omega = 1.5 reached"
    folds = [b for b in branch.bifurcations if b["kind"] == "fold"]
    assert len(folds) == 2 and all(1.05 < b["value"] < 1.07 for b in folds)
    s = _steps(branch, step)
    np.testing.assert_allclose(s[:, 0], step, rtol=1e-6, err_msg="arclength (no halving)")
    assert s[:, 1].max() <= 0.3 * step, f"largest distance from the prediction {s[:, 1].max()}"
    its = np.array([p.iterations for p in branch.points[1:]])
    assert its.mean() <= 3.5, (f"{its.mean():.2f} corrector iterations per point on average "
                               f"(clean 3.09), at most {its.max()}")
    assert its.max() <= 4, f"{np.count_nonzero(its > 4)} points needed more than 4 iterations"


# ----------------------------------------------------------------------------- limit cycle


def _largest_nontrivial(mu: np.ndarray) -> float:
    """The largest modulus of an autonomous orbit's multipliers without the trivial one (the
    multiplier nearest +1)."""
    return float(np.abs(np.delete(mu, np.argmin(np.abs(mu - 1.0)))).max())


DS = 0.5  # the step the default ds = 1 comes down to on this branch (its first solve fails)


@pytest.mark.slow
def test_limit_cycle_secant_predictor_and_a_point_against_shooting():
    """The reduced L-pipe (2 + 2 + 2 elements) from its Hopf point: two small cycles
    (amplitudes 0.2, 0.4 along the critical eigenvector), then one pseudo-arclength step of
    ds = 0.5 along their secant. The step is taken without halving (branch.failed == 0;
    with the predictor's sign flipped: 2 failures, the point then at arclength 0.125 and
    u = 7.584 instead of 7.628), the corrected point lies at arclength ds along the secant
    and within 0.5 ds of the secant prediction (measured 0.34 ds: the branch bends from the
    Hopf point, u - u_cr ~ amplitude^2), and its corrector needs at most 8 Newton
    iterations (measured 8; flipped: 10). At ds = 1 (the default) the first solve fails
    and the step is halved to this one, on clean code as well.

    The point is then checked against autonomous shooting (shooting.shoot, its own RK4
    steps per period) at its u from a state after a transient of 30 from the equilibrium
    with the tip moved by (0, 0.03): period within 1e-9 relative (measured 7e-13), tip-X
    amplitude within 1e-5 relative (measured 7.7e-7: the two sample the orbit at different
    steps, 1303 and 1296 per period), and the largest nontrivial Floquet multiplier's modulus
    (0.868: stable) within 1e-8 (measured 2e-11). About 15 s."""
    from ancfpipe import dynamics, eigen, shooting, statics, stepping
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.supports import Support

    m = Model(paper_l_pipe(2), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    st = eigen.stability(m, u_max=9.0, tol=1e-6)
    branch = continuation.limit_cycle_branch(m, st.u_cr, st.omega_cr, eps=(0.2, 0.4),
                                             u_stop=8.0, ds=DS, max_points=3)
    assert len(branch.points) == 3
    n = m.n_free
    scale = np.r_[np.full(2 * n, 1 / math.sqrt(2 * n)), st.omega_cr / (2 * math.pi), 1.0]
    X = [np.r_[p.y0, p.period, p.u] * scale for p in branch.points]
    secant = (X[1] - X[0]) / np.linalg.norm(X[1] - X[0])
    d = X[2] - X[1]
    along, off = float(secant @ d), float(np.linalg.norm(d - DS * secant))
    p = branch.points[2]
    assert branch.failed == 0, (f"{branch.failed} arclength solves failed (step halved) at "
                                f"ds = {DS}; the first point at arclength {along:.3g}, "
                                f"u = {p.u:.5f}")
    assert along == pytest.approx(DS, rel=1e-6), f"first arclength point at {along:.4g}"
    assert off <= 0.5 * DS, f"the corrected point {off / DS:.3g} ds from the prediction"
    assert p.iterations <= 8, f"{p.iterations} corrector iterations (clean 8)"

    q = statics.equilibrium(m, u=p.u)
    m = m.at(u=p.u)
    r = dynamics.simulate(m, dynamics.start_state(m, q[m.free], (0.0, 0.03)), 30.0,
                          stepping.Options(record_from=29.0))
    orbit = shooting.shoot(m, r.y, period=p.period * 1.01)
    _t, tip = shooting.orbit_tip(m, orbit)
    amplitude = 0.5 * float(np.ptp(tip[:, 0]))
    mu_branch, mu_shoot = (_largest_nontrivial(mu) for mu in (p.multipliers, orbit.multipliers))
    assert orbit.period == pytest.approx(p.period, rel=1e-9)
    assert amplitude == pytest.approx(p.amplitude, rel=1e-5)
    assert mu_shoot == pytest.approx(mu_branch, abs=1e-8)
