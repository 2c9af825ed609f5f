# SPDX-License-Identifier: MIT
"""The variational equations stepped in C (runtime/_variational.pxi): the exact Jacobian,
the monodromy as the derivative of the RK4 map, and Benettin's QR logs."""

from __future__ import annotations

import numpy as np
import pytest
from ancfpipe import _core, dynamics
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.stepping import Options
from ancfpipe.supports import Support


@pytest.fixture(scope="module")
def forced():
    """The paper's 12-element L-pipe at u = 5, d0 = 0.05, omega = 35, off its equilibrium."""
    m = Model(paper_l_pipe(4), (Support(0, "clamped"),),
              Parameters(u=5.0, beta=0.5, Pi0=1e4, d0=0.05, omega=35.0), flow=True, base=True)
    rng = np.random.default_rng(20211115)
    y = np.r_[m.q0[m.free], np.zeros(m.n_free)] + 0.01 * rng.standard_normal(2 * m.n_free)
    return m, m.first_order(), y


def _central(fun, y, cols, h):
    out = []
    for j in cols:
        e = np.zeros_like(y)
        e[j] = h
        out.append((fun(y + e) - fun(y - e)) / (2 * h))
    return np.array(out).T


def test_jacobian_is_df_dy(forced):
    """Every column against central differences of f (h = 1e-6: truncation ~ h^2 |f'''|,
    round-off ~ 1e-16 |f| / h, together below 1e-8 of max |J|)."""
    m, f, y = forced
    J = _core.Variational(f).jacobian(0.3, y)
    fd = _central(lambda z: f(0.3, z), y, range(y.size), 1e-6)
    assert np.abs(J - fd).max() <= 1e-8 * np.abs(J).max()
    # the structure [[0, I], [., .]]
    n = m.n_free
    assert np.array_equal(J[:n, :n], np.zeros((n, n)))
    assert np.array_equal(J[:n, n:], np.eye(n))


def test_monodromy_is_the_derivative_of_the_rk4_map(forced):
    """Phi over 200 RK4 steps equals central differences of FirstOrder.rk4's map (columns
    of q and of qd; dynamics.simulate's RK4 run), to 1e-6 of max |Phi| (the differences' own
    error), and the state equals rk4's bit for bit."""
    m, f, y = forced
    dt, steps = 2e-4, 200

    def period_map(z):
        return dynamics.simulate(m, z, 0.1 + steps * dt, Options(dt=dt, every=0.0), t0=0.1).y

    yT, Phi, done, ok = _core.Variational(f).monodromy(y, t0=0.1, dt=dt, nsteps=steps)
    assert ok and done == steps
    assert np.array_equal(yT, period_map(y))
    cols = [0, 7, m.n_free - 1, m.n_free, m.n_free + 20, 2 * m.n_free - 1]
    fd = _central(period_map, y, cols, 1e-6)
    assert np.abs(Phi[:, cols] - fd).max() <= 1e-6 * np.abs(Phi).max()


def test_benettin_logs_at_an_equilibrium_are_the_rk4_growth_factors():
    """At the static state of the unforced pipe (u = 5) J is constant and equals the eigen
    analysis' state matrix; with every direction (k = 2 nf) re-orthonormalised each step
    the QR logs of one step sum to ln |det R(h J)| = sum_i ln |R(h lambda_i)| (R the RK4
    polynomial: not int tr J dt, which RK4's damping of the stiff axial modes does not keep).
    Tolerance 1e-9 relative (eigenvalue round-off); the rows come back orthonormal."""
    from ancfpipe.statics import continuation
    from ancfpipe.timestep import rk4_amplification

    m = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    q = continuation(m, [5.0]).q[0][m.free]
    m = m.at(u=5.0)
    n, dt, steps = m.n_free, 2e-4, 20
    y = np.r_[q, np.zeros(n)]
    v = _core.Variational(m.first_order())
    J = v.jacobian(0.0, y)
    M, C, K = m.linearised(q)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    assert np.abs(J - A).max() <= 1e-9 * np.abs(A).max()
    logs, yT, V, done, ok = v.benettin(y, np.eye(2 * n), t0=0.0, dt=dt, nsteps=steps, every=1)
    assert ok and done == steps and logs.shape == (steps, 2 * n)
    expected = np.log(rk4_amplification(dt * np.linalg.eigvals(J))).sum()
    assert np.allclose(logs.sum(axis=1), expected, rtol=1e-9, atol=1e-9)
    assert np.abs(V @ V.T - np.eye(2 * n)).max() < 1e-12
    assert np.abs(yT - y).max() < 1e-9  # the equilibrium stays put


def test_bad_shapes_are_refused(forced):
    m, f, y = forced
    v = _core.Variational(f)
    with pytest.raises(ValueError, match="values"):
        v.monodromy(y[:-1], t0=0.0, dt=1e-4, nsteps=1)
    with pytest.raises(ValueError, match="every"):
        v.benettin(y, np.eye(y.size)[:1].copy(), t0=0.0, dt=1e-4, nsteps=10, every=0)
