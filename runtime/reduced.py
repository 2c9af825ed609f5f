# SPDX-License-Identifier: MIT
"""The reduced-resolution variant of a scene (``--reduced``): the same geometry and mesh, short
runs and few sweep values, for smoke tests and the gallery's quick pass."""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType

from .scene_types import (
    AtlasAnalysis,
    BifurcationAnalysis,
    ResponseAnalysis,
    Scene,
    StabilityAnalysis,
)

#: --reduced: time-integration budgets of the smoke-test variant of a scene.
REDUCED_T_END = 2.0
REDUCED_TRANSIENT = 1.0  # peaks; stroboscopic sweeps drop no transient (whole periods are long)
REDUCED_RECORD = 2.0
REDUCED_SAMPLES = 2
REDUCED_PEAKS = 10
#: --reduced stability grid. 1.0 would do for the scan, but eigen.stability refines u_cr by
#: plain Newton jumps from the lower bracket, which fail for a jump of 0.5 near the L-pipe's
#: u_cr (u = 7 -> 7.5); 0.5 keeps the first bisection jump at 0.25.
REDUCED_U_STEP = 0.5


def reduce(scene: Scene) -> Scene:
    """A reduced-resolution variant of any scene for smoke tests; geometry and mesh are kept.

    Bifurcation: 3 values spanning the range, short transient and record; an atlas likewise
    with 3 x values by 2 y values (its ends). Response: t_end
    cut to REDUCED_T_END, record_from scaled alike. Stability: u_step REDUCED_U_STEP and
    tol 1e-2. Static and modes are cheap and unchanged.
    """
    reduced = {}
    for name, a in scene.analyses.items():
        if isinstance(a, BifurcationAnalysis):
            span = a.stop - a.start
            strobe = a.sampling == "stroboscopic"
            a = replace(
                a, step=span / 2.0 if span > 0 else a.step, periods=1,
                t_transient=0.0 if strobe else min(a.t_transient, REDUCED_TRANSIENT),
                t_record=min(a.t_record, REDUCED_RECORD),
                samples=min(a.samples, REDUCED_SAMPLES if strobe else REDUCED_PEAKS))
        elif isinstance(a, AtlasAnalysis):
            strobe = a.sampling == "stroboscopic"
            x_span, y_span = a.x_stop - a.x_start, a.y_stop - a.y_start
            a = replace(
                a, x_step=x_span / 2.0 if x_span > 0 else a.x_step,
                y_step=y_span if y_span > 0 else a.y_step, periods=1,
                t_transient=0.0 if strobe else min(a.t_transient, REDUCED_TRANSIENT),
                t_record=min(a.t_record, REDUCED_RECORD),
                samples=min(a.samples, REDUCED_SAMPLES if strobe else REDUCED_PEAKS))
        elif isinstance(a, ResponseAnalysis):
            t_end = min(a.t_end, REDUCED_T_END)
            a = replace(a, t_end=t_end, record_from=a.record_from * t_end / a.t_end)
        elif isinstance(a, StabilityAnalysis):
            a = replace(a, u_step=max(a.u_step, REDUCED_U_STEP), tol=max(a.tol, 1e-2))
        reduced[name] = a
    return replace(scene, analyses=MappingProxyType(reduced))
