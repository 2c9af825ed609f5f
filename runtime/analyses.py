# SPDX-License-Identifier: MIT
"""The analyses of a scene: statics, modes, stability, time response and bifurcation sweeps.

Each analysis function takes ``(scene, model, analysis, outdir, progress, *, plot=True)`` and
returns ``(summary, arrays, plots)``: a JSON-ready dict, the arrays to store (one .npz per
analysis) and the PNG files it wrote into ``outdir`` (none with ``plot=False``; matplotlib is
then never imported). All quantities are dimensionless (lengths / L,
time tau of eq. 4); displacements are relative to the reference (undeformed) tip.
"""

from __future__ import annotations

import functools
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import __version__, accuracy, budget
from . import defaults as D
from .budget import memory_guard
from .dynamics import simulate_with
from .eigen import spectrum
from .eigen import stability as stability_scan
from .errors import ComputationError, InputError
from .model import Model, Parameters
from .plots_response import dominant_frequency
from .presentation import (
    NOT_ESTIMATED,
    Progress,
    _frequency_text,
    _json_float,
    _nice_factor,
    _shapes,
    _thin,
    _u_label,
    _u_marks,
    newton_summary,
    throttled,
)
from .scene import Scene
from .scene_keys import SCENE_KEYS, _dt_field, _step, scene_error, scene_keys  # noqa: F401
from .scene_types import (
    BifurcationAnalysis,
    ModesAnalysis,
    ResponseAnalysis,
    StabilityAnalysis,
    StaticAnalysis,
)
from .statics import StaticPath, path
from .steady import extrema, on_period, start_state, tip_reference  # noqa: F401 (extrema)
from .units import omega_to_hz

if TYPE_CHECKING:  # sweeps and their pool are imported by the sweeps that run (6-9 ms)
    import concurrent.futures as cf

    from .sweep_point import PointSpec

Result = tuple[dict, dict[str, np.ndarray], list[Path]]

#: Initial tip displacement of the bifurcation sweeps (defaults.SWEEP_PERTURBATION).
SWEEP_PERTURBATION = D.SWEEP_PERTURBATION
#: Branches tracked by the stability scan, and how many of them are plotted (Fig. 5b).
TRACKED_MODES, PLOTTED_MODES = 6, 4
#: Snapshots kept of a response for the oscillating-shape plot (Fig. 9).
SNAPSHOTS = 60
#: u_cr bracket of the continuation's Hopf point: the first cycles lie about 1e-4 above it.
HOPF_TOL = 1e-6


# --------------------------------------------------------------------------- helpers


def _plots():
    """The plot module, imported at the first picture (matplotlib only when plotting)."""
    from . import plots

    return plots


def needs_flow(scene: Scene) -> bool:
    """True if any analysis of the scene runs at u != 0 or scans u (flow kernels needed)."""
    base_u = scene.dimensionless().u
    for a in scene.analyses.values():
        if isinstance(a, StabilityAnalysis):
            return True
        if isinstance(a, BifurcationAnalysis) and (a.parameter == "u" or base_u != 0.0):
            return True
        if isinstance(a, StaticAnalysis) and any(u != 0.0 for u in a.u):
            return True
        if isinstance(a, (ModesAnalysis, ResponseAnalysis)) and a.u != 0.0:
            return True
    return not scene.analyses and base_u != 0.0


@memory_guard("building the model")
def build_model(scene: Scene) -> Model:
    """The scene's Model: flow kernels if any analysis needs u != 0, excitation kernels if forced.

    Args:
        scene: A validated scene.

    Returns:
        The Model at the scene's u (0 without flow kernels) and excitation.
    """
    d = scene.dimensionless()
    flow = needs_flow(scene)
    exc = scene.excitation
    params = Parameters(
        u=d.u if flow else 0.0, beta=d.beta, Pi0=d.Pi0,
        d0=exc.d0 if exc else 0.0, omega=exc.omega if exc else 0.0,
        direction=exc.vector() if exc else (1.0, 0.0),
        extra=getattr(scene.parameters, "extra", ()),
    )
    return Model(scene.pipe(), scene.supports, params, flow=flow, base=exc is not None,
                 gauss_points=scene.numerics.gauss_points)


def static_path(model: Model, us: Sequence[float], u_step: float = D.U_STEP,
                tol: float = D.NEWTON_TOL, progress: Progress | None = None) -> StaticPath:
    """statics.path with progress lines "statics: u = ..." at most once a second."""
    report = throttled(progress)
    return path(model, us, u_step, tol, lambda u: report(f"statics: u = {u:.3f}"))


def equilibria(model: Model, us: Sequence[float], u_step: float = D.U_STEP,
               tol: float = D.NEWTON_TOL, progress: Progress | None = None) -> np.ndarray:
    """Static equilibria (full coordinates, one row per entry of ``us``, in that order); see
    ``statics.path``."""
    return static_path(model, us, u_step, tol, progress).q


def _equilibrium(scene: Scene, model: Model, u: float, progress: Progress | None) -> np.ndarray:
    num = scene.numerics
    return equilibria(model, [u], num.u_step, num.newton_tol, progress)[0]


def _scene_u(scene: Scene, model: Model) -> float:
    """The scene's own u (0 for a model without flow kernels)."""
    return scene.dimensionless().u if model.flow else 0.0


def _tip_is_free(model: Model) -> bool:
    i = 4 * model.pipe.tip_node
    return bool(np.isin([i, i + 1], model.free).all())


# --------------------------------------------------------------------------- preflight


@scene_keys
def preflight(scene: Scene, model: Model) -> None:
    """Cheap checks that scene validation cannot make without a model; run before computing.

    Refuses a scene whose estimated memory exceeds the safe share of the RAM
    (budget.check; the time limit is the CLI's, --allow-large), a stability scan below u = 0
    (the scan continues the statics upwards from 0), a tip perturbation of a held tip, and a
    time step above the RK4 stability limit (checked about the reference state: the limit
    hardly depends on the state, docs/model.md row 11).

    Raises:
        InputError: naming the key.
    """
    src = scene.source
    budget.check(scene, allow_large=True)
    for name, a in scene.analyses.items():
        field = f"analysis.{name}"
        if isinstance(a, StabilityAnalysis) and a.u_min < 0:
            raise InputError(f"{field}.u_min", f"must be >= 0, got {a.u_min!r}",
                             "the scan starts from the static path at u = 0; give u_min >= 0", src)
        if isinstance(a, ResponseAnalysis):
            if any(a.perturb_tip) and not _tip_is_free(model):
                raise InputError(f"{field}.perturb_tip", "the tip position is held by a support",
                                 "perturb a free end, or leave perturb_tip out", src)
            dt = a.dt
            key = _dt_field(scene, dt, f"{field}.dt")
        elif isinstance(a, BifurcationAnalysis):
            dt, key = scene.numerics.dt, "numerics.dt"
        else:
            continue
        if dt is not None:
            u = a.u if isinstance(a, ResponseAnalysis) else _scene_u(scene, model)
            with model.at(u=u):
                _step(scene, model, model.q0[model.free], dt, key)


