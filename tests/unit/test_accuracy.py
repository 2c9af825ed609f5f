# SPDX-License-Identifier: MIT
"""The error estimators of runtime/accuracy.py are honest on small cases: each estimate is
within a factor 3 of the true error against a converged reference (the project's criterion,
docs/accuracy.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from ancfpipe import accuracy as acc
from ancfpipe import dynamics, statics
from ancfpipe.eigen import stability
from ancfpipe.geometry import Arc, Straight, build_pipe, paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.stepping import Options
from ancfpipe.supports import Support

HONEST = 3.0  # estimate / true error must lie in [1/3, 3]


def _honest(estimate, true) -> np.ndarray:
    ratio = np.asarray(estimate, dtype=float) / np.asarray(true, dtype=float)
    return (ratio >= 1 / HONEST) & (ratio <= HONEST)


def straight(n: int, **kw) -> Model:
    return Model(straight_pipe(1.0, n), (Support(0, "clamped"),),
                 Parameters(beta=0.2, Pi0=1e4, **kw), flow=True)


def l_pipe(per_segment: int, **kw) -> Model:
    return Model(paper_l_pipe(per_segment), (Support(0, "clamped"),),
                 Parameters(beta=0.5, Pi0=1e4, **kw), flow=True, base=kw.get("d0", 0) != 0)


# --------------------------------------------------------------------------- building blocks


def test_richardson_is_exact_for_a_pure_power_law():
    exact, c = 2.5, 0.7
    coarse, fine = exact + c * 0.1**3, exact + c * 0.05**3
    ext, err_c, err_f = acc.richardson(coarse, fine, 3.0)
    assert ext == pytest.approx(exact, abs=1e-15)
    assert err_c == pytest.approx(c * 0.1**3, rel=1e-12)
    assert err_f == pytest.approx(c * 0.05**3, rel=1e-12)


def test_observed_order_recovers_the_exponent():
    values = [1.0 + 3.0 * h**4 - 0.5 * h**6 for h in (0.4, 0.2, 0.1, 0.05)]
    order = acc.observed_order(values)
    assert order.shape == (2,)
    assert order[-1] == pytest.approx(4.0, abs=0.02)  # h^6 term: 4.0 + O(h^2)


def test_refined_doubles_every_segment_and_keeps_supports_in_place():
    pipe = build_pipe((0.1, 0.2), 30.0, [Straight(0.4, 2), Arc(0.2, 60.0, 3),
                                         Straight(0.6 - 0.2 * math.pi / 3, 1)])
    model = Model(pipe, (Support(0, "clamped"), Support(2, "pinned")), Parameters(Pi0=1e4))
    fine = acc.refined(model)
    assert [s.elements for s in fine.pipe.segments] == [4, 6, 2]
    assert fine.pipe.n_elements == 2 * pipe.n_elements
    np.testing.assert_allclose(fine.pipe.nodes[::2], pipe.nodes, atol=1e-14)
    assert [(s.node, s.kind) for s in fine.supports] == [(0, "clamped"), (4, "pinned")]
    assert fine.params == model.params and fine.gauss_points == model.gauss_points


def test_tip_extremes_are_fourth_order_accurate_between_samples():
    w, h = 15.0, 0.01  # omega h = 0.15, like HHT on the u = 8 limit cycle
    peak = math.pi / (2 * w)
    t = peak + h * (np.arange(-10, 10) + 0.5)  # samples h/2 either side of a maximum
    x, v = 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t)
    lo, hi = acc.tip_extremes(t, x, v)
    raw = 0.3 - x.max()
    assert raw == pytest.approx(0.3 * (w * h) ** 2 / 8, rel=1e-2)  # the samples' own error
    assert abs(hi - 0.3) < 0.3 * (w * h) ** 4 / 100  # Hermite: O((omega h)^4)
    assert lo == pytest.approx(x.min())  # no interior minimum: the end sample


def test_predictability_horizon_is_the_first_parting_time():
    t = np.linspace(0.0, 10.0, 1001)
    a = np.zeros((t.size, 2))
    b = a.copy()
    b[:, 1] = 1e-6 * np.exp(1.5 * t)  # parts by 1e-2 at ln(1e4)/1.5 = 6.14
    assert acc.predictability_horizon(t, a, b) == pytest.approx(math.log(1e4) / 1.5, abs=0.011)
    assert acc.predictability_horizon(t, a, a) is None


def test_estimate_as_dict_is_json_with_complex_and_missing_values():
    e = acc.Estimate(np.array([1 + 2j, 3 + 0j]), np.array([0.1, np.nan]), "m", 0.5)
    d = json.loads(json.dumps(e.as_dict(), allow_nan=False))
    assert d["value"] == [[1.0, 2.0], [3.0, 0.0]] and d["error"] == [0.1, None]
    assert e.max_error == 0.1


# --------------------------------------------------------------------------- spatial


def test_modes_estimate_is_honest_on_a_straight_cantilever():
    """3, 6 and 12 elements against 48: the four lowest frequencies at u = 2."""
    ref = acc.modes_estimate(straight(48), 2.0).value
    for n in (3, 6, 12):
        est = acc.modes_estimate(straight(n), 2.0)
        true = np.abs(est.value - ref)
        assert np.all(_honest(est.error, true)), (n, est.error, true)
        # the extrapolated value is closer than the coarse one
        assert np.all(np.abs(est.extrapolated - ref) < true)


def test_critical_velocity_estimate_is_honest_on_a_straight_cantilever():
    """u_cr of the straight cantilever (beta = 0.2, classical 5.59) on 3, 6, 12 elements."""
    ref = stability(straight(48), 5.7, 5.5, 0.1, tol=1e-9, newton_tol=1e-9).u_cr
    assert ref == pytest.approx(5.5914, abs=2e-4)
    for n in (3, 6, 12):
        est = acc.critical_velocity_estimate(straight(n), 6.5, 5.0, tol=1e-9)
        true = abs(est.value - ref)
        assert _honest(est.error, true), (n, est.error, true)


def test_static_estimate_is_honest_on_the_l_pipe():
    """Tip position at u = 3 and 8 on 3 and 6 elements against 48 (4 x 16 + Richardson is
    not needed: 48 is 1e-4 from 96 while the 6-element error is 1e-2)."""
    ref = statics.continuation(l_pipe(16), [3.0, 8.0], tol=1e-8)
    ref_tip = l_pipe(16).tip(ref.q)
    for per in (1, 2):
        est = acc.static_estimate(l_pipe(per), [3.0, 8.0])
        true = np.abs(est.tip.value - ref_tip)
        assert np.all(est.residual < 1e-10)
        big = true > 1e-3  # components that moved: honest; tiny ones: estimate tiny too
        assert np.all(_honest(est.tip.error[big], true[big])), (per, est.tip.error, true)
        assert np.all(est.tip.error[~big] < 3e-3)


# --------------------------------------------------------------------------- temporal


def _forced(per_segment: int = 1):
    m = l_pipe(per_segment, d0=0.01, omega=17.5)
    q = statics.continuation(m, [5.0]).q[0][m.free]
    m = m.at(u=5.0)
    return m, np.concatenate([q, np.zeros(m.n_free)]), 2 * math.pi / 17.5


def test_step_doubling_is_honest_for_hht_on_the_forced_response():
    """HHT at 16 and 32 steps per forcing period against an RK4 reference (its error is
    below 1e-9 here): the tip extremes and the stroboscopic samples over t = 3..6."""
    m, y0, T = _forced()
    ref = dynamics.simulate(m, y0, 6.0 + T, Options(period=T))
    window = (round(3.0 / T) * T, round(6.0 / T) * T)
    q_ref = acc.response_quantities(ref.t, ref.tip, ref.tip_rate, window, T)
    for k in (16, 32):
        est = acc.response_estimate(m, y0, window[1], window[0], dt=T / k, integrator="hht",
                                    hht_alpha=-0.05, period=T)
        assert not est.parted
        for name in ("tip_min", "tip_max", "strobe"):
            e = est.quantities[name]
            true = np.abs(e.value - q_ref[name])
            assert true.max() > 1e-7  # a real error, not round-off
            ratio = e.max_error / true.max()
            assert 1 / HONEST <= ratio <= HONEST, (k, name, e.max_error, true.max())


def test_response_estimate_flags_parting_and_withholds_late_pointwise_errors():
    """The chaotic case (u = 5, d0 = 0.05, omega = 70.5), 1 + 1 + 1 elements, RK4: the runs
    at dt and dt/2 part near t = 2."""
    m = l_pipe(1, d0=0.05, omega=70.5)
    q = statics.continuation(m, [5.0]).q[0][m.free]
    m = m.at(u=5.0)
    y0 = np.concatenate([q, np.zeros(m.n_free)])
    T = 2 * math.pi / 70.5
    est = acc.response_estimate(m, y0, 12.0, 0.0, integrator="rk4", period=T,
                                probes=[0.5, 11.5])
    assert est.parted and 0.5 < est.horizon < 11.5
    err = est.quantities["tip_at"].error
    assert np.all(np.isfinite(err[0])) and np.all(np.isnan(err[1]))
    strobe = est.quantities["strobe"]
    times = (math.ceil(0.0) + np.arange(strobe.value.size)) * T
    assert np.all(np.isnan(strobe.error[times >= est.horizon]))
    assert np.all(np.isfinite(strobe.error[times < est.horizon]))


# --------------------------------------------------------------------------- cheap estimates


def test_newton_tip_error_is_the_tip_error_of_a_perturbed_equilibrium():
    """An equilibrium moved by 1e-6 (random, all free coordinates): the one-solve estimate
    |K^-1 r| at the tip against the true tip error; Newton's linear model is exact to
    O(1e-12) there, so the two agree to 1 % (far inside the factor 3)."""
    m = l_pipe(1)
    q = statics.continuation(m, [3.0]).q[0]
    dq = np.zeros_like(q)
    dq[m.free] = 1e-6 * np.random.default_rng(1).standard_normal(m.n_free)
    m = m.at(u=1.0)
    est = acc.newton_tip_error(m, [3.0], q + dq)[0]
    true = np.abs(m.tip(q + dq) - m.tip(q))
    np.testing.assert_allclose(est, true, rtol=1e-2)
    assert m.params.u == 1.0  # left as it was


def test_common_grid_times_are_on_both_runs():
    for first, every, factor in [(0, 1, 2), (3, 3, 2), (5, 5, 4), (6, 3, 4), (7, 1, 4)]:
        start, spacing = acc.common_grid(first, every, factor)
        assert start >= first and (start - first) % every == 0 and start % factor == 0
        assert spacing % every == 0 and spacing % factor == 0 and start - first < factor * every


def test_linearised_error_follows_the_known_series():
    """RK4: (omega h)^4 / 120 and damping (omega h)^5 / 144; HHT (alpha = 0, trapezoidal
    rule): frequency error (omega h)^2 / 12 and no damping."""
    for wh in (0.01, 0.05):
        rel, zeta = acc.linearised_error("rk4", wh, 1.0)
        assert rel == pytest.approx(wh**4 / 120, rel=1e-2)
        assert zeta == pytest.approx(wh**5 / 144, rel=1e-2)
        rel, zeta = acc.linearised_error("hht", wh, 1.0, hht_alpha=0.0)
        assert rel == pytest.approx(wh**2 / 12, rel=1e-2) and abs(zeta) < 1e-12
        assert acc.linearised_error("hht", wh, 1.0, hht_alpha=-0.05)[1] > 0  # it damps
