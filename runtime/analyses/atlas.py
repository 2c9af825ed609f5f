# SPDX-License-Identifier: MIT
"""The atlas analysis: a grid over two of u, omega, d0, every point a classified sweep point.

The grid's points run through sweeps.run_sweep as one sweep of flat indices k = iy nx + ix,
cut into one chunk per row (n_chunks = the number of rows, equal blocks): each row is computed
in order, every point warm-started from its neighbour along x (the inner parameter), and rows
run in parallel on whatever executor run_sweep uses. Checkpoints, resume, interruption and
progress are run_sweep's. Each point is sweep_point.classified_point of the bifurcation
sweep of x at the row's y, so a row equals the one-parameter sweep run as one chunk.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import defaults as D
from ..errors import InputError
from ..integrators import ORDER
from ..jsonable import hook, plain
from ..memory import memory_guard
from ..model import Model
from ..scene_types import ATLAS_AXES, AtlasAnalysis, ResponseAnalysis, Scene
from ..timestep import step_for
from .bifurcation import _brief, _sweep_settings
from .common import Result, equilibrium, error_entry, scene_u, tip_is_free
from .keys import scene_error, scene_keys
from .presentation import NOT_ESTIMATED, Progress, throttled
from .sweep_point import PointSpec, classified_point

if TYPE_CHECKING:
    import concurrent.futures as cf

#: The paper's one-parameter sweeps (its Figs. 8, 11, 12, 14: omega 0.5 .. 100 at fixed u
#: and d0; the shipped runtime/scenes/fig*_u*_d*.toml), drawn on an atlas that holds them:
#: (figure, swept parameter, its range, the fixed parameters).
PAPER_SWEEPS = tuple(
    (f"Fig. {fig}({panel})", "omega", (0.5, 100.0), {"u": u, "d0": d0})
    for fig, u in ((8, 5.0), (11, 7.0), (12, 8.0), (14, 12.0))
    for panel, d0 in (("a", 0.001), ("b", 0.01), ("c", 0.05)))

#: Class codes of the ``class_code`` array: this order, then period-n as n (period-1 is 1).
CLASS_CODES = {"static": 0, "quasi-periodic": -1, "chaotic": -2, "unresolved": -3}


@dataclass(frozen=True, eq=False)
class AtlasSpec:
    """What an atlas worker needs (small, picklable): the scene's sweep point, the grid and
    each row's equilibrium (free coordinates; None where x = "u", whose points continue it)."""

    base: PointSpec
    x: str
    y: str
    x_values: np.ndarray
    y_values: np.ndarray
    row_q_eq: tuple[np.ndarray | None, ...]


def point_values(spec: AtlasSpec, index: int) -> dict[str, float]:
    """The parameters of grid point ``index`` (= iy nx + ix): {x: x value, y: y value}."""
    iy, ix = divmod(int(index), spec.x_values.size)
    return {spec.x: float(spec.x_values[ix]), spec.y: float(spec.y_values[iy])}


def point_spec(spec: AtlasSpec, index: int) -> tuple[PointSpec, float]:
    """The sweep point of grid point ``index`` and the value it is called with: the x value
    for x = "u" or "omega"; omega for x = "d0" (the point's d0 then is in its parameters).
    The worker's model is cached by token, which names what the sweep point takes from it
    (sweep_point._sampled sets u and, in an omega sweep, omega): d0, and omega along u."""
    iy = int(index) // spec.x_values.size
    values = point_values(spec, index)
    b = spec.base
    params = b.params.replace(**values)
    token = f"{b.token}/d0={params.d0!r}" + (f"/omega={params.omega!r}" if spec.x == "u" else "")
    sp = replace(b, token=token, params=params, q_eq=spec.row_q_eq[iy])
    return sp, values["u"] if spec.x == "u" else params.omega


def atlas_point(spec: AtlasSpec, index: float, warm: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray, dict]:
    """One grid point (the task given to sweeps.run_sweep): classified_point at the point's
    parameters, warm-started from the previous point of its row (never across rows)."""
    k = int(index)
    if k % spec.x_values.size == 0:
        warm = None  # a row starts cold (its chunk does too: one chunk per row)
    sp, value = point_spec(spec, k)
    return classified_point(sp, value, warm)


