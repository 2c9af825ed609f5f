# SPDX-License-Identifier: MIT
"""Continuation of forced periodic responses in omega (map_continuation.continue_map,
continuation.forced_branch): a Duffing oscillator written here independently (its folds
against harmonic balance) and the weakly forced coarse L-pipe (against its linear frequency
response)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe.continuation import forced_branch
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.map_continuation import continue_map
from ancfpipe.model import Model, Parameters
from ancfpipe.statics import continuation as static_path
from ancfpipe.supports import Support
from scipy.optimize import fsolve

# x'' + c x' + k x + a x^3 = F cos(omega t): a hardening Duffing oscillator with two folds
C, K, A, F = 0.05, 1.0, 0.05, 0.1
N = 200  # RK4 steps per forcing period


def _f(t, y, w):
    return np.array([y[1], F * math.cos(w * t) - C * y[1] - K * y[0] - A * y[0] ** 3])


def _jac(y):
    return np.array([[0.0, 1.0], [-K - 3 * A * y[0] ** 2, -C]])


def _duffing_period(y, w, tangent=True):
    """RK4 over one forcing period; with the tangent, the exact derivative of the RK4 map."""
    h, t, y, Phi, xs = 2 * math.pi / w / N, 0.0, np.array(y, float), np.eye(2), [y[0]]
    for _ in range(N):
        k1 = _f(t, y, w)
        y2 = y + h / 2 * k1
        k2 = _f(t + h / 2, y2, w)
        y3 = y + h / 2 * k2
        k3 = _f(t + h / 2, y3, w)
        y4 = y + h * k3
        k4 = _f(t + h, y4, w)
        if tangent:
            P1 = _jac(y) @ Phi
            P2 = _jac(y2) @ (Phi + h / 2 * P1)
            P3 = _jac(y3) @ (Phi + h / 2 * P2)
            P4 = _jac(y4) @ (Phi + h * P3)
            Phi = Phi + h / 6 * (P1 + 2 * P2 + 2 * P3 + P4)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        xs.append(y[0])
    return y, Phi, 0.5 * (max(xs) - min(xs))


def _duffing_map(y, w):
    P, Phi, _ = _duffing_period(y, w)
    d = 1e-6 * w
    dp = (_duffing_period(y, w + d, False)[0] - _duffing_period(y, w - d, False)[0]) / (2 * d)
    return P, Phi, dp


def _harmonic_balance_fold(guess):
    """Fold of A^2 ((k - w^2 + 3/4 a A^2)^2 + (c w)^2) = F^2 (one-harmonic balance): G = 0
    and dG/dA = 0, near ``guess`` (A, w)."""
    def eqs(z):
        amp, w = z
        d = K - w ** 2 + 0.75 * A * amp ** 2
        return [amp ** 2 * (d ** 2 + (C * w) ** 2) - F ** 2,
                2 * amp * (d ** 2 + (C * w) ** 2) + amp ** 2 * 2 * d * 1.5 * A * amp]
    return fsolve(eqs, guess)


def test_duffing_folds_are_located_and_agree_with_harmonic_balance():
    """From omega = 0.6 to 1.5 the branch goes up the hardening resonance, turns back at the
    upper fold (the jump-down point), runs unstable to the lower fold and on: two folds,
    each located to a multiplier at +1 within 1e-9 (measured 1e-14 and 1.2e-11), the
    unstable part between them. Against one-harmonic balance (independent of the RK4 map;
    it neglects the 3rd harmonic, of relative size a A^2 / (32 w^2) ~ 5e-3 at A = 1.8):
    omega within 5e-4 relative (measured 2.2e-4 and 4e-5), the amplitude within 1 %
    (measured 0.5 % and 0.03 %)."""
    branch = continue_map(_duffing_map, np.zeros(2), 0.6, 1.5, 0.05,
                          amplitude=lambda y, w: _duffing_period(y, w, False)[2],
                          max_points=400)
    assert branch.stop_reason == "omega = 1.5 reached"
    folds = [b for b in branch.bifurcations if b["kind"] == "fold"]
    assert len(folds) == 2 == len(branch.bifurcations)
    upper, lower = folds
    assert upper["value"] > lower["value"] and upper["amplitude"] > lower["amplitude"]
    for b in folds:
        assert b["located"] and abs(b["multiplier"][0] - 1.0) <= 1e-9
        amp, w = _harmonic_balance_fold((b["amplitude"], b["value"]))
        assert abs(b["value"] - w) <= 5e-4 * w
        assert abs(b["amplitude"] - amp) <= 0.01 * amp
    p = np.array([q.p for q in branch.points])
    stable = np.array([q.floquet["stable"] for q in branch.points])
    kinds = {q.floquet["kind"] for q in branch.points if not q.floquet["stable"]}
    assert kinds == {"fold"}  # one real multiplier outside: the saddle branch
    assert stable[0] and stable[-1] and np.count_nonzero(np.diff(stable.astype(int))) == 2
    amp = np.array([q.amplitude for q in branch.points])  # the unstable part: between folds
    assert np.all((amp[~stable] < upper["amplitude"]) & (amp[~stable] > lower["amplitude"]))
    assert np.any(np.diff(p) < 0)  # the branch turned back in omega


def test_weakly_forced_coarse_pipe_follows_its_linear_frequency_response():
    """3-element L-pipe at u = 5, d0 = 1e-4, omega 14..24 across its damped 2nd mode
    (w = 18.9 + 7.2i): every branch point's tip-X amplitude equals |X(omega)| of the
    linearised model (first-order A = df/dy at the equilibrium, the forcing's first
    harmonic from f(t, y_eq) over a period) within 1e-3 relative (measured 5e-6: the
    nonlinearity is O(d0^2) and RK4's phase error small at 400+ steps per period); the
    branch is stable, without bifurcations, and its multipliers at omega = 20 are
    those of the linearisation's RK4 map, R(lambda h)^N with R the RK4 amplification
    (moduli within 1e-4: parametric terms O(d0); exp(lambda T) differs by 1 % for the
    lightly damped axial modes, which the RK4 step damps)."""
    m = Model(paper_l_pipe(1), (Support(0, "clamped"),),
              Parameters(u=5.0, beta=0.5, Pi0=1e4, d0=1e-4, omega=14.0), flow=True, base=True)
    q = static_path(m, [5.0]).q[0][m.free]
    branch = forced_branch(m, q, 14.0, 24.0, 1.0)
    assert branch.stop_reason == "omega = 24 reached" and not branch.bifurcations
    assert all(p.floquet["stable"] for p in branch.points)
    n = m.n_free
    M, Cm, Km = m.linearised(q)
    lin = np.block([[np.zeros((n, n)), np.eye(n)],
                    [-np.linalg.solve(M, Km), -np.linalg.solve(M, Cm)]])
    pos = -np.ones(m.pipe.n_coords, int)
    pos[m.free] = np.arange(n)
    ix = pos[4 * m.pipe.tip_node]
    y_eq = np.r_[q, np.zeros(n)]
    amps = []
    for p in branch.points:
        m = m.at(omega=p.p)
        rhs = m.first_order()
        ts = np.arange(64) * 2 * math.pi / p.p / 64
        g = np.array([rhs(t, y_eq) for t in ts])
        g1 = 2 / 64 * (g * np.exp(-1j * p.p * ts)[:, None]).sum(axis=0)
        X = np.linalg.solve(1j * p.p * np.eye(2 * n) - lin, g1)[ix]
        assert abs(p.amplitude - abs(X)) <= 1e-3 * abs(X)
        amps.append(abs(X))
    assert max(amps) > 1.5 * min(amps)  # the response does vary over the range
    at20 = min(branch.points, key=lambda p: abs(p.p - 20.0))
    z = np.linalg.eigvals(lin) * 2 * math.pi / at20.p / branch.steps  # lambda h
    rk4 = (1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24) ** branch.steps  # the RK4 map's
    expected = np.sort(np.abs(rk4))[::-1]
    assert np.allclose(np.abs(at20.multipliers)[:6], expected[:6], rtol=1e-4)


@pytest.mark.slow
def test_period_doubling_of_the_forced_l_pipe_is_located_and_confirmed_by_runs():
    """6-element L-pipe (2 + 2 + 2) at u = 5, d0 = 0.05 (Fig. 8c's forcing): the period-1
    branch continued from omega = 29 loses stability by period doubling near omega = 30
    (the 12-element model: 28.003, docs/dynamics.md), located to a multiplier at -1 within
    1e-8; stable before it, unstable after. Independent check by plain runs from the
    branch's orbits nudged off them (rates + 1e-2; tau = 150 dropped, 20 sampled): about
    0.3 below it (|mu| = 0.98) the strobe samples return to one cluster, about 0.4 above it
    (|mu| = 1.03) they settle on two (classify.steady_motion): a period doubling. (From rest
    the pipe reaches a
    coexisting period-2 motion already at omega = 29.6, where shooting from the rest state
    fails: the first orbit is found at omega = 29.)"""
    from ancfpipe.classify import steady_motion

    m = Model(paper_l_pipe(2), (Support(0, "clamped"),),
              Parameters(u=5.0, beta=0.5, Pi0=1e4, d0=0.05, omega=29.0), flow=True, base=True)
    q = static_path(m, [5.0]).q[0][m.free]
    branch = forced_branch(m, q, 29.0, 30.6, 0.5)
    pd = [b for b in branch.bifurcations if b["kind"] == "period-doubling"]
    assert len(pd) == 1 and pd[0]["located"]
    assert abs(pd[0]["multiplier"][0] + 1.0) <= 1e-8 and pd[0]["multiplier"][1] == 0.0
    w = pd[0]["value"]
    assert 29.8 < w < 30.2
    assert all(p.floquet["stable"] for p in branch.points if p.p < w - 1e-6)
    assert not any(p.floquet["stable"] for p in branch.points if p.p > w + 1e-6)
    for target, period in ((w - 0.3, 1), (w + 0.4, 2)):
        p = min(branch.points, key=lambda p: abs(p.p - target))
        m = m.at(omega=p.p)
        y0 = p.y0 + 1e-2 * np.r_[np.zeros(m.n_free), np.ones(m.n_free)]  # off the orbit
        verdict, _ = steady_motion(m, y0, 150.0, 20 * 2 * math.pi / p.p, 5.0)
        assert verdict["poincare"]["clusters"] == period, verdict["reason"]
