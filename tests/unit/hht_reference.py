# SPDX-License-Identifier: MIT
"""An independent HHT-alpha (Hilber, Hughes and Taylor 1977) for the tests, in NumPy.

Full Newton on the accelerations with dense matrices: F(q, v, t) from the generated residual
kernel (Model.residual at qdd = 0; the compiled loop composes F from the roles instead), the
iteration matrix M + (1 + alpha) gamma h C + (1 + alpha) beta h^2 K from Model.linearised (C
and the flow's K are constant: the flow is linear in q and qd). The algorithm of the former
FirstOrder.hht: predictor a_{n+1} = a_n, then, if Newton fails, the constant-displacement
one q_{n+1} = q_n; converged when max |beta h^2 delta a| <= tol; F_{n+1} evaluated at the
accepted state (``consistent``: from the step's equation, as the compiled loop does).
"""

from __future__ import annotations

import numpy as np


def hht(model, y0, t0: float, h: float, nsteps: int, alpha: float, *, watch=(), every=1,
        start=0, tol=1e-10, max_iter=12, consistent=False):
    """(record times, records of y[watch] at steps start, start + every, ... < nsteps, the
    final y, Newton iterations) of nsteps HHT steps of h from y0 at t0."""
    n = model.n_free
    free = model.free
    gam, bet = 0.5 - alpha, 0.25 * (1.0 - alpha) ** 2
    M, C, _ = model.linearised(y0[:n])

    def force(q, v, t):
        qd = np.zeros(model.pipe.n_coords)
        qd[free] = v
        return model.residual(model.full(q), qd, None, t)[free]

    def newmark(q, v, a, a1):
        return (q + h * v + h * h * ((0.5 - bet) * a + bet * a1),
                v + h * ((1.0 - gam) * a + gam * a1))

    q, v = np.array(y0[:n], float), np.array(y0[n:], float)
    F_old = force(q, v, t0)
    a = np.linalg.solve(M, -F_old)
    times, rows, iterations = [], [], 0
    for s in range(nsteps):
        if s >= start and (s - start) % every == 0:
            times.append(t0 + s * h)
            rows.append(np.r_[q, v][list(watch)])
        t1 = t0 + (s + 1) * h
        for attempt in range(2):
            a1 = a.copy() if attempt == 0 else -(v / (bet * h) + (0.5 - bet) / bet * a)
            converged = False
            for _ in range(max_iter):
                q1, v1 = newmark(q, v, a, a1)
                R = M @ a1 + (1.0 + alpha) * force(q1, v1, t1) - alpha * F_old
                J = (M + (1.0 + alpha) * gam * h * C
                     + (1.0 + alpha) * bet * h * h * model.linearised(q1)[2])
                d = np.linalg.solve(J, R)
                a1 -= d
                iterations += 1
                if np.abs(bet * h * h * d).max() <= tol:
                    converged = True
                    break
            if converged:
                break
        else:
            raise AssertionError(f"reference HHT: Newton failed at step {s}")
        q1, v1 = newmark(q, v, a, a1)
        F_old = (-(M @ a1 - alpha * F_old) / (1.0 + alpha) if consistent
                 else force(q1, v1, t1))
        q, v, a = q1, v1, a1
    return (np.array(times), np.array(rows).reshape(len(times), len(watch)), np.r_[q, v],
            iterations)
