# SPDX-License-Identifier: MIT
"""The bifurcation analysis: sweeps of omega or u, classified (Figs. 6-8, 11, 12, 14)."""

from __future__ import annotations

import functools
import math
import os
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import defaults as D
from .. import progress as bars
from ..errors import InputError
from ..integrators import ORDER
from ..jsonable import plain
from ..memory import memory_guard
from ..model import Model
from ..scene_types import BifurcationAnalysis, ResponseAnalysis, Scene
from ..timestep import step_for
from ..version import __version__
from .common import Result, equilibrium, error_entry, plotting, scene_u, tip_is_free
from .keys import scene_error, scene_keys
from .presentation import NOT_ESTIMATED, Progress, throttled
from .sweep_point import PointSpec, classified_point, step_cost, sweep_cost, sweep_point

if TYPE_CHECKING:
    import concurrent.futures as cf

#: Initial tip displacement of the bifurcation sweeps (defaults.SWEEP_PERTURBATION).
SWEEP_PERTURBATION = D.SWEEP_PERTURBATION


def _sweep_settings(scene: Scene, model: Model, a: BifurcationAnalysis,
                    perturb: tuple[float, float]) -> dict:
    """Everything that fixes a sweep's results, for its checkpoint key.

    ``poincare_at`` (plots only) is left out, and ``lyapunov``/``lyapunov_time`` while the
    exponent is off, so a sweep checkpointed before those keys existed keeps its key; its
    points written without a class are computed again (sweeps.run_sweep's ``with_info``).
    """
    pipe = model.pipe
    settings = asdict(a)
    settings.pop("poincare_at", None)
    numerics = asdict(scene.numerics)
    numerics.pop("error_estimate", None)  # no sweep point depends on it: --error-estimate resumes
    if not a.lyapunov:
        settings.pop("lyapunov", None)
        settings.pop("lyapunov_time", None)
    out = {
        "version": __version__,
        "nodes": pipe.nodes, "element_length": pipe.element_length, "curved": pipe.curved,
        "supports": [[s.node, s.kind] for s in model.supports],
        "params": asdict(model.params), "flow": model.flow, "base": model.base,
        "gauss_points": model.gauss_points, "analysis": settings,
        "numerics": numerics, "perturb": list(perturb),
    }
    if model.points:  # only then: the keys of sweeps without point terms stay as they were
        out["points"] = [asdict(t) for t in model.points]
    return out


