# SPDX-License-Identifier: MIT
"""The response's ``error`` entry (docs/scenes.md, "Errors in summary.json"), beside the
estimators it reads (accuracy: step doubling, the linearised integrator, dt / 2)."""

from __future__ import annotations

import time

import numpy as np

from .. import accuracy
from ..errors import ComputationError
from ..integrators import RANGE_FLOOR
from ..model import Model
from ..scene_types import ResponseAnalysis, Scene
from ..window_stats import window_spread
from .common import error_entry
from .presentation import NOT_ESTIMATED, Progress


def response_error(scene: Scene, model: Model, a: ResponseAnalysis, r, y0: np.ndarray,
                    step, first: int, every: int, period: float | None, summary: dict,
                    progress: Progress | None) -> dict:
    """Response ``error`` (docs/scenes.md, "Errors in summary.json"): relative errors of the
    reported quantities in stepping.quantities' keys (``tip_x_range``, ``frequency``,
    ``strobe``, ``max``) and absolute ones of ``tip_min``/``tip_max``, with ``how``.

    genalpha / newmark / a tolerance: the integrator's own estimate (a second run). Fixed-step
    rk4 and hht, always: step doubling (accuracy.coarse_step_estimate: a run at 2 dt, for
    HHT also 4 dt and the observed order) where 2 dt is within RK4_DOUBLING_LIMIT of the RK4
    stability limit and the runs succeed; on an unforced unresolved window (a transient: no
    recurrence) where the coarsest of those runs would drift more than accuracy.PHASE_LIMIT
    in phase by the record's end (coarse_phase: HHT at the coarsest allowed steps), step
    halving instead (a run at dt / 2, as dt_half); else the
    linearised integrator's
    frequency error and numerical damping at dominant_omega (accuracy.linearised_error).
    ``dt_half``: a second run at dt / 2 and Richardson (accuracy.response_estimate) with
    numerics.error_estimate. Chaotic motion (the classification): pointwise errors
    (``strobe``) are meaningless and the ``horizon`` is reported instead.
    """
    t0 = time.perf_counter()
    num = scene.numerics
    h = step.dt
    n_rec = summary["window"][1] - summary["window"][0]
    chaotic = summary["classification"].get("class") == "chaotic"
    fields: dict = {"tip_sampling": _sampling_error(summary, h * every)}
    how = ["tip_min/tip_max: extrema of the cubic Hermite interpolant of the recorded tip and "
           "its rate; tip_sampling bounds its error, (omega dt_rec)^4 / 384 of the half "
           "range (raw samples: (omega dt_rec)^2 / 8)"]
    if r.t.size < 4 or n_rec <= 0:
        how.append("not estimated: fewer than 4 samples recorded")
        why = f"not estimated: {r.t.size} samples recorded (4 needed)"
        return error_entry(how, t0, **fields, **{k: why for k in (
            "tip_min", "tip_max", "tip_x_range", "frequency", "max")})
    if r.error:
        how.append(f"integrator ({r.method}): {r.error.get('how', '')}")
        if chaotic and r.error.get("tolerance_met") is False:
            how.append("the motion is chaotic (classification): its runs part after the "
                       "predictability horizon, so no step meets a pointwise tolerance on "
                       "it; report its statistics (bifurcation samples, spectra) instead")
        fields.update({k: v for k, v in r.error.items() if k not in ("how", "runs")})
        own = "not estimated: the integrator's own estimate (a second run) is the one given"
        fields["dt_half"] = own
        if period is None and "strobe" in fields:
            fields["strobe"] = "none: the motion is not forced (no stroboscopic samples)"
        for k in ("tip_min", "tip_max"):
            fields[k] = ("not estimated: the integrator's two runs are compared on the tip-X "
                         "range, the frequency and the strobe samples (relative errors) only")
        horizon = f"{own}; where its runs part is not recorded"
        irregular = summary["classification"].get("class") in ("unresolved", "quasi-periodic")
        spread = (_spread_fields(r, r.error.get("runs", ()), summary)
                  if chaotic or irregular else None)
        return error_entry(how, t0, **_pointwise(fields, chaotic, horizon, spread, irregular,
                                                 parted=irregular))
    cheap = halved = None
    omega = summary["dominant_omega"]
    # the phase of a free oscillation drifts, a forced one's is held by the forcing, and a
    # recurring (or static) window's extremes do not move with it: only an unforced
    # unresolved window (a transient) is checked
    cls = summary["classification"].get("class")
    drifts = period is None and cls == "unresolved"
    irregular = cls in ("unresolved", "quasi-periodic")  # no recurrence: may be chaotic
    phase = (accuracy.coarse_phase(r.method, omega, h, float(r.t[-1]), num.hht_alpha)
             if drifts and isinstance(omega, float) and omega > 0 else 0.0)
    if r.method == "rk4" and 2.0 * h > accuracy.RK4_DOUBLING_LIMIT * step.dt_max:
        why = (f"2 dt = {2 * h:.4g} is above {accuracy.RK4_DOUBLING_LIMIT:g} of the RK4 "
               f"stability limit {step.dt_max:.4g}")
    elif phase > accuracy.PHASE_LIMIT:  # the coarser runs are outside the asymptotic range
        f = accuracy.COARSE_FACTORS[r.method][-1]
        if progress is not None:
            progress("response: error estimate, a second run at dt / 2 (the step is coarse)")
        halved = accuracy.response_estimate(model, y0, a.t_end, first * h, dt=h,
                                            integrator=r.method, hht_alpha=num.hht_alpha,
                                            period=period)
        cheap = halved
        coarse = (f"step halving in place of step doubling: the run at {f} dt = {f * h:.4g} "
                  f"would drift {phase:.2g} rad in phase at dominant_omega by t = "
                  f"{float(r.t[-1]):.4g} (linearised), more than "
                  f"{accuracy.PHASE_LIMIT:g}, outside the asymptotic range; ")
    else:
        try:
            cheap = accuracy.coarse_step_estimate(
                model, y0, a.t_end, step, r.t, r.tip, r.tip_rate, first, every, r.method,
                num.hht_alpha, period)
        except ComputationError as err:
            why = f"the run at 2 dt = {2 * h:.4g} failed ({' '.join(str(err).split()[:12])} ...)"
    horizon = ("not estimated: no second run (set numerics.error_estimate = true, or "
               "--error-estimate)")
    if cheap is not None:
        fields.update(_quantity_errors(cheap))
        how.append(("" if halved is None else coarse)
                   + next(iter(cheap.quantities.values())).method)
        horizon = cheap.horizon
        fields["horizon_how"] = cheap.note
    else:
        fields.update(_linearised(r.method, summary["dominant_omega"], h, num.hht_alpha,
                                  a.t_end, period is not None))
        how.append(f"linearised: the {r.method} amplification at dominant_omega and dt "
                   f"({why}): frequency error, numerical damping_ratio and the phase error "
                   "at t_end; an indication only, not shown honest: the higher modes and "
                   "harmonics are not included (set numerics.error_estimate = true for "
                   "dt_half)")
    if num.error_estimate and halved is not None:
        fields["dt_half"] = ("the estimate given: the run at dt / 2 is the one made always "
                             "at this coarse step")
    elif num.error_estimate:
        if progress is not None:
            progress("response: error estimate, a second run at dt / 2")
        est = accuracy.response_estimate(model, y0, a.t_end, first * h, dt=h,
                                         integrator=r.method, hht_alpha=num.hht_alpha,
                                         period=period)
        fine = _pointwise(_quantity_errors(est), chaotic, est.horizon,
                          _spread_fields(r, est.runs, summary)
                          if chaotic or est.parted else None, irregular)
        fine["horizon_how"] = est.note
        fine["wall_time"] = est.wall_time
        fields["dt_half"] = fine
        if isinstance(horizon, str):  # no cheap second run: the horizon of these two
            horizon = est.horizon
            fields["horizon_how"] = est.note
        how.append(f"dt_half: {next(iter(est.quantities.values())).method}")
    else:
        fields["dt_half"] = NOT_ESTIMATED
    spread = (_spread_fields(r, () if cheap is None else cheap.runs, summary)
              if chaotic or isinstance(horizon, float) else None)
    return error_entry(how, t0, **_pointwise(fields, chaotic, horizon, spread, irregular))


