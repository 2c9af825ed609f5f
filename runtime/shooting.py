# SPDX-License-Identifier: MIT
"""Periodic orbits by shooting, their Floquet multipliers and how they lose stability.

The period map P(y0) = y(t0 + T) of the paper's fixed-step RK4 is differentiated exactly by
the variational equations in the core (``Variational.monodromy``, the derivative of
the discrete map), and Newton solves P(y0) = y0:

- forced motion: T = n 2 pi / omega (period-n), t0 the forcing phase;
    (Phi - I) dy = y0 - P(y0);
- the autonomous limit cycle (no forcing): T unknown, with the phase condition
  f(y_r) . (y0 - y_r) = 0 through the previous iterate y_r (the Poincare plane across the
  flow there), and dP/dT = f(P(y0)); the step dt = T / N with N fixed, so the period is
  continuous.

Floquet multipliers are the eigenvalues of Phi = dP/dy0: inside the unit circle stable. The
kind of loss of stability is read from the critical multipliers (those on or outside the
unit circle, the trivial multiplier 1 of an autonomous orbit excepted): a real one through
+1 is a fold (cyclic fold, or pitchfork with symmetry), through -1 a period doubling, a
complex pair a Neimark-Sacker (torus) bifurcation. Time is dimensionless (tau of eq. 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._core import FirstOrder, Variational
from .dynamics import simulate
from .errors import ComputationError, InputError
from .model import Model
from .record import BLOW_UP
from .stepping import Options
from .timestep import choose_step, steps_in

UNIT_TOL = 1e-6  # |mu| within this of 1 counts as on the unit circle


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit of eq. (5) found by shooting.

    Attributes:
        y0: state [q_free, qd_free] at t0 on the orbit. t0: its time (the forcing phase).
        period: T (dimensionless). steps: RK4 steps per period; dt = period / steps.
        monodromy: Phi = dP/dy0 (2 nf x 2 nf). multipliers: its eigenvalues, largest modulus
            first. autonomous: the period was an unknown (limit cycle).
        iterations: Newton iterations. residual: max |P(y0) - y0| / max(1, max |y0|).
        floquet: the stability verdict of ``floquet``.
    """

    y0: np.ndarray
    t0: float
    period: float
    steps: int
    monodromy: np.ndarray
    multipliers: np.ndarray
    autonomous: bool
    iterations: int
    residual: float
    floquet: dict

    @property
    def dt(self) -> float:
        """The RK4 step of the period map (period / steps)."""
        return self.period / self.steps

    @property
    def stable(self) -> bool:
        """True if every non-trivial Floquet multiplier is inside the unit circle."""
        return bool(self.floquet["stable"])


def floquet(multipliers: np.ndarray, autonomous: bool, tol: float = UNIT_TOL) -> dict:
    """Stability from Floquet multipliers, JSON-ready.

    The trivial multiplier of an autonomous orbit (the one closest to +1) is set aside and
    reported with its distance from 1. Critical multipliers: |mu| >= 1 - tol among the rest.
    ``kind``: None (stable), "fold" (real, through +1), "period-doubling" (real, through
    -1), "neimark-sacker" (complex pair); the largest critical multiplier decides.
    """
    mu = np.asarray(multipliers, complex)
    rest = np.ones(mu.size, bool)
    out: dict = {}
    if autonomous:
        i = int(np.argmin(np.abs(mu - 1.0)))
        rest[i] = False
        out["trivial"] = [float(mu[i].real), float(mu[i].imag)]
        out["trivial_error"] = float(abs(mu[i] - 1.0))
    others = mu[rest]
    order = np.argsort(-np.abs(others))
    others = others[order]
    lead = others[0]
    out["max_modulus"] = float(abs(lead))
    out["leading"] = [float(lead.real), float(lead.imag)]
    critical = others[np.abs(others) >= 1.0 - tol]
    out["stable"] = bool(critical.size == 0)
    if critical.size == 0:
        out["kind"] = None
    elif abs(lead.imag) > tol * max(1.0, abs(lead)):
        out["kind"] = "neimark-sacker"
        out["angle"] = float(abs(np.angle(lead)))  # rad per period: the new frequency
    else:
        out["kind"] = "fold" if lead.real > 0 else "period-doubling"
    out["critical"] = [[float(z.real), float(z.imag)] for z in critical]
    return out


