# SPDX-License-Identifier: MIT
"""The continuation analysis: the flutter limit cycle in u, the forced response in omega."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import defaults as D
from ..continuation import MapBranch, forced_branch, hopf_fit, limit_cycle_branch
from ..eigen import stability as stability_scan
from ..errors import ComputationError
from ..jsonable import plain
from ..memory import memory_guard
from ..model import Model
from ..scene_types import Scene
from ..shooting import orbit_tip, shoot
from .common import Result, equilibrium, error_entry
from .keys import scene_keys
from .presentation import NOT_ESTIMATED, Progress, throttled

#: u_cr bracket of the continuation's Hopf point: the first cycles lie about 1e-4 above it.
HOPF_TOL = 1e-6


@scene_keys
@memory_guard("the continuation analysis")
def run(scene: Scene, model: Model, analysis, outdir: Path,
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
    a = analysis
    if a.parameter == "omega":
        return _forced_continuation(scene, model, a, outdir, progress, plot=plot)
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
                                ds=a.ds, max_points=a.max_points, tol=a.tol,
                                progress=progress)
    pts = branch.points
    u = np.array([p.u for p in pts])
    amp = np.array([p.amplitude for p in pts])
    stable = np.array([p.floquet["stable"] for p in pts])
    summary = plain({**branch.to_dict(), "hopf": hopf_fit(branch, len(a.eps)),
                     "integrator": "rk4"})
    summary["error"] = _branch_error(scene, model, branch, HOPF_TOL, progress)
    pngs = []
    if plot:
        from .. import plots_dynamics  # lazy: matplotlib only when plotting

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
    u = scene.params().u  # needs_flow does not look at a continuation
    q_eq = equilibrium(scene, model, u, progress)[model.free]
    model = model.at(u=u)  # the flow kernels where u != 0
    if progress is not None:
        progress(f"continuation: the forced response in omega from {a.start:g} towards "
                 f"{a.stop:g} (u = {u:g}, d0 = {model.params.d0:g})")
    branch = forced_branch(model, q_eq, a.start, a.stop, a.step, max_points=a.max_points,
                           transient=a.transient, tol=a.tol, progress=throttled(progress))
    pts = branch.points
    omega = np.array([p.p for p in pts])
    amp = np.array([p.amplitude for p in pts])
    stable = np.array([p.floquet["stable"] for p in pts])
    summary = plain({**branch.to_dict(), "u": u, "d0": model.params.d0, "integrator": "rk4"})
    summary["error"] = _branch_error(scene, model, branch, None, progress)
    pngs = []
    if plot:
        from .. import plots_dynamics  # lazy: matplotlib only when plotting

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
    t0 = time.perf_counter()
    forced = isinstance(branch, MapBranch)  # else the limit cycle's CycleBranch in u
    tol = branch.tol
    located = [abs(b["test"]) for b in branch.bifurcations
               if b.get("located") and b.get("test") is not None]
    how = [f"points: Newton on the RK4 period map ({branch.steps} steps per period) to a "
           f"relative residual of {tol:g}",
           "bifurcation_test: largest |test function| at a located bifurcation"]
    fields = {"newton_tol": tol, "bifurcation_test": (max(located) if located else
                                                      "none: no bifurcation located on the branch"),
              "steps_per_period": branch.steps}
    if hopf_tol is not None:
        fields["hopf_bracket"] = hopf_tol
        how.append("hopf_bracket: the stability scan's bracket of u_cr, where the branch starts")
    if not scene.numerics.error_estimate or not branch.points:
        fields["amplitude"] = NOT_ESTIMATED
        return error_entry(how, t0, **fields)
    last = branch.points[-1]
    if progress is not None:
        progress("continuation: error estimate, the last point at twice the steps per period")
    if forced:
        model = model.at(omega=float(last.p))
        orbit = shoot(model, last.y0, steps=2 * branch.steps, tol=D.NEWTON_TOL)
    else:
        model = model.at(u=float(last.u))
        orbit = shoot(model, last.y0, period=last.period, steps=2 * branch.steps,
                      tol=D.NEWTON_TOL)
        fields["period"] = abs(orbit.period - last.period) * 16.0 / 15.0
    _, tip = orbit_tip(model, orbit)
    fine = 0.5 * float(np.ptp(tip[:, 0]))
    fields["amplitude"] = abs(fine - last.amplitude) * 16.0 / 15.0
    fields["at"] = float(last.p if forced else last.u)
    how.append(f"amplitude{'' if forced else ', period'}: the last point (at "
               f"{'omega' if forced else 'u'} = {fields['at']:.6g}) shot again at "
               f"{2 * branch.steps} steps per period (Newton to {D.NEWTON_TOL:g}), "
               "|Q(N) - Q(2N)| 16/15 (RK4, order 4), which holds the point's Newton error as "
               "well as the temporal one")
    return error_entry(how, t0, **fields)