# --------------------------------------------------------------------------- static


@scene_keys
@memory_guard("the static analysis")
def static(scene: Scene, model: Model, analysis: StaticAnalysis, outdir: Path,
           progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Equilibria at the requested u, continued from u = 0 (eq. 7; Figs. 4, 5a).

    Summary: ``u`` (as given), ``tip_displacement`` [[dX, dY], ...] from the reference tip,
    the achieved Newton residual (``newton_summary``; arrays ``residual``, ``relative`` per u)
    and ``error`` (``_static_error``).
    """
    us = list(analysis.u)
    num = scene.numerics
    path = static_path(model, us, num.u_step, num.newton_tol, progress)
    q = path.q
    tip = model.tip(q) - tip_reference(model)
    order = np.argsort(us, kind="stable")
    pngs = [_plots().configurations(
        outdir / "static.png", [model.centreline(q[i]) for i in order],
        reference=model.centreline(model.q0), values=[us[i] for i in order],
        title="static configurations")] if plot else []
    summary = {"u": [float(u) for u in us], "tip_displacement": tip.tolist(),
               **newton_summary(float(path.residual.max(initial=0.0)),
                                float(path.relative.max(initial=0.0)), num.newton_tol)}
    summary["error"] = _static_error(scene, model, us, path)
    arrays = {"u": np.array(us, dtype=float), "q": q, "tip_displacement": tip,
              "residual": path.residual, "relative": path.relative}
    return summary, arrays, pngs


# --------------------------------------------------------------------------- modes


@scene_keys
@memory_guard("the modes analysis")
def modes(scene: Scene, model: Model, analysis: ModesAnalysis, outdir: Path,
          progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Complex frequencies and mode shapes about the equilibrium at u (eq. 8; Fig. 2, Table 1).

    Summary: ``u``, ``omega`` [[Re w, Im w], ...] for the lowest ``count`` by Re w, ``hz``
    (Re w in Hz) for physical scenes and ``error`` (``_modes_error``). The plot shows the
    real part of each complex shape about the equilibrium.
    """
    num = scene.numerics
    eq = static_path(model, [analysis.u], num.u_step, num.newton_tol, progress)
    q = eq.q[0]
    model.set(u=analysis.u)
    spec = spectrum(model, q[model.free], with_modes=True)
    k = min(analysis.count, spec.w.size)
    w, shapes = spec.w[:k], spec.modes[:, :k]
    summary: dict = {"u": float(analysis.u), "omega": [[float(z.real), float(z.imag)] for z in w]}
    titles = [f"mode {j + 1}: {_frequency_text(z)}" for j, z in enumerate(w)]
    if scene.is_physical:
        hz = [omega_to_hz(float(z.real), scene.parameters, scene.length_scale) for z in w]
        summary["hz"] = hz
        titles = [f"{t} ({f:.1f} Hz)" for t, f in zip(titles, hz)]
    summary["error"] = _modes_error(scene, model, analysis, eq, k)
    pngs = [_plots().mode_shapes(outdir / "modes.png", model.centreline(q),
                                 [model.centreline(shapes[:, j]) for j in range(k)],
                                 titles)] if plot else []
    return summary, {"u": np.float64(analysis.u), "w": w, "modes": shapes, "q": q}, pngs


# --------------------------------------------------------------------------- stability


@scene_keys
@memory_guard("the stability analysis")
def stability(scene: Scene, model: Model, analysis: StabilityAnalysis, outdir: Path,
              progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Eigenvalues about the static path over u; first loss of stability (eqs. 8-9; Fig. 5).

    Summary: ``u_cr`` (None if stable up to u_max), ``mode`` (branch numbered from u_min),
    ``type`` ("flutter" or "divergence"), ``omega_cr`` (Re w at u_cr), the achieved Newton
    residual over every equilibrium used (``newton_summary``) and ``error``
    (``_stability_error``). Plots: Argand
    diagram of the lowest four branches, Re w and Im w versus u, and the equilibria scanned.
    """
    st = stability_scan(model, analysis.u_max, analysis.u_min, analysis.u_step, analysis.tol,
                        count=TRACKED_MODES, newton_tol=scene.numerics.newton_tol,
                        progress=throttled(progress))
    summary = {"u_cr": _json_float(st.u_cr), "mode": st.mode, "type": st.kind,
               "omega_cr": _json_float(st.omega_cr), "u_min": analysis.u_min,
               "u_max": analysis.u_max,
               **newton_summary(st.newton_residual, st.newton_relative,
                                scene.numerics.newton_tol)}
    summary["error"] = _stability_error(scene, model, analysis, st, progress)
    if progress is not None:
        found = (f"u_cr = {st.u_cr:.5g} ({st.kind}, mode {st.mode})" if st.u_cr is not None
                 else f"stable up to u = {analysis.u_max:g}")
        progress(f"stability: {found}")
    pngs = _stability_plots(scene, model, st, outdir) if plot else []
    arrays = {"u": st.u, "w": st.w, "q": st.q,
              "u_cr": np.float64(np.nan if st.u_cr is None else st.u_cr)}
    return summary, arrays, pngs


def _stability_plots(scene: Scene, model: Model, st, outdir: Path) -> list[Path]:
    """Argand diagram, Re w and Im w versus u, and the equilibria scanned (Fig. 5)."""
    plots = _plots()
    keep = _thin(st.u.size)
    return [
        plots.argand(outdir / "stability_argand.png", st.u, st.w, PLOTTED_MODES,
                     u_marks=_u_marks(st.u), title="complex frequencies (labels: u)"),
        plots.frequencies_vs_u(outdir / "stability_frequencies.png", st.u, st.w, PLOTTED_MODES,
                               title=scene.title),
        plots.configurations(
            outdir / "stability_configurations.png", _shapes(model, st.q[keep]),
            reference=model.centreline(model.q0), values=st.u[keep],
            title="static configurations"),
    ]


# --------------------------------------------------------------------------- error entries


def _error_entry(how: list[str], t0: float, **fields) -> dict:
    """An analysis's ``error``: the fields, ``how`` (the estimators, "; "-joined) and
    ``wall_time`` (s spent on the estimates since t0), JSON-ready."""
    return _json_ready({"how": "; ".join(how), **fields,
                        "wall_time": time.perf_counter() - t0})


def _newton_fields(residual: float, relative: float) -> dict:
    return {"newton_residual": residual, "newton_residual_relative": relative}


def _static_error(scene: Scene, model: Model, us: list[float], path: StaticPath) -> dict:
    """Static ``error``: the Newton residual; ``tip_newton`` [[eX, eY], ...] per u, the tip's
    error due to it (accuracy.newton_tip_error); ``tip_discretisation`` per u by a second
    mesh and Richardson (accuracy.static_estimate) with numerics.error_estimate, else
    NOT_ESTIMATED. Absolute, dimensionless lengths."""
    t0 = time.perf_counter()
    num = scene.numerics
    saved = model.params.u
    how = ["newton_residual: achieved max |r| (absolute, and relative to the force scale s)",
           "tip_newton: |dq| at the tip, dq = K^-1 r with the tangent at each equilibrium"]
    fields = _newton_fields(float(path.residual.max(initial=0.0)),
                            float(path.relative.max(initial=0.0)))
    fields["tip_newton"] = accuracy.newton_tip_error(model, us, path.q)
    if num.error_estimate:
        est = accuracy.static_estimate(model, us, num.u_step, num.newton_tol)
        row = {float(u): i for i, u in enumerate(est.u)}
        fields["tip_discretisation"] = np.array([est.tip.error[row[abs(float(u))]]
                                                 for u in us])
        fields["tip_discretisation_wall_time"] = est.tip.wall_time
        how.append(f"tip_discretisation: {est.tip.method}")
    else:
        fields["tip_discretisation"] = NOT_ESTIMATED
    model.set(u=saved)
    return _error_entry(how, t0, **fields)


def _modes_error(scene: Scene, model: Model, a: ModesAnalysis, eq: StaticPath,
                 count: int) -> dict:
    """Modes ``error``: the equilibrium's Newton residual; ``omega`` the discretisation error
    |w - w_exact| of each complex frequency reported (accuracy.modes_estimate: a second mesh
    and Richardson; ``hz`` the same in Hz for physical scenes) with numerics.error_estimate,
    else NOT_ESTIMATED."""
    t0 = time.perf_counter()
    num = scene.numerics
    how = ["newton_residual: achieved max |r| of the equilibrium"]
    fields = _newton_fields(float(eq.residual.max()), float(eq.relative.max()))
    if num.error_estimate:
        est = accuracy.modes_estimate(model, a.u, count, num.u_step, num.newton_tol)
        fields["omega"] = est.error
        if scene.is_physical:
            fields["hz"] = [omega_to_hz(float(e), scene.parameters, scene.length_scale)
                            for e in est.error]
        how.append(f"omega: {est.method}")
    else:
        fields["omega"] = NOT_ESTIMATED
    model.set(u=a.u)
    return _error_entry(how, t0, **fields)


def _stability_error(scene: Scene, model: Model, a: StabilityAnalysis, st,
                     progress: Progress | None) -> dict:
    """Stability ``error``: the Newton residual over the equilibria; ``u_cr_bisection`` (half
    the final bracket, at most tol / 2); ``u_cr`` and ``omega_cr`` by a second mesh and
    Richardson (accuracy.critical_estimates, the bisection tolerance included in u_cr) with
    numerics.error_estimate, else NOT_ESTIMATED."""
    t0 = time.perf_counter()
    num = scene.numerics
    how = ["newton_residual: achieved max |r| over every equilibrium of the scan",
           "u_cr_bisection: half the bracket width tol of the bisection"]
    fields = _newton_fields(st.newton_residual, st.newton_relative)
    fields["u_cr_bisection"] = 0.5 * a.tol if st.u_cr is not None else None
    if num.error_estimate and st.u_cr is not None:
        if progress is not None:
            progress("stability: error estimate on the refined mesh")
        est = accuracy.critical_estimates(model, a.u_max, a.u_min, a.u_step, a.tol,
                                          num.newton_tol, coarse=st)
        fields["u_cr"], fields["omega_cr"] = est["u_cr"].error, est["omega_cr"].error
        how += [est["u_cr"].method, est["omega_cr"].method]
    elif num.error_estimate:
        fields["u_cr"] = fields["omega_cr"] = (f"not estimated: stable up to u_max = "
                                               f"{a.u_max:g}")
    else:
        fields["u_cr"] = fields["omega_cr"] = NOT_ESTIMATED
    return _error_entry(how, t0, **fields)



# --------------------------------------------------------------------------- response


@scene_keys
@memory_guard("the response analysis")
def response(scene: Scene, model: Model, analysis: ResponseAnalysis, outdir: Path,
             progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Time history after a tip perturbation of the equilibrium at u (eq. 5; Figs. 9-10, 13).

    With an excitation the step divides the forcing period (output_every steps times a whole
    number) and the record starts on a multiple of output_every steps, so that the Poincare
    map samples the state once per period exactly. Summary:
    ``window`` [t0, t1] recorded, ``tip_min`` and ``tip_max`` [X, Y] of the tip displacement
    from the reference tip, ``dominant_omega`` of the tip's X displacement (None for a
    constant signal) and the step ``dt``.
    """
    a = analysis
    q_eq = _equilibrium(scene, model, a.u, progress)
    model.set(u=a.u)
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
    per_period = int(round(period / h)) if period is not None else None
    first = math.ceil(a.record_from / h / every - 1e-9) * every  # a multiple of every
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
    dominant = None
    if t.size >= 4:
        dominant = _json_float(dominant_frequency(t, disp[:, 0]))
    window = [float(t[0]), float(t[-1])] if t.size else [float(a.record_from)] * 2
    extremes = ([accuracy.tip_extremes(t, disp[:, c], r.tip_rate[:, c]) for c in range(2)]
                if t.size else None)
    summary = {
        "u": float(a.u), "window": window,
        "tip_min": [e[0] for e in extremes] if t.size else None,
        "tip_max": [e[1] for e in extremes] if t.size else None,
        "dominant_omega": dominant, "dt": h, "steps": r.work["steps"],
        "integrator": r.integrator, "tolerance": scene.numerics.tolerance,
        "work": r.work,
    }
    summary["classification"] = _classification(model, a, t, disp[:, 0], r)
    summary["error"] = _response_error(scene, model, a, r, y0, step, first, every, period,
                                       summary, progress)
    if not len(r.snaps):
        summary["shapes"] = (f"not recorded: the {r.integrator} run of integrators.integrate "
                             "keeps the tip only (no response_shapes.png)")
    pngs = []
    label = _u_label(model)
    if plot and t.size >= 4:
        pngs.append(_plots().response(outdir / "response.png", t, disp[:, 0], disp[:, 1],
                                   title=label, xdot=r.tip_rate[:, 0],
                                   poincare=poincare, x_label="$X_{tip}$", y_label="$Y_{tip}$"))
    if len(r.snaps):
        static_line = model.centreline(q_eq)
        frames = _shapes(model, r.snaps)
        spread = max(float(np.abs(f - static_line).max()) for f in frames)
        magnify = _nice_factor(0.1 / spread) if spread > 0 else 1.0
        if plot:
            pngs.append(_plots().oscillating_shapes(
                outdir / "response_shapes.png", model.centreline(model.q0), static_line, frames,
                magnify=magnify, title=label))
        summary["magnify"] = magnify
    arrays = {"t": t, "tip": r.tip, "tip_rate": r.tip_rate, "tip_displacement": disp,
              "snap_t": r.snap_t, "snaps": r.snaps, "q_static": q_eq, "y_final": r.y,
              "poincare": poincare if poincare is not None else np.zeros((0, 2))}
    return summary, arrays, pngs


def _classification(model: Model, a: ResponseAnalysis, t: np.ndarray, x: np.ndarray,
                    r) -> dict:
    """classify.classify_response of the recorded tip X, the exponent if asked for."""
    from .classify import classify_response  # lazy: only a response needs it

    duration = (a.lyapunov_time or (a.t_end - a.record_from)) if a.lyapunov else None
    verdict = classify_response(model, t, x, r.y, r.t_final, duration)
    if verdict["class"] == "unresolved" and not a.lyapunov and "Lyapunov" in verdict["reason"]:
        verdict["reason"] += " (set analysis.response.lyapunov = true)"
    return _json_ready(verdict)


def _json_ready(value):
    """Nested dicts, lists and arrays with NaN and infinities as None (JSON has neither)."""
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _json_ready(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return _json_float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def _response_error(scene: Scene, model: Model, a: ResponseAnalysis, r, y0: np.ndarray,
                    step, first: int, every: int, period: float | None, summary: dict,
                    progress: Progress | None) -> dict:
    """Response ``error`` (docs/scenes.md, "Errors in summary.json"): relative errors of the
    reported quantities in integrators.integrate's keys (``tip_x_range``, ``frequency``,
    ``strobe``, ``max``) and absolute ones of ``tip_min``/``tip_max``, with ``how``.

    genalpha / newmark / a tolerance: the integrator's own estimate (a second run). Fixed-step
    rk4 and hht, always: step doubling (accuracy.coarse_step_estimate: a run at 2 dt, for
    HHT also 4 dt and the observed order) where 2 dt is within RK4_DOUBLING_LIMIT of the RK4
    stability limit and the runs succeed, else the linearised integrator's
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
    if r.error:
        how.append(f"integrator ({r.integrator}): {r.error.get('how', '')}")
        fields.update({k: v for k, v in r.error.items() if k != "how"})
        fields["dt_half"] = ("not estimated: the integrator's own estimate (a second run) is "
                             "the one given")
        return _error_entry(how, t0, **fields)
    if r.t.size < 4 or n_rec <= 0:
        how.append("not estimated: fewer than 4 samples recorded")
        return _error_entry(how, t0, **fields)
    cheap = None
    if r.integrator == "rk4" and 2.0 * h > accuracy.RK4_DOUBLING_LIMIT * step.dt_max:
        why = (f"2 dt = {2 * h:.4g} is above {accuracy.RK4_DOUBLING_LIMIT:g} of the RK4 "
               f"stability limit {step.dt_max:.4g}")
    else:
        try:
            cheap = accuracy.coarse_step_estimate(
                model, y0, a.t_end, step, r.t, r.tip, r.tip_rate, first, every, r.integrator,
                num.hht_alpha, period)
        except ComputationError as err:
            why = f"the run at 2 dt = {2 * h:.4g} failed ({' '.join(str(err).split()[:12])} ...)"
    horizon = ("not estimated: no second run (set numerics.error_estimate = true, or "
               "--error-estimate)")
    if cheap is not None:
        fields.update(_quantity_errors(cheap))
        how.append(next(iter(cheap.quantities.values())).method)
        horizon = cheap.horizon
        fields["horizon_how"] = cheap.note
    else:
        fields.update(_linearised(r.integrator, summary["dominant_omega"], h, num.hht_alpha,
                                  a.t_end, period is not None))
        how.append(f"linearised: the {r.integrator} amplification at dominant_omega and dt "
                   f"({why}): frequency error, numerical damping_ratio and the phase error "
                   "at t_end; an indication only, not shown honest: the higher modes and "
                   "harmonics are not included (set numerics.error_estimate = true for "
                   "dt_half)")
    if num.error_estimate:
        if progress is not None:
            progress("response: error estimate, a second run at dt / 2")
        est = accuracy.response_estimate(model, y0, a.t_end, first * h, dt=h,
                                         integrator=r.integrator, hht_alpha=num.hht_alpha,
                                         period=period)
        fine = _pointwise(_quantity_errors(est), chaotic, est.horizon)
        fine["horizon_how"] = est.note
        fine["wall_time"] = est.wall_time
        fields["dt_half"] = fine
        if isinstance(horizon, str):  # no cheap second run: the horizon of these two
            horizon = est.horizon
            fields["horizon_how"] = est.note
        how.append(f"dt_half: {next(iter(est.quantities.values())).method}")
    else:
        fields["dt_half"] = NOT_ESTIMATED
    return _error_entry(how, t0, **_pointwise(fields, chaotic, horizon))


def _quantity_errors(est) -> dict:
    """accuracy.ResponseEstimate -> the error fields: absolute tip_min, tip_max and the
    relative ones (accuracy.relative_errors)."""
    q = est.quantities
    value = {k: e.value for k, e in q.items()}
    error = {k: e.error for k, e in q.items()}
    # the error of the displacement's extremes is the tip position's (same offset)
    return {"tip_min": error["tip_min"], "tip_max": error["tip_max"],
            **accuracy.relative_errors(error, value)}


def _linearised(integrator: str, omega: float | None, h: float, alpha: float,
                t_end: float, forced: bool) -> dict:
    none = ("not estimated: the linearised estimate gives the frequency only (set "
            "numerics.error_estimate = true, or --error-estimate, for dt_half)")
    keys = ("tip_min", "tip_max", "tip_x_range") + (("strobe",) if forced else ())
    out = {k: none for k in keys}
    if omega is None or not omega > 0:
        return {**out, "frequency": None, "damping_ratio": None, "phase": None, "max": None}
    rel, zeta = accuracy.linearised_error(integrator, omega, h, alpha)
    return {**out, "frequency": rel, "damping_ratio": zeta, "phase": rel * omega * t_end,
            "max": rel}


def _sampling_error(summary: dict, spacing: float) -> float | None:
    """(omega dt_rec)^4 / 384 of the tip's half range: the bound on the Hermite interpolant's
    error of a sinusoid at dominant_omega sampled every dt_rec."""
    w = summary["dominant_omega"]
    if w is None or summary["tip_min"] is None:
        return None
    half = 0.5 * max(hi - lo for lo, hi in zip(summary["tip_min"], summary["tip_max"]))
    return (w * spacing) ** 4 / 384.0 * half


def _pointwise(fields: dict, chaotic: bool, horizon) -> dict:
    """The ``horizon`` of two runs (None: they stay within accuracy.PART_DISTANCE; a string:
    there is no second run) and, for chaotic motion or runs that part, the pointwise errors
    (``strobe``) replaced by what they mean; ``max`` then of tip_x_range and frequency."""
    fields = dict(fields, horizon=horizon)
    parted = isinstance(horizon, float)
    if not (chaotic or parted):
        return fields
    when = f"t = {horizon:.4g}" if parted else "a time not estimated"
    if "strobe" in fields:
        fields["strobe"] = (f"meaningless: the runs part by {accuracy.PART_DISTANCE:g} at "
                            f"{when} (the predictability horizon); pointwise values after it "
                            "have no error")
    spread = [fields.get(k) for k in ("tip_x_range", "frequency")]
    fields["max"] = max((v for v in spread if isinstance(v, float)), default=None)
    fields["note"] = ("chaotic (classification): tip_x_range and frequency errors are the "
                      "spread of two runs, not errors" if chaotic else
                      f"the runs part at {when}: chaotic motion (then tip_x_range and "
                      "frequency errors are only the spread of two runs) or the phase drift "
                      "of a periodic one (then they are errors)")
    return fields


# --------------------------------------------------------------------------- bifurcation


def _sweep_settings(scene: Scene, model: Model, a: BifurcationAnalysis,
                    perturb: tuple[float, float]) -> dict:
    """Everything that fixes a sweep's results, for its checkpoint key.

    ``poincare_at`` (plots only) is left out, and ``lyapunov``/``lyapunov_time`` while the
    exponent is off, so a sweep checkpointed before those keys existed keeps its key and
    resumes (its points then carry no class: ``_point_classes`` classifies their samples).
    """
    pipe = model.pipe
    settings = asdict(a)
    settings.pop("poincare_at", None)
    numerics = asdict(scene.numerics)
    numerics.pop("error_estimate", None)  # no sweep point depends on it: --error-estimate resumes
    if not a.lyapunov:
        settings.pop("lyapunov", None)
        settings.pop("lyapunov_time", None)
    return {
        "version": __version__,
        "nodes": pipe.nodes, "element_length": pipe.element_length, "curved": pipe.curved,
        "supports": [[s.node, s.kind] for s in model.supports],
        "params": asdict(model.params), "flow": model.flow, "base": model.base,
        "gauss_points": model.gauss_points, "analysis": settings,
        "numerics": numerics, "perturb": list(perturb),
    }


def _sweep_perturbation(scene: Scene, model: Model) -> tuple[float, float]:
    """The response's perturb_tip if the scene gives one, else SWEEP_PERTURBATION.

    Zero when the tip is held by a support.
    """
    if not _tip_is_free(model):
        return (0.0, 0.0)
    sweep = next((a for a in scene.analyses.values() if isinstance(a, BifurcationAnalysis)), None)
    if sweep is not None and sweep.perturb_tip is not None:
        return tuple(sweep.perturb_tip)
    resp = next((a for a in scene.analyses.values() if isinstance(a, ResponseAnalysis)), None)
    if resp is not None and any(resp.perturb_tip):
        return tuple(resp.perturb_tip)
    return SWEEP_PERTURBATION


@scene_keys
@memory_guard("the bifurcation analysis")
def bifurcation(scene: Scene, model: Model, analysis: BifurcationAnalysis, outdir: Path,
                progress: Progress | None = None, *, executor: cf.Executor | None = None,
                perturb: tuple[float, float] | None = None, plot: bool = True) -> Result:
    """Sweep of omega or u, sampled stroboscopically or at peaks (Figs. 6-8, 11, 12, 14).

    Runs through sweeps.run_sweep, resumable: finished values are checkpointed under
    ``outdir/.sweep-bifurcation/<key hash>/`` and never recomputed. The key hashes the model,
    the sweep settings and the numerics, so a changed scene starts a fresh folder.

    Args:
        scene, model, analysis, outdir, progress: as for every analysis.
        executor: concurrent.futures executor for the chunks (default: the pool of
            ancfpipe.pool, owned by sweeps.run_sweep).
        perturb: initial tip displacement (default: the response's perturb_tip, else
            SWEEP_PERTURBATION).
        plot: write bifurcation.png (False: no picture, matplotlib not imported).

    Summary: ``parameter``, ``values``, ``samples`` (one list per value), ``record``,
    ``sampling``, ``checkpoints`` (the folder), ``classes`` (per value: ``value``,
    ``class``, ``reason`` and the evidence in brief, ``source`` "computed" or
    "checkpoint samples") and ``class_counts``. Plots: bifurcation.png coloured by class,
    and bifurcation_poincare.png for the values of ``poincare_at``.
    """
    from .sweep_point import PointSpec, classified_point, sweep_cost
    from .sweeps import run_sweep, sweep_key

    a = analysis
    perturb = _sweep_perturbation(scene, model) if perturb is None else tuple(perturb)
    u0 = _scene_u(scene, model)
    q_eq = None
    if a.parameter == "omega":
        q_eq = _equilibrium(scene, model, u0, progress)[model.free]
    model.set(u=u0, omega=scene.excitation.omega if scene.excitation else 0.0)
    key = sweep_key(a.parameter, _sweep_settings(scene, model, a, perturb))
    spec = PointSpec(token=key, pipe=model.pipe, supports=tuple(model.supports),
                     params=model.params, flow=model.flow, base=model.base,
                     gauss_points=model.gauss_points, analysis=a, numerics=scene.numerics,
                     perturb=perturb, q_eq=q_eq)
    folder = outdir / ".sweep-bifurcation" / key.split(":")[1]
    values = a.values()
    if progress is not None:
        progress(f"bifurcation: {values.size} values of {a.parameter} "
                 f"({values[0]:g} .. {values[-1]:g}, {a.sampling}), checkpoints in {folder}")
    report = throttled(progress, 5.0)
    try:
        result = run_sweep(values, functools.partial(classified_point, spec),
                           checkpoint_dir=folder,
                           executor=executor, warm_start=a.warm_start, key=key,
                           cost=sweep_cost(a, values),
                           progress=lambda done, total: report(
                               f"bifurcation: {done}/{total} values done"))
    except InputError as err:
        raise scene_error(err, scene) from None
    samples = [np.asarray(s, dtype=float) for s in result.samples]
    info = _point_classes(model, a, values, samples, result.info)
    classes = [i["class"] for i in info]
    p = model.params
    fixed = [f"u = {p.u:g}"] if a.parameter == "omega" else []
    if model.base:
        fixed.append(f"d0 = {p.d0:g}")
        if a.parameter == "u":
            fixed.append(f"omega = {p.omega:g}")
    pngs = [_plots().bifurcation(
        outdir / "bifurcation.png", values, samples,
        xlabel=r"$\omega$" if a.parameter == "omega" else "$u$",
        ylabel=f"${a.record.upper()}_{{tip}}$ displacement ({a.sampling})",
        title=", ".join(fixed) or "no excitation", classes=classes)] if plot else []
    if plot and a.poincare_at:
        at = sorted({int(np.argmin(np.abs(values - v))) for v in a.poincare_at})
        from . import plots_dynamics  # lazy: matplotlib only when plotting

        pngs.append(plots_dynamics.poincare(
            outdir / "bifurcation_poincare.png",
            [(info[i].get("section") or {}).get("x", samples[i]) for i in at],
            [(info[i].get("section") or {}).get("xdot") for i in at],
            [f"{a.parameter} = {values[i]:g}: {classes[i]}" for i in at],
            title=", ".join(fixed) or "no excitation"))
    counts = {c: classes.count(c) for c in sorted(set(classes))}
    if progress is not None:
        progress("bifurcation: " + ", ".join(f"{c} {k}" for c, k in counts.items()))
    error = _sweep_error(scene, model, spec, values, result, classes, progress)
    summary = {"parameter": a.parameter, "values": values.tolist(),
               "samples": [s.tolist() for s in samples], "record": a.record,
               "sampling": a.sampling, "checkpoints": os.fspath(folder),
               "classes": [_json_ready(_brief(v, i)) for v, i in zip(values, info)],
               "class_counts": counts, "error": error}
    lengths = [s.size for s in samples]
    arrays = {"values": values, "samples_flat": np.concatenate(samples),
              "samples_offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
              "classes": np.array(classes)}
    return summary, arrays, pngs


def _sweep_error(scene: Scene, model: Model, spec: PointSpec, values: np.ndarray, result,
                 classes: list[str], progress: Progress | None) -> dict:
    """Bifurcation ``error``: with numerics.error_estimate the temporal error of the samples
    at one value, the periodic (or static) one with the fewest steps per forcing period (the
    largest omega; u sweeps: the largest u), by running it at the sweep's step h and at h / 2
    from the same start: max |S(h) - S(h / 2)| 2^p / (2^p - 1), p the integrator's order
    (absolute, dimensionless length). Not per value: the others' errors are not estimated.
    Chaotic and quasi-periodic values are skipped (pointwise errors mean nothing there)."""
    from .dynamics import step_for
    from .integrators import ORDER
    from .sweep_point import sweep_point

    t0 = time.perf_counter()
    a, num = spec.analysis, scene.numerics
    how = [f"samples: {num.integrator}; per value not estimated"]
    if not num.error_estimate:
        return _error_entry(how, t0, samples=NOT_ESTIMATED)
    if num.tolerance is not None:
        return _error_entry(how, t0, samples=f"not estimated: the adaptive integrator meets "
                            f"numerics.tolerance = {num.tolerance:g} per value (relative)")
    ok = [i for i, c in enumerate(classes) if c.startswith("period") or c == "static"]
    if not ok:
        return _error_entry(how, t0, samples="not estimated: no periodic or static value "
                            "(pointwise errors of chaotic or quasi-periodic samples mean nothing)")
    i = ok[-1]  # values ascend: the largest omega (fewest steps per period) or u
    warm = result.states[i - 1] if a.warm_start and i > 0 else None
    n = model.n_free
    q_eq = spec.q_eq if a.parameter == "omega" else np.asarray(result.states[i])[1:1 + n]
    with model.at(**{a.parameter: float(values[i])}):
        period = 2 * math.pi / float(values[i]) if a.parameter == "omega" else None
        h = step_for(num, model, q_eq, num.dt, period).dt
    if progress is not None:
        progress(f"bifurcation: error estimate, {a.parameter} = {values[i]:g} at dt = {h:.3g} "
                 "and dt / 2")
    runs = []
    for k, dt in enumerate((h, 0.5 * h)):
        sp = replace(spec, numerics=replace(num, dt=dt), token=f"{spec.token}/error{k}")
        runs.append(np.asarray(sweep_point(sp, float(values[i]), warm)[0], dtype=float))
    p = 2.0 ** ORDER[num.integrator]
    how.append(f"samples: the value {a.parameter} = {values[i]:g} run at dt = {h:.4g} and "
               f"dt / 2 from the same start, max |S(dt) - S(dt / 2)| 2^p / (2^p - 1), "
               f"p = {ORDER[num.integrator]}")
    if runs[0].shape != runs[1].shape:
        return _error_entry(how, t0, samples="not estimated: the two runs give different "
                            "numbers of samples (peaks)", at=float(values[i]))
    err = float(np.abs(runs[0] - runs[1]).max(initial=0.0)) * p / (p - 1.0)
    return _error_entry(how, t0, samples=err, at=float(values[i]), dt=h)


def _point_classes(model: Model, a: BifurcationAnalysis, values: np.ndarray,
                   samples: list[np.ndarray], info: list) -> list[dict]:
    """The class of every sweep point: as computed by sweep_point, or, for a point loaded
    from a checkpoint written without one, from its stored samples alone
    (``source = "checkpoint samples"``; stroboscopic: classify_samples with the samples'
    own spread as the scale; peaks: the recurrence of the alternate extrema)."""
    from .classify import classify_samples, recurrence

    out = []
    for v, s, i in zip(values, samples, info):
        if i is not None:
            if (i["class"] == "unresolved" and not a.lyapunov
                    and "Lyapunov" in i.get("reason", "")):
                i["reason"] += " (set analysis.bifurcation.lyapunov = true)"
            out.append(i)
            continue
        if a.sampling == "stroboscopic":
            omega = float(v) if a.parameter == "omega" else model.params.omega
            c = classify_samples(s, omega, a.periods, float(np.ptp(s)) if s.size else 0.0)
        else:
            c = _class_from_extrema(s, recurrence)
        c["source"] = "checkpoint samples"
        c["reason"] += ("; classified from the checkpoint's samples (written without a "
                        "class: no spectrum of the motion or exponent)")
        out.append(c)
    return out


def _class_from_extrema(s: np.ndarray, recurrence) -> dict:
    """Class from the last extrema of a peak-sampled point (maxima and minima alternate)."""
    if s.size <= 1:
        return {"class": "static", "reason": "one sample: the motion died out"}
    start = 0 if s.size < 2 or s[0] > s[1] else 1
    tops = s[start::2]
    tol = 1e-3 * max(float(np.ptp(s)), 1e-6)
    n, errors = recurrence(tops, 8, tol)
    if n is None:
        return {"class": "unresolved", "reason": "the maxima do not recur up to period 8",
                "poincare": {"clusters": None, "recurrence_error": errors}}
    return {"class": f"period-{n}", "period": n, "reason": f"{n} cluster(s) of maxima",
            "poincare": {"clusters": n, "spread": errors[n - 1]}}


def _brief(value: float, info: dict) -> dict:
    """A sweep point's class with its evidence in brief, for summary.json."""
    out = {"value": float(value), "class": info["class"], "reason": info.get("reason", ""),
           "source": info.get("source")}
    pc = info.get("poincare") or {}
    out["clusters"], out["spread"] = pc.get("clusters"), pc.get("spread")
    sp = info.get("spectrum")
    if sp:
        out["lines"] = [round(float(f), 6) for f, _ in sp.get("lines", [])[:4]]
        out["commensurate"] = sp.get("commensurate")
    ly = info.get("lyapunov")
    if ly:
        out["exponent"], out["half_width"] = ly["exponents"][0], ly["half_width"][0]
    return out


# --------------------------------------------------------------------------- continuation


@scene_keys
@memory_guard("the continuation analysis")
def continuation(scene: Scene, model: Model, analysis, outdir: Path,
                 progress: Progress | None = None, *, plot: bool = True) -> Result:
    """The flutter limit cycle continued in u from its Hopf point (continuation.py; issue 10).

    The stability scan 0..u_max gives u_cr and omega_cr; the branch (shooting on the RK4
    period map, pseudo-arclength in (y0, T, u)) runs to u_stop. Summary: ``u_cr``,
    ``omega_cr``, ``period_cr``, ``points`` (u, period, amplitude = tip-X half
    peak-to-peak, stable, max_modulus), ``bifurcations`` (changes of stability with their
    kind), ``hopf`` (continuation.hopf_fit of the first points: criticality with its
    evidence). Plots: the branch (solid stable, dashed unstable, markers at bifurcations)
    and the Floquet multipliers of the first and last points on the unit circle (none with
    ``plot=False``: matplotlib is then not imported).
    """
    from .continuation import hopf_fit, limit_cycle_branch
    from .errors import ComputationError

    a = analysis
    if a.parameter == "omega":
        return _forced_continuation(scene, model, a, outdir, progress, plot=plot)
    if not model.flow:  # no analysis of the scene at u != 0: the flow kernels are needed
        model = Model(model.pipe, model.supports, model.params, flow=True, base=model.base,
                      gauss_points=model.gauss_points)
    st = stability_scan(model, a.u_max, 0.0, scene.numerics.u_step, HOPF_TOL,
                        newton_tol=scene.numerics.newton_tol, progress=throttled(progress))
    if st.u_cr is None or st.kind != "flutter":
        raise ComputationError(
            f"no flutter (Hopf point) up to u = {a.u_max:g}"
            + (f" (the first loss of stability is {st.kind} at u = {st.u_cr:.5g})"
               if st.u_cr is not None else "")
            + "; raise analysis.continuation.u_max, or there is no limit cycle to follow")
    if progress is not None:
        progress(f"continuation: Hopf point u_cr = {st.u_cr:.6g}, omega_cr = "
                 f"{st.omega_cr:.6g}; following the limit cycle to u = {a.u_stop:g}")
    branch = limit_cycle_branch(model, st.u_cr, st.omega_cr, eps=a.eps, u_stop=a.u_stop,
                                ds=a.ds, max_points=a.max_points, progress=progress)
    pts = branch.points
    u = np.array([p.u for p in pts])
    amp = np.array([p.amplitude for p in pts])
    stable = np.array([p.floquet["stable"] for p in pts])
    summary = _json_ready({**branch.to_dict(), "hopf": hopf_fit(branch, len(a.eps))})
    summary["error"] = _branch_error(scene, model, branch, HOPF_TOL, progress)
    pngs = []
    if plot:
        from . import plots_dynamics  # lazy: matplotlib only when plotting

        pngs = [plots_dynamics.branch(outdir / "continuation.png", u, amp, stable,
                                      branch.bifurcations, hopf=st.u_cr,
                                      title="flutter limit cycle from its Hopf point"),
                plots_dynamics.multipliers(
                    outdir / "continuation_multipliers.png",
                    [pts[0].multipliers, pts[-1].multipliers],
                    [f"u = {pts[0].u:.4g}", f"u = {pts[-1].u:.4g}"],
                    title="Floquet multipliers")]
    mu = np.array([p.multipliers for p in pts])
    arrays = {"u": u, "period": np.array([p.period for p in pts]), "amplitude": amp,
              "stable": stable, "y0": np.array([p.y0 for p in pts]), "multipliers": mu}
    return summary, arrays, pngs


def _forced_continuation(scene: Scene, model: Model, a, outdir: Path,
                         progress: Progress | None, *, plot: bool) -> Result:
    """The forced period-1 response continued in omega (continuation.forced_branch): the
    scene's excitation and u, from the equilibrium there. Summary: ``parameter``,
    ``points`` (value, amplitude = tip-X half peak-to-peak, stable, max_modulus, kind),
    ``bifurcations`` (located: value, kind, amplitude, the crossing ``multiplier`` and its
    ``test`` distance from the unit circle, ``between`` the neighbours), ``stop_reason``,
    ``steps_per_period``, ``u``, ``d0``. Arrays: ``omega``, ``amplitude``, ``stable``,
    ``y0``, ``multipliers``. Plots: the branch and the multipliers of its first and last
    points."""
    from .continuation import forced_branch

    u = scene.dimensionless().u  # needs_flow does not look at a continuation
    if u != 0.0 and not model.flow:
        model = Model(model.pipe, model.supports, model.params, flow=True, base=model.base,
                      gauss_points=model.gauss_points)
    q_eq = _equilibrium(scene, model, u, progress)[model.free]
    model.set(u=u)
    if progress is not None:
        progress(f"continuation: the forced response in omega from {a.start:g} towards "
                 f"{a.stop:g} (u = {u:g}, d0 = {model.params.d0:g})")
    branch = forced_branch(model, q_eq, a.start, a.stop, a.step, max_points=a.max_points,
                           transient=a.transient, progress=throttled(progress))
    pts = branch.points
    omega = np.array([p.p for p in pts])
    amp = np.array([p.amplitude for p in pts])
    stable = np.array([p.floquet["stable"] for p in pts])
    summary = _json_ready({**branch.to_dict(), "u": u, "d0": model.params.d0})
    summary["error"] = _branch_error(scene, model, branch, None, progress)
    pngs = []
    if plot:
        from . import plots_dynamics  # lazy: matplotlib only when plotting

        pngs = [plots_dynamics.branch(
                    outdir / "continuation.png", omega, amp, stable, branch.bifurcations,
                    title=f"forced response, u = {u:g}, d0 = {model.params.d0:g}",
                    xlabel=r"$\omega$"),
                plots_dynamics.multipliers(
                    outdir / "continuation_multipliers.png",
                    [pts[0].multipliers, pts[-1].multipliers],
                    [f"omega = {pts[0].p:.4g}", f"omega = {pts[-1].p:.4g}"],
                    title="Floquet multipliers")]
    arrays = {"omega": omega, "amplitude": amp, "stable": stable,
              "y0": np.array([p.y0 for p in pts]),
              "multipliers": np.array([p.multipliers for p in pts])}
    return summary, arrays, pngs


def _branch_error(scene: Scene, model: Model, branch, hopf_tol: float | None,
                  progress: Progress | None) -> dict:
    """Continuation ``error``: always the Newton tolerance of every point (relative residual of
    the period map), the largest |test function| of the located bifurcations (a multiplier's
    distance from its crossing) and, for the u branch, the Hopf point's bracket; with
    numerics.error_estimate the temporal error of the last point's amplitude (and period,
    u branch) by shooting it again at twice the RK4 steps per period, Richardson with order 4:
    |Q(N) - Q(2N)| 16/15 (absolute, dimensionless). Else NOT_ESTIMATED."""
    from .continuation import MapBranch
    from .shooting import orbit_tip, shoot

    t0 = time.perf_counter()
    forced = isinstance(branch, MapBranch)  # else the limit cycle's CycleBranch in u
    tol = branch.tol
    located = [abs(b["test"]) for b in branch.bifurcations
               if b.get("located") and b.get("test") is not None]
    how = [f"points: Newton on the RK4 period map ({branch.steps} steps per period) to a "
           f"relative residual of {tol:g}",
           "bifurcation_test: largest |test function| at a located bifurcation"]
    fields = {"newton_tol": tol, "bifurcation_test": max(located) if located else None,
              "steps_per_period": branch.steps}
    if hopf_tol is not None:
        fields["hopf_bracket"] = hopf_tol
        how.append("hopf_bracket: the stability scan's bracket of u_cr, where the branch starts")
    if not scene.numerics.error_estimate or not branch.points:
        fields["amplitude"] = NOT_ESTIMATED
        return _error_entry(how, t0, **fields)
    last = branch.points[-1]
    if progress is not None:
        progress("continuation: error estimate, the last point at twice the steps per period")
    if forced:
        model.set(omega=float(last.p))
        orbit = shoot(model, last.y0, steps=2 * branch.steps)
    else:
        model.set(u=float(last.u))
        orbit = shoot(model, last.y0, period=last.period, steps=2 * branch.steps)
        fields["period"] = abs(orbit.period - last.period) * 16.0 / 15.0
    _, tip = orbit_tip(model, orbit)
    fine = 0.5 * float(np.ptp(tip[:, 0]))
    fields["amplitude"] = abs(fine - last.amplitude) * 16.0 / 15.0
    fields["at"] = float(last.p if forced else last.u)
    how.append(f"amplitude{'' if forced else ', period'}: the last point (at "
               f"{'omega' if forced else 'u'} = {fields['at']:.6g}) shot again at "
               f"{2 * branch.steps} steps per period (Newton to 1e-10), |Q(N) - Q(2N)| 16/15 "
               "(RK4, order 4), which holds the point's Newton error as well as the temporal one")
    return _error_entry(how, t0, **fields)


#: Analysis name -> function, as in the scene's [analysis.*] tables.
ANALYSES: dict[str, Callable[..., Result]] = {
    "static": static,
    "modes": modes,
    "stability": stability,
    "response": response,
    "bifurcation": bifurcation,
    "continuation": continuation,
}
