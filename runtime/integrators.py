# SPDX-License-Identifier: MIT
"""Time integration of eq. (5) by method and tolerance: generalized-alpha (Chung and Hulbert
1993) with local error control, its HHT and Newmark special cases, and the paper's RK4.

The loops are compiled (``genalpha`` in runtime/_integrate.pxi, ``FirstOrder.rk4``);
this module picks the coefficients, maps the user's ``tolerance`` (relative error of the
reported response quantities) to the loop's local tolerance, and estimates the error reached
by a second run (Richardson): see ``integrate``. Time is dimensionless (tau of eq. 4).
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._core import genalpha
from .errors import ComputationError, InputError
from .model import Model
from .record import BLOW_UP, tip_slots
from .spectra import STATIC_AMPLITUDE, dominant_frequency
from .timestep import choose_step

METHODS = ("genalpha", "hht", "newmark", "rk4")
LOCAL_PER_TOLERANCE = 0.2  # local atol = this * tolerance * tip range (u = 8: error ~ tolerance / 2)
#: Smallest tip-X range (dimensionless, a fraction of the pipe length) that errors are taken
#: relative to: below it the tolerance is absolute (an error of at most tolerance * 1e-3 L). Without the floor a motion that dies out
#: (range -> 0) drove the local tolerance to zero and the run to its step limit (580 s at u = 5).
RANGE_FLOOR = 1e-3
ORDER = {"genalpha": 2, "hht": 2, "newmark": 2, "rk4": 4}
#: Largest cut of the local tolerance per retry when the estimate misses the tolerance.
MAX_CUT = 8.0
# rho_inf for which the local error control works (u = 8 limit cycle, tolerance 1e-3: 7000
# steps for 0.5..0.92; 0.95 and 1 (Newmark): 200000, the estimate then sees the barely damped
# axial modes in a_{n+1} - a_n; 0: 740000, a_n lags the acceleration by a whole step)
ADAPTIVE_RHO = (0.5, 0.92)


def genalpha_parameters(rho_inf: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of Chung and Hulbert (1993) for spectral radius at
    infinity rho_inf in [0, 1] (their eq. 25 and 17, 20, residual weights as in genalpha):
    second order, unconditionally stable, least low-frequency dissipation for that rho_inf."""
    if not 0.0 <= rho_inf <= 1.0:
        raise InputError("numerics.rho_inf", f"{rho_inf!r} is outside [0, 1]",
                         "use a value in [0, 1] (1: no damping, 0: asymptotic annihilation)")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    return am, af, gamma, 0.25 * (1.0 - am + af) ** 2


def hht_parameters(alpha: float) -> tuple[float, float, float, float]:
    """HHT-alpha as generalized-alpha: alpha_m = 0, alpha_f = -alpha, alpha in [-1/3, 0]
    (rho_inf = (1 + alpha) / (1 - alpha)); FirstOrder.hht is this case."""
    if not -1.0 / 3.0 <= alpha <= 0.0:
        raise InputError("numerics.hht_alpha", f"{alpha!r} is outside [-1/3, 0]",
                         "use a value in [-1/3, 0]")
    return 0.0, -alpha, 0.5 - alpha, 0.25 * (1.0 - alpha) ** 2


