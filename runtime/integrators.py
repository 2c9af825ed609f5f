# SPDX-License-Identifier: MIT
"""The runs of one dynamics.simulate: its options checked, its step, and with a tolerance or an
error estimate the second run and Richardson's estimate (see ``run``); the scheme's spectral
radius. One run each is stepping.run (the compiled loops), checked by stepping.check. Time is
dimensionless (tau of eq. 4).
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from . import checks
from . import defaults as D
from .errors import InputError
from .model import Model
from .record import tip_extremes
from .stepping import NEWTON, Options, Run, check, genalpha_parameters
from .stepping import run as run_once
from .timestep import StepChoice, choose_step, step_onto

#: Local atol = this * tolerance * tip range (u = 8: an error of about tolerance / 2).
LOCAL_PER_TOLERANCE = 0.2
#: Smallest tip-X range (dimensionless, a fraction of the pipe length) that errors are taken
#: relative to: below it the tolerance is absolute (an error of at most tolerance * 1e-3 L).
#: Without the floor a motion that dies out (range -> 0) drove the local tolerance to zero
#: and the run to its step limit (580 s at u = 5).
RANGE_FLOOR = 1e-3
ORDER = {"genalpha": 2, "hht": 2, "newmark": 2, "rk4": 4}
#: Largest cut of the local tolerance per retry when the estimate misses the tolerance.
MAX_CUT = 8.0
# rho_inf for which the local error control works (u = 8 limit cycle, tolerance 1e-3: 7000
# steps for 0.5..0.92; 0.95 and 1 (Newmark): 200000, the estimate then sees the barely damped
# axial modes in a_{n+1} - a_n; 0: 740000, a_n lags the acceleration by a whole step)
ADAPTIVE_RHO = (0.5, 0.92)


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


def validate(options: Options) -> None:
    """Refuse what no run can do: an unknown method or Newton, a tolerance with RK4, outside
    (0, 1), or where the step control fails (check_adaptive)."""
    method, tolerance = options.method, options.tolerance
    if method not in D.INTEGRATORS:
        raise InputError("numerics.integrator", f"unknown integrator {method!r}",
                         f"use one of {', '.join(D.INTEGRATORS)}")
    if options.newton not in NEWTON:
        raise InputError("newton", f"unknown Newton iteration {options.newton!r}",
                         f"use one of {', '.join(NEWTON)}")
    if tolerance is not None and method == "rk4":
        raise InputError("numerics.tolerance", "RK4 is fixed-step (the paper's scheme)",
                         'use numerics.integrator = "genalpha" with a tolerance, or give dt')
    if tolerance is not None and not D.MIN_TOLERANCE <= tolerance < 1.0:
        raise InputError("numerics.tolerance",
                         f"{tolerance!r} is not in [{D.MIN_TOLERANCE:g}, 1)",
                         D.option("numerics", "tolerance").fix)
    if tolerance is not None and options.watch is not None:
        raise InputError("watch", "a tolerance is met on the tip's quantities",
                         "record the tip (watch = None) with a tolerance")
    if tolerance is not None:
        check_adaptive(method, options.rho_inf, options.hht_alpha)
    # the numbers, as the scene's keys are checked (checks.option: defaults.OPTIONS' ranges)
    if options.dt is not None:
        checks.option("numerics", "dt", options.dt)
    for name in ("hht_alpha", "rho_inf", "steps_per_period"):
        checks.option("numerics", name, getattr(options, name))
    for name in ("every", "newton_tol", "period"):
        value = getattr(options, name)
        if value is not None:
            checks.number(name, value, **({"ge": 0.0} if name == "every" else {"gt": 0.0}))
    if options.record_from is not None:
        checks.number("record_from", options.record_from)
    checks.number("snap_every", options.snap_every, ge=0.0)
    checks.integer("max_iter", options.max_iter, ge=1)


def step_of(model: Model, y0: np.ndarray, options: Options) -> StepChoice:
    """The run's step: ``options.step`` as it is; a given dt, rounded to divide the period
    (not checked against the RK4 limit: no eigen analysis); else timestep.choose_step's."""
    if options.step is not None:
        return options.step
    if options.dt is None:
        return choose_step(model, y0[:model.n_free], period=options.period,
                           integrator=options.method, steps_per_period=options.steps_per_period)
    h = step_onto(options.period, options.dt) if options.period else float(options.dt)
    return StepChoice(h, math.nan, math.nan, math.nan, f"{options.method} step {h:.3g}, given")