def _quantity_errors(est) -> dict:
    """accuracy.ResponseEstimate -> the error fields: absolute tip_min, tip_max and the
    relative ones (accuracy.relative_errors)."""
    q = est.quantities
    value = {k: e.value for k, e in q.items()}
    error = {k: e.error for k, e in q.items()}
    # the error of the displacement's extremes is the tip position's (same offset)
    return {"tip_min": error["tip_min"], "tip_max": error["tip_max"],
            **accuracy.relative_errors(error, value)}


def _linearised(integrator: str, omega: float | str, h: float, alpha: float,
                t_end: float, forced: bool) -> dict:
    none = ("not estimated: the linearised estimate gives the frequency only (set "
            "numerics.error_estimate = true, or --error-estimate, for dt_half)")
    keys = ("tip_min", "tip_max", "tip_x_range") + (("strobe",) if forced else ())
    out = {k: none for k in keys}
    if not isinstance(omega, float) or not omega > 0:
        why = f"not estimated: no dominant frequency ({omega})"
        return {**out, "frequency": why, "damping_ratio": why, "phase": why, "max": why}
    rel, zeta = accuracy.linearised_error(integrator, omega, h, alpha)
    return {**out, "frequency": rel, "damping_ratio": zeta, "phase": rel * omega * t_end,
            "max": rel}


