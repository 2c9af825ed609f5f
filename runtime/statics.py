# SPDX-License-Identifier: MIT
"""Static equilibria, eq. (7): Newton-Raphson with the analytic tangent and continuation in u."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .errors import ComputationError
from .model import Model


@dataclass(frozen=True)
class StaticPath:
    """Equilibria along u.

    Attributes:
        u: flow velocities of the requested states.
        q: (n_u, n_coords) full coordinates of each equilibrium.
        residual: max |K_u q + f_el(q)| on the free coordinates at each state.
        steps: continuation steps taken (accepted), for the record.
    """

    u: np.ndarray
    q: np.ndarray
    residual: np.ndarray
    steps: int


def newton(model: Model, q_free: np.ndarray, tol: float = 1e-10, max_iter: int = 25,
           raise_on_fail: bool = True) -> tuple[np.ndarray, list[float], bool]:
    """Solve K_u q + f_el(q) = 0 (eq. 7) at the model's current u.

    Converged when max |residual| <= tol (absolute, dimensionless force; roundoff is about
    1e-12 at Pi0 = 1e4). Steps are halved (up to 6 times) while they do not reduce the
    residual. Returns (q_free, residual history, converged).
    """
    q = np.array(q_free, dtype=float)
    r = model.static_residual(q)
    history = [float(np.abs(r).max())]
    for _ in range(max_iter):
        if history[-1] <= tol:
            return q, history, True
        if not np.all(np.isfinite(r)):
            break
        dq = sla.solve(model.static_tangent(q), -r, check_finite=False)
        for _halving in range(7):
            trial = q + dq
            r_trial = model.static_residual(trial)
            n_trial = float(np.abs(r_trial).max())
            if np.isfinite(n_trial) and n_trial < max(history[-1], 1e3 * tol):
                break
            dq *= 0.5
        q, r = trial, r_trial
        history.append(n_trial)
    ok = history[-1] <= tol
    if not ok and raise_on_fail:
        raise ComputationError(
            f"Newton did not converge at u = {model.params.u:.6g}: residual history "
            + ", ".join(f"{h:.2e}" for h in history)
            + f" (tolerance {tol:.1e}); try a smaller numerics.u_step")
    return q, history, ok


def continuation(model: Model, targets: Sequence[float], u_step: float = 0.25,
                 tol: float = 1e-10, u_start: float = 0.0, q_start: np.ndarray | None = None,
                 min_step: float = 1e-5,
                 progress: Callable[[float], None] | None = None) -> StaticPath:
    """Follow the equilibrium from (u_start, q_start) through increasing target velocities.

    The step in u is at most ``u_step``, halved when Newton fails, and the predictor is the
    path tangent dq/du = -K^-1 dR/du (docs/model.md row 10: a jump of 1 in u fails near u = 9).
    The model's u is left at the last target. Raises ComputationError if the step collapses.
    """
    targets = np.asarray(sorted(float(t) for t in targets))
    if targets.size and targets[0] < u_start - 1e-14:
        raise ValueError(f"targets must be >= u_start = {u_start}")
    q = model.q0[model.free].copy() if q_start is None else np.array(q_start, dtype=float)
    u = float(u_start)
    model.set(u=u)
    q, _, _ = newton(model, q, tol)
    states, norms, steps = [], [], 0
    for target in targets:
        h = min(u_step, target - u)
        while u < target - 1e-14:
            h = min(h, target - u)
            u_new = target if target - u - h < 1e-12 else u + h
            pred = q + (u_new - u) * _path_tangent(model, q) if model.flow and u > 0 else q
            model.set(u=u_new)
            q_new, _, ok = newton(model, pred, tol, raise_on_fail=False)
            if not ok:
                model.set(u=u)
                h *= 0.5
                if h < min_step:
                    newton(model, pred, tol)  # raises with the residual history
                continue
            q, u, steps = q_new, u_new, steps + 1
            h = min(u_step, 2.0 * h)
            if progress is not None:
                progress(u)
        model.set(u=float(target))
        r = float(np.abs(model.static_residual(q)).max())
        states.append(model.full(q))
        norms.append(r)
    return StaticPath(targets, np.array(states).reshape(len(states), -1), np.array(norms), steps)


def _path_tangent(model: Model, q: np.ndarray) -> np.ndarray:
    """dq/du along the equilibrium path at the model's current u."""
    return -sla.solve(model.static_tangent(q), model.static_du(q), check_finite=False)
