# SPDX-License-Identifier: MIT
"""Lyapunov exponents from the variational equations (Benettin et al. 1980), in the core.

The state y = [q_free, qd_free] and k tangent vectors are stepped together by the paper's
RK4 with the exact Jacobian (``Variational``, runtime/_variational.pxi) and
re-orthonormalised (QR by modified Gram-Schmidt) every ``renorm`` steps; the exponents are
the time averages of the logs of the QR diagonal. Exponents are per unit dimensionless time
tau (eq. 4); ``per_period`` multiplies by the forcing period.

Confidence interval: batch means. The logs after an alignment time are cut into ``batches``
consecutive batches of equal duration; each batch gives a rate, and the half-width is
t_{(1+c)/2, B-1} s_B / sqrt(B) (Student t, s_B the batches' standard deviation). Batches
much longer than the correlation time of the local growth rates make them nearly
independent; the default of 10 batches over a run of many forcing (or oscillation) periods
does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._core import Variational
from .dynamics import simulate
from .errors import ComputationError, InputError
from .model import Model
from .record import BLOW_UP
from .stepping import Options
from .timestep import StepChoice, choose_step, steps_covering, steps_in


@dataclass(frozen=True)
class Exponents:
    """Lyapunov exponents with their confidence interval.

    Attributes:
        value: (k,) exponents, largest first (1 / unit time of the logs).
        half_width: (k,) half-widths of the ``confidence`` interval (batch means).
        batch: (B, k) the batch rates. running: (n, k) running averages after the alignment
            time, at times ``times`` (the convergence curve).
        duration: averaged time. aligned: time dropped before averaging.
        confidence: level of the interval.
    """

    value: np.ndarray
    half_width: np.ndarray
    batch: np.ndarray
    running: np.ndarray
    times: np.ndarray
    duration: float
    aligned: float
    confidence: float

    @property
    def largest(self) -> float:
        """The largest exponent (per unit dimensionless time)."""
        return float(self.value[0])

    def sign(self, i: int = 0) -> int:
        """+1 / -1 if exponent i is positive / negative beyond its interval, else 0."""
        v, h = float(self.value[i]), float(self.half_width[i])
        return 1 if v - h > 0 else -1 if v + h < 0 else 0

    def to_dict(self) -> dict:
        """JSON-ready summary (no per-step arrays)."""
        return {"exponents": [float(v) for v in self.value],
                "half_width": [float(h) for h in self.half_width],
                "confidence": self.confidence, "batches": int(self.batch.shape[0]),
                "duration": float(self.duration), "aligned": float(self.aligned),
                "method": "Benettin QR, exact tangent; CI from batch means (Student t)"}


def from_logs(logs: np.ndarray, interval: float, align: float = 0.0, batches: int = 10,
              confidence: float = 0.95) -> Exponents:
    """Exponents and their batch-means interval from QR logs.

    Args:
        logs: (n, k) ln R_rr of successive re-orthonormalisations, ``interval`` apart in time.
        interval: the time between two re-orthonormalisations.
        align: time dropped at the start (the tangent vectors turning onto the leading
            directions).
        batches: number of batch means (>= 2); the averaged part is cut into this many.
        confidence: the level of the interval (Student t over the batch means).
    """
    logs = np.atleast_2d(np.asarray(logs, float))
    skip = steps_covering(align, interval)
    used = logs[skip:]
    per = used.shape[0] // batches
    if batches < 2 or per < 1:
        raise InputError("lyapunov.batches", f"{used.shape[0]} re-orthonormalisations after the "
                         f"alignment time cannot make {batches} batches (need >= 2 and one "
                         "each)", "integrate longer or renormalise more often")
    used = used[:per * batches]
    rates = used.reshape(batches, per, -1).sum(axis=1) / (per * interval)
    value = used.sum(axis=0) / (used.shape[0] * interval)
    spread = rates.std(axis=0, ddof=1)
    from scipy import stats  # here: scipy.stats costs 0.4-0.6 s to import

    half = stats.t.ppf(0.5 + confidence / 2, batches - 1) * spread / math.sqrt(batches)
    n = np.arange(1, used.shape[0] + 1)[:, None]
    running = np.cumsum(used, axis=0) / (n * interval)
    times = skip * interval + n[:, 0] * interval
    return Exponents(value, half, rates, running, times, used.shape[0] * interval,
                     skip * interval, confidence)


def lyapunov(model: Model, y0: np.ndarray, duration: float, t0: float = 0.0, k: int = 1,
             transient: float = 0.0, align: float | None = None, renorm: float | None = None,
             batches: int = 10, step: StepChoice | None = None, seed: int = 0,
             confidence: float = 0.95) -> tuple[Exponents, np.ndarray, float]:
    """The first k Lyapunov exponents of the motion from y0 = [q_free, qd_free] at t0.

    The state is first stepped for ``transient`` (plain RK4), then state and k tangent
    vectors (random orthonormal start, ``seed``) for ``duration``, re-orthonormalised every
    ``renorm`` (default: the forcing period when forced, else 0.05; rounded to whole steps).
    ``align`` (default duration / 10) is dropped before averaging. The step is the RK4 step
    of dynamics.choose_step at y0 (dividing the forcing period when forced).

    Returns:
        (exponents per unit time, final state, final time).
    """
    n = model.n_free
    y0 = np.array(y0, dtype=float)
    if y0.shape != (2 * n,):
        raise ValueError(f"y0 needs {2 * n} values")
    if not 1 <= k <= 2 * n:
        raise InputError("lyapunov.k", f"{k} exponents asked of a system of dimension {2 * n}",
                         f"use 1 <= k <= {2 * n}")
    forced = model.base and model.params.d0 != 0.0
    period = 2 * math.pi / model.params.omega if forced else None
    if step is None:
        step = choose_step(model, y0[:n], period=period)
    h = step.dt
    every = max(1, steps_in(renorm if renorm is not None else (period or 0.05), h))
    t = t0
    if transient > 0.0:
        steps = steps_covering(transient, h)
        try:
            y0 = simulate(model, y0, t0 + steps * h, Options(step=step, every=0.0), t0=t0).y
        except ComputationError as err:
            err.add_note("in the transient before the Lyapunov exponents")
            raise
        t = t0 + steps * h
    rhs = model.first_order()
    rng = np.random.default_rng(seed)
    V0 = np.ascontiguousarray(np.linalg.qr(rng.standard_normal((2 * n, k)))[0].T)
    nsteps = every * max(1, int(round(duration / (every * h))))
    logs, y, _, done, ok = Variational(rhs).benettin(y0, V0, t0=t, dt=h, nsteps=nsteps,
                                                     every=every, bound=BLOW_UP)
    if not ok:
        raise ComputationError(f"the motion or its tangent blew up at t = {t + done * h:.6g} "
                               "(check u and d0, or renormalise more often)")
    interval = every * h
    est = from_logs(logs, interval, duration / 10 if align is None else align, batches,
                    confidence)
    return est, y, t + nsteps * h
