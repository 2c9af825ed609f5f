# SPDX-License-Identifier: MIT
"""One compiled run of eq. (5) for every integrator: its options, its result, its status.

``Options`` (frozen) is what a run of dynamics.simulate, the one public entry, may be asked:
the method (RK4, HHT, Newmark, generalized-alpha), a fixed step or a tolerance, the records,
a period, Newton, the error estimate. ``run`` makes one compiled run with them, RK4 in
FirstOrder.rk4 and the implicit methods in _core.genalpha, of which HHT and Newmark are
special cases (``coefficients``: the map, written once); it returns a ``Run``, whose
``status`` is a ``Status``, and ``check`` is the one place where a status becomes an error.
The step is chosen in dynamics.simulate, the tolerance and the error estimate are
integrators.run's. Time is dimensionless (tau of eq. 4).

Records (one rule for both loops): the tip, or the components ``watch`` names, at
record_from + k every in the window [record_from, t_end); at a fixed step the window starts
at the first step at or after record_from and ``every`` is a whole number of steps (the
samples are the steps' states), under step control the samples are interpolated in the step
(cubic Hermite). Snapshots of the whole state likewise every ``snap_every``. With a
``period``, the state at every t0 + k period <= t_end (its strobe samples; steps under
control are clipped onto those times).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import defaults as D
from ._core import STATUS_NAMES, FirstOrder, genalpha
from .errors import ComputationError, InputError, param
from .memory import out_of_memory
from .model import Model
from .record import BLOW_UP, check_record, tip_slots
from .spectra import STATIC_AMPLITUDE, dominant_frequency
from .timestep import StepChoice, steps_covering, steps_in

NEWTON = ("modified", "full")


class Status(enum.Enum):
    """How a compiled run ended (the loops' status, _core.STATUS_NAMES), with what
    ``check`` says of it and the fix it names (settings by their neutral names,
    errors.param, as scene keys once an analysis reports the error)."""

    OK = ("ok", "", "")
    NEWTON_FAILED = ("newton_failed", "Newton did not converge",
                     f"reduce {param('dt')} or raise {param('steps_per_period')}")
    BLEW_UP = ("blew_up", f"the state blew up (non-finite or beyond {BLOW_UP:.0e})",
               "the motion may be unbounded (check u and d0) or the step too large")
    STEP_LIMIT = ("step_limit", "the step limit was reached",
                  f"loosen {param('tolerance')} or shorten t_end")
    TOLERANCE_NOT_MET = ("tolerance_not_met",
                         "the local error stays above the tolerance at the smallest step",
                         f"loosen {param('tolerance')} or use a fixed {param('dt')}")
    STOPPED = ("stopped", "the run was stopped from another thread",
               "nothing to fix: a second run is cancelled so when its result is not needed")

    def __init__(self, code: str, message: str, fix: str) -> None:
        self.code, self.message, self.fix = code, message, fix

    @classmethod
    def of(cls, code: int) -> Status:
        """The Status of a loop's integer status."""
        return _BY_CODE[STATUS_NAMES[code]]


_BY_CODE = {s.code: s for s in Status}


@dataclass(frozen=True)
class Options:
    """What a run of dynamics.simulate is asked (every default from runtime/defaults.py).

    Attributes:
        method: "rk4" (the paper's, explicit, fixed step), "hht" (hht_alpha), "newmark"
            (average acceleration) or "genalpha" (rho_inf); the last three are
            generalized-alpha (``coefficients``).
        dt: the step, fixed or the first under step control; rounded to divide ``period``.
            None: timestep.choose_step's rule.
        step: a step already chosen (timestep.StepChoice), used as it is; wins over dt.
        tolerance: relative error wanted of the reported quantities (tip-X range, dominant
            frequency, strobe samples relative to the range): step control and two runs
            (integrators.run). None: a fixed step. Implicit methods only.
        rho_inf: generalized-alpha's spectral radius at infinity. hht_alpha: HHT's alpha.
        steps_per_period: the implicit methods' step rule (timestep.choose_step).
        period: a period the run keeps to (the forcing period): a step chosen here or given
            as dt divides it, and the state is kept at every t0 + k period (strobe).
        record_from: start of the record (None: t0). every: record spacing in time (None:
            every step at a fixed step, RECORD_SPACING under step control; 0: no record).
        snap_every: snapshot spacing in time (0: none).
        watch: the components of y = [q_free, qd_free] recorded (Run.watched); None: the
            tip's, with Run.tip and Run.tip_rate.
        newton: "modified" (the factorisation kept while Newton contracts fast) or "full".
        newton_tol: Newton's tolerance in q; None: STEP_NEWTON_TOL at a fixed step. Under
            step control it is relative to the local tolerance (None: STEP_NEWTON_TOL_LOCAL).
        max_iter: Newton iterations per attempt of a step.
        estimate: estimate the error of the reported quantities by a second run
            (integrators.run).
    """

    method: str = D.INTEGRATOR
    dt: float | None = None
    step: StepChoice | None = None
    tolerance: float | None = None
    rho_inf: float = D.RHO_INF
    hht_alpha: float = D.HHT_ALPHA
    steps_per_period: int = D.STEPS_PER_PERIOD
    period: float | None = None
    record_from: float | None = None
    every: float | None = None
    snap_every: float = 0.0
    watch: tuple[int, ...] | None = None
    newton: str = NEWTON[0]
    newton_tol: float | None = None
    max_iter: int = D.STEP_MAX_ITER
    estimate: bool = False


@dataclass(frozen=True)
class Run:
    """A time history and how it was computed (dynamics.simulate's result).

    Attributes:
        t: (k,) record times. tip, tip_rate: (k, 2) tip position (X, Y) and rate (None when
            Options.watch names other components). watched: (k, w) the watched components.
        snap_t, snaps: snapshot times and full coordinates (j, n_coords).
        strobe_t, strobe_tip: the times t0 + k period at or after record_from and the tip
            there (j, 2).
        y: final state [q_free, qd_free]; t_final: its time.
        method: the integrator. status: how the run ended (``check`` raises for all but OK);
            t_fail: where it stopped if not OK.
        h: the step (the first under step control); step: the StepChoice it came from.
        steps, rejected, newton, factorisations, worst, retries: this run's steps, rejected
            steps, Newton iterations, factorisations, most iterations of a step and Newton
            retries (a fresh matrix or the constant-displacement predictor).
        local_tolerance: the local tolerance of q under step control (None: fixed step).
        error: the estimated relative errors of the reported quantities (``quantities``:
            tip_x_range, frequency, strobe, max) and ``how``; empty if not estimated.
        work: runs, steps, rejected, newton, factorisations summed over every run made.
    """

    t: np.ndarray
    tip: np.ndarray | None
    tip_rate: np.ndarray | None
    watched: np.ndarray
    snap_t: np.ndarray
    snaps: np.ndarray
    strobe_t: np.ndarray
    strobe_tip: np.ndarray
    y: np.ndarray
    t_final: float
    method: str
    status: Status
    t_fail: float | None
    h: float
    step: StepChoice
    steps: int
    rejected: int = 0
    newton: int = 0
    factorisations: int = 0
    worst: int = 0
    retries: int = 0
    local_tolerance: float | None = None
    error: dict = field(default_factory=dict)
    work: dict = field(default_factory=dict)

    @cached_property
    def quantities(self) -> dict:
        """The reported response quantities of the tip (``quantities``); empty when the tip
        was not recorded."""
        return {} if self.tip is None else quantities(self.t, self.tip, self.strobe_tip)


def quantities(t: np.ndarray, tip: np.ndarray, strobe_tip: np.ndarray) -> dict:
    """The reported response quantities: tip-X range (max - min over the record), dominant
    angular frequency of tip X (spectra.dominant_frequency; NaN when too short or at rest:
    amplitude below spectra.STATIC_AMPLITUDE, where a frequency means nothing) and
    the stroboscopic tip samples."""
    freq = math.nan
    if t.size >= 4 and np.ptp(tip[:, 0]) > 2.0 * STATIC_AMPLITUDE:  # no frequency at rest
        freq = float(dominant_frequency(t, tip[:, 0]))
    return {"tip_x_range": float(np.ptp(tip[:, 0])) if t.size else math.nan,
            "frequency": freq, "strobe": np.array(strobe_tip)}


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
    (rho_inf = (1 + alpha) / (1 - alpha)): gamma = 1/2 - alpha, beta = (1 - alpha)^2 / 4."""
    if not -1.0 / 3.0 <= alpha <= 0.0:
        raise InputError("numerics.hht_alpha", f"{alpha!r} is outside [-1/3, 0]",
                         "use a value in [-1/3, 0]")
    return 0.0, -alpha, 0.5 - alpha, 0.25 * (1.0 - alpha) ** 2


def coefficients(method: str, rho_inf: float = D.RHO_INF, alpha: float = D.HHT_ALPHA
                 ) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of an implicit method: generalized-alpha (rho_inf),
    HHT-alpha (alpha) or Newmark's average acceleration (alpha_m = alpha_f = 0)."""
    if method == "genalpha":
        return genalpha_parameters(rho_inf)
    if method == "hht":
        return hht_parameters(alpha)
    if method == "newmark":
        return 0.0, 0.0, 0.5, 0.25
    raise InputError("numerics.integrator", f"unknown method {method!r}",
                     f"use one of {', '.join(D.INTEGRATORS)}")


def run(fo: FirstOrder, model: Model, y0: np.ndarray, t0: float, t_end: float,
        options: Options, step: StepChoice, h: float | None = None, atol: float = 0.0) -> Run:
    """One compiled run of ``fo`` (model.first_order()) from y0 = [q_free, qd_free] at t0
    to t_end at the step h (default step.dt): fixed, or with atol > 0 the first step of the
    step control keeping the local error of q below atol. How the run ended is its status;
    ``check`` turns it into an error. The records' buffers are refused before allocation
    if they would not fit in memory (record.check_record)."""
    h = step.dt if h is None else float(h)
    watch = _tip_watch(model) if options.watch is None else np.array(options.watch, np.intp)
    start = t0 if options.record_from is None else max(float(options.record_from), t0)
    try:
        if atol > 0.0:
            r = _controlled(fo, model, y0, t0, t_end, options, h, atol, watch, start)
        else:
            r = _fixed(fo, model, y0, t0, t_end, options, h, watch, start)
    except MemoryError as err:
        raise out_of_memory(f"the time integration (dt = {h:.4g})", err) from None
    return _result(model, r, options, step, h, atol, start)


def check(run: Run) -> Run:
    """The run if it went through, else the one ComputationError for its status: what
    happened, where, and the fix."""
    status = run.status
    if status is Status.OK:
        return run
    where = (f"t = {run.t_fail:.6g} under step control (local tolerance "
             f"{run.local_tolerance:.3g}, first step {run.h:.4g})" if run.local_tolerance
             else f"t = {run.t_fail:.6g} with dt = {run.h:.4g}")
    if status is Status.BLEW_UP and math.isfinite(run.step.dt_max) and run.method == "rk4":
        where += f" (RK4 limit {run.step.dt_max:.4g} at the start)"
    raise ComputationError(f"{run.method}: {status.message} at {where}; {status.fix}")


def _whole(spacing: float, h: float) -> int:
    """A spacing in time as whole steps (at least one; 0: none)."""
    return max(1, steps_in(spacing, h)) if spacing > 0.0 else 0


def _fixed(fo, model, y0, t0, t_end, options, h, watch, start) -> dict:
    """A fixed-step run: its records on steps (module docstring)."""
    nsteps = steps_in(t_end - t0, h)
    first = max(0, steps_covering(start - t0, h))
    every = 1 if options.every is None else _whole(options.every, h)
    snap = _whole(options.snap_every, h)
    strobe = steps_in(options.period, h) if options.period else 0
    n_rec = max(0, nsteps - first)
    check_record(model, -(-n_rec // every) if every else 0,
                 (-(-n_rec // snap) if snap else 0) + (nsteps // strobe + 1 if strobe else 0),
                 watch.size, f"{nsteps:.3g} steps of dt = {h:.4g}")
    if options.method == "rk4":
        return fo.rk4(y0, t0=t0, dt=h, nsteps=nsteps, watch=watch, every=every,
                      snap_every=snap, strobe_every=strobe, start=first, bound=BLOW_UP)
    return _implicit(fo, y0, t0, t0 + nsteps * h, h, options, watch, t0 + first * h,
                     every * h, snap * h, 0.0)


def _controlled(fo, model, y0, t0, t_end, options, h, atol, watch, start) -> dict:
    """A run under step control: its records interpolated on their grid."""
    every = D.RECORD_SPACING if options.every is None else options.every
    span = max(0.0, t_end - start)
    rows = math.ceil(span / every) if every > 0 else 0
    snaps = math.ceil(span / options.snap_every) if options.snap_every > 0 else 0
    strobes = int((t_end - t0) / options.period) + 1 if options.period else 0
    check_record(model, rows, snaps + strobes, watch.size,
                 f"every {every:.4g} from {start:.4g} to {t_end:.4g}")
    return _implicit(fo, y0, t0, t_end, h, options, watch, start, every, options.snap_every,
                     atol)


def _implicit(fo, y0, t0, t_end, h, options, watch, record_from, record_dt, snap_dt,
              atol) -> dict:
    """genalpha with the method's coefficients and the loop's settings (runtime/defaults.py).

    A fixed-step run with modified Newton that fails (its stopping test needs a contraction
    below 0.99, which a correction stalled at round-off near the tolerance does not show)
    is made again with full Newton, whose test is max |delta q| <= newton_tol."""
    args = genalpha_arguments(options, t0, t_end, h, watch, record_from, record_dt, snap_dt,
                              atol)
    r = genalpha(fo, y0, **args)
    if (args["modified"] and atol == 0.0
            and Status.of(r["status"]) is Status.NEWTON_FAILED):
        r = genalpha(fo, y0, **(args | {"modified": False}))
    return r


def genalpha_arguments(options: Options, t0: float, t_end: float, h: float,
                       watch: np.ndarray, record_from: float, record_dt: float,
                       snap_dt: float, atol: float = 0.0) -> dict:
    """Every keyword of _core.genalpha for a run with ``options`` (the loop's settings from
    runtime/defaults.py): the method's coefficients, Newton, the records (already on their
    grid, stepping.run's rule), the step control when atol > 0."""
    am, af, gamma, beta = coefficients(options.method, options.rho_inf, options.hht_alpha)
    tol = options.newton_tol
    if atol > 0.0:
        tol = (D.STEP_NEWTON_TOL_LOCAL if tol is None else tol) * atol
    elif tol is None:
        tol = D.STEP_NEWTON_TOL
    return dict(t0=t0, t_end=t_end, h0=h, alpha_m=am, alpha_f=af, gamma=gamma, beta=beta,
                watch=watch, record_from=record_from, record_dt=record_dt, snap_dt=snap_dt,
                strobe_period=options.period or 0.0, atol=atol, rtol=0.0, bound=BLOW_UP,
                newton_tol=tol, max_iter=options.max_iter,
                modified=options.newton == NEWTON[0], slow_rate=D.NEWTON_SLOW_RATE,
                refactor_ratio=D.REFACTOR_RATIO, h_min=D.H_MIN, h_max=0.0,
                max_steps=D.MAX_STEPS, extrapolate=True, keep_low=D.KEEP_STEP[0],
                keep_high=D.KEEP_STEP[1], consistent_force=True)


def _tip_watch(model: Model) -> np.ndarray:
    """The tip's free components in y: positions, then rates."""
    slots, _ = tip_slots(model)
    free = [int(s) for s in slots if s >= 0]
    return np.array(free + [model.n_free + s for s in free], np.intp)


def _tip(model: Model, positions: np.ndarray, rates: np.ndarray | None = None
         ) -> np.ndarray:
    """(k, 2) tip coordinates from the records of its free components (``positions``, the
    held ones from the reference) or, with ``rates``, the tip rate (zero where held)."""
    slots, fixed = tip_slots(model)
    out = (np.tile(np.asarray(fixed, float), (positions.shape[0], 1)) if rates is None
           else np.zeros((positions.shape[0], 2)))
    k = 0
    for c in range(2):
        if slots[c] >= 0:
            out[:, c] = (positions if rates is None else rates)[:, k]
            k += 1
    return out


def _result(model: Model, r: dict, options: Options, step: StepChoice, h: float,
            atol: float, start: float) -> Run:
    """The loop's dict as a Run."""
    W = r["watched"]
    tip = rate = None
    if options.watch is None:
        m = W.shape[1] // 2
        tip, rate = _tip(model, W[:, :m]), _tip(model, W[:, :m], W[:, m:])
    slots, _ = tip_slots(model)
    Y = r["strobe_y"][r["strobe_t"] >= start - 1e-12]
    strobe_tip = _tip(model, Y[:, [int(s) for s in slots if s >= 0]])
    snaps = (np.array([model.full(s[:model.n_free]) for s in r["snaps"]]) if len(r["snaps"])
             else np.zeros((0, model.pipe.n_coords)))
    status = Status.of(r["status"])
    return Run(r["t"], tip, rate, W, r["snap_t"], snaps,
               r["strobe_t"][r["strobe_t"] >= start - 1e-12], strobe_tip, r["y"],
               float(r["t_final"]), options.method, status,
               None if status is Status.OK else float(r["t_final"]), h, step, int(r["steps"]),
               int(r.get("rejected", 0)), int(r.get("newton", 0)),
               int(r.get("factorisations", 0)), int(r.get("worst", 0)),
               int(r.get("retries", 0)), atol if atol > 0.0 else None)
