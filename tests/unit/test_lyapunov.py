# SPDX-License-Identifier: MIT
"""Lyapunov exponents: the batch-means estimator, a published check case written
independently here, and the L-pipe's periodic, limit-cycle and chaotic motions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe.errors import InputError
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.lyapunov import from_logs, lyapunov
from ancfpipe.model import Model, Parameters
from ancfpipe.statics import continuation
from ancfpipe.supports import Support


def ueda_logs(periods: int, per: int = 100, k: float = 0.05, B: float = 7.5) -> np.ndarray:
    """Ueda's forced Duffing oscillator x'' + k x' + x^3 = B cos t from x = x' = 0, with its
    own RK4 variational integrator (both tangent directions, Gram-Schmidt once a forcing
    period): (periods, 2) logs of the QR diagonal, 2 pi apart."""
    h = 2 * math.pi / per

    def f(t, z):  # z = [x, x', then the two tangent vectors (dx, dx')]
        x, v = z[0], z[1]
        s = -3.0 * x * x
        return [v, -k * v - x ** 3 + B * math.cos(t),
                z[3], s * z[2] - k * z[3], z[5], s * z[4] - k * z[5]]

    z = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0]
    logs = np.empty((periods, 2))
    for p in range(periods):
        for n in range(per):
            t = (p * per + n) * h
            a = f(t, z)
            b = f(t + h / 2, [zi + h / 2 * ai for zi, ai in zip(z, a)])
            c = f(t + h / 2, [zi + h / 2 * bi for zi, bi in zip(z, b)])
            d = f(t + h, [zi + h * ci for zi, ci in zip(z, c)])
            z = [zi + h / 6 * (ai + 2 * bi + 2 * ci + di)
                 for zi, ai, bi, ci, di in zip(z, a, b, c, d)]
        n1 = math.hypot(z[2], z[3])  # Gram-Schmidt: R11, then R22 of the remainder
        e1 = (z[2] / n1, z[3] / n1)
        r12 = e1[0] * z[4] + e1[1] * z[5]
        w = (z[4] - r12 * e1[0], z[5] - r12 * e1[1])
        n2 = math.hypot(*w)
        logs[p] = math.log(n1), math.log(n2)
        z[2:] = [e1[0], e1[1], w[0] / n2, w[1] / n2]
    return logs


def test_ueda_oscillator_against_the_published_exponent():
    """Ueda's system (k = 0.05, B = 7.5): published exponents 0.0999, 0, -0.1499 (RK4,
    dt = 0.001; J. C. Sprott, Chaos and Time-Series Analysis, OUP 2001, pp. 182-183 and 429,
    as tabulated at https://sites.google.com/view/lyapunov-spectrum/home/duffing_eqs; the
    system is Y. Ueda, J. Stat. Phys. 20, 181 (1979)). Over 1500 forcing periods the
    largest must hold 0.0999 within its 95 % interval, the interval be narrower than 0.01
    (so that it can fail), and the two exponents sum to -k (Liouville: the divergence of the
    flow), to 1e-3 (RK4 at 100 steps per period)."""
    T = 2 * math.pi
    est = from_logs(ueda_logs(1500), T, align=100 * T)
    assert abs(est.value[0] - 0.0999) <= est.half_width[0]
    assert est.half_width[0] < 0.01
    assert est.sign(0) == 1
    assert abs(est.value.sum() + 0.05) < 1e-3


def test_estimator_on_known_logs():
    """Constant growth: the rate exactly, no spread; alternating growth averaging to 0 over
    each batch: 0 with a zero-width interval; a noisy zero-mean rate: sign 0."""
    est = from_logs(np.full((100, 2), [0.3, -0.1]), 0.5, align=5.0, batches=5)
    assert np.allclose(est.value, [0.6, -0.2]) and np.allclose(est.half_width, 0.0)
    assert est.duration == pytest.approx(45.0) and est.aligned == pytest.approx(5.0)
    assert (est.sign(0), est.sign(1)) == (1, -1)
    assert est.running.shape == (90, 2) and np.allclose(est.running[-1], est.value)
    rng = np.random.default_rng(1)
    noisy = from_logs(rng.normal(0.0, 1.0, (400, 1)), 1.0, batches=10)
    assert noisy.sign(0) == 0 and 0.05 < noisy.half_width[0] < 0.3  # 1.96 * 1 / sqrt(400) ~ 0.1
    with pytest.raises(InputError, match="batches"):
        from_logs(np.zeros((5, 1)), 1.0, batches=10)


def _l_pipe(u: float, d0: float = 0.0, omega: float = 10.0) -> tuple[Model, np.ndarray]:
    m = Model(paper_l_pipe(4), (Support(0, "clamped"),),
              Parameters(u=u, beta=0.5, Pi0=1e4, d0=d0, omega=omega), flow=True,
              base=d0 != 0.0)
    return m, continuation(m, [u]).q[0][m.free]


@pytest.mark.slow
def test_l_pipe_limit_cycle_has_a_zero_exponent():
    """The unforced flutter limit cycle at u = 8 (reached by tau = 40 from a 0.001 tip
    push): the largest exponent is 0 within its interval (the direction along the orbit),
    the second negative beyond its own."""
    from ancfpipe.dynamics import tip_perturbation

    m, q = _l_pipe(8.0)
    y0 = np.r_[tip_perturbation(m, q, (0.0, 0.001)), np.zeros(m.n_free)]
    est, _, _ = lyapunov(m, y0, 20.0, k=2, transient=45.0)
    assert est.sign(0) == 0 and abs(est.value[0]) < 0.5
    assert est.sign(1) == -1


@pytest.mark.slow
def test_l_pipe_chaotic_and_period_1_exponents():
    """u = 5, d0 = 0.05, from the static state at rest, tau = 50 dropped, 50 averaged:
    omega = 70.5 positive beyond its interval (measured 0.82 +- 0.33); omega = 17.5
    (period-1; tau = 20 dropped, 10 averaged) negative beyond it (measured -2.29 +- 0.05
    over 50)."""
    m, q = _l_pipe(5.0, 0.05, 70.5)
    y0 = np.r_[q, np.zeros(m.n_free)]
    chaos, _, _ = lyapunov(m, y0, 50.0, transient=50.0)
    assert chaos.sign(0) == 1
    m = m.at(omega=17.5)
    periodic, _, _ = lyapunov(m, y0, 10.0, transient=20.0)
    assert periodic.sign(0) == -1 and periodic.largest < -1.0


def test_lyapunov_refuses_bad_k():
    m, q = _l_pipe(2.0)
    with pytest.raises(InputError, match="lyapunov.k"):
        lyapunov(m, np.r_[q, np.zeros(m.n_free)], 1.0, k=0)