def run(model: Model, y0: np.ndarray, t0: float, t_end: float, options: Options) -> Run:
    """Every run of one dynamics.simulate from y0 = [q_free, qd_free] at t0 to t_end, each
    checked (stepping.check); the reported run, with ``error`` and the ``work`` of all.
    With an estimate, ``error["runs"]`` holds every run's window_statistics (the reported
    run's among them), in the order made.

    Fixed step (no tolerance): one run; with ``estimate`` a second at dt / 2 (no snapshots, the
    same record times) and the error of the first |Q_dt - Q_dt/2| 2^p / (2^p - 1), p the order
    (2; RK4 4); dt / 2, not 2 dt: RK4 at 2 dt may be beyond its stability limit.

    With a tolerance (Richardson from a second run, not from accumulated local errors, which
    bound neither a phase nor an amplitude on a limit cycle): run A at the local tolerance
    atol_A and run B at atol_B = atol_A / r (r >= 8); the global error goes as
    h^2 ~ atol^(2/3), so the error of B is |Q_A - Q_B| / (r^(2/3) - 1). B is reported.
    atol_A = 0.2 * tolerance * tip range (a unit range first, then run A's); with
    ``estimate``, if the estimate exceeds the tolerance, atol is cut accordingly and one more
    run made (at most 2 more). On two cores A and B run at once, B at atol_A / 8 on a second
    thread (cancelled and run again after A when A's range asks for a tighter atol_B); the
    results are those of the sequential runs, bit for bit.
    """
    validate(options)
    n = model.n_free
    y0 = checks.finite_array("y0", y0, 2 * n)
    t0 = checks.number("t0", t0)
    t_end = checks.number("t_end", t_end, gt=t0, fix=f"give t_end > t0 = {t0:g}")
    step = step_of(model, y0, options)
    dt = step.dt
    fo = model.first_order()
    # the estimate's other runs: no snapshots, records at the reported run's times
    other = replace(options, snap_every=0.0, every=dt if options.every is None and
                    options.tolerance is None else options.every)
    work = {"runs": 0, "steps": 0, "rejected": 0, "newton": 0, "factorisations": 0}

    def once(h: float, atol: float, opts: Options = options, rhs=fo) -> Run:
        return check(run_once(rhs, model, y0, t0, t_end, opts, step, h, atol))

    statistics: list[dict] = []  # each run's window statistics, in the order made

    def count(*runs: Run) -> None:
        for r in runs:
            for k in ("steps", "rejected", "newton", "factorisations"):
                work[k] += getattr(r, k)
            work["runs"] += 1
            statistics.append(window_statistics(r))

    def go(h: float, atol: float, opts: Options = options) -> Run:
        out = once(h, atol, opts)
        count(out)
        return out

    err: dict = {}
    tolerance = options.tolerance
    if tolerance is None:
        r = go(dt, 0.0)
        if options.estimate:
            p = 2.0 ** ORDER[options.method]
            fine = go(0.5 * dt, 0.0, other)
            err = _relative_errors(r.quantities, fine.quantities, (p - 1.0) / p)
            err["how"] = (f"second run at dt / 2: |Q(dt) - Q(dt / 2)| 2^p / (2^p - 1), "
                          f"p = {ORDER[options.method]}")
            err["runs"] = statistics
        return replace(r, error=err, work=work)
    atol_a = LOCAL_PER_TOLERANCE * tolerance
    # B at atol_a / 8 (what a tip range of 1 / 8 or more asks) on a second thread beside A;
    # cancelled, and run again tighter, if A's range asks for less
    beside = None
    if _parallel():
        fo_b = model.first_order()
        beside = _Beside(fo_b, lambda: once(dt, atol_a / 8.0, options, fo_b))
    try:
        ra = go(dt, atol_a, other)
    except BaseException:
        if beside is not None:
            beside.cancel()
        raise
    Qa = ra.quantities
    scale = max(Qa["tip_x_range"], RANGE_FLOOR) if np.isfinite(Qa["tip_x_range"]) else 1.0
    atol = min(atol_a / 8.0, LOCAL_PER_TOLERANCE * tolerance * scale)
    if beside is not None and atol == atol_a / 8.0:
        r = beside.result()
        count(r)
    else:
        if beside is not None:
            beside.cancel()
        r = go(dt, atol)
    Q = r.quantities
    ratio = atol_a / atol
    err = _relative_errors(Q, Qa, ratio ** (2.0 / 3.0) - 1.0)
    history, cuts = [err["max"]], 1.0
    for _ in range(2):
        if not options.estimate or err["max"] <= tolerance:
            break
        # at most MAX_CUT per retry (twice the steps): on a chaotic motion the two runs
        # part and the estimate never falls, and an uncapped cut made one run take hours
        cut = min(MAX_CUT, max(2.0, (err["max"] / (0.5 * tolerance)) ** 1.5))
        Qa, atol = Q, atol / cut
        r = go(dt, atol)
        Q = r.quantities
        err = _relative_errors(Q, Qa, cut ** (2.0 / 3.0) - 1.0)
        history.append(err["max"])
        cuts *= cut
    err["how"] = ("Richardson from two runs at local tolerances atol and atol * r: "
                  "|Q(atol) - Q(r atol)| / (r^(2/3) - 1)")
    err["runs"] = statistics
    if options.estimate:
        err["tolerance_met"] = bool(err["max"] <= tolerance)
        if not err["tolerance_met"]:
            err["how"] += "; " + not_met(tolerance, history, cuts, work["runs"])
    return replace(r, error=err, work=work)


