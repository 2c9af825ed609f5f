# SPDX-License-Identifier: MIT
"""The time step: the RK4 stability limit of eq. (5)'s linearisation and the step choice.

The step is checked against the RK4 stability region for every eigenvalue of the linearised
system at the start state (docs/model.md, "Stiffness and the RK4 step": |lambda|max grows
with Pi0 and the mesh, and RK4 is stable up to about 2.83/|lambda|max); the implicit methods
take theirs by accuracy from the lowest modes. Time is dimensionless (tau of eq. 4).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from . import defaults as D
from .defaults import Numerics
from .eigen import spectrum
from .errors import InputError
from .model import Model

log = logging.getLogger("ancfpipe")
IMPLICIT = ("hht", "genalpha", "newmark")  # step chosen by accuracy (choose_step)


def steps_covering(span: float, h: float) -> int:
    """The fewest whole steps h that cover ``span`` (a span within 1e-9 steps of a whole
    number of them counts as that number): the first step at or after a time, or the
    whole forcing periods that cover a transient."""
    return math.ceil(span / h - 1e-9)


def step_onto(period: float, h: float) -> float:
    """The largest step at most h that divides ``period`` (the forcing period): every
    sample then falls on the same forcing phase."""
    return period / steps_covering(period, h)


def steps_in(span: float, h: float) -> int:
    """The whole number of steps h in ``span``, which h divides (to round-off)."""
    return int(round(span / h))


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def rk4_step_limit(lam: np.ndarray) -> float:
    """Largest h with |R(h lambda)| <= 1 for every stable eigenvalue lambda (bisection).

    Eigenvalues with Re lambda >= 0 (neutral or physically unstable modes) are held to the
    imaginary-axis limit 2 sqrt(2)/|lambda|; they are never the stiff ones.
    """
    lam = lam[np.abs(lam) > 1e-12]
    stiff = lam[np.abs(lam) >= 0.05 * np.abs(lam).max()]
    h_max = np.inf
    neutral = stiff[stiff.real >= 0]
    if neutral.size:
        h_max = 2 * math.sqrt(2) / float(np.abs(neutral).max())
    z = stiff[stiff.real < 0]
    if z.size:  # the same bisection for every z at once
        lo, hi = np.zeros(z.size), 3.0 / np.abs(z)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            ok = rk4_amplification(mid * z) <= 1.0 + 1e-12
            lo = np.where(ok, mid, lo)
            hi = np.where(ok, hi, mid)
        h_max = min(h_max, float(lo.min()))
    return float(h_max)


def largest_magnitude(M: np.ndarray, C: np.ndarray, K: np.ndarray, iterations: int = 40
                      ) -> float:
    """An estimate of |lambda|max of the state matrix A = [[0, I], [-M^-1 K, -M^-1 C]]
    (eq. 9) by power iteration from a fixed start: the geometric mean of the growth factors
    ||A x|| / ||x|| over the last half of ``iterations`` (a single factor overshoots by orders
    of magnitude, A being far from normal; the mean settles within a few per cent of
    |lambda|max: the L-pipe, u = 0..8). It only names the RK4 limit in an implicit step's
    note and StepChoice.rho."""
    n = M.shape[0]
    X = -np.linalg.solve(M, np.hstack([K, C]))
    x = np.cos(np.arange(2 * n) * 1.3) + 0.1
    x /= np.linalg.norm(x)
    logs = []
    for _ in range(iterations):
        y = np.concatenate([x[n:], X @ x])
        size = float(np.linalg.norm(y))
        if not (size > 0.0 and math.isfinite(size)):
            break
        logs.append(math.log(size))
        x = y / size
    if not logs:
        return 0.0
    return math.exp(sum(logs[len(logs) // 2:]) / len(logs[len(logs) // 2:]))


@dataclass(frozen=True)
class StepChoice:
    """The time step and why.

    Attributes:
        dt: step used. dt_max: RK4 stability limit at the start state. rho: |lambda|max.
        stiffness: |lambda|max / smallest nonzero |lambda|. note: a sentence for the user.
    """

    dt: float
    dt_max: float
    rho: float
    stiffness: float
    note: str


def choose_step(model: Model, q_free: np.ndarray, dt: float | None = None,
                safety: float = D.RK4_SAFETY, period: float | None = None,
                integrator: str = D.INTEGRATOR,
                steps_per_period: int = D.STEPS_PER_PERIOD,
                u: float | None = None) -> StepChoice:
    """Choose the step: RK4 at safety * dt_max (dt > dt_max refused); the implicit methods
    (HHT, generalized-alpha, Newmark) by accuracy, the same rule for all.

    RK4 needs every eigenvalue (the dense eigen analysis, rk4_step_limit); the implicit
    methods only the 4 lowest modes (eigen.spectrum(count=4)), with rho = |lambda|max
    estimated (largest_magnitude) and dt_max = 2 sqrt(2) / rho reported as an estimate.

    Implicit: 2 pi / (steps_per_period * omega_fast), omega_fast the larger of the 4th lowest |w|
    and twice the forcing frequency. With ``period`` the step divides it exactly. ``u``:
    the flow velocity (default the model's; the model is not changed).
    """
    if integrator in IMPLICIT:  # only the lowest 4 modes set the step: no dense solve
        spec = spectrum(model, q_free, u=u, count=4)
        rho = max(largest_magnitude(*model.at(u=u).linearised(q_free)),
                  float(np.abs(spec.lam).max()))
        mag = np.abs(spec.lam)
        low = float(mag[mag > 1e-9 * rho].min())
        dt_max = 2 * math.sqrt(2) / rho  # about (the imaginary-axis limit)
        fast = float(np.sort(np.abs(spec.w))[min(3, spec.w.size - 1)])
        if period is not None:
            fast = max(fast, 2.0 * 2 * math.pi / period)
        step = float(dt) if dt is not None else 2 * math.pi / (steps_per_period * fast)
        if period is not None:
            step = step_onto(period, step)
        name = {"hht": "HHT", "genalpha": "generalized-alpha", "newmark": "Newmark"}[integrator]
        note = (f"{name} step {step:.3g} ({2 * math.pi / (fast * step):.3g} steps per period of "
                f"omega = {fast:.3g}; the RK4 limit would be about {dt_max:.3g})")
        log.info(note)
        return StepChoice(step, math.inf, rho, rho / low, note)
    spec = spectrum(model, q_free, u=u)
    lam = spec.lam
    mag = np.abs(lam)
    rho = float(mag.max())
    low = float(mag[mag > 1e-9 * rho].min())
    dt_max = rk4_step_limit(lam)
    if integrator != "rk4":
        raise InputError("integrator", f"unknown integrator {integrator!r}",
                         f"use one of {', '.join(D.INTEGRATORS)}")
    if dt is not None:
        if dt > dt_max:
            raise InputError("dt", f"{dt:.4g} is above the RK4 stability limit {dt_max:.4g} "
                             f"(|lambda|max = {rho:.4g})",
                             f"use dt <= {dt_max:.4g}, or leave dt out for {safety} of the limit")
        step = float(dt)
    else:
        step = safety * dt_max
    if period is not None:
        step = step_onto(period, step)
    ratio = rho / low
    note = (f"RK4 step {step:.3g} (limit {dt_max:.3g}, |lambda|max {rho:.3g})")
    if ratio > 1e3:
        note += (f"; stiff: |lambda|max/|lambda|min = {ratio:.3g}, the step is set by the axial "
                 f"(Pi0) modes, {2 * math.pi / (low * step):.3g} steps per slowest period")
    log.info(note)
    return StepChoice(step, dt_max, rho, ratio, note)


def step_for(numerics: Numerics, model: Model, q_free: np.ndarray, dt: float | None,
             period: float | None = None) -> StepChoice:
    """choose_step with the integrator settings of ``numerics``."""
    return choose_step(model, q_free, dt, period=period, integrator=numerics.integrator,
                       steps_per_period=numerics.steps_per_period)