def _sampling_error(summary: dict, spacing: float) -> float | str:
    """(omega dt_rec)^4 / 384 of the tip's half range: the bound on the Hermite interpolant's
    error of a sinusoid at dominant_omega sampled every dt_rec."""
    w = summary["dominant_omega"]
    if isinstance(summary["tip_min"], str):
        return "not estimated: no sample recorded"
    if not isinstance(w, float):
        return f"not estimated: no dominant frequency ({w})"
    half = 0.5 * max(hi - lo for lo, hi in zip(summary["tip_min"], summary["tip_max"]))
    return (w * spacing) ** 4 / 384.0 * half


def _pointwise(fields: dict, chaotic: bool, horizon, spread: dict | None = None,
               irregular: bool = False, parted: bool | None = None) -> dict:
    """The ``horizon`` of two runs (None: they stay within accuracy.PART_DISTANCE; a string:
    there is no second run), ``kind`` ("error", or "spread" where the window statistics'
    entries are spreads) and, for chaotic motion or runs that part, the pointwise errors
    (``strobe``) replaced by what they mean; ``max`` then of tip_x_range and frequency.

    ``spread`` (``_spread_fields``): a chaotic window's statistics (tip_min, tip_max,
    tip_x_range, frequency) get it in place of their errors, labelled; an ``irregular``
    window (unresolved or quasi-periodic: no recurrence) whose runs part (``parted``;
    default: a horizon is given) keeps its errors (they are errors for a motion drifting in
    phase) and gets the spread beside them (``spread``: should the motion be chaotic)."""
    fields = dict(fields, horizon=horizon, kind="error")
    known = isinstance(horizon, float)
    beside = (spread is not None and irregular and not chaotic
              and (known if parted is None else parted))
    if not (chaotic or known or beside):
        return fields
    if chaotic or known:
        when = f"t = {horizon:.4g}" if known else "a time not estimated"
        if "strobe" in fields:
            fields["strobe"] = (f"meaningless: the runs part by {accuracy.PART_DISTANCE:g} at "
                                f"{when} (the predictability horizon); pointwise values after "
                                "it have no error")
        note = ("chaotic (classification): tip_x_range and frequency errors are the spread "
                "of two runs, not errors" if chaotic else
                f"the runs part at {when}: chaotic motion (then tip_x_range and frequency "
                "errors are only the spread of two runs) or the phase drift of a periodic one "
                "(then they are errors)")
        values = [fields.get(k) for k in ("tip_x_range", "frequency")]
        fields["max"] = max((v for v in values if isinstance(v, float)), default=None)
    else:
        note = ("no recurrence (classification): a chaotic motion (then tip_x_range and "
                "frequency errors are only the spread of runs) or a periodic or "
                "quasi-periodic one (then they are errors)")
    if chaotic and spread is not None:
        how = spread.pop("how")
        fields.update(spread, kind="spread", spread_how=how)
        values = [fields.get(k) for k in ("tip_x_range", "frequency")]
        fields["max"] = max((v for v in values if isinstance(v, float)), default=None)
        note = ("chaotic (classification): tip_min, tip_max, tip_x_range and frequency are "
                "statistics of the window, and their entries are its spread (about one "
                "standard deviation over realisations of the motion: what a converged run's "
                "value may differ by; spread_how), not errors")
    elif beside:
        fields["spread_how"] = spread.pop("how")
        fields["spread"] = spread
        note += ("; should it be chaotic (analysis.response.lyapunov = true tells), the "
                 "window statistics are uncertain by their spread instead (spread, "
                 "spread_how)")
    fields["note"] = note
    return fields


def _spread_fields(r, runs, summary: dict) -> dict:
    """window_stats.window_spread of the reported run's record (and the ``runs``' statistics) in
    the error entry's units: tip_min and tip_max absolute [X, Y], tip_x_range relative to
    the range (at least RANGE_FLOOR) and frequency to dominant_omega, with ``how``."""
    spread = window_spread(r.t, r.tip, r.tip_rate, runs)
    rng = summary["tip_max"][0] - summary["tip_min"][0]
    w = summary["dominant_omega"]
    frequency = (float(spread["dominant_omega"] / w)
                 if isinstance(w, float) and w > 0 and np.isfinite(spread["dominant_omega"])
                 else f"none: no dominant frequency ({w})")
    return {"tip_min": spread["tip_min"].tolist(), "tip_max": spread["tip_max"].tolist(),
            "tip_x_range": float(spread["tip_x_range"] / max(abs(rng), RANGE_FLOOR)),
            "frequency": frequency, "how": spread["method"]}
