# SPDX-License-Identifier: MIT
"""The static analysis: equilibria continued in u (eq. 7; Figs. 4, 5a) and their error."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import accuracy
from ..defaults import Numerics
from ..memory import memory_guard
from ..model import Model
from ..scene_types import Scene, StaticAnalysis
from ..static_arclength import Fold
from ..statics import StaticPath
from ..steady import tip_reference
from .common import Result, error_entry, newton_fields, plotting, static_path
from .keys import scene_keys
from .presentation import NOT_ESTIMATED, Progress, newton_summary


@scene_keys
@memory_guard("the static analysis")
def run(scene: Scene, model: Model, analysis: StaticAnalysis, outdir: Path,
           progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Equilibria at the requested u, continued from u = 0 (eq. 7; Figs. 4, 5a).

    Summary: ``u`` (as given), ``tip_displacement`` [[dX, dY], ...] from the reference tip,
    ``branch`` (folds passed before each u), ``folds`` and ``branch_points`` (``_folds``), the
    achieved Newton residual (``newton_summary``; arrays ``residual``, ``relative`` and
    ``branch`` per u) and ``error`` (``_static_error``).
    """
    us = list(analysis.u)
    num = scene.numerics
    path = static_path(model, us, num.u_step, num.newton_tol, progress)
    q = path.q
    tip = model.tip(q) - tip_reference(model)
    order = np.argsort(us, kind="stable")
    pngs = [plotting().configurations(
        outdir / "static.png", [model.centreline(q[i]) for i in order],
        reference=model.centreline(model.q0), values=[us[i] for i in order],
        title="static configurations")] if plot else []
    summary = {"u": [float(u) for u in us], "tip_displacement": tip.tolist(),
               "branch": [int(b) for b in path.branch],
               "folds": _folds(scene, model, us, path),
               "branch_points": [{"u_low": b.u_low, "u_high": b.u_high}
                                 for b in path.branch_points],
               **newton_summary(float(path.residual.max(initial=0.0)),
                                float(path.relative.max(initial=0.0)), num.newton_tol)}
    summary["error"] = _static_error(scene, model, us, path)
    arrays = {"u": np.array(us, dtype=float), "q": q, "tip_displacement": tip,
              "residual": path.residual, "relative": path.relative, "branch": path.branch}
    return summary, arrays, pngs


#: A refined mesh's fold is the coarse one's if it turns the same way within this of its u.
FOLD_WINDOW = 1.0


def _folds(scene: Scene, model: Model, us: list[float], path: StaticPath) -> list[dict]:
    """The path's folds: ``u`` (where the path turns; ``u_error`` bounds its error),
    ``tip`` [dX, dY] (from the reference tip), ``turns_to`` ("lower u" or "higher u"),
    ``index`` (folds before it) and ``mesh``: with numerics.error_estimate, whether the mesh
    with every segment's elements doubled has it (``refined_u``, ``mesh_verdicts``), else
    what would tell."""
    if not path.folds:
        return []
    n = model.pipe.n_elements
    entries = [{"u": f.u, "u_error": f.u_error,
                "tip": (model.tip(f.q) - tip_reference(model)).tolist(),
                "turns_to": "lower u" if f.turns_to < 0 else "higher u", "index": f.index}
               for f in path.folds]
    if not scene.numerics.error_estimate:
        for e in entries:
            e["mesh"] = (f"not checked: the fold may belong to the {n}-element mesh; "
                         "numerics.error_estimate = true (or --error-estimate) finds whether a "
                         "refined mesh has it")
        return entries
    fine = _refined(model, us, scene.numerics).folds
    for e, verdict in zip(entries, mesh_verdicts(path.folds, fine, n)):
        e.update(verdict)
    return entries


def mesh_verdicts(coarse: Sequence[Fold], fine: Sequence[Fold], n: int) -> list[dict]:
    """Per fold of the n-element mesh: ``refined_u`` (the u of the 2n-element mesh's fold
    that turns the same way nearest to it within FOLD_WINDOW, each used once; None if there
    is none) and ``mesh``, which says so."""
    free, out = list(range(len(fine))), []
    for f in coarse:
        near = [i for i in free if fine[i].turns_to == f.turns_to
                and abs(fine[i].u - f.u) <= FOLD_WINDOW]
        if near:
            i = min(near, key=lambda i: abs(fine[i].u - f.u))
            free.remove(i)
            out.append({"refined_u": fine[i].u,
                        "mesh": f"moves with the mesh: at u = {f.u:.6g} on {n} elements, "
                                f"{fine[i].u:.6g} on {2 * n}"})
        else:
            out.append({"refined_u": None,
                        "mesh": f"not on the refined mesh ({2 * n} elements): a "
                                f"discretisation artefact of the {n}-element mesh (the refined "
                                "path does not turn there); use more elements "
                                "(geometry.segments' elements)"})
    return out


def _refined(model: Model, us: list[float], num: Numerics) -> StaticPath:
    """The static path on the mesh with every segment's elements doubled, as
    accuracy.static_estimate solves it (the tolerance grown by round-off)."""
    fine = accuracy.refined(model, 2)
    return static_path(fine, us, num.u_step, num.newton_tol * 2 ** accuracy.ROUNDOFF_GROWTH)


def _static_error(scene: Scene, model: Model, us: list[float], path: StaticPath) -> dict:
    """Static ``error``: the Newton residual; ``tip_newton`` [[eX, eY], ...] per u, the tip's
    error due to it (accuracy.newton_tip_error); ``tip_discretisation`` per u by a second
    mesh and Richardson (accuracy.static_estimate) with numerics.error_estimate, else
    NOT_ESTIMATED. Absolute, dimensionless lengths."""
    t0 = time.perf_counter()
    num = scene.numerics
    how = ["newton_residual: achieved max |r| (absolute, and relative to the force scale s)",
           "tip_newton: |dq| at the tip, dq = K^-1 r with the tangent at each equilibrium"]
    fields = newton_fields(float(path.residual.max(initial=0.0)),
                            float(path.relative.max(initial=0.0)))
    fields["tip_newton"] = accuracy.newton_tip_error(model, us, path.q)
    if num.error_estimate:
        est = accuracy.static_estimate(model, us, num.u_step, num.newton_tol)
        row = {float(u): i for i, u in enumerate(est.u)}
        fields["tip_discretisation"] = np.array([est.tip.error[row[float(u)]]
                                                 for u in us])
        fields["tip_discretisation_wall_time"] = est.tip.wall_time
        how.append(f"tip_discretisation: {est.tip.method}")
    else:
        fields["tip_discretisation"] = NOT_ESTIMATED
    return error_entry(how, t0, **fields)
