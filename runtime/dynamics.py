# SPDX-License-Identifier: MIT
"""Time integration of eq. (5): ``simulate`` from a start state, the stepping loops in C.

The paper's fixed-step RK4 and the fixed-step HHT run here; generalized-alpha, Newmark and any
run with a ``tolerance`` go to integrators.integrate (adaptive steps, an error estimate). The
step is chosen and checked by ``timestep.choose_step``. Time is dimensionless (tau of eq. 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import defaults as D
from . import integrators
from ._core import genalpha
from .defaults import Numerics
from .errors import ComputationError, InputError, param
from .memory import out_of_memory
from .model import Model
from .record import BLOW_UP, check_record, tip_slots
from .statics import SingularTangent, solve_tangent
from .timestep import StepChoice, choose_step

ADAPTIVE_ONLY = ("genalpha", "newmark")  # run by integrators.integrate even at a fixed step


def simulate_with(numerics: Numerics, model: Model, y0: np.ndarray, t_end: float,
                  step: StepChoice, **kw) -> Response:
    """simulate with the integrator settings of ``numerics`` and a chosen step."""
    return simulate(model, y0, t_end, step=step, integrator=numerics.integrator,
                    hht_alpha=numerics.hht_alpha, rho_inf=numerics.rho_inf,
                    tolerance=numerics.tolerance, **kw)


@dataclass(frozen=True)
class Response:
    """A time history.

    Attributes:
        t: (n,) times of the recorded samples.
        tip: (n, 2) tip position (X, Y) in the moving frame; tip_rate: (n, 2) its velocity.
        snap_t, snaps: times and full coordinates (k, n_coords) of snapshots (may be empty).
        y: final state [q_free, qd_free]; t_final: its time. step: the StepChoice (the
            first step of an adaptive run).
        integrator: the method that ran. error: the integrator's estimate of the relative
            errors of the reported quantities (integrators.integrate: tip_x_range,
            frequency, strobe, max, and ``how``); empty when not estimated (fixed-step RK4
            and HHT). work: steps, rejected, newton (iterations) of the reported run, and
            the totals over every run made for the estimate (``total``).
    """

    t: np.ndarray
    tip: np.ndarray
    tip_rate: np.ndarray
    snap_t: np.ndarray
    snaps: np.ndarray
    y: np.ndarray
    t_final: float
    step: StepChoice
    integrator: str = D.INTEGRATOR
    error: dict = field(default_factory=dict)
    work: dict = field(default_factory=dict)


def simulate(model: Model, y0: np.ndarray, t_end: float, t0: float = 0.0,
             dt: float | None = None, record_from: float | None = None, every: int = 1,
             snap_every: int = 0, period: float | None = None,
             step: StepChoice | None = None, integrator: str = D.INTEGRATOR,
             hht_alpha: float = D.HHT_ALPHA,
             steps_per_period: int = D.STEPS_PER_PERIOD,
             u: float | None = None, rho_inf: float = D.RHO_INF,
             tolerance: float | None = None) -> Response:
    """Integrate eq. (5) from y0 = [q_free, qd_free] at t0 to t_end.

    ``integrator``: "rk4" (the paper's) or "hht" (implicit HHT-alpha, Newton to 1e-10 in q),
    both fixed-step here; "genalpha" (``rho_inf``), "newmark", and any method with a
    ``tolerance`` run in integrators.integrate (``_integrate``).
    ``u``: the flow velocity (default the model's current one; the model is left as it was).

    Records the tip every ``every`` steps and full snapshots every ``snap_every`` steps from
    ``record_from`` on (integrators.integrate: the tip every ``every`` steps' time, no
    snapshots). Raises ComputationError on blow-up (non-finite or |y| > 1e6).
    """
    with model.at(u=u):
        if integrator in ADAPTIVE_ONLY or tolerance is not None:
            return _integrate(model, y0, t_end, t0, dt, record_from, every, period, step,
                              integrator, hht_alpha, steps_per_period, rho_inf, tolerance)
        return _simulate(model, y0, t_end, t0, dt, record_from, every, snap_every, period,
                         step, integrator, hht_alpha, steps_per_period)


def _integrate(model: Model, y0, t_end, t0, dt, record_from, every, period, step, integrator,
               hht_alpha, steps_per_period, rho_inf, tolerance) -> Response:
    """simulate by integrators.integrate, mapped to a Response (no snapshots).

    The tip is recorded every ``every * step.dt`` in time from ``record_from`` (Hermite
    interpolation in the step), so that a step dividing the forcing period gives records
    on whole periods as the fixed-step loops do; the steps are also clipped onto
    t0 + k period (``period``, default the model's forcing period when forced), whose
    samples enter the error estimate. The estimate is always made (a second run).
    """
    n = model.n_free
    y0 = np.array(y0, dtype=float)
    if period is None and model.base and model.params.d0 != 0.0:
        period = 2.0 * math.pi / model.params.omega
    if step is None:
        step = choose_step(model, y0[:n], dt, period=period, integrator="hht",
                           steps_per_period=steps_per_period)
    r = integrators.integrate(
        model, y0, t_end, t0=t0, method=integrator, rho_inf=rho_inf, alpha=hht_alpha,
        dt=step.dt, tolerance=tolerance, record_from=record_from, every=every * step.dt,
        strobe_period=period, estimate=True)
    work = {"steps": r.steps, "rejected": r.rejected, "newton": r.newton,
            "factorisations": r.factorisations, "total": dict(r.work)}
    return Response(r.t, r.tip, r.tip_rate, np.zeros(0), np.zeros((0, model.pipe.n_coords)),
                    r.y, r.t_final, step, integrator, dict(r.error), work)


def _simulate(model: Model, y0, t_end, t0, dt, record_from, every, snap_every, period, step,
              integrator, hht_alpha, steps_per_period) -> Response:
    """simulate at the model's current parameters."""
    n = model.n_free
    y0 = np.array(y0, dtype=float)
    if y0.shape != (2 * n,):
        raise ValueError(f"y0 needs {2 * n} values")
    if step is None:
        step = choose_step(model, y0[:n], dt, period=period, integrator=integrator,
                           steps_per_period=steps_per_period)
    h = step.dt
    nsteps = int(round((t_end - t0) / h))
    rec = 0 if record_from is None else max(0, int(math.ceil((record_from - t0) / h - 1e-9)))
    slots, fixed = tip_slots(model)
    watch = np.array([s for s in slots if s >= 0] + [n + s for s in slots if s >= 0], np.intp)
    check_record(model, nsteps, rec, every, snap_every, watch.size, h)
    try:
        rhs = model.first_order()
        if integrator == "hht" and snap_every == 0:
            tw, W, S, y, done, ok, its = _hht_modified(rhs, y0, t0, h, nsteps, watch, every,
                                                       rec, hht_alpha)
        elif integrator == "hht":
            tw, W, S, y, done, ok, its = rhs.hht(y0, t0, h, nsteps, watch, every, snap_every,
                                                  rec, BLOW_UP, hht_alpha)
        else:
            tw, W, S, y, done, ok = rhs.rk4(y0, t0, h, nsteps, watch, every, snap_every, rec,
                                            BLOW_UP)
    except MemoryError as err:
        raise out_of_memory(f"the time integration ({nsteps} steps of dt = {h:.4g})",
                            err) from None
    if integrator == "hht" and not ok and np.all(np.isfinite(y)) and np.abs(y).max() < BLOW_UP:
        raise ComputationError(
            f"HHT Newton iteration did not converge at t = {t0 + done * h:.6g} with "
            f"dt = {h:.4g}; reduce {param('dt')} or raise {param('steps_per_period')}")
    if not ok:
        raise ComputationError(
            f"time integration blew up at t = {t0 + done * h:.6g} (state non-finite or beyond "
            f"{BLOW_UP:.0e}) with dt = {h:.4g} (RK4 limit {step.dt_max:.4g} at the start); "
            "the motion may be unbounded (check u and d0) or the step too large")
    tip = np.tile(fixed, (tw.size, 1)).astype(float)
    rate = np.zeros_like(tip)
    k = 0
    for c in range(2):
        if slots[c] >= 0:
            tip[:, c] = W[:, k]
            k += 1
    for c in range(2):
        if slots[c] >= 0:
            rate[:, c] = W[:, k]
            k += 1
    snaps = (np.array([model.full(s[:n]) for s in S]) if len(S)
             else np.zeros((0, model.pipe.n_coords)))
    snap_t = t0 + h * (rec + snap_every * np.arange(len(S))) if snap_every else np.zeros(0)
    work = {"steps": int(done), "rejected": 0,
            "newton": int(its[0]) if integrator == "hht" else 0}
    return Response(tw, tip, rate, snap_t, snaps, y, t0 + done * h, step, integrator, {}, work)


def _hht_modified(rhs, y0: np.ndarray, t0: float, h: float, nsteps: int, watch: np.ndarray,
                  every: int, rec: int, alpha: float) -> tuple:
    """FirstOrder.hht's run and results (records y[watch] at steps rec, rec + every, ...
    below nsteps) by _core.genalpha's HHT case (alpha_m = 0, alpha_f = -alpha) at the fixed
    step h with modified Newton: the iteration matrix is kept while Newton contracts by 0.2
    or better per iteration (2 factorisations in a 14400-step sweep point instead of one per
    iteration: 2.5 times faster), to the same tolerance (remaining error of q estimated
    below 1e-10; the records then agree with FirstOrder.hht's to about 1e-10, absolute).
    No snapshots (FirstOrder.hht keeps them). A step where modified Newton fails (its
    stopping test needs a contraction below 0.99, which a correction stalled at round-off
    near the tolerance does not show: the straight cantilever's first step at omega =
    50.25) is retried by genalpha itself (a fresh matrix, then q_{n+1} = q_n); should the
    run still fail, it is made by FirstOrder.hht, whose test is max |delta q| <= 1e-10."""
    coef = (0.0, -alpha, 0.5 - alpha, 0.25 * (1.0 - alpha) ** 2)
    r = genalpha(rhs, y0, t0, t0 + nsteps * h, h, *coef, watch, t0 + rec * h,
                 every * h if every > 0 else 0.0, atol=0.0, bound=BLOW_UP, modified=True,
                 newton_tol=1e-10)
    if r["status"] == 1:  # Newton failed: the full-Newton loop, as before
        return rhs.hht(y0, t0, h, nsteps, watch, every, 0, rec, BLOW_UP, alpha)
    count = -(-(nsteps - rec) // every) if every > 0 and nsteps > rec else 0
    ok = r["status"] == 0
    return (r["t"][:count], r["watched"][:count], np.zeros((0, rhs.nf * 2)), r["y"],
            int(r["steps"]), ok, (int(r["newton"]), int(r["worst"])))


def tip_perturbation(model: Model, q_free: np.ndarray, dtip: tuple[float, float]) -> np.ndarray:
    """q_free plus the static shape of a tip load along ``dtip`` that moves the tip by |dtip|
    in that direction (eq. 9 tangent; the tip may also move a little across it).

    A single load along dtip is used, not an exact 2x2 fit of both tip components: with the
    flow's follower stiffness the tip compliance can be nearly singular (the L-pipe near
    u = 10), and an exact fit then needs huge loads and a far-from-static start.
    """
    slots, _ = tip_slots(model)
    if np.any(slots < 0):
        raise InputError("perturb_tip", "the tip position is held by a support",
                         "perturb a free end, or leave perturb_tip out")
    d = np.asarray(dtip, float)
    size = float(np.hypot(*d))
    if size == 0.0:
        return np.array(q_free, dtype=float)
    e = d / size
    F = np.zeros(model.n_free)
    F[slots] = e
    try:
        D = solve_tangent(model.static_tangent(q_free), F)
    except SingularTangent as err:
        raise ComputationError(f"the tip perturbation cannot be computed: {err}; perturb the "
                               "equilibrium at another u") from None
    along = float(e @ D[slots])
    if abs(along) < 1e-12 * np.abs(D).max():
        raise ComputationError("a tip load along perturb_tip does not move the tip along it; "
                               "perturb in another direction")
    return q_free + (size / along) * D


def start_state(model: Model, q_free: np.ndarray,
                perturb_tip: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """y0 = [q, qd] at rest: q_free with the tip displaced by ``perturb_tip``
    (``tip_perturbation``; zero: unchanged) and zero rates, for ``simulate``."""
    moved = tip_perturbation(model, q_free, perturb_tip) if any(perturb_tip) else q_free
    return np.concatenate([moved, np.zeros(model.n_free)])
