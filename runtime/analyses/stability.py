# SPDX-License-Identifier: MIT
"""The stability analysis: eigenvalues along the static path, u_cr (eqs. 8-9; Fig. 5)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import accuracy
from ..eigen import stability as stability_scan
from ..jsonable import json_float
from ..memory import memory_guard
from ..model import Model
from ..scene_types import Scene, StabilityAnalysis
from .common import Result, error_entry, newton_fields, plotting
from .keys import scene_keys
from .presentation import (
    NOT_ESTIMATED,
    Progress,
    _shapes,
    _thin,
    _u_marks,
    newton_summary,
    throttled,
)

#: Branches tracked by the stability scan, and how many of them are plotted (Fig. 5b).
TRACKED_MODES, PLOTTED_MODES = 6, 4


@scene_keys
@memory_guard("the stability analysis")
def run(scene: Scene, model: Model, analysis: StabilityAnalysis, outdir: Path,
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
    summary = {"u_cr": json_float(st.u_cr), "mode": st.mode, "type": st.kind,
               "omega_cr": json_float(st.omega_cr), "u_min": analysis.u_min,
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
    plots = plotting()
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
    fields = newton_fields(st.newton_residual, st.newton_relative)
    fields["u_cr_bisection"] = (0.5 * a.tol if st.u_cr is not None else
                                f"none: stable up to u_max = {a.u_max:g} (no u_cr to bracket)")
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
    return error_entry(how, t0, **fields)
