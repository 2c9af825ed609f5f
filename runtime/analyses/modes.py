# SPDX-License-Identifier: MIT
"""The modes analysis: complex frequencies and shapes about an equilibrium (eq. 8; Fig. 2)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import accuracy
from ..eigen import spectrum
from ..memory import memory_guard
from ..model import Model
from ..scene_types import ModesAnalysis, Scene
from ..statics import StaticPath
from ..units import omega_to_hz
from .common import Result, error_entry, newton_fields, plotting, static_path
from .keys import scene_keys
from .presentation import NOT_ESTIMATED, Progress, _frequency_text


@scene_keys
@memory_guard("the modes analysis")
def run(scene: Scene, model: Model, analysis: ModesAnalysis, outdir: Path,
          progress: Progress | None = None, *, plot: bool = True) -> Result:
    """Complex frequencies and mode shapes about the equilibrium at u (eq. 8; Fig. 2, Table 1).

    Summary: ``u``, ``omega`` [[Re w, Im w], ...] for the lowest ``count`` by Re w, ``hz``
    (Re w in Hz) for physical scenes and ``error`` (``_modes_error``). The plot shows the
    real part of each complex shape about the equilibrium.
    """
    num = scene.numerics
    eq = static_path(model, [analysis.u], num.u_step, num.newton_tol, progress)
    q = eq.q[0]
    spec = spectrum(model, q[model.free], with_modes=True, u=analysis.u)
    k = min(analysis.count, spec.w.size)
    w, shapes = spec.w[:k], spec.modes[:, :k]
    summary: dict = {"u": float(analysis.u), "omega": [[float(z.real), float(z.imag)] for z in w]}
    titles = [f"mode {j + 1}: {_frequency_text(z)}" for j, z in enumerate(w)]
    if scene.is_physical:
        hz = [omega_to_hz(float(z.real), scene.parameters, scene.length_scale) for z in w]
        summary["hz"] = hz
        titles = [f"{t} ({f:.1f} Hz)" for t, f in zip(titles, hz)]
    summary["error"] = _modes_error(scene, model, analysis, eq, k)
    pngs = [plotting().mode_shapes(outdir / "modes.png", model.centreline(q),
                                 [model.centreline(shapes[:, j]) for j in range(k)],
                                 titles)] if plot else []
    return summary, {"u": np.float64(analysis.u), "w": w, "modes": shapes, "q": q}, pngs


def _modes_error(scene: Scene, model: Model, a: ModesAnalysis, eq: StaticPath,
                 count: int) -> dict:
    """Modes ``error``: the equilibrium's Newton residual; ``omega`` the discretisation error
    |w - w_exact| of each complex frequency reported (accuracy.modes_estimate: a second mesh
    and Richardson; ``hz`` the same in Hz for physical scenes) with numerics.error_estimate,
    else NOT_ESTIMATED."""
    t0 = time.perf_counter()
    num = scene.numerics
    how = ["newton_residual: achieved max |r| of the equilibrium"]
    fields = newton_fields(float(eq.residual.max()), float(eq.relative.max()))
    if num.error_estimate:
        est = accuracy.modes_estimate(model, a.u, count, num.u_step, num.newton_tol)
        fields["omega"] = est.error
        if scene.is_physical:
            fields["hz"] = [omega_to_hz(float(e), scene.parameters, scene.length_scale)
                            for e in est.error]
        how.append(f"omega: {est.method}")
    else:
        fields["omega"] = NOT_ESTIMATED
    return error_entry(how, t0, **fields)