def _perturbation(scene: Scene, model: Model, a: AtlasAnalysis) -> tuple[float, float]:
    """The atlas's perturb_tip, else the response's if any, else SWEEP_PERTURBATION (zero
    for a held tip), as the bifurcation sweep's."""
    if not tip_is_free(model):
        return (0.0, 0.0)
    if a.perturb_tip is not None:
        return tuple(a.perturb_tip)
    resp = next((r for r in scene.analyses.values() if isinstance(r, ResponseAnalysis)), None)
    if resp is not None and any(resp.perturb_tip):
        return tuple(resp.perturb_tip)
    return D.SWEEP_PERTURBATION


def _third(a: AtlasAnalysis, params) -> tuple[str, float]:
    """The parameter of ATLAS_AXES on neither axis and its (the scene's) value."""
    name = next(n for n in ATLAS_AXES if n not in (a.x, a.y))
    return name, float(getattr(params, name))


@scene_keys
@memory_guard("the atlas")
def run(scene: Scene, model: Model, analysis: AtlasAnalysis, outdir: Path,
        progress: Progress | None = None, *, executor: cf.Executor | None = None,
        plot: bool = True) -> Result:
    """A (x, y) atlas: every grid point classified, with its evidence and amplitude.

    Runs through sweeps.run_sweep, resumable point by point: checkpoints under
    ``outdir/.sweep-bifurcation/atlas-<key hash>/`` (the key hashes the model, the grid, the
    per-point settings and the numerics). Arrays (``atlas.npz``): ``x_values`` (nx,),
    ``y_values`` (ny,), ``classes``, ``class_code`` (CLASS_CODES; period-n as n),
    ``peak_to_peak`` (the tip coordinate's peak-to-peak, dimensionless length), ``exponent``
    (nan without lyapunov), ``evidence`` (JSON per point) all (ny, nx); ``samples_flat`` and
    ``samples_offsets`` in point order. Plots: atlas_classes.png (a class map with a legend)
    and atlas_amplitude.png, with the paper's sweeps (PAPER_SWEEPS) that lie in the grid drawn
    as lines.
    """
    from ..sweeps import run_sweep, sweep_key  # sweeps and their pool: only when one runs

    a = analysis
    perturb = _perturbation(scene, model, a)
    u0 = scene_u(scene, model)
    model = model.at(u=u0, omega=scene.excitation.omega)
    xv, yv = a.x_values(), a.y_values()
    third = _third(a, model.params)
    rows_u = yv if a.y == "u" else np.full(yv.size, u0)
    eq: dict[float, np.ndarray] = {}
    if a.x != "u":  # each row's equilibrium, as the omega sweep finds its own
        for u in dict.fromkeys(rows_u.tolist()):
            eq[u] = equilibrium(scene, model, u, progress)[model.free]
    row_q_eq = tuple(eq.get(float(u)) for u in rows_u)
    point = a.point()
    settings = _sweep_settings(scene, model, point, perturb)
    settings["atlas"] = {"x": a.x, "y": a.y, "x_values": xv, "y_values": yv}
    key = sweep_key("atlas", settings)
    base = PointSpec(token=key, pipe=model.pipe, supports=tuple(model.supports),
                     params=model.params, flow=model.flow, base=model.base,
                     gauss_points=model.gauss_points, analysis=point, numerics=scene.numerics,
                     perturb=perturb, q_eq=None, points=model.points)
    spec = AtlasSpec(base, a.x, a.y, xv, yv, row_q_eq)
    folder = outdir / ".sweep-bifurcation" / f"atlas-{key.split(':')[1]}"
    n = xv.size * yv.size
    if progress is not None:
        progress(f"atlas: {xv.size} x {yv.size} points ({a.x} {xv[0]:g} .. {xv[-1]:g} along "
                 f"each row, {a.y} {yv[0]:g} .. {yv[-1]:g}; {third[0]} = {third[1]:g}), "
                 f"checkpoints in {folder}")
    report = throttled(progress, 5.0)
    try:
        result = run_sweep(np.arange(n, dtype=float), functools.partial(atlas_point, spec),
                           checkpoint_dir=folder, executor=executor, n_chunks=yv.size,
                           warm_start=a.warm_start, key=key, with_info=True,
                           progress=lambda done, total: report(
                               f"atlas: {done}/{total} points done"))
    except InputError as err:
        raise scene_error(err, scene) from None
    info = result.info
    shape = (yv.size, xv.size)
    classes = np.array([i["class"] for i in info]).reshape(shape)
    p2p = np.array([float(i.get("peak_to_peak", math.nan)) for i in info]).reshape(shape)
    briefs = [_point_brief(spec, k, i) for k, i in enumerate(info)]
    exponent = np.array([math.nan if b.get("exponent") is None else b["exponent"]
                         for b in briefs]).reshape(shape)
    counts = {c: int(np.sum(classes == c)) for c in sorted(set(classes.ravel().tolist()))}
    lines = paper_lines(a, third, xv, yv)
    if progress is not None:
        progress("atlas: " + ", ".join(f"{c} {k}" for c, k in counts.items()))
    error = _atlas_error(scene, model, spec, result, progress)
    pngs = []
    if plot:
        from .. import plots_atlas  # lazy: matplotlib only when plotting

        title = f"{ATLAS_AXES[third[0]].label} = {third[1]:g}"
        labels = (ATLAS_AXES[a.x].label, ATLAS_AXES[a.y].label)
        pngs = [plots_atlas.class_map(outdir / "atlas_classes.png", xv, yv, classes, *labels,
                                      title=title, lines=lines),
                plots_atlas.amplitude_map(outdir / "atlas_amplitude.png", xv, yv, p2p, *labels,
                                          title=title, lines=lines,
                                          label=f"tip {a.record.upper()} peak-to-peak")]
    samples = [np.asarray(s, dtype=float) for s in result.samples]
    lengths = [s.size for s in samples]
    summary = {"x": a.x, "y": a.y, "x_values": xv.tolist(), "y_values": yv.tolist(),
               "fixed": {third[0]: third[1]}, "points": n, "record": a.record,
               "sampling": a.sampling, "checkpoints": os.fspath(folder),
               "classes": classes.tolist(), "class_counts": counts,
               "peak_to_peak": p2p.tolist(), "paper_sweeps": [
                   {k: v for k, v in line.items() if k != "range"} for line in lines],
               "error": error}
    arrays = {"x_values": xv, "y_values": yv, "classes": classes,
              "class_code": np.vectorize(_code, otypes=[np.int64])(classes),
              "peak_to_peak": p2p, "exponent": exponent,
              "evidence": np.array([json.dumps(b, default=hook, allow_nan=True)
                                    for b in briefs]).reshape(shape),
              "samples_flat": np.concatenate(samples) if samples else np.empty(0),
              "samples_offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)}
    return summary, arrays, pngs


def _code(name: str) -> int:
    """A class's code (CLASS_CODES; period-n: n)."""
    return int(name.split("-")[1]) if name.startswith("period-") else CLASS_CODES[name]


def _point_brief(spec: AtlasSpec, k: int, info: dict) -> dict:
    """A grid point's class with its evidence in brief (the bifurcation's, the point's
    parameters, its peak-to-peak, and a lattice fit's bases and residual)."""
    values = point_values(spec, k)
    out = plain({**values, **_brief(values[spec.x], info)})
    out.pop("value", None)
    out["peak_to_peak"] = info.get("peak_to_peak")
    fit = (info.get("spectrum") or {}).get("lattice")
    if isinstance(fit, dict):
        out["lattice"] = {key: fit.get(key) for key in ("bases", "order", "residual", "chance")}
    return out


def paper_lines(a: AtlasAnalysis, third: tuple[str, float], xv: np.ndarray,
                yv: np.ndarray) -> list[dict]:
    """The paper's sweeps (PAPER_SWEEPS) that lie in the grid: swept along an axis, at the
    atlas's value of its third parameter, with their fixed value on the other axis inside its
    range. Each: ``figure``, ``along`` (the axis swept), ``at`` {parameter: value}, ``range``
    (the swept range clipped to the grid) and ``row`` (the grid row or column index that is
    that value, None if it falls between)."""
    out = []
    axes = {a.x: xv, a.y: yv}
    for figure, swept, (lo, hi), fixed in PAPER_SWEEPS:
        other = a.y if swept == a.x else a.x if swept == a.y else None
        if other is None or not math.isclose(fixed.get(third[0], math.nan), third[1],
                                             rel_tol=1e-12, abs_tol=1e-15):
            continue
        at, grid = fixed[other], axes[other]
        if not grid.min() - 1e-12 <= at <= grid.max() + 1e-12:
            continue
        span = (max(lo, float(axes[swept].min())), min(hi, float(axes[swept].max())))
        if span[0] > span[1]:
            continue
        hit = np.flatnonzero(np.isclose(grid, at, rtol=0.0, atol=1e-9))
        out.append({"figure": figure, "along": "x" if swept == a.x else "y", "at": {other: at},
                    "range": span, "row": int(hit[0]) if hit.size else None})
    return out


def _atlas_error(scene: Scene, model: Model, spec: AtlasSpec, result,
                 progress: Progress | None) -> dict:
    """The atlas's ``error``. With numerics.tolerance: the worst of the periodic and static
    points' own estimates (relative, the integrator's two runs; the spread at the others).
    Else, with numerics.error_estimate, the temporal error of one periodic (or static) point,
    the one with the largest omega (fewest steps per forcing period), run at the atlas's step
    h and at h / 2 from the same start: max |S(h) - S(h / 2)| 2^p / (2^p - 1) of its samples
    and the same of its peak-to-peak (absolute, dimensionless length). Not per point."""
    t0 = time.perf_counter()
    num = scene.numerics
    info = result.info
    periodic = [k for k, i in enumerate(info) if _periodic(i["class"])]
    if num.tolerance is not None:
        how = ["samples_relative: per point the integrator's estimate from two runs at local "
               "tolerances atol and atol / r (integrators.run), the largest relative error of "
               "its strobe samples, tip range and frequency; the worst over the periodic and "
               "static points; spread: the same at the others, where two runs part"]
        est = [(k, (i.get("integrator_error") or {}).get("max")) for k, i in enumerate(info)]
        fields: dict = {"tolerance": num.tolerance}
        worst = [(e, k) for k, e in est if e is not None and k in set(periodic)]
        if worst:
            e, k = max(worst)
            fields.update(samples_relative=e, at=point_values(spec, k),
                          tolerance_met=e <= num.tolerance)
        else:
            fields["samples_relative"] = "not estimated: no periodic or static point"
        other = [e for k, e in est if e is not None and k not in set(periodic)]
        if other:
            fields["spread"] = max(other)
        return error_entry(how, t0, **fields)
    how = [f"samples, peak_to_peak: {num.integrator}; per point not estimated"]
    if not num.error_estimate:
        return error_entry(how, t0, samples=NOT_ESTIMATED, peak_to_peak=NOT_ESTIMATED)
    if not periodic:
        return error_entry(how, t0, samples="not estimated: no periodic or static point "
                           "(pointwise errors of chaotic or quasi-periodic samples mean nothing)")
    k = max(periodic, key=lambda j: (point_spec(spec, j)[0].params.omega, j))
    sp, value = point_spec(spec, k)
    nx = spec.x_values.size
    warm = result.states[k - 1] if sp.analysis.warm_start and k % nx else None
    at = model.at(**point_values(spec, k))
    q_eq = sp.q_eq if sp.q_eq is not None else np.asarray(result.states[k])[1:1 + model.n_free]
    period = 2 * math.pi / at.params.omega
    h = step_for(num, at, q_eq, num.dt, period).dt
    if progress is not None:
        progress(f"atlas: error estimate at {point_values(spec, k)}, dt = {h:.3g} and dt / 2")
    runs = []
    for j, dt in enumerate((h, 0.5 * h)):
        one = replace(sp, numerics=replace(num, dt=dt), token=f"{sp.token}/error{j}",
                      analysis=replace(sp.analysis, lyapunov=False))
        samples, _, i = classified_point(one, value, warm)
        runs.append((np.asarray(samples, dtype=float), float(i.get("peak_to_peak", math.nan))))
    p = 2.0 ** ORDER[num.integrator]
    how.append(f"samples, peak_to_peak: the point {point_values(spec, k)} run at dt = {h:.4g} "
               "and dt / 2 from the same start, max |S(dt) - S(dt / 2)| 2^p / (2^p - 1), "
               f"p = {ORDER[num.integrator]}")
    if runs[0][0].shape != runs[1][0].shape:
        return error_entry(how, t0, samples="not estimated: the two runs give different "
                           "numbers of samples", at=point_values(spec, k))
    err = float(np.abs(runs[0][0] - runs[1][0]).max(initial=0.0)) * p / (p - 1.0)
    return error_entry(how, t0, samples=err, peak_to_peak=abs(runs[0][1] - runs[1][1]) * p
                       / (p - 1.0), at=point_values(spec, k), dt=h)


def _periodic(kind: str) -> bool:
    """True for the classes whose samples have pointwise errors (periodic and static)."""
    return kind.startswith("period") or kind == "static"
