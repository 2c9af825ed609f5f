# SPDX-License-Identifier: MIT
"""The static analysis: equilibria continued in u (eq. 7; Figs. 4, 5a) and their error."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import accuracy
from ..memory import memory_guard
from ..model import Model
from ..scene_types import Scene, StaticAnalysis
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
    the achieved Newton residual (``newton_summary``; arrays ``residual``, ``relative`` per u)
    and ``error`` (``_static_error``).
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
               **newton_summary(float(path.residual.max(initial=0.0)),
                                float(path.relative.max(initial=0.0)), num.newton_tol)}
    summary["error"] = _static_error(scene, model, us, path)
    arrays = {"u": np.array(us, dtype=float), "q": q, "tip_displacement": tip,
              "residual": path.residual, "relative": path.relative}
    return summary, arrays, pngs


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