def _sweep_perturbation(scene: Scene, model: Model) -> tuple[float, float]:
    """The response's perturb_tip if the scene gives one, else SWEEP_PERTURBATION.

    Zero when the tip is held by a support.
    """
    if not tip_is_free(model):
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
def run(scene: Scene, model: Model, analysis: BifurcationAnalysis, outdir: Path,
                progress: Progress | None = None, *, executor: cf.Executor | None = None,
                perturb: tuple[float, float] | None = None, plot: bool = True) -> Result:
    """Sweep of omega or u, sampled stroboscopically or at peaks (Figs. 6-8, 11, 12, 14).

    Runs through sweeps.run_sweep, resumable: finished values are checkpointed under
    ``outdir/.sweep-bifurcation/<key hash>/`` and never recomputed. The key hashes the model,
    the sweep settings and the numerics, so a changed scene starts a fresh folder.

    Args:
        scene: The validated scene.
        model: Its model (scene.model()).
        analysis: The [analysis.bifurcation] spec.
        outdir: Folder of the plots and of the checkpoints (``.sweep-bifurcation``).
        progress: Progress lines, or None.
        executor: concurrent.futures executor for the chunks (default: the pool of
            ancfpipe.pool, owned by sweeps.run_sweep).
        perturb: initial tip displacement (default: the response's perturb_tip, else
            SWEEP_PERTURBATION).
        plot: write bifurcation.png (False: no picture, matplotlib not imported).

    Summary: ``parameter``, ``values``, ``samples`` (one list per value), ``record``,
    ``sampling``, ``checkpoints`` (the folder), ``classes`` (per value: ``value``,
    ``class``, ``reason``, the evidence in brief and ``source`` "computed") and
    ``class_counts``. Plots: bifurcation.png coloured by class,
    and bifurcation_poincare.png for the values of ``poincare_at``.
    """
    from ..sweeps import run_sweep, sweep_key  # sweeps and their pool: only when one runs

    a = analysis
    perturb = _sweep_perturbation(scene, model) if perturb is None else tuple(perturb)
    u0 = scene_u(scene, model)
    q_eq = None
    if a.parameter == "omega":
        q_eq = equilibrium(scene, model, u0, progress)[model.free]
    model = model.at(u=u0, omega=scene.excitation.omega if scene.excitation else 0.0)
    key = sweep_key(a.parameter, _sweep_settings(scene, model, a, perturb))
    spec = PointSpec(token=key, pipe=model.pipe, supports=tuple(model.supports),
                     points=model.points, params=model.params, flow=model.flow, base=model.base,
                     gauss_points=model.gauss_points, analysis=a, numerics=scene.numerics,
                     perturb=perturb, q_eq=q_eq)
    folder = outdir / ".sweep-bifurcation" / key.split(":")[1]
    values = a.values()
    if progress is not None:
        progress(f"bifurcation: {values.size} values of {a.parameter} "
                 f"({values[0]:g} .. {values[-1]:g}, {a.sampling}), checkpoints in {folder}")
    report = throttled(None if bars.active() else progress, 5.0)  # the bar says it
    try:
        result = run_sweep(values, functools.partial(classified_point, spec),
                           checkpoint_dir=folder,
                           executor=executor, warm_start=a.warm_start, key=key,
                           cost=sweep_cost(a, values), with_info=True, label="bifurcation",
                           eta_cost=step_cost(model, a, scene.numerics, q_eq, values)
                           if bars.active() else None,
                           progress=lambda done, total: report(
                               f"bifurcation: {done}/{total} values done"))
    except InputError as err:
        raise scene_error(err, scene) from None
    samples = [np.asarray(s, dtype=float) for s in result.samples]
    info = _point_classes(a, result.info)
    classes = [i["class"] for i in info]
    p = model.params
    fixed = [f"u = {p.u:g}"] if a.parameter == "omega" else []
    if model.base:
        fixed.append(f"d0 = {p.d0:g}")
        if a.parameter == "u":
            fixed.append(f"omega = {p.omega:g}")
    pngs = [plotting().bifurcation(
        outdir / "bifurcation.png", values, samples,
        xlabel=r"$\omega$" if a.parameter == "omega" else "$u$",
        ylabel=f"${a.record.upper()}_{{tip}}$ displacement ({a.sampling})",
        title=", ".join(fixed) or "no excitation", classes=classes)] if plot else []
    if plot and a.poincare_at:
        at = sorted({int(np.argmin(np.abs(values - v))) for v in a.poincare_at})
        from .. import plots_dynamics  # lazy: matplotlib only when plotting

        pngs.append(plots_dynamics.poincare(
            outdir / "bifurcation_poincare.png",
            [(info[i].get("section") or {}).get("x", samples[i]) for i in at],
            [(info[i].get("section") or {}).get("xdot") for i in at],
            [f"{a.parameter} = {values[i]:g}: {classes[i]}" for i in at],
            title=", ".join(fixed) or "no excitation"))
    counts = {c: classes.count(c) for c in sorted(set(classes))}
    if progress is not None:
        progress("bifurcation: " + ", ".join(f"{c} {k}" for c, k in counts.items()))
    error = _sweep_error(scene, model, spec, values, result, info, progress)
    summary = {"parameter": a.parameter, "values": values.tolist(),
               "samples": [s.tolist() for s in samples], "record": a.record,
               "sampling": a.sampling, "checkpoints": os.fspath(folder),
               "classes": [plain(_brief(v, i)) for v, i in zip(values, info)],
               "class_counts": counts, "error": error}
    lengths = [s.size for s in samples]
    arrays = {"values": values, "samples_flat": np.concatenate(samples),
              "samples_offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
              "classes": np.array(classes)}
    return summary, arrays, pngs


