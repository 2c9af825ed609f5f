# SPDX-License-Identifier: MIT
"""The response analysis: a time history after a tip perturbation (eq. 5; Figs. 9-10, 13)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import accuracy
from ..classify import classify_response
from ..dynamics import simulate_with, start_state
from ..errors import InputError
from ..jsonable import json_float, plain
from ..memory import memory_guard
from ..model import Model
from ..scene_types import ResponseAnalysis, Scene
from ..spectra import dominant_frequency, on_period
from ..steady import tip_reference
from ..timestep import steps_covering, steps_in
from .common import Result, equilibrium, plotting
from .keys import _dt_field, _step, scene_error, scene_keys
from .presentation import Progress, _nice_factor, _shapes, _u_label
from .response_error import response_error

#: Snapshots kept of a response for the oscillating-shape plot (Fig. 9).
SNAPSHOTS = 60


@scene_keys
@memory_guard("the response analysis")
def run(scene: Scene, model: Model, analysis: ResponseAnalysis, outdir: Path,
             progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Time history after a tip perturbation of the equilibrium at u (eq. 5; Figs. 9-10, 13).

    With an excitation the step divides the forcing period (output_every steps times a whole
    number) and the record starts on a multiple of output_every steps, so that the Poincare
    map samples the state once per period exactly. Summary:
    ``window`` [t0, t1] recorded, ``tip_min`` and ``tip_max`` [X, Y] of the tip displacement
    from the reference tip, ``dominant_omega`` of the tip's X displacement (a string saying
    why for a constant signal or a record too short) and the step ``dt``; an empty record
    gives strings saying so.
    """
    a = analysis
    q_eq = equilibrium(scene, model, a.u, progress)
    model = model.at(u=a.u)
    q_free = q_eq[model.free]
    try:
        y0 = start_state(model, q_free, a.perturb_tip)
    except InputError as err:
        raise scene_error(err, scene) from None
    exc = scene.excitation
    period = 2.0 * math.pi / exc.omega if exc is not None else None
    every = a.output_every
    step = _step(scene, model, q_free, a.dt, _dt_field(scene, a.dt, "analysis.response.dt"),
                 None if period is None else period / every)
    h = step.dt
    per_period = steps_in(period, h) if period is not None else None
    first = steps_covering(a.record_from / h, every) * every  # a multiple of every
    snap_every = max(1, int(round(a.t_end / h - first)) // SNAPSHOTS)
    if progress is not None:
        progress(f"response: {_u_label(model)}, t = 0 .. {a.t_end:g}, {step.note}")
    r = simulate_with(scene.numerics, model, y0, a.t_end, step, record_from=first * h,
                      every=every, snap_every=snap_every)
    disp = r.tip - tip_reference(model)
    t = r.t
    poincare = None
    if per_period is not None:
        section = on_period(t, h, per_period)
        poincare = np.column_stack([disp[section, 0], r.tip_rate[section, 0]])
    dominant = (f"none: {t.size} samples recorded, a spectrum needs 4 (a longer record, or a "
                "smaller output_every)")
    if t.size >= 4:
        dominant = (json_float(dominant_frequency(t, disp[:, 0]))
                    or "none: the tip's X displacement is constant over the record")
    window = [float(t[0]), float(t[-1])] if t.size else [float(a.record_from)] * 2
    extremes = ([accuracy.tip_extremes(t, disp[:, c], r.tip_rate[:, c]) for c in range(2)]
                if t.size else None)
    empty = (f"not recorded: no sample in the record from {a.record_from:g} to t_end = "
             f"{a.t_end:g} (record_from below t_end by at least dt * output_every = "
             f"{h * every:.3g})")
    summary = {
        "u": float(a.u), "window": window,
        "tip_min": [e[0] for e in extremes] if t.size else empty,
        "tip_max": [e[1] for e in extremes] if t.size else empty,
        "dominant_omega": dominant, "dt": h, "steps": r.steps,
        "integrator": r.method, "tolerance": scene.numerics.tolerance,
        "work": _work(r),
    }
    summary["classification"] = _classification(model, a, t, disp[:, 0], r)
    summary["error"] = response_error(scene, model, a, r, y0, step, first, every, period,
                                       summary, progress)
    if not len(r.snaps):
        summary["shapes"] = (f"not recorded: the {r.method} run estimates its own error "
                             "and keeps the tip only (no response_shapes.png)")
    pngs = []
    label = _u_label(model)
    if plot and t.size >= 4:
        pngs.append(plotting().response(outdir / "response.png", t, disp[:, 0], disp[:, 1],
                                   title=label, xdot=r.tip_rate[:, 0],
                                   poincare=poincare, x_label="$X_{tip}$", y_label="$Y_{tip}$"))
    if len(r.snaps):
        static_line = model.centreline(q_eq)
        frames = _shapes(model, r.snaps)
        spread = max(float(np.abs(f - static_line).max()) for f in frames)
        magnify = _nice_factor(0.1 / spread) if spread > 0 else 1.0
        if plot:
            pngs.append(plotting().oscillating_shapes(
                outdir / "response_shapes.png", model.centreline(model.q0), static_line, frames,
                magnify=magnify, title=label))
        summary["magnify"] = magnify
    arrays = {"t": t, "tip": r.tip, "tip_rate": r.tip_rate, "tip_displacement": disp,
              "snap_t": r.snap_t, "snaps": r.snaps, "q_static": q_eq, "y_final": r.y,
              "poincare": poincare if poincare is not None else np.zeros((0, 2))}
    return summary, arrays, pngs


def _work(r) -> dict:
    """The run's steps, rejected steps and Newton iterations; with its own error estimate
    also its factorisations and the totals over every run made (``total``)."""
    work = {"steps": r.steps, "rejected": r.rejected, "newton": r.newton}
    if r.error:
        work |= {"factorisations": r.factorisations, "total": dict(r.work)}
    return work


def _classification(model: Model, a: ResponseAnalysis, t: np.ndarray, x: np.ndarray,
                    r) -> dict:
    """classify.classify_response of the recorded tip X, the exponent if asked for."""
    duration = (a.lyapunov_time or (a.t_end - a.record_from)) if a.lyapunov else None
    verdict = classify_response(model, t, x, r.y, r.t_final, duration)
    if verdict["class"] == "unresolved" and not a.lyapunov and "Lyapunov" in verdict["reason"]:
        verdict["reason"] += " (set analysis.response.lyapunov = true)"
    return plain(verdict)