def period_map(model: Model, y0: np.ndarray, t0: float, period: float, steps: int,
               rhs: FirstOrder | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(P(y0), Phi) over ``steps`` RK4 steps of period / steps from t0."""
    rhs = model.first_order() if rhs is None else rhs
    yT, Phi, done, ok = Variational(rhs).monodromy(np.asarray(y0, float), t0=t0,
                                                   dt=period / steps, nsteps=steps,
                                                   bound=BLOW_UP)
    if not ok:
        raise ComputationError(f"the motion blew up at t = {t0 + done * period / steps:.6g} "
                               "within one period of the shooting guess; start from a state "
                               "closer to the orbit (a longer transient)")
    return yT, Phi


def _forced(model: Model) -> bool:
    return bool(model.base and model.params.d0 != 0.0)


def shoot(model: Model, y_guess: np.ndarray, t0: float = 0.0, periods: int = 1,
          period: float | None = None, steps: int | None = None, tol: float = 1e-10,
          max_iter: int = 12) -> PeriodicOrbit:
    """Newton on the period map from ``y_guess`` (a state near the orbit at t0).

    Forced models (d0 != 0): T = ``periods`` forcing periods (period-n), t0 the phase.
    Unforced: the autonomous limit cycle, ``period`` the guess of T (required). ``steps``
    per period: default from dynamics.choose_step (RK4 at 0.8 of its limit). Converged when
    max |P(y0) - y0| <= tol max(1, max |y0|) (and, autonomous, the period's update below tol
    T). Raises ComputationError if Newton does not converge within ``max_iter``.
    """
    n = model.n_free
    y = np.array(y_guess, dtype=float)
    if y.shape != (2 * n,):
        raise ValueError(f"y_guess needs {2 * n} values")
    autonomous = not _forced(model)
    if autonomous:
        if period is None or not period > 0:
            raise InputError("shooting.period", "an unforced limit cycle needs a guess of its "
                             "period", "give the period of a long run (e.g. from its zero "
                             "crossings)")
        T = float(period)
    else:
        if periods < 1:
            raise InputError("shooting.periods", f"{periods} forcing periods",
                             "use 1 for period-1, n for period-n")
        T = periods * 2 * math.pi / model.params.omega
    if steps is None:
        steps = steps_in(T, choose_step(model, y[:n], period=T).dt)
    rhs = model.first_order()
    history = []
    for it in range(1, max_iter + 1):
        yT, Phi = period_map(model, y, t0, T, steps, rhs)
        R = yT - y
        scale = max(1.0, float(np.abs(y).max()))
        res = float(np.abs(R).max()) / scale
        history.append(res)
        if autonomous:
            f_end = rhs(t0 + T, yT)
            f_ref = rhs(t0, y)
            A = np.zeros((2 * n + 1, 2 * n + 1))
            A[:2 * n, :2 * n] = Phi - np.eye(2 * n)
            A[:2 * n, 2 * n] = f_end
            A[2 * n, :2 * n] = f_ref
            d = np.linalg.solve(A, np.r_[-R, 0.0])
            dy, dT = d[:2 * n], float(d[2 * n])
        else:
            dy, dT = np.linalg.solve(Phi - np.eye(2 * n), -R), 0.0
        if res <= tol and abs(dT) <= tol * T:
            break
        y = y + dy
        T = T + dT
        if not T > 0 or not np.all(np.isfinite(y)):
            raise ComputationError("shooting diverged (non-finite state or period <= 0); "
                                   "start from a state closer to the orbit")
    else:
        raise ComputationError(
            f"shooting did not converge in {max_iter} Newton iterations (relative residuals "
            f"{', '.join(f'{r:.2g}' for r in history[-4:])}); start from a state closer to "
            "the orbit (a longer transient) or raise max_iter")
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    return PeriodicOrbit(y, t0, T, steps, Phi, mu, autonomous, it, res,
                         floquet(mu, autonomous))


def orbit_tip(model: Model, orbit: PeriodicOrbit) -> tuple[np.ndarray, np.ndarray]:
    """(t, tip (X, Y)) at every RK4 step over one period of the orbit (the full tip
    coordinates, not relative to the reference)."""
    try:
        r = simulate(model, orbit.y0, orbit.t0 + (orbit.steps + 1) * orbit.dt,
                     Options(dt=orbit.dt), t0=orbit.t0)
    except ComputationError as err:
        err.add_note("the orbit replayed: shoot it again")
        raise
    return r.t, r.tip