def _sweep_error(scene: Scene, model: Model, spec: PointSpec, values: np.ndarray, result,
                 info: list[dict], progress: Progress | None) -> dict:
    """Bifurcation ``error``. With numerics.tolerance: every value's own estimate
    (``_tolerance_error``). Else, with numerics.error_estimate, the temporal error of the samples
    at one value, the periodic (or static) one with the fewest steps per forcing period (the
    largest omega; u sweeps: the largest u), by running it at the sweep's step h and at h / 2
    from the same start: max |S(h) - S(h / 2)| 2^p / (2^p - 1), p the integrator's order
    (absolute, dimensionless length). Not per value: the others' errors are not estimated.
    Chaotic and quasi-periodic values are skipped (pointwise errors mean nothing there)."""
    t0 = time.perf_counter()
    a, num = spec.analysis, scene.numerics
    classes = [i["class"] for i in info]
    if num.tolerance is not None:
        return _tolerance_error(t0, values, info, num.tolerance, a.parameter)
    how = [f"samples: {num.integrator}; per value not estimated"]
    if not num.error_estimate:
        return error_entry(how, t0, samples=NOT_ESTIMATED)
    ok = [i for i, c in enumerate(classes) if _periodic(c)]
    if not ok:
        return error_entry(how, t0, samples="not estimated: no periodic or static value "
                            "(pointwise errors of chaotic or quasi-periodic samples mean nothing)")
    i = ok[-1]  # values ascend: the largest omega (fewest steps per period) or u
    warm = result.states[i - 1] if a.warm_start and i > 0 else None
    n = model.n_free
    q_eq = spec.q_eq if a.parameter == "omega" else np.asarray(result.states[i])[1:1 + n]
    period = 2 * math.pi / float(values[i]) if a.parameter == "omega" else None
    h = step_for(num, model.at(**{a.parameter: float(values[i])}), q_eq, num.dt, period).dt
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
        return error_entry(how, t0, samples="not estimated: the two runs give different "
                            "numbers of samples (peaks)", at=float(values[i]))
    err = float(np.abs(runs[0] - runs[1]).max(initial=0.0)) * p / (p - 1.0)
    return error_entry(how, t0, samples=err, at=float(values[i]), dt=h)


def _periodic(kind: str) -> bool:
    """True for the classes whose samples have pointwise errors (periodic and static)."""
    return kind.startswith("period") or kind == "static"


def _tolerance_error(t0: float, values: np.ndarray, info: list[dict], tolerance: float,
                     parameter: str) -> dict:
    """A tolerance sweep's ``error``: each value's own estimate (the integrator's two runs,
    relative to the tip-X range: the largest of its strobe, range and frequency errors),
    its worst over the periodic and static values and where the tolerance is not met; over
    the other values the same number is the spread of two runs that part (chaotic or
    quasi-periodic motion), reported as ``spread``, not as an error. ``samples``: the
    worst relative estimate times its value's peak-to-peak (absolute, dimensionless length)."""
    how = ["samples_relative: per value the integrator's estimate from two runs at local "
           "tolerances atol and atol / r (integrators.run), the largest relative error of "
           "its strobe samples, tip-X range and frequency; the worst over the periodic and "
           "static values; samples: the same times that value's tip peak-to-peak",
           "spread: the same number at the other values, where two runs part (no error)"]
    est = [(float(v), i["class"], (i.get("integrator_error") or {}).get("max"))
           for v, i in zip(values, info)]
    p2p = {float(v): i.get("peak_to_peak") for v, i in zip(values, info)}
    if all(e is None for _, _, e in est):
        return error_entry(how, t0, samples_relative="not estimated: the checkpoints hold no "
                           "per-value estimate (delete the checkpoint folder to recompute)")
    periodic = [(v, e) for v, c, e in est if _periodic(c) and e is not None]
    other = [(v, e) for v, c, e in est if not _periodic(c) and e is not None]
    fields: dict = {"tolerance": tolerance}
    if periodic:
        v, e = max(periodic, key=lambda p: p[1])
        fields.update(samples_relative=e, at=v,
                      samples=e * p2p[v] if p2p[v] is not None else None,
                      not_met_at=[v for v, e in periodic if e > tolerance])
        fields["tolerance_met"] = not fields["not_met_at"]
    else:
        fields["samples_relative"] = ("not estimated: no periodic or static value (pointwise "
                                      "errors of chaotic or quasi-periodic samples mean nothing)")
    if other:
        fields["spread"] = max(e for _, e in other)
        fields["spread_at"] = [v for v, _ in other]
    fields["per_value"] = [{parameter: v, "class": c, "estimate": e} for v, c, e in est]
    return error_entry(how, t0, **fields)


def _point_classes(a: BifurcationAnalysis, info: list[dict]) -> list[dict]:
    """The class of every sweep point as sweep_point computed it, the reason of an
    unresolved one naming the key that would decide it."""
    for i in info:
        if i["class"] == "unresolved" and not a.lyapunov and "Lyapunov" in i.get("reason", ""):
            i["reason"] += " (set analysis.bifurcation.lyapunov = true)"
    return info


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
        if "lattice" in sp:  # the torus test's fit (bases, combinations, chance) or why none
            out["lattice"] = sp["lattice"]
    ly = info.get("lyapunov")
    if ly:
        out["exponent"], out["half_width"] = ly["exponents"][0], ly["half_width"][0]
    return out