def coefficients(method: str, rho_inf: float = 0.9, alpha: float = -0.05
                 ) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of an implicit method; Newmark is average acceleration."""
    if method == "genalpha":
        return genalpha_parameters(rho_inf)
    if method == "hht":
        return hht_parameters(alpha)
    if method == "newmark":
        return 0.0, 0.0, 0.5, 0.25
    raise InputError("numerics.integrator", f"unknown method {method!r}",
                     f"use one of {', '.join(METHODS)}")


def spectral_radius(rho_inf: float, omega_h: float) -> float:
    """Spectral radius of the generalized-alpha amplification matrix for the undamped linear
    oscillator x'' + w^2 x = 0 at w h = omega_h (Chung and Hulbert 1993, eq. 13)."""
    am, af, g, b = genalpha_parameters(rho_inf)
    return float(np.abs(np.linalg.eigvals(amplification(am, af, g, b, omega_h))).max())


def amplification(am: float, af: float, g: float, b: float, wh: float) -> np.ndarray:
    """Amplification matrix of (x, h v, h^2 a) for x'' + w^2 x = 0, h = 1, w = wh."""
    w2 = wh * wh
    # unknowns at n+1: x1 = x + v + (1/2 - b) a + b a1, v1 = v + (1 - g) a + g a1,
    # (1 - am) a1 + am a + w2 ((1 - af) x1 + af x) = 0  -> solve for a1 linearly
    A = np.zeros((3, 3))
    for j, e in enumerate(np.eye(3)):
        x, v, a = e
        a1 = -(am * a + w2 * ((1 - af) * (x + v + (0.5 - b) * a) + af * x)) / (
            (1 - am) + w2 * (1 - af) * b)
        A[:, j] = [x + v + (0.5 - b) * a + b * a1, v + (1 - g) * a + g * a1, a1]
    return A


@dataclass
class Integration:
    """A time history and how it was computed.

    Attributes:
        t, tip, tip_rate: uniform record times, tip (X, Y) and its rate (n, 2).
        strobe_t, strobe_tip: times t0 + k period (>= record_from) and the tip there (k, 2).
        y: final state [q_free, qd_free]; t_final its time.
        steps, rejected, newton, factorisations: counts of the reported run (summed over
            all runs, with their number, in ``work``). error: relative errors of the reported quantities (see ``integrate``).
        quantities: tip_x_range, frequency (rad per tau) and strobe (k, 2) of the run.
    """

    t: np.ndarray
    tip: np.ndarray
    tip_rate: np.ndarray
    strobe_t: np.ndarray
    strobe_tip: np.ndarray
    y: np.ndarray
    t_final: float
    method: str
    steps: int
    rejected: int
    newton: int
    factorisations: int
    local_tolerance: float | None
    quantities: dict
    error: dict = field(default_factory=dict)
    work: dict = field(default_factory=dict)


def quantities(t: np.ndarray, tip: np.ndarray, strobe_tip: np.ndarray) -> dict:
    """The reported response quantities: tip-X range (max - min over the record), dominant
    angular frequency of tip X (plots.dominant_frequency; NaN when too short or at rest:
    amplitude below spectra.STATIC_AMPLITUDE, where a frequency means nothing) and
    the stroboscopic tip samples."""
    freq = math.nan
    if t.size >= 4 and np.ptp(tip[:, 0]) > 2.0 * STATIC_AMPLITUDE:  # no frequency at rest
        freq = float(dominant_frequency(t, tip[:, 0]))
    return {"tip_x_range": float(np.ptp(tip[:, 0])) if t.size else math.nan,
            "frequency": freq, "strobe": np.array(strobe_tip)}


def _relative_errors(fine: dict, coarse: dict, divisor: float) -> dict:
    """|fine - coarse| / divisor relative to each quantity (strobe: to the tip-X range)."""
    scale = max(abs(fine["tip_x_range"]), RANGE_FLOOR)
    out = {"tip_x_range": abs(fine["tip_x_range"] - coarse["tip_x_range"]) / divisor / scale,
           "frequency": (abs(fine["frequency"] - coarse["frequency"]) / divisor
                         / abs(fine["frequency"]) if np.isfinite(fine["frequency"]) else 0.0)}
    a, b = fine["strobe"], coarse["strobe"]
    out["strobe"] = (float(np.abs(a - b).max()) / divisor / scale
                     if a.size and a.shape == b.shape else 0.0)
    out["max"] = max(out.values())
    return out


def _watch(model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    slots, fixed = tip_slots(model)
    if np.any(slots < 0):
        raise InputError("analysis.response", "the tip is held by a support",
                         "record a free end")
    n = model.n_free
    return np.r_[slots, n + slots].astype(np.intp), slots, fixed


def _parallel() -> bool:
    """Whether a second run may go on a thread of its own: two cores, and not in a sweep's
    worker process (pool.die_with_parent sets ANCFPIPE_WORKER; the pool has one per core)."""
    return (os.cpu_count() or 1) >= 2 and not os.environ.get("ANCFPIPE_WORKER")


class _Beside:
    """A run on a thread of its own while the caller's thread does another: the compiled
    loops release the GIL, so the two take the time of the longer. ``result()`` waits for
    it (re-raising its error); ``cancel()`` stops it within a step (FirstOrder.stop)."""

    def __init__(self, fo, fn: Callable[[], tuple[dict, dict]]):
        self.fo, self.out, self.error = fo, None, None

        def work() -> None:
            try:
                self.out = fn()
            except BaseException as err:  # noqa: BLE001 (re-raised in result())
                self.error = err

        self.thread = threading.Thread(target=work, name="ancfpipe-second-run", daemon=True)
        self.thread.start()

    def result(self) -> tuple[dict, dict]:
        self.thread.join()
        if self.error is not None:
            raise self.error
        return self.out

    def cancel(self) -> None:
        self.fo.stop = True
        self.thread.join()


def _run(model: Model, fo, y0: np.ndarray, t0: float, t_end: float, method: str, coef,
         h: float, atol: float, record_from: float, record_dt: float,
         strobe_period: float | None, newton: str, newton_tol: float) -> dict:
    watch, slots, _ = _watch(model)
    if method == "rk4":
        if strobe_period:
            h = strobe_period / math.ceil(strobe_period / h - 1e-9)
        every = max(1, int(round(record_dt / h)))
        nsteps = int(round((t_end - t0) / h))
        start = max(0, int(math.ceil((record_from - t0) / h - 1e-9)))
        tw, W, _S, y, done, ok = fo.rk4(y0, t0, h, nsteps, watch, every, 0, start, BLOW_UP)
        out = {"t": tw, "watched": W, "y": y, "t_final": t0 + done * h, "steps": done,
               "rejected": 0, "newton": 0, "factorisations": 0, "status": 0 if ok else 2,
               "t_fail": t0 + done * h}
        if strobe_period:  # re-run is not needed: RK4 steps divide the period, sample y
            per = int(round(strobe_period / h))
            k = int((t_end - t0) / strobe_period + 1e-9)
            ts, Ys, yy = [t0], [y0[slots]], np.array(y0)
            for j in range(k):  # period by period (few periods; no records)
                _t, _w, _s, yy, _d, ok2 = fo.rk4(yy, t0 + j * strobe_period, h, per, watch, 0,
                                                 0, per, BLOW_UP)
                ts.append(t0 + (j + 1) * strobe_period)
                Ys.append(yy[slots])
            out["strobe_t"], out["strobe_y_tip"] = np.array(ts), np.array(Ys)
        else:
            out["strobe_t"], out["strobe_y_tip"] = np.zeros(0), np.zeros((0, 2))
        return out
    am, af, g, b = coef
    if strobe_period and atol <= 0.0:  # a fixed step divides the period
        h = strobe_period / math.ceil(strobe_period / h - 1e-9)
    r = genalpha(fo, y0, t0, t_end, h, am, af, g, b, watch, record_from, record_dt,
                       strobe_period or 0.0, atol=atol, bound=BLOW_UP,
                       modified=(newton == "modified"),
                       newton_tol=newton_tol if atol <= 0 else newton_tol * atol)
    r["strobe_y_tip"] = r["strobe_y"][:, slots]
    return r


def check_adaptive(method: str, rho_inf: float, alpha: float) -> None:
    """Refuse a tolerance where the step control fails (ADAPTIVE_RHO)."""
    lo, hi = ADAPTIVE_RHO
    if method == "newmark":
        raise InputError("numerics.tolerance", "Newmark (no numerical damping) cannot control "
                         "its step: the error estimate sees the undamped axial modes",
                         f'use numerics.integrator = "genalpha" with rho_inf in [{lo}, {hi}]')
    if method == "hht":
        rho = (1.0 + alpha) / (1.0 - alpha)
        if not lo <= rho <= hi:
            raise InputError("numerics.hht_alpha", f"{alpha:g} (rho_inf {rho:.3g}) is outside "
                             f"the range where the step control works with a tolerance",
                             f"use hht_alpha in [{(lo - 1) / (lo + 1):.3f}, "
                             f"{(hi - 1) / (hi + 1):.3f}]")
    elif method == "genalpha" and not lo <= rho_inf <= hi:
        raise InputError("numerics.rho_inf", f"{rho_inf:g} is outside [{lo}, {hi}], where the "
                         "step control works with a tolerance",
                         f"use rho_inf in [{lo}, {hi}] (0.9 is the default), or a fixed dt")


def _check(r: dict, method: str, h: float) -> None:
    if r["status"] == 1:
        raise ComputationError(
            f"{method}: Newton did not converge at t = {r['t_fail']:.6g} (step {h:.3g}); "
            "use a smaller numerics.dt or a tolerance")
    if r["status"] == 2:
        raise ComputationError(
            f"{method}: the state blew up at t = {r['t_fail']:.6g} (non-finite or beyond "
            f"{BLOW_UP:.0e}); the motion may be unbounded (check u and d0) or the step too large")
    if r["status"] == 3:
        raise ComputationError(f"{method}: step limit reached at t = {r['t_fail']:.6g}; "
                               "loosen numerics.tolerance or shorten t_end")
    if r["status"] == 4:
        raise ComputationError(
            f"{method}: the local error stays above the tolerance at the smallest step "
            f"(t = {r['t_fail']:.6g}); loosen numerics.tolerance or use a fixed numerics.dt")


def integrate(model: Model, y0: np.ndarray, t_end: float, *, t0: float = 0.0,
              method: str = "genalpha", rho_inf: float = 0.9, alpha: float = -0.05,
              dt: float | None = None, tolerance: float | None = None,
              record_from: float | None = None, every: float | None = None,
              strobe_period: float | None = None, estimate: bool = True,
              newton: str = "modified", newton_tol: float | None = None) -> Integration:
    """Integrate eq. (5) from y0 = [q_free, qd_free] at t0 to t_end.

    Args:
        method: "genalpha" (rho_inf), "hht" (alpha), "newmark" or "rk4" (fixed step).
        dt: fixed step (implicit default: dynamics.choose_step's HHT rule; RK4: 0.8 of its
            stability limit). tolerance: relative error wanted for the reported quantities
            (tip-X range over the record, dominant frequency, strobe samples relative to the
            tip-X range); implicit methods only; adaptive steps, dt is then the first step.
        record_from, every: the tip is recorded every ``every`` (time, default 0.01) from
            record_from (default t0) on, interpolated in the step (Hermite).
        strobe_period: record the tip exactly at t0 + k period (steps clipped onto them).
        estimate: estimate the error of the reported quantities by a second run (below).
        newton: "modified" (factorisation kept while it converges) or "full".
        newton_tol: Newton stops at max |delta q| <= newton_tol (fixed step, default 1e-10,
            dimensionless lengths) or <= newton_tol * atol (adaptive, default 1e-2: the
            iteration error is then 1 % of the local error allowed per step).

    Error estimate (Richardson from a second run, not from accumulated local errors, which
    bound neither a phase nor an amplitude on a limit cycle): with a tolerance, run A at the
    local tolerance atol_A and run B at atol_B = atol_A / r (r >= 8); the global error goes
    as h^2 ~ atol^(2/3), so the error of B is |Q_A - Q_B| / (r^(2/3) - 1). B is reported.
    atol_A = 0.2 * tolerance * tip range (a unit range first, then run A's); if the estimate
    exceeds the tolerance, atol is cut accordingly and one more run made (at most 2 more).
    On two cores A and B run at once, B at atol_A / 8 on a second thread (cancelled and run
    again after A when A's range asks for a tighter atol_B); the results are those of the
    sequential runs, bit for bit.
    With a fixed step: a second run at dt / 2, error of the dt run |Q_dt - Q_dt/2| 2^p / (2^p - 1),
    p the order (2; RK4 4).
    """
    if method not in METHODS:
        raise InputError("numerics.integrator", f"unknown integrator {method!r}",
                         f"use one of {', '.join(METHODS)}")
    n = model.n_free
    y0 = np.array(y0, dtype=float)
    if y0.shape != (2 * n,):
        raise ValueError(f"y0 needs {2 * n} values")
    if tolerance is not None and method == "rk4":
        raise InputError("numerics.tolerance", "RK4 is fixed-step (the paper's scheme)",
                         'use numerics.integrator = "genalpha" with a tolerance, or give dt')
    if tolerance is not None and not 0.0 < tolerance < 1.0:
        raise InputError("numerics.tolerance", f"{tolerance!r} is not in (0, 1)",
                         "give a relative error such as 1e-3")
    if tolerance is not None:
        check_adaptive(method, rho_inf, alpha)
    record_from = t0 if record_from is None else float(record_from)
    every = 0.01 if every is None else float(every)
    coef = None if method == "rk4" else coefficients(method, rho_inf, alpha)
    fo = model.first_order()
    _, slots, fixed = _watch(model)
    if dt is None:
        dt = choose_step(model, y0[:n], period=strobe_period,
                         integrator="rk4" if method == "rk4" else "hht").dt
    if newton_tol is None:
        newton_tol = 1e-10 if tolerance is None else 1e-2
    work = {"runs": 0, "steps": 0, "rejected": 0, "newton": 0, "factorisations": 0}

    def run(h: float, atol: float, rhs=fo) -> tuple[dict, dict]:
        r = _run(model, rhs, y0, t0, t_end, method, coef, h, atol, record_from, every,
                 strobe_period, newton, newton_tol)
        _check(r, method, h)
        tip = r["watched"][:, :2]
        keep = r["strobe_t"] >= record_from - 1e-12
        return r, quantities(r["t"], tip, r["strobe_y_tip"][keep])

    def count(*runs: tuple[dict, dict]) -> None:
        for r, _q in runs:
            for k in ("steps", "rejected", "newton", "factorisations"):
                work[k] += int(r[k])
            work["runs"] += 1

    def go(h: float, atol: float) -> tuple[dict, dict]:
        out = run(h, atol)
        count(out)
        return out

    err: dict = {}
    atol = None
    if tolerance is None:
        r, Q = go(dt, 0.0)
        if estimate:  # dt / 2, not 2 dt: RK4 at 2 dt may be beyond its stability limit
            p = 2.0 ** ORDER[method]
            _r2, Q2 = go(0.5 * dt, 0.0)
            err = _relative_errors(Q, Q2, (p - 1.0) / p)
            err["how"] = (f"second run at dt / 2: |Q(dt) - Q(dt / 2)| 2^p / (2^p - 1), "
                          f"p = {ORDER[method]}")
    else:
        atol_a = LOCAL_PER_TOLERANCE * tolerance
        # B at atol_a / 8 (what a tip range of 1 / 8 or more asks) on a second thread
        # beside A; cancelled, and run again tighter, if A's range asks for less
        beside = None
        if _parallel():
            fo_b = model.first_order()
            beside = _Beside(fo_b, lambda: run(dt, atol_a / 8.0, fo_b))
        try:
            ra, Qa = go(dt, atol_a)
        except BaseException:
            if beside is not None:
                beside.cancel()
            raise
        scale = max(Qa["tip_x_range"], RANGE_FLOOR) if np.isfinite(Qa["tip_x_range"]) else 1.0
        atol = min(atol_a / 8.0, LOCAL_PER_TOLERANCE * tolerance * scale)
        if beside is not None and atol == atol_a / 8.0:
            r, Q = beside.result()
            count((r, Q))
        else:
            if beside is not None:
                beside.cancel()
            r, Q = go(dt, atol)
        ratio = atol_a / atol
        err = _relative_errors(Q, Qa, ratio ** (2.0 / 3.0) - 1.0)
        for _ in range(2):
            if not estimate or err["max"] <= tolerance:
                break
            # at most MAX_CUT per retry (twice the steps): on a chaotic motion the two runs
            # part and the estimate never falls, and an uncapped cut made one run take hours
            cut = min(MAX_CUT, max(2.0, (err["max"] / (0.5 * tolerance)) ** 1.5))
            Qa, atol = Q, atol / cut
            r, Q = go(dt, atol)
            err = _relative_errors(Q, Qa, cut ** (2.0 / 3.0) - 1.0)
        err["how"] = ("Richardson from two runs at local tolerances atol and atol * r: "
                      "|Q(atol) - Q(r atol)| / (r^(2/3) - 1)")
        if estimate and err["max"] > tolerance:
            err["how"] += (f"; the tolerance {tolerance:g} is NOT met after "
                           f"{work['runs']} runs (a chaotic motion's runs part, so no "
                           "step meets a pointwise tolerance there)")
    tip = r["watched"][:, :2] + 0.0
    rate = r["watched"][:, 2:]
    keep = r["strobe_t"] >= record_from - 1e-12
    return Integration(r["t"], tip, rate, r["strobe_t"][keep], r["strobe_y_tip"][keep],
                       r["y"], float(r["t_final"]), method, int(r["steps"]),
                       int(r["rejected"]), int(r["newton"]), int(r.get("factorisations", 0)),
                       atol, Q, err, work)