def window_statistics(r: Run) -> dict:
    """The window statistics of a run's tip record: ``tip_min`` and ``tip_max`` [X, Y]
    (record.tip_extremes, between samples) and ``dominant_omega`` (stepping.quantities);
    empty without a tip record. Over a chaotic window they differ between runs by the
    statistics' spread (window_stats.window_spread reads them from Run.error["runs"])."""
    if r.tip is None or r.t.size < 2:
        return {}
    ext = [tip_extremes(r.t, r.tip[:, c], r.tip_rate[:, c]) for c in range(2)]
    return {"tip_min": [e[0] for e in ext], "tip_max": [e[1] for e in ext],
            "dominant_omega": r.quantities["frequency"]}


def not_met(tolerance: float, history: list[float], cuts: float, runs: int) -> str:
    """What is true of a tolerance the runs did not meet: the estimate reached, and whether
    it fell as the local tolerance was cut (``history``: the estimate after each pair of
    runs; ``cuts``: the product of the cuts), which tells runs that converge too slowly from
    runs that do not converge. Nothing here knows the motion's class: a chaotic motion's
    explanation is the analysis's (analyses.response_error)."""
    reached = history[-1]
    text = (f"the tolerance {tolerance:g} is NOT met: the estimate reached {reached:.2g} "
            f"after {runs} runs")
    if len(history) < 2:
        return text + " (no retry was made)"
    steps = " -> ".join(f"{v:.2g}" for v in history)
    predicted, fell = cuts ** (2.0 / 3.0), history[0] / reached if reached > 0 else math.inf
    said = (f" ({steps} as the local tolerance was cut {cuts:.3g} times, where the method's "
            f"order predicts a fall of {predicted:.3g} times")
    if fell >= 0.5 * predicted:
        return text + said + (": the runs converge as the order says, and the retries stop "
                              f"after two, each cutting at most {MAX_CUT:g} times); a "
                              f"tolerance tighter by the factor missed, about "
                              f"{max(tolerance * tolerance / reached, D.MIN_TOLERANCE):.1g}, "
                              "meets it")
    if fell >= 2.0:
        return text + said + (": the runs converge, more slowly than the order says (not yet "
                              "in their asymptotic range), and the retries stop after two, "
                              f"each cutting at most {MAX_CUT:g} times); the numbers carry "
                              "this estimate, not the tolerance: a fixed step checked by "
                              "numerics.error_estimate (rk4, or hht with dt) gives an error "
                              "to rely on")
    return text + said + (": the runs do not converge on this window, their records "
                          "differing as much at every tolerance, so no step meets a "
                          "pointwise tolerance here)")
