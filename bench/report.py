# SPDX-License-Identifier: MIT
"""`make report`: docs/accuracy.md and docs/accuracy/*.png, error against run time.

    .venv/bin/python bench/report.py [--out DOCS] [--quick]

Every number in the page is measured in this run, on this machine: spatial convergence of the
paper's L-pipe, the error estimators of ancfpipe.accuracy against the true error, work-precision
diagrams of the time integrators, stiff cases (Pi0 up to 1e8) and extreme cases run through the
command line. The page and its figures are written as one set (runtime/atomic.py): the old set
stays until the new one is complete. --quick: coarser and shorter, for trying the driver out
(the page says so). Not a test.

The time integrators are one table (INTEGRATORS): name -> how to run a case at a setting (a step
or a tolerance). A new integrator is one more entry there.
"""

from __future__ import annotations

import os

# A dense solve of 384 unknowns took 50x longer with OpenBLAS's 2 threads than with 1 on this
# loaded 2-core machine (measured and reported below); set before numpy is imported.
_BLAS_GIVEN = os.environ.get("OPENBLAS_NUM_THREADS")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from datetime import datetime, timezone  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import window_report  # noqa: E402
from ancfpipe import __version__, atomic, dynamics, eigen, statics, stepping, timestep  # noqa: E402
from ancfpipe import accuracy as acc  # noqa: E402
from ancfpipe import defaults as D  # noqa: E402
from ancfpipe.errors import ComputationError, InputError  # noqa: E402
from ancfpipe.geometry import paper_l_pipe  # noqa: E402
from ancfpipe.integrators import step_of  # noqa: E402
from ancfpipe.model import Model, Parameters  # noqa: E402
from ancfpipe.stepping import NEWTON, Options  # noqa: E402
from ancfpipe.supports import Support  # noqa: E402
from bench_kernels import machine  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HONEST = 3.0  # an estimate within this factor of the true error is honest (issue 8)
PART = acc.PART_DISTANCE


# =========================================================================== utilities


def log(msg: str) -> None:
    """A progress line on stderr, with the time of day."""
    print(f"[report {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def newton_tol(n_el: int, Pi0: float = 1e4) -> float:
    """The Newton tolerance of the report: the project default. Since issue 7 the criterion is
    relative to the force scale (statics.solve), so round-off no longer grows past it with the
    mesh or Pi0 and no per-case scaling is needed (it once was: the absolute 1e-10 failed at
    96 elements)."""
    return D.NEWTON_TOL


def l_model(per: int, Pi0: float = 1e4, beta: float = 0.5, d0: float = 0.0,
            omega: float = 0.0, clamp: str = "clamped") -> Model:
    """The paper's L-pipe, per + per + per elements, with flow (and base motion if d0)."""
    return Model(paper_l_pipe(per), (Support(0, clamp),),
                 Parameters(beta=beta, Pi0=Pi0, d0=d0, omega=omega), flow=True, base=d0 != 0.0)


def equilibrium(model: Model, u: float) -> np.ndarray:
    """The static equilibrium at u (free coordinates), continued from u = 0."""
    n_el = model.pipe.n_elements
    q = statics.continuation(model, [u], tol=newton_tol(n_el, model.params.Pi0)).q[0]
    return q[model.free]  # of model.at(u=u): the caller runs that model


def fmt(x, digits: int = 3) -> str:
    """A number for a table: ``digits`` significant digits, exponent form outside 1e-3 .. 1e5."""
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    x = float(x)
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.{max(1, digits - 1)}e}"


def table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    """A Markdown table; cells that are not strings are formatted by fmt."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(fmt(c) if not isinstance(c, str) else c for c in r) + " |"
            for r in rows]
    return "\n".join(out)


def timed(fn, *a, **kw):
    """(fn(*a, **kw), its wall time in s)."""
    t0 = time.perf_counter()
    out = fn(*a, **kw)
    return out, time.perf_counter() - t0


# --------------------------------------------------------------------------- figures


class Figures:
    """PNG figures kept in memory until the page is written with them."""

    def __init__(self) -> None:
        self.files: dict[str, bytes] = {}

    def new(self, ncols: int = 1, width: float = 5.2, height: float = 3.8):
        """A figure of ``ncols`` axes side by side: (figure, [axes])."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=(width * ncols, height), layout="constrained")
        axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
        return fig, axes

    def save(self, fig, name: str) -> str:
        """Keep the figure as accuracy/<name> (PNG, 110 dpi); returns that relative path."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        self.files[f"accuracy/{name}"] = buf.getvalue()
        return f"accuracy/{name}"


STYLE = {"RK4": ("o", "#1f77b4"), "HHT": ("s", "#d62728"), "genalpha": ("P", "#ff7f0e"),
         "DOP853": ("^", "#2ca02c"),
         "Radau": ("v", "#9467bd"), "BDF": ("D", "#8c564b")}


# =========================================================================== 1. spatial


SPATIAL_PER = (1, 2, 3, 4, 5, 8, 16)  # 3, 6, 9, 12, 15, 24, 48 elements
REF_PER = 32  # 96 elements: with 48, the Richardson reference


def spatial_quantities(per: int, u_max: float = 9.0) -> dict:
    """u_cr, static tips at u = 3 and 8, four lowest w at u = 0 and u = 5 on per+per+per
    elements, each with its own wall time (s)."""
    n_el = 3 * per
    tol = newton_tol(n_el)
    out = {}
    m = l_model(per)
    st, w_cr = timed(eigen.stability, m, u_max, 0.0, 0.25, 1e-7, newton_tol=tol)
    out["u_cr"] = (st.u_cr, w_cr)
    m = l_model(per)
    path, w_st = timed(statics.continuation, m, [3.0, 8.0], tol=tol)
    tips = m.tip(path.q)
    out["tip u=3"] = (tips[0], w_st)
    out["tip u=8"] = (tips[1], w_st)
    out["residual"] = path.residual
    m = l_model(per)
    t0 = time.perf_counter()
    w0 = eigen.spectrum(m, m.q0[m.free]).w
    out["w u=0"] = (w0, time.perf_counter() - t0)
    t0 = time.perf_counter()
    w5 = eigen.spectrum(m.at(u=5.0), equilibrium(m, 5.0)).w
    out["w u=5"] = (w5, time.perf_counter() - t0)
    return out


SPATIAL_NAMES = ("u_cr", "tip u=3", "tip u=8", "w u=0", "w u=5")


def _match(ref_w: np.ndarray, w: np.ndarray) -> np.ndarray:
    return eigen.track([ref_w, w], ref_w.size)[1]


def spatial_section(rep: "Report", figs: Figures, quick: bool) -> dict:
    """Section 1: the spatial quantities on every mesh against the Richardson reference, with
    their table and figure; returns the data the estimators and the reading use."""
    pers = SPATIAL_PER[:5] if quick else SPATIAL_PER
    ref_pers = (8, 16) if quick else (16, REF_PER)
    data = {}
    for per in sorted(set(pers) | set(ref_pers) | {ref_pers[0] // 2}):
        log(f"spatial: {3 * per} elements")
        data[per] = spatial_quantities(per)
    # the reference: Richardson from the two finest meshes, with the order observed on the
    # three finest (clipped to 1..6)
    a, b = ref_pers
    c = a // 2
    ref, ref_order, ref_unc, raw = {}, {}, {}, {}
    for name in SPATIAL_NAMES:
        vals = []
        for per in (c, a, b):
            v = data[per][name][0]
            if name.startswith("w"):
                v = _match(data[b][name][0][:4], v)
            vals.append(np.asarray(v))
        raw[name] = float(acc.observed_order(vals)[0])
        p = float(np.clip(raw[name], 1.0, 6.0))
        ext, _, err_fine = acc.richardson(vals[1], vals[2], p)
        ref[name], ref_order[name], ref_unc[name] = ext, p, float(np.abs(err_fine).max())
    rows, series = [], {}
    for name in SPATIAL_NAMES:
        errs, walls, ns = [], [], []
        for per in pers:
            v, wall = data[per][name]
            v = _match(ref[name], v) if name.startswith("w") else np.asarray(v)
            scale = np.abs(ref[name]) if name.startswith("w") else 1.0
            err = float(np.max(np.abs(v - ref[name]) / scale))
            errs.append(err)
            walls.append(wall)
            ns.append(3 * per)
        series[name] = (np.array(ns), np.array(errs), np.array(walls))
        nested = [i for i, n in enumerate(ns) if n in (3, 6, 12, 24, 48)]
        orders = acc.observed_order([np.asarray(_val(data[pers[i]][name][0], ref[name], name))
                                     for i in nested])
        rows.append((name, errs, walls, orders))
    # table
    head = ["quantity (error measure)"] + [f"{3 * p} el" for p in pers]
    trows = []
    for name, errs, walls, _ in rows:
        measure = {"u_cr": "abs", "tip u=3": "abs, max of X, Y", "tip u=8": "abs, max of X, Y",
                   "w u=0": "rel, max of 4", "w u=5": "rel, max of 4"}[name]
        trows.append([f"{name} ({measure})"] + [fmt(e, 2) for e in errs])
        trows.append(["  wall time (s)"] + [fmt(w, 2) for w in walls])
    order_rows = [[name] + [fmt(o, 2) for o in orders] for name, _, _, orders in rows]
    nested_n = [n for n in (3, 6, 12, 24, 48) if n // 3 in pers]
    order_head = ["quantity"] + [f"{a}-{b}-{c}" for a, b, c in
                                 zip(nested_n, nested_n[1:], nested_n[2:])]
    ref_rows = [[name, _show(ref[name]), fmt(ref_order[name], 2), fmt(ref_unc[name], 2)]
                for name in SPATIAL_NAMES]
    # figure
    fig, (ax1, ax2) = figs.new(2)
    for name, (ns, errs, walls) in series.items():
        ax1.loglog(ns, errs, "o-", label=name)
        ax2.loglog(walls, errs, "o-", label=name)
        for n, e, w in zip(ns, errs, walls):
            ax2.annotate(str(n), (w, e), fontsize=6, xytext=(2, 2), textcoords="offset points")
    nn = np.array([3.0, 48.0])
    for p, ls in ((2, ":"), (4, "--")):
        ax1.loglog(nn, 1e-1 * (nn / 3) ** -p, "k" + ls, lw=0.8, label=f"order {p}")
    from matplotlib.ticker import FixedLocator, NullLocator, ScalarFormatter

    ax1.xaxis.set_major_locator(FixedLocator([3, 6, 12, 24, 48]))
    ax1.xaxis.set_minor_locator(NullLocator())
    ax1.xaxis.set_major_formatter(ScalarFormatter())
    ax1.set_xlabel("elements (n/3 per segment)")
    ax1.set_ylabel("error against the reference")
    ax1.set_title("spatial convergence, L-pipe")
    ax2.set_xlabel("wall time of the computation (s)")
    ax2.set_ylabel("error against the reference")
    ax2.set_title("error against run time (labels: elements)")
    ax1.legend(fontsize=7)
    png = figs.save(fig, "spatial_convergence.png")
    rep.add(f"""
## 1. Spatial convergence

The paper's L-pipe (beta = 0.5, Pi0 = 1e4, clamped-free) on
n = {', '.join(str(3 * p) for p in pers)} elements (n/3 per segment). Quantities: u_cr
(eigen.stability from u = 0 to 9, u_step 0.25,
bisection to 1e-7), the static tip (X, Y) at u = 3 and u = 8 (statics.continuation), the four
lowest complex frequencies w at u = 0 and u = 5 (eigen.spectrum; at u = 5 the first two are the
overdamped first mode's imaginary pair). The Newton tolerance is the project's default,
{newton_tol(12):.0e} relative to the force scale (statics.newton).

**Reference**: Richardson extrapolation from {3 * a} and {3 * b} elements with the order observed
on {3 * c}/{3 * a}/{3 * b}; its own uncertainty is taken as its distance from the
{3 * b}-element value.

{table(["quantity", "reference", "order used", "reference uncertainty"], ref_rows)}

Error against the reference (wall time of each computation below it, this machine; u_cr's time
is the whole scan, the tips' the whole continuation to u = 8):

{table(head, trows)}

Observed order log2(e(n)/e(2n)) from nested triplets of meshes:

{table(order_head, order_rows)}

![spatial convergence]({png})
""")
    return {"data": data, "ref": ref, "ref_unc": ref_unc, "series": series, "rows": rows,
            "ref_order_raw": raw, "ref_meshes": f"{3 * c}/{3 * a}/{3 * b} elements",
            "orders": {name: orders for name, _, _, orders in rows}}


CLAMP_PER = (2, 4, 8, 16, 32)  # 6 .. 96 elements


def clamp_section(rep: "Report", quick: bool) -> dict:
    """The two clamps (docs/model.md, "What a clamp holds") on the L-pipe at Pi0 = 1e4 and
    1e2: successive differences |Q(n) - Q(2n)| of the four lowest |w| at u = 0 (relative, max)
    and the static tip at u = 3 (absolute), and the order log2 of their ratios; no reference
    needed."""
    pers = CLAMP_PER[:4] if quick else CLAMP_PER
    out, rows = {}, []
    for Pi0 in (1e4, 1e2):
        for clamp in ("clamped", "clamped-free-stretch"):
            w, tips, walls = [], [], []
            for per in pers:
                log(f"clamps: Pi0 = {Pi0:g}, {clamp}, {3 * per} elements")
                m = l_model(per, Pi0=Pi0, clamp=clamp)
                t0 = time.perf_counter()
                w.append(np.sort(np.abs(eigen.spectrum(m, m.q0[m.free]).w))[:4])
                tips.append(np.asarray(m.tip(statics.continuation(m, [3.0]).q[0])))
                walls.append(time.perf_counter() - t0)
            dw = [float(np.max(np.abs(a - b) / np.abs(b))) for a, b in zip(w, w[1:])]
            dt = [float(np.max(np.abs(a - b))) for a, b in zip(tips, tips[1:])]
            out[(Pi0, clamp)] = {"w": w, "tip": tips, "dw": dw, "dtip": dt, "wall": walls}
            for name, d in (("|w| u=0 (rel)", dw), ("tip u=3 (abs)", dt)):
                orders = [math.log2(a / b) if a > 0 and b > 0 else math.nan
                          for a, b in zip(d, d[1:])]
                rows.append([f"Pi0 = {Pi0:g}, {clamp}", name]
                            + [fmt(x, 2) for x in d] + [" / ".join(f"{o:.2g}" for o in orders)])
    # the continuum limit both ways: the held clamp's two finest extrapolated at order 1, the
    # free one's finest (fourth order: its own error is below the next difference)
    lim = {}
    for Pi0 in (1e4, 1e2):
        held, free = out[(Pi0, "clamped")], out[(Pi0, "clamped-free-stretch")]
        ext = 2 * held["w"][-1] - held["w"][-2]
        lim[Pi0] = float(np.max(np.abs(ext - free["w"][-1]) / np.abs(free["w"][-1])))
    # a jump of the reference curvature at a node: two arcs, the same radius or not
    from ancfpipe.geometry import Arc, build_pipe

    jumps = []
    for name, segs in (("arc R + arc R", lambda k: [Arc(1 / math.pi, 90.0, k),
                                                     Arc(1 / math.pi, 90.0, k)]),
                       ("arc R + arc 2R", lambda k: [Arc(1 / math.pi, 90.0, k),
                                                      Arc(2 / math.pi, 45.0, k)]),
                       ("arc R + arc -R (S bend)", lambda k: [Arc(1 / math.pi, 90.0, k),
                                                               Arc(1 / math.pi, -90.0, k)])):
        w = []
        for per in pers:
            log(f"clamps: {name}, {2 * per} elements")
            m = Model(build_pipe((0.0, 0.0), -90.0, segs(per)),
                      (Support(0, "clamped-free-stretch"),), Parameters(beta=0.5, Pi0=1e2),
                      flow=True)
            w.append(np.sort(np.abs(eigen.spectrum(m, m.q0[m.free]).w))[:4])
        d = [float(np.max(np.abs(a - b) / np.abs(b))) for a, b in zip(w, w[1:])]
        orders = [math.log2(a / b) if a > 0 and b > 0 else math.nan for a, b in zip(d, d[1:])]
        jumps.append([name] + [fmt(x, 2) for x in d] + [" / ".join(f"{o:.2g}" for o in orders)])
    head = ["case", "quantity"] + [f"{3 * a}-{3 * b}" for a, b in zip(pers, pers[1:])] + [
        "order of successive ratios"]
    jhead = ["pipe (L = 1, Pi0 = 1e2, clamped-free-stretch)"] + [
        f"{2 * a}-{2 * b}" for a, b in zip(pers, pers[1:])] + ["order of successive ratios"]
    rep.add(f"""
### Why the order falls on fine meshes: the stretch is held continuous where it jumps

The bending energy of (A.8) uses the curvature per *current* arc length, kappa = theta' / f
(f the stretch, theta' the turning per reference length), so the axial force conjugate to f,
Pi0 eps f - (kappa - kappa0) kappa / f, contains the bending moment times kappa. Where the
reference curvature kappa0 jumps (a straight-arc junction) or where the stretch is prescribed
(the paper's clamp, which fixes the whole slope r' and so f = 1), the exact solution's stretch
jumps by about M dkappa / Pi0, while the C1 elements share r' at the node and keep f
continuous: a boundary layer one element long, and a first-order error whose constant goes as
1 / Pi0. A physical clamp holds the position and the direction only (`clamped-free-stretch`,
docs/model.md, "What a clamp holds"). Successive differences |Q(n) - Q(2n)| on the L-pipe
({', '.join(str(3 * p) for p in pers)} elements; no reference needed) and the order log2 of
consecutive ratios:

{table(head, rows)}

The junctions alone, on two arcs (the clamp's stretch free):

{table(jhead, jumps)}

With the stretch held at the clamp the differences end up halving per refinement, the sooner
the softer the pipe axially (Pi0 = 1e2); freeing it restores fourth order on a single arc and
on two arcs of one radius, but not across a jump of kappa0, which the L-pipe has twice. The
two clamps have the same continuum limit: the held clamp's two finest meshes extrapolated at
order 1 and the free clamp's finest differ by {fmt(lim[1e4], 2)} (Pi0 = 1e4) and
{fmt(lim[1e2], 2)} (Pi0 = 1e2), relative, in the four lowest |w| at u = 0. At the paper's
Pi0 = 1e4 the first-order term is small (it shows from about 48 elements on); it is why the
observed order above falls below 4 on the finest meshes, and why a Richardson estimate there
should use the measured order, not 4.
""")
    return {"data": out, "limit_gap": lim}


def _val(v, ref, name):
    return _match(ref, v) if name.startswith("w") else v


# =========================================================================== 2. estimators


def spatial_estimators(spatial: dict, quick: bool) -> list:
    """The spatial estimators (second mesh + Richardson) against the true error."""
    ref = spatial["ref"]
    pers = (1, 2, 4) if quick else (1, 2, 4, 8)
    out = []
    for per in pers:
        n_el = 3 * per
        tol = newton_tol(n_el)
        log(f"estimators: spatial, {n_el} elements")
        s = acc.static_estimate(l_model(per), [3.0, 8.0], tol=tol)
        for k, name in enumerate(("tip u=3", "tip u=8")):
            out.append(_paired("static " + name, n_el, s.tip.value[k], s.tip.error[k],
                               ref[name], s.tip.wall_time, ("X", "Y")))
        for u, name in ((0.0, "w u=0"), (5.0, "w u=5")):
            e = acc.modes_estimate(l_model(per), u, 4, tol=tol)
            out.append(_paired("modes " + name, n_el, e.value, e.error,
                               _match(e.value, ref[name]), e.wall_time,
                               [f"mode {j + 1}" for j in range(4)]))
        e = acc.critical_velocity_estimate(l_model(per), 9.0, tol=1e-7, newton_tol=tol)
        out.append(_paired("u_cr", n_el, e.value, e.error, ref["u_cr"], e.wall_time, ("",)))
    return out


def _paired(name, setting, value, error, ref, wall, parts) -> tuple:
    """A row for the component with the largest true error: its estimate beside it."""
    value, error = np.atleast_1d(value), np.atleast_1d(np.asarray(error, dtype=float))
    true = np.abs(value - np.atleast_1d(ref))
    k = int(np.argmax(true))
    rel = float(true[k] / max(abs(value[k]), 1e-300))
    label = f"{name} ({parts[k]})" if parts[k] else name
    return (label, setting, float(error[k]), float(true[k]), wall, rel)


def estimator_table(rows: list) -> tuple[str, int, int]:
    """Markdown table of (quantity, setting, estimate, true, wall, note) rows; the number of
    honest estimates and of estimates given (withheld ones, after a horizon, not counted)."""
    lines, ok, given = [], 0, 0
    for name, setting, est, true, wall, _note in rows:
        if est is None:
            verdict = "withheld (after the horizon)" if true is not None else "run failed"
            ratio = None
        else:
            given += 1
            ratio = est / true if true else math.inf
            good = 1 / HONEST <= ratio <= HONEST
            ok += bool(good)
            verdict = "yes" if good else "**no**"
        lines.append([name, str(setting), fmt(est, 2), fmt(true, 2), fmt(ratio, 2), verdict,
                      fmt(wall, 2)])
    head = ["quantity", "mesh / step", "estimated error", "true error", "ratio", "within 3x",
            "estimator wall (s)"]
    return table(head, lines), ok, given


def estimators_text(rep: "Report", figs: Figures, sp_est: list, tm_est: list) -> list:
    """Section 2: each estimate against the true error, and why an estimate is off where one is;
    returns ((honest, total), unresolved) of the spatial and the temporal estimates."""
    tab_sp, ok_sp, n_sp = estimator_table(sp_est)
    errors = [r for r in tm_est if r[0].split(": ")[-1] != "horizon"]
    tab_tm, ok_tm, n_tm = estimator_table(errors)
    hz_rows = [[r[0], r[1], fmt(r[2]) if r[2] is not None else "not parted by the end"]
               for r in tm_est if r[0].endswith("horizon")]
    failed = [[r[0], r[1], r[5]] for r in tm_est if r[2] is None and r[3] is None
              and not r[0].endswith("horizon")]
    why = []
    for r in list(sp_est) + errors:
        if r[2] is None or not r[3]:
            continue
        ratio = r[2] / r[3]
        if 1 / HONEST <= ratio <= HONEST:
            continue
        if isinstance(r[5], float) and r[5] > 0.3:
            reason = (f"the mesh does not resolve it (true error {r[5]:.0%} of the value): the "
                      "doubled mesh's nearest value is not the same mode or state, and no "
                      "second-mesh estimate can hold there")
        elif r[3] < 1e-12:
            reason = "the error is at round-off level"
        else:
            reason = "the two runs are not yet in the asymptotic range"
        why.append(f"- {r[0]}, {r[1]}: estimate / true = {ratio:.2g}; {reason}.")
    fig, axes = figs.new(1, width=5.5, height=4.5)
    ax = axes[0]
    for rows, colour, lab in ((sp_est, "#1f77b4", "spatial (second mesh)"),
                              (errors, "#d62728", "temporal (step doubling)")):
        pts = [(r[3], r[2]) for r in rows if r[2] and r[3] and r[2] > 0 and r[3] > 0]
        if pts:
            x, y = zip(*pts)
            ax.loglog(x, y, "o", color=colour, label=lab, alpha=0.8)
    lo, hi = ax.get_xlim()
    xx = np.array([lo, hi])
    ax.fill_between(xx, xx / HONEST, xx * HONEST, color="0.88", label=f"within {HONEST:g}x")
    ax.loglog(xx, xx, "k-", lw=0.8, label="estimate = true")
    ax.set_xlabel("true error (against the converged reference)")
    ax.set_ylabel("estimated error")
    ax.set_title("error estimators against the true error")
    ax.legend(fontsize=8)
    png = figs.save(fig, "estimators.png")
    rep.add(f"""
## 2. The error estimators against the true error

`ancfpipe.accuracy`: the estimators behind the `error` entries of summary.json (the spatial
ones and dt_half with `numerics.error_estimate` / `--error-estimate`).
Spatial: the same computation on a second mesh with every segment's elements doubled, and
Richardson with SPATIAL_ORDER = {acc.SPATIAL_ORDER:g}: the caller's error is estimated as
|Q(n) - Q(2n)| x 4/3 (u_cr: plus the bisection tolerance). Temporal: step doubling, Richardson
with the integrator's order (RK4 4, HHT 2) applied to each reported measure. True error:
against the references of sections 1 and 3, in the same (absolute) unit. Honest: estimate /
true in [1/{HONEST:g}, {HONEST:g}].

Spatial: {ok_sp} of {n_sp} honest.

{tab_sp}

Temporal: {ok_tm} of {n_tm} honest.

{tab_tm}

![estimators]({png})

Chaotic case: the predictability horizon by step doubling (when the runs at dt and dt/2 part by
{PART:g}); compare with when each step's run parts from the reference (section 3, case c):

{table(["case", "integrator, step", "estimated horizon"], hz_rows)}
""" + ("\nWhere an estimate is not within a factor 3, and why:\n\n" + "\n".join(why) + "\n"
       if why else "\nEvery estimate given is within a factor 3 of the true error.\n")
      + ("\nRuns that failed (no estimate):\n\n" + table(["case", "step", "message"], failed)
       + "\n" if failed else ""))
    unresolved = sum(1 for w in why if "does not resolve" in w)
    return [((ok_sp, n_sp), unresolved), ((ok_tm, n_tm), 0)]


# =========================================================================== 3. integrators


@dataclass
class Case:
    """A time-integration benchmark: model, start, horizon, reported quantities.

    Every fixed step divides ``grid``; the window and the probe lie on it. SciPy's solutions
    are sampled every grid / dense.
    """

    key: str
    title: str
    model: Model
    y0: np.ndarray
    t_end: float
    window: tuple[float, float]
    grid: float
    dense: int
    period: float | None
    probes: tuple[float, ...]
    measures: Callable[[dict], dict[str, np.ndarray]]
    relative: tuple[str, ...]  # measures whose error is shown relative to the reference
    sources: dict[str, str] = field(default_factory=dict)  # measure -> response quantity
    hht_divisors: tuple[int, ...] = (1, 2, 4, 8, 16)  # HHT steps: grid / divisor
    ref_fraction: float = 0.25  # reference RK4 step / RK4 limit (its check: twice that)
    limit: float = 0.0  # RK4 stability limit at the start (filled in)

    def quantities(self, run: "Run") -> dict[str, np.ndarray]:
        """The case's measures of one run over its window."""
        q = acc.response_quantities(run.t, run.tip, run.rate, self.window, self.period,
                                    self.probes)
        return self.measures(q)


@dataclass
class Run:
    """One integration: the tip on the integrator's output grid, cost and status."""

    integrator: str
    setting: float
    t: np.ndarray
    tip: np.ndarray
    rate: np.ndarray
    wall: float
    steps: int
    newton: float | None = None  # Newton iterations per step (implicit integrators)
    status: str = "ok"
    t_reached: float = 0.0
    quantities: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    horizon: float | None = None
    estimate: dict = field(default_factory=dict)  # the integrator's own error estimate, if any


def _tip_slots(model: Model) -> np.ndarray:
    i = 4 * model.pipe.tip_node
    return np.searchsorted(model.free, [i, i + 1])


def _failed(name: str, setting: float, message: str, wall: float, t: float = 0.0) -> Run:
    z = np.zeros((0, 2))
    return Run(name, setting, np.zeros(0), z, z, wall, 0, None, message, t)


def run_rk4(case: Case, dt: float) -> Run:
    """dynamics.simulate with RK4 (the paper's scheme, in C), every step recorded."""
    t0 = time.perf_counter()
    try:
        step = timestep.choose_step(case.model, case.y0[:case.model.n_free], dt)
        r = dynamics.simulate(case.model, case.y0, case.t_end + dt, Options(step=step,
                                                                           record_from=0.0))
    except (ComputationError, InputError) as err:
        return _failed("RK4", dt, str(err), time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    return Run("RK4", dt, r.t, r.tip, r.tip_rate, wall, int(round(r.t_final / dt)), None, "ok",
               r.t_final)


def run_hht(case: Case, dt: float, alpha: float) -> Run:
    """HHT with full Newton (the algorithm of the former FirstOrder.hht) by stepping.run,
    whose Run keeps the Newton iterations and how a failed run ended."""
    m = case.model
    options = Options(method="hht", hht_alpha=alpha, dt=dt, newton=NEWTON[1], record_from=0.0)
    step = step_of(m, case.y0, options)
    t0 = time.perf_counter()
    r = stepping.run(m.first_order(), m, case.y0, 0.0, case.t_end + dt, options, step)
    wall = time.perf_counter() - t0
    name = f"HHT a={alpha:g}"
    if r.status is not stepping.Status.OK:
        return _failed(name, dt, f"{r.status.message} at t = {r.t_fail:.4g}", wall, r.t_fail)
    return Run(name, dt, r.t, r.tip, r.tip_rate, wall, r.steps, r.newton / max(r.steps, 1),
               "ok", r.t_final)


def run_genalpha(case: Case, tolerance: float) -> Run:
    """dynamics.simulate with a tolerance (generalized-alpha, rho_inf 0.9, adaptive steps,
    its own Richardson estimate): the tip sampled every grid / dense, strobe times exact. The
    wall time is the whole call, estimate runs included; ``estimate`` keeps what the
    integrator reported of its own error."""
    t0 = time.perf_counter()
    try:
        r = dynamics.simulate(case.model, case.y0, case.t_end, Options(
            method="genalpha", tolerance=tolerance, record_from=0.0,
            every=case.grid / case.dense, period=case.period, estimate=True))
    except (ComputationError, InputError) as err:
        return _failed("genalpha", tolerance, str(err), time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    steps = int(r.work.get("steps", r.steps))
    run = Run("genalpha", tolerance, r.t, r.tip, r.tip_rate, wall, steps,
              r.work.get("newton", r.newton) / max(steps, 1), "ok", r.t_final)
    run.estimate = {k: v for k, v in r.error.items() if not isinstance(v, str)}
    return run


class _TimeLimit(Exception):
    pass


class _Newton:
    """Counts SciPy's Newton iterations (Radau and BDF) through their module functions."""

    iterations = 0

    @classmethod
    def install(cls) -> None:
        from scipy.integrate._ivp import bdf, radau

        for mod, name in ((radau, "solve_collocation_system"), (bdf, "solve_bdf_system")):
            f = getattr(mod, name, None)
            if f is None or getattr(f, "_counted", False):
                continue

            def counted(*a, _f=f, **kw):
                out = _f(*a, **kw)
                cls.iterations += int(out[1])
                return out

            counted._counted = True
            setattr(mod, name, counted)


def _counting(base):
    class Counted(base):
        accepted = 0

        def _step_impl(self):
            ok, msg = super()._step_impl()
            if ok:
                type(self).accepted += 1
            return ok, msg

    Counted.__name__ = base.__name__
    return Counted


def jacobian(model: Model):
    """The analytic Jacobian of y' = f(t, y): [[0, I], [-M^-1 (K_u + K_T(q)), -M^-1 C]]."""
    n = model.n_free
    M, C, _ = model.linearised(model.q0[model.free])
    Minv = np.linalg.inv(M)
    MC = Minv @ C

    def jac(t, y):
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -Minv @ model.static_tangent(y[:n])
        J[n:, n:] = -MC
        return J

    return jac


def run_scipy(case: Case, rtol: float, method: str, limit: float) -> Run:
    """solve_ivp with the compiled right-hand side (and the analytic Jacobian for the implicit
    methods), atol = rtol, sampled every grid / dense; stopped after ``limit`` seconds."""
    from scipy.integrate import BDF, DOP853, Radau

    base = {"DOP853": DOP853, "Radau": Radau, "BDF": BDF}[method]
    cls = _counting(base)
    f = case.model.first_order()
    reached = [0.0]
    t0 = time.perf_counter()
    deadline = t0 + limit

    def fun(t, y):
        if time.perf_counter() > deadline:
            raise _TimeLimit
        reached[0] = t
        return f(t, y)

    h = case.grid / case.dense
    t_eval = np.arange(0, int(round(case.t_end / h)) + 1) * h
    kw = {} if method == "DOP853" else {"jac": jacobian(case.model)}
    _Newton.install()
    _Newton.iterations = 0
    try:
        sol = solve_ivp(fun, (0.0, t_eval[-1]), case.y0, method=cls, t_eval=t_eval, rtol=rtol,
                        atol=rtol, **kw)
    except _TimeLimit:
        wall = time.perf_counter() - t0
        return _failed(method, rtol, f"time limit {limit:g} s at t = {reached[0]:.3g} "
                       f"(projected {limit * case.t_end / max(reached[0], 1e-9):.0f} s)",
                       wall, reached[0])
    wall = time.perf_counter() - t0
    if sol.status != 0:
        return _failed(method, rtol, sol.message, wall, reached[0])
    slots = _tip_slots(case.model)
    n = case.model.n_free
    steps = cls.accepted
    newton = _Newton.iterations / steps if method != "DOP853" and steps else None
    return Run(method, rtol, sol.t, sol.y[slots].T, sol.y[n + slots].T, wall, steps, newton,
               "ok", float(sol.t[-1]))


@dataclass(frozen=True)
class Integrator:
    """An entry of the integrator table: run(case, setting) -> Run over settings(case)."""

    name: str
    family: str
    setting: str  # "dt" or "rtol"
    settings: Callable[[Case, bool], list[float]]
    run: Callable[[Case, float], Run]


def _rk4_steps(case: Case, quick: bool) -> list[float]:
    fr = (0.95, 0.5) if quick else (0.95, 0.8, 0.5)
    return [case.grid / math.ceil(case.grid / (f * case.limit)) for f in fr]


def _hht_steps(case: Case, quick: bool) -> list[float]:
    k = case.hht_divisors[::2] if quick else case.hht_divisors
    return [case.grid / j for j in k]


def _tols(*values):
    return lambda case, quick: list(values[:2] if quick else values)


SCIPY_LIMIT = {"DOP853": 60.0, "Radau": 60.0, "BDF": 20.0}  # s per solve_ivp run


def integrators(limit: dict[str, float] = SCIPY_LIMIT) -> list[Integrator]:
    """The table of integrators compared in the report (adding one is adding an entry)."""
    table_ = [Integrator("RK4", "RK4", "dt", _rk4_steps, run_rk4)]
    for alpha in (0.0, -0.05, -0.3):
        table_.append(Integrator(f"HHT a={alpha:g}", "HHT", "dt", _hht_steps,
                                 lambda c, dt, a=alpha: run_hht(c, dt, a)))
    table_ += [
        Integrator("genalpha", "genalpha", "tolerance", _tols(1e-2, 1e-3, 1e-4, 1e-5),
                   run_genalpha),
        Integrator("DOP853", "DOP853", "rtol", _tols(1e-6, 1e-9),
                   lambda c, r: run_scipy(c, r, "DOP853", limit["DOP853"])),
        Integrator("Radau", "Radau", "rtol", _tols(1e-3, 1e-5, 1e-7),
                   lambda c, r: run_scipy(c, r, "Radau", limit["Radau"])),
        Integrator("BDF", "BDF", "rtol", _tols(1e-4, 1e-7),
                   lambda c, r: run_scipy(c, r, "BDF", limit["BDF"])),
    ]
    return table_


INTEGRATORS = integrators()


# --------------------------------------------------------------------------- cases


def make_cases(quick: bool) -> list[Case]:
    """The time-integration cases of section 3, from the equilibria (shorter with ``quick``)."""
    per = 4
    cases = []
    # (a) the flutter limit cycle at u = 8
    m = l_model(per)
    q = equilibrium(m, 8.0)
    m = m.at(u=8.0)
    y0 = np.concatenate([dynamics.tip_perturbation(m, q, (0.0, 1e-3)), np.zeros(m.n_free)])
    t_end, rec = (30.0, 20.0) if quick else (50.0, 30.0)
    cases.append(Case(
        "limit_cycle", f"(a) limit cycle, u = 8, t = 0..{t_end:g}, recorded {rec:g}..{t_end:g}",
        m, y0, t_end, (rec, t_end), 0.02, 8, None, (),
        lambda q: {"tip-X range": q["tip_max"][0] - q["tip_min"][0],
                   "frequency": q["dominant_omega"]},
        ("tip-X range", "frequency"),
        {"tip-X range": "tip_max", "frequency": "dominant_omega"}, (1, 2, 4, 8, 16, 32)))
    # (b) forced, steady
    T = 2 * math.pi / 17.5
    m = l_model(per, d0=0.01, omega=17.5)
    q = equilibrium(m, 5.0)
    m = m.at(u=5.0)
    t_end, rec = (20.0, 12.0) if quick else (30.0, 20.0)
    cases.append(Case(
        "forced", f"(b) forced, u = 5, d0 = 0.01, omega = 17.5, t = 0..{t_end:g}",
        m, np.concatenate([q, np.zeros(m.n_free)]), math.floor(t_end / T) * T,
        (math.ceil(rec / T) * T, math.floor(t_end / T) * T), T / 8, 16, T, (),
        lambda q: {"amplitude": 0.5 * (q["tip_max"][0] - q["tip_min"][0]),
                   "stroboscopic X": q["strobe"]},
        ("amplitude",), {"amplitude": "tip_max", "stroboscopic X": "strobe"},
        (1, 2, 4, 8, 16, 32, 64)))
    # (c) chaotic
    T = 2 * math.pi / 70.5
    m = l_model(per, d0=0.05, omega=70.5)
    q = equilibrium(m, 5.0)
    m = m.at(u=5.0)
    probe = round(5.0 / (T / 8)) * (T / 8)
    cases.append(Case(
        "chaotic", "(c) chaotic, u = 5, d0 = 0.05, omega = 70.5, t = 0..12",
        m, np.concatenate([q, np.zeros(m.n_free)]), 12.0, (0.0, 12.0), T / 8, 4, T, (probe,),
        lambda q: {"tip at t=5": q["tip_at"][0]}, (), {"tip at t=5": "tip_at"},
        (1, 2, 4, 8, 16, 32), 0.125))
    for c in cases:
        lam = eigen.spectrum(c.model, c.y0[:c.model.n_free]).lam
        c.limit = timestep.rk4_step_limit(lam)
    return cases


def reference_run(case: Case, quick: bool) -> tuple[Run, Run]:
    """RK4 at case.ref_fraction of its limit and at twice that: the reference, its check."""
    runs = []
    for f in (2 * case.ref_fraction, case.ref_fraction):
        dt = case.grid / math.ceil(case.grid / (f * case.limit))
        log(f"{case.key}: reference RK4 dt = {dt:.3g}")
        runs.append(run_rk4(case, dt))
    return runs[1], runs[0]


def crossing_frequency(run: Run, window: tuple[float, float]) -> float:
    """2 pi / mean period between upward crossings of the mean by tip X (linear
    interpolation between samples), over the window: an estimate of the frequency that does
    not depend on a spectrum's resolution."""
    sel = (run.t >= window[0]) & (run.t <= window[1])
    t, x = run.t[sel], run.tip[sel, 0] - run.tip[sel, 0].mean()
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return 2 * math.pi * (tc.size - 1) / (tc[-1] - tc[0]) if tc.size > 2 else math.nan


def on_grid(run: Run, grid: float) -> tuple[np.ndarray, np.ndarray]:
    """(k, tip) at the times k * grid."""
    k = np.round(run.t / grid)
    on = np.abs(run.t - k * grid) <= 1e-6 * grid
    return k[on].astype(np.int64), run.tip[on]


def horizon_between(a: Run, b: Run, grid: float) -> float | None:
    """When two runs part (accuracy.predictability_horizon) on their common grid points."""
    ka, ta = on_grid(a, grid)
    kb, tb = on_grid(b, grid)
    common, ia, ib = np.intersect1d(ka, kb, return_indices=True)
    return acc.predictability_horizon(common * grid, ta[ia], tb[ib])


def resampled(case: Case, run: Run) -> Run:
    """The run's tip on the case's common grid (spacing grid / dense), cubic Hermite in (tip,
    rate) between its samples, the rate linearly: the frequency of every run is taken on the
    same sample times, so the spectral peak's dependence on the sampling cancels and what
    remains is the integrator's error (on each run's own samples, RK4's frequency "error" at
    dt = 2e-4 was 9.2e-8 of sampling against 4.6e-10 of integration). The extremes stay on
    each run's own samples (Hermite-refined there): on the coarser common grid the stiff
    axial wiggles, which RK4 near its limit dephases, alias into them."""
    h = case.grid / case.dense
    t = np.arange(0, int(math.floor(run.t[-1] / h + 1e-9)) + 1) * h
    t = t[t >= run.t[0] - 1e-12]
    i = np.clip(np.searchsorted(run.t, t, side="right") - 1, 0, run.t.size - 2)
    t0, t1 = run.t[i], run.t[i + 1]
    dt = (t1 - t0)[:, None]
    s_ = ((t - t0) / (t1 - t0))[:, None]
    x0, x1, v0, v1 = run.tip[i], run.tip[i + 1], run.rate[i], run.rate[i + 1]
    tip = ((2 * s_**3 - 3 * s_**2 + 1) * x0 + (s_**3 - 2 * s_**2 + s_) * dt * v0
           + (-2 * s_**3 + 3 * s_**2) * x1 + (s_**3 - s_**2) * dt * v1)
    rate = (1 - s_) * v0 + s_ * v1
    return Run(run.integrator, run.setting, t, tip, rate, run.wall, run.steps, run.newton,
               run.status, run.t_reached)


def scored_quantities(case: Case, run: Run) -> dict:
    """case.quantities of a run, the frequency on the common grid (``resampled``)."""
    q = case.quantities(run)
    if "frequency" in q:
        q["frequency"] = case.quantities(resampled(case, run))["frequency"]
    return q


def score(case: Case, run: Run, ref: dict) -> None:
    """Quantities of a run (``scored_quantities``) and their errors against the reference's
    (relative where listed)."""
    if run.status != "ok":
        return
    run.quantities = scored_quantities(case, run)
    for k, v in run.quantities.items():
        r = np.asarray(ref[k])
        v = np.asarray(v)
        if v.shape != r.shape:
            run.errors[k] = math.nan
            continue
        e = float(np.max(np.abs(v - r)))
        run.errors[k] = e / float(np.max(np.abs(r))) if k in case.relative else e


def work_precision(quick: bool) -> dict:
    """Every integrator at every setting on every case, scored against the case's reference run."""
    results = {}
    for case in make_cases(quick):
        ref, check = reference_run(case, quick)
        ref_q = scored_quantities(case, ref)
        check_q = scored_quantities(case, check)
        ref_err = {k: float(np.max(np.abs(np.asarray(check_q[k]) - ref_q[k])))
                   / (float(np.max(np.abs(ref_q[k]))) if k in case.relative else 1.0)
                   for k in ref_q}
        ref_horizon = horizon_between(check, ref, case.grid)
        runs = []
        for integ in INTEGRATORS:
            for s in integ.settings(case, quick):
                log(f"{case.key}: {integ.name} {integ.setting} = {s:.3g}")
                r = integ.run(case, s)
                r.integrator = integ.name
                score(case, r, ref_q)
                if case.key == "chaotic" and r.status == "ok":
                    r.horizon = horizon_between(r, ref, case.grid)
                runs.append(r)
        if "frequency" in ref_q:
            ref_q_cross = crossing_frequency(ref, case.window)
        else:
            ref_q_cross = None
        results[case.key] = {"case": case, "ref": ref, "check": check, "ref_q": ref_q,
                             "crossing_omega": ref_q_cross,
                             "ref_err": ref_err, "ref_horizon": ref_horizon, "runs": runs}
    return results


def _family(name: str) -> str:
    return name.split()[0]


def wp_text(rep: "Report", figs: Figures, results: dict) -> None:
    """Section 3: the work-precision tables and figures of work_precision's results."""
    rep.add("""
## 3. Work-precision: error against wall time

Each integrator runs each case at several settings (fixed step dt, or rtol = atol for SciPy's
adaptive ones); the error of what a response summary reports is measured against a reference
run and plotted against the wall time of the integration (this machine, one core). RK4 and HHT
are the compiled loops of ancfpipe (dynamics.simulate; HHT with full Newton through
stepping.run, whose Run gives its Newton iterations); DOP853, Radau and BDF are
scipy.integrate.solve_ivp driven by the
compiled right-hand side (Model.first_order()) and, for Radau and BDF, the analytic Jacobian
[[0, I], [-M^-1 (K_u + K_T(q)), -M^-1 C]] (dense, 96 states), sampled on a uniform grid by their
dense output. Each SciPy run is stopped after {lim} (then marked with its projected time).
The tip extremes are refined between samples by cubic Hermite interpolation with the recorded
rate (accuracy.tip_extremes; the raw sample extremes carry an extra (omega dt)^2/8 of the
amplitude), the frequency is spectra.dominant_frequency over the window, so every integrator is
scored on the same window.

The reference is RK4 at a quarter of its stability limit (an eighth for the chaotic case); its
own error is measured against RK4 at twice its step (the "reference check" rows).
""".replace("{lim}", ", ".join(f"{v:g} s ({k})" for k, v in SCIPY_LIMIT.items())))
    for key, res in results.items():
        case, runs = res["case"], res["runs"]
        names = list(res["ref_q"])
        head = ["integrator", "setting", "wall (s)", "steps", "Newton its/step"] + [
            f"{n} error" + (" (rel)" if n in case.relative else " (abs)") for n in names]
        if key == "chaotic":
            head.append(f"time parted by {PART:g} from the reference")
        rows = []
        for r in runs:
            if r.status != "ok":
                rows.append([r.integrator, fmt(r.setting), fmt(r.wall, 2), "-", "-"]
                            + [r.status] + [""] * (len(head) - 6))
                continue
            row = [r.integrator, fmt(r.setting), fmt(r.wall, 2), str(r.steps), fmt(r.newton, 2)]
            row += [fmt(r.errors[n], 2) for n in names]
            if key == "chaotic":
                rh = res["ref_horizon"]
                h = r.horizon
                row.append(">= " + fmt(rh) + " (reference)" if h is None or (
                    rh is not None and h >= rh) else fmt(h))
            rows.append(row)
        ref = res["ref"]
        rows.append(["reference check: RK4", fmt(res["check"].setting), fmt(res["check"].wall, 2),
                     str(res["check"].steps), "-"] + [fmt(res["ref_err"][n], 2) for n in names]
                    + ([fmt(res["ref_horizon"])] if key == "chaotic" else []))
        values = ", ".join(f"{n} = {_show(res['ref_q'][n])}" for n in names)
        own = ", ".join(f"{n} {fmt(res['ref_err'][n] / 15, 2)}"
                        + (" (rel)" if n in case.relative else "") for n in names)
        fig, axes = figs.new(len(names) + (1 if key == "chaotic" else 0))
        for ax, n in zip(axes, names):
            for fam in STYLE:
                pts = [(r.wall, r.errors[n]) for r in runs
                       if r.status == "ok" and _family(r.integrator) == fam
                       and r.errors.get(n, 0) > 0]
                if not pts:
                    continue
                marker, colour = STYLE[fam]
                for integ in sorted({r.integrator for r in runs if _family(r.integrator) == fam}):
                    p = [(r.wall, r.errors[n]) for r in runs if r.integrator == integ
                         and r.status == "ok" and r.errors.get(n, 0) > 0]
                    if p:
                        x, y = zip(*sorted(p))
                        ls = {"HHT a=0": "-", "HHT a=-0.05": "--",
                              "HHT a=-0.3": ":"}.get(integ, "-")
                        ax.loglog(x, y, marker=marker, color=colour, ls=ls, label=integ)
            ax.set_xlabel("wall time (s)")
            ax.set_ylabel(f"{n} error" + (" (relative)" if n in case.relative else " (absolute)"))
            ax.set_title(f"{case.title.split(',')[0]}: {n}", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=7)
        if key == "chaotic":
            ax = axes[-1]
            rh = res["ref_horizon"] if res["ref_horizon"] is not None else case.t_end
            for r in runs:
                if r.status == "ok":
                    marker, colour = STYLE[_family(r.integrator)]
                    if r.horizon is None or r.horizon >= rh:  # beyond what the reference shows
                        ax.semilogx(r.wall, rh, marker=marker, color=colour, ls="", ms=10,
                                    mfc="white")
                    else:
                        ax.semilogx(r.wall, r.horizon, marker=marker, color=colour, ls="")
            ax.axhline(rh, color="k", lw=0.8, ls="--",
                       label="reference check parts (open markers: at least this)")
            ax.legend(fontsize=7)
            ax.set_xlabel("wall time (s)")
            ax.set_ylabel(f"time parted by {PART:g} from the reference")
            ax.set_title("predictability horizon", fontsize=9)
        png = figs.save(fig, f"wp_{key}.png")
        note = ""
        if res.get("crossing_omega"):
            wc, wf = res["crossing_omega"], float(res["ref_q"]["frequency"])
            note = ("\nThe spectral estimate itself (spectra.dominant_frequency, "
                    f"{wf:.8g}) differs "
                    f"from the reference's mean-crossing frequency ({wc:.8g}) by "
                    f"{fmt(abs(wf - wc) / wc, 2)} relative: the resolution of a "
                    f"{case.window[1] - case.window[0]:g}-unit record. Temporal errors of the "
                    "frequency below that are invisible in a summary.\n")
        rep.add(f"""
### {case.title}

RK4 stability limit at the start: {fmt(case.limit, 3)}; reference RK4 dt = {fmt(ref.setting, 3)}
({ref.steps} steps, {ref.wall:.1f} s): {values}. The reference's own error, |check - reference|
/ 15 (RK4, half the step): {own}; errors at or below it are not resolved.

{table(head, rows)}
{note}{tolerance_text(case, res)}
![work-precision {key}]({png})
""")


def tolerance_met(case: Case, res: dict, run: Run) -> dict[str, float]:
    """A genalpha run's true errors in the integrator's own measure: relative to the
    reference's value for ranges and frequencies, relative to the tip-X range for positions
    (dynamics.simulate's definition of ``tolerance``)."""
    ref_q = res["ref_q"]
    span = None
    if "tip-X range" in ref_q:
        span = float(ref_q["tip-X range"])
    elif "amplitude" in ref_q:
        span = 2.0 * float(ref_q["amplitude"])
    out = {}
    for n, e in run.errors.items():
        out[n] = e if n in case.relative else (e / span if span else math.nan)
    return out


def tolerance_text(case: Case, res: dict) -> str:
    """Does the adaptive integrator meet the tolerance it was given (issue 8), and is its own
    estimate honest? Periodic cases only (a chaotic run's pointwise error is not a tolerance)."""
    runs = [r for r in res["runs"] if r.integrator == "genalpha"]
    if case.key == "chaotic" or not runs:
        return ""
    rows = []
    for r in runs:
        if r.status != "ok":
            rows.append([fmt(r.setting), r.status, "", "", ""])
            continue
        true = tolerance_met(case, res, r)
        worst = max(true.values())
        est = r.estimate.get("max", math.nan)
        rows.append([fmt(r.setting), fmt(est, 2),
                     ", ".join(f"{n} {fmt(v, 2)}" for n, v in true.items()),
                     "yes" if worst <= r.setting else "**no**",
                     fmt(est / worst, 2) if worst > 0 else "-"])
    return ("\nThe adaptive generalized-alpha runs against their tolerance (true errors "
            "relative, positions relative to the tip-X range, as `numerics.tolerance` is "
            "defined; the estimate is the integrator's own, integrators.run):\n\n"
            + table(["tolerance", "its estimate (max)", "true error", "met",
                     "estimate / true (max)"], rows) + "\n")


def _show(v) -> str:
    v = np.asarray(v)
    if np.iscomplexobj(v):
        return ", ".join(f"{z.real:.6g}{z.imag:+.5g}i" for z in v.ravel())
    if v.ndim == 0:
        return f"{float(v):.8g}"
    if v.size <= 2:
        return "[" + ", ".join(f"{x:.8g}" for x in v) + "]"
    return f"{v.size} samples in [{v.min():.6g}, {v.max():.6g}]"


# --------------------------------------------------------------------------- temporal estimators


def temporal_estimators(results: dict, quick: bool) -> list:
    """acc.response_estimate (step doubling) against the true error from the reference:
    RK4 at 0.8 of its limit (the default rule, rounded to divide the grid) and HHT
    (alpha = -0.05) at several steps."""
    rows = []
    for key, res in results.items():
        case, ref_q = res["case"], res["ref_q"]
        settings = [("rk4", case.grid / math.ceil(case.grid / (0.8 * case.limit)), 0.0)]
        settings += [("hht", case.grid / k, -0.05) for k in ((1, 8) if quick else (1, 4, 8))]
        for integ, dt, alpha in settings:
            label = integ.upper() + (f" a={alpha:g}" if integ == "hht" else "")
            log(f"estimators: {key} {label} dt = {dt:.3g}")
            try:
                est = acc.response_estimate(case.model, case.y0, case.window[1], case.window[0],
                                            dt=dt, integrator=integ, hht_alpha=alpha,
                                            period=case.period, probes=case.probes)
            except (ComputationError, InputError) as err:
                rows.append((f"{key}: {label}", f"dt = {fmt(dt)}", None, None, 0.0, str(err)))
                continue
            q = est.quantities
            value = case.measures({k: e.value for k, e in q.items()})
            ext = case.measures({k: e.extrapolated for k, e in q.items()})
            # the true error of the dt run, scored as the work-precision runs are (the same
            # step and start, on the common grid)
            same = run_rk4(case, dt) if integ == "rk4" else run_hht(case, dt, alpha)
            truth = scored_quantities(case, same) if same.status == "ok" else value
            for name in value:
                true = float(np.max(np.abs(np.asarray(truth[name]) - ref_q[name])))
                if np.any(np.isnan(np.asarray(q[case.sources[name]].error))):
                    e = None  # after the predictability horizon: no pointwise estimate
                else:  # Richardson of the measure itself (the measures are linear)
                    e = float(np.max(np.abs(np.asarray(value[name]) - ext[name])))
                rows.append((f"{key}: {name}", f"{label}, dt = {fmt(dt)}", e, true,
                             est.wall_time, est.note))
            if key == "chaotic":
                rows.append((f"{key}: horizon", f"{label}, dt = {fmt(dt)}", est.horizon,
                             None, est.wall_time, "horizon"))
    return rows


# =========================================================================== 4. stiff cases


def rk4_measured_limit(model: Model, q_eq: np.ndarray, guess: float, steps: int = 4000,
                       iters: int = 12) -> float:
    """Largest RK4 step that stays stable: bisection on runs of ``steps`` steps from the
    equilibrium (polished by Newton to round-off) plus a random displacement of 1e-7 per
    coordinate. A step is unstable when the run blew up, or the largest displacement from the
    equilibrium over the second half of the run is 10 times that over the first half (growth),
    or 1e4 times the initial one (a stiff mode just above the limit grows within a few hundred
    steps and saturates near 1e-2 by the nonlinearity; stable runs stay within about 100
    times, the transient of short elements' slopes).

    Returns (lo, hi): the largest stable and the smallest unstable step found."""
    n = model.n_free
    q_eq, _, _ = statics.newton(model, q_eq, tol=1e-300, max_iter=3, raise_on_fail=False)
    rng = np.random.default_rng(8)
    y0 = np.concatenate([q_eq + 1e-7 * rng.standard_normal(n), np.zeros(n)])
    rhs = model.first_order()
    every = steps // 40

    def stable(dt: float) -> bool:
        options = Options(dt=dt, every=every * dt, watch=tuple(range(n)))
        r = stepping.run(rhs, model, y0, 0.0, steps * dt, options,
                         step_of(model, y0, options))
        if r.status is not stepping.Status.OK or r.steps < steps:
            return False
        W = r.watched
        d = np.abs(W - q_eq).max(axis=1)
        late, early = d[d.size // 2:].max(), d[:d.size // 2].max()
        return bool(late < 10.0 * early and late < 1e4 * d[0])

    lo, hi = 0.5 * guess, 1.5 * guess
    if not stable(lo) or stable(hi):
        return math.nan, math.nan
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo, hi


STIFF_LIMIT = 15.0  # s per SciPy run in the stiff cases
STIFF_TARGET, STIFF_T_END = 1e-5, 1.0  # tip error (the tip moves ~1e-2), horizon


def stiff_section(quick: bool) -> dict:
    """Section 4's measurements for Pi0 = 1e2 .. 1e8: the RK4 limit, predicted and measured, what
    each integrator costs to reach one accuracy on a forced run, and the default statics."""
    pis = (1e2, 1e4, 1e6, 1e8)
    meshes = (4,) if quick else (4, 16)
    t_end, target = STIFF_T_END, STIFF_TARGET
    T = 2 * math.pi / 17.5
    limits, costs, breaks = [], [], []
    for per in meshes:
        for Pi0 in pis:
            n_el = 3 * per
            label = f"{n_el} el, Pi0 = {Pi0:.0e}"
            log(f"stiff: {label}")
            # what the defaults do: statics with the default (relative) Newton tolerance
            m = l_model(per, Pi0=Pi0)
            try:
                statics.continuation(m, [5.0])
                default_statics = "ok"
            except ComputationError as err:
                default_statics = "fails: " + str(err).split(":")[0]
            m = l_model(per, Pi0=Pi0)
            q = equilibrium(m, 5.0)
            m = m.at(u=5.0)
            spec = eigen.spectrum(m, q)
            pred = timestep.rk4_step_limit(spec.lam)
            (lo, hi), wall = timed(rk4_measured_limit, m, q, pred)
            rho = float(np.abs(spec.lam).max())
            dev = max(abs(lo - pred), abs(hi - pred)) / pred
            limits.append((n_el, Pi0, rho, pred, (lo, hi), dev, wall))
            breaks.append((n_el, Pi0, default_statics))
            # one fixed accuracy on a forced run (t = 0..1), reference: HHT a = 0 Richardson
            mf = l_model(per, Pi0=Pi0, d0=0.01, omega=17.5)
            qf = equilibrium(mf, 5.0)
            mf = mf.at(u=5.0)
            case = Case("stiff", label, mf, np.concatenate([qf, np.zeros(mf.n_free)]), t_end,
                        (0.0, t_end), T / 8, 4, T, (), lambda x: x, ())
            case.limit = timestep.rk4_step_limit(eigen.spectrum(mf, qf).lam)
            r1, r2 = run_hht(case, T / 1024, 0.0), run_hht(case, T / 2048, 0.0)
            k1, p1 = on_grid(r1, case.grid)
            k2, p2 = on_grid(r2, case.grid)
            ref = p2 + (p2 - p1) / 3.0  # Richardson, order 2
            ref_k = k2

            def traj_err(run: Run) -> float:
                k, p = on_grid(run, case.grid)
                common, ia, ib = np.intersect1d(k, ref_k, return_indices=True)
                if common.size < ref_k.size - 1:
                    return math.nan
                return float(np.abs(p[ia] - ref[ib]).max())

            row = {"label": label, "n_el": n_el, "Pi0": Pi0}
            # RK4 at 0.8 of its limit (the default rule); long runs timed on a tenth
            dt = case.grid / math.ceil(case.grid / (0.8 * case.limit))
            steps = int(round(t_end / dt))
            short = steps > (2e5 if per == 4 else 5e4)
            cut = replace_case(case, t_end / 10) if short else case
            r = run_rk4(cut, dt)
            row["RK4"] = (dt, r.wall * (10 if short else 1), traj_err(r) if not short else None,
                          None, "timed on t = 0..0.1, x10" if short else "")
            # HHT a = -0.05: halve from T/16 until the target is met
            for k in (16, 32, 64, 128, 256, 512, 1024):
                r = run_hht(case, T / k, -0.05)
                e = traj_err(r) if r.status == "ok" else math.nan
                if r.status == "ok" and e <= target:
                    break
            row["HHT a=-0.05"] = (T / k, r.wall, e, r.newton, r.status if r.status != "ok" else "")
            for method, tols in (("Radau", (1e-4, 1e-5, 1e-6, 1e-7, 1e-8)),
                                 ("BDF", (1e-5,)), ("DOP853", (1e-6,))):
                for tol in tols:
                    r = run_scipy(case, tol, method, STIFF_LIMIT)
                    e = traj_err(r) if r.status == "ok" else math.nan
                    if r.status != "ok" or e <= target:
                        break
                row[method] = (tol, r.wall, e, r.newton, r.status if r.status != "ok" else "")
            row["check"] = traj_err(run_hht(case, T / 512, 0.0))
            costs.append(row)
    return {"limits": limits, "costs": costs, "breaks": breaks}


def _projected(cell) -> tuple[float, bool]:
    """Wall time of a stiff-table cell, or the projected one of a run stopped by its limit."""
    note = cell[4] or ""
    if "projected" in note:
        return float(note.split("projected ")[1].split(" s")[0]), True
    return cell[1], False


def replace_case(case: Case, t_end: float) -> Case:
    """The case cut at t_end, its window the whole run."""
    from dataclasses import replace

    return replace(case, t_end=t_end, window=(0.0, t_end))


def stiff_text(rep: "Report", figs: Figures, stiff: dict) -> None:
    """Section 4: the tables and figure of stiff_section's measurements."""
    limits, costs, breaks = stiff["limits"], stiff["costs"], stiff["breaks"]
    target, t_end = STIFF_TARGET, STIFF_T_END
    lim_rows = [[f"{n}", f"{p:.0e}", fmt(rho, 4), f"{pred:.5e}", f"{lo:.5e}", f"{hi:.5e}",
                 f"{100 * (lo - pred) / pred:+.3f} % .. {100 * (hi - pred) / pred:+.3f} %"
                 if math.isfinite(dev) else "n/a",
                 "yes" if dev <= 0.2 else "**no**", fmt(w, 2)]
                for n, p, rho, pred, (lo, hi), dev, w in limits]
    names = ["RK4", "HHT a=-0.05", "Radau", "BDF", "DOP853"]
    cost_rows = []
    for row in costs:
        line = [row["label"]]
        for nm in names:
            s, wall, e, newton, note = row[nm]
            txt = f"{fmt(s)}: {fmt(wall, 2)} s"
            if e is not None and math.isfinite(e):
                txt += f", err {fmt(e, 1)}"
            if newton is not None:
                txt += f", {newton:.1f} its"
            if note:
                txt += f" ({note})"
            line.append(txt)
        line.append(fmt(row["check"], 1))
        cost_rows.append(line)
    fig, (ax1, ax2) = figs.new(2)
    for n in sorted({r[0] for r in limits}):
        sel = [r for r in limits if r[0] == n]
        ax1.loglog([r[1] for r in sel], [r[3] for r in sel], "o-", label=f"{n} el predicted")
        ax1.loglog([r[1] for r in sel], [r[4][0] for r in sel], "x", ms=9,
                   label=f"{n} el measured")
    ax1.set_xlabel("Pi0")
    ax1.set_ylabel("RK4 stability limit dt")
    ax1.set_title("RK4 limit: predicted (eigenvalues) and measured")
    ax1.legend(fontsize=7)
    for nm in names:
        for n in sorted({r["n_el"] for r in costs}):
            sel = [r for r in costs if r["n_el"] == n]
            walls = [_projected(r[nm]) for r in sel]
            marker, colour = STYLE[_family(nm)]
            ax2.loglog([r["Pi0"] for r in sel], [w for w, _ in walls], marker=marker,
                       color=colour, ls="-" if n == 12 else "--", label=f"{nm}, {n} el")
            cut = [(r["Pi0"], w) for r, (w, stopped) in zip(sel, walls) if stopped]
            if cut:
                ax2.loglog(*zip(*cut), marker=marker, ls="", ms=11, mfc="white", color=colour)
    ax2.set_xlabel("Pi0")
    ax2.set_ylabel("wall time (s)")
    ax2.text(0.02, 0.02, "large open markers: projected (run stopped at its time limit)",
             transform=ax2.transAxes, fontsize=7)
    ax2.set_title(f"forced run t = 0..{t_end:g} at tip error <= {target:g}")
    ax2.legend(fontsize=6, ncol=2)
    png = figs.save(fig, "stiff.png")
    brk = [[f"{n}", f"{p:.0e}", s] for n, p, s in breaks]
    fails_at = {}
    for n in sorted({b[0] for b in breaks}):
        bad = [p for m, p, st in breaks if m == n and st != "ok"]
        every = len(bad) == len([1 for m, _, _ in breaks if m == n])
        fails_at[n] = ("at every Pi0 (the mesh alone puts the round-off above 1e-10)" if every
                       else f"from Pi0 = {min(bad):.0e}" if bad else "never")
    rk4 = {(r["n_el"], r["Pi0"]): r["RK4"][1] for r in costs}
    growth = []
    for n in sorted({m for m, _ in rk4}):
        ps = [p for m, p in rk4 if m == n]
        growth.append(f"{n} el: {rk4[(n, max(ps))] / rk4[(n, min(ps))]:.3g}x")
    over = [f"{nm} ({r['label']})" for r in costs for nm in names
            if r[nm][4] and "time limit" in r[nm][4]]
    hht_its = [r["HHT a=-0.05"][3] for r in costs if r["HHT a=-0.05"][3] is not None]
    statics_ok = all(v == "never" for v in fails_at.values())
    breaks_text = (
        "What breaks first as Pi0 grows: "
        + ("not the statics (the default Newton tolerance is relative to the force scale, "
           "so the residual's round-off, which grows with Pi0 and the mesh, stays below it: "
           if statics_ok else "the statics with the default Newton tolerance (")
        + "; ".join(f"{n} el: fails {v}" for n, v in fails_at.items())
        + ")"
        + "; but the explicit integrators' cost, which grows as sqrt(Pi0) (RK4 wall time from "
        f"the smallest to the largest Pi0: {', '.join(growth)}; the guards are the refusal of "
        "an RK4 step above the limit and, issue 7, a cost estimate before the run)"
        + (f"; SciPy runs stopped by the time limit: {', '.join(over)}" if over else "")
        + (f". HHT's Newton iterations per step stay at {min(hht_its):.1f}-{max(hht_its):.1f}"
           " and its step is set by accuracy alone." if hht_its else "."))
    rep.add(f"""
## 4. Stiff cases: Pi0 from 1e2 to 1e8

The L-pipe at u = 5 on 12 and 48 elements. **Predicted** RK4 limit: timestep.rk4_step_limit
from the eigenvalues of the linearised system at the equilibrium. **Measured**: bisection (12
halvings of [0.5, 1.5] x predicted) on runs of 4000 RK4 steps from the equilibrium plus a
random displacement of 1e-7 per coordinate (the equilibrium polished by Newton to round-off);
a step is unstable when the run blew up, or the largest displacement from the equilibrium over
the second half of the run is 10 times that over the first half, or 1e4 times the initial one
(just above the limit a stiff mode grows within a few hundred steps and then saturates near
1e-2 by the nonlinearity, without blowing up; stable runs stay within about 100 times). The
measured limit is the bracket [largest stable, smallest unstable] step found.

{table(["elements", "Pi0", "abs(lambda) max", "predicted dt", "largest stable dt",
        "smallest unstable dt", "deviation from predicted", "within 20 %",
        "bisection wall (s)"], lim_rows)}

![stiff cases]({png})

**Wall time at one accuracy.** The forced run u = 5, d0 = 0.01, omega = 17.5 from rest,
t = 0..{t_end:g}: the tip error (max over every eighth of a forcing period) against a reference,
HHT with alpha = 0 at T/1024 and T/2048 extrapolated (order 2), must be <= {target:g} (the
tip moves about 1e-2). RK4 runs at 0.8 of its limit (its error is then far below the target);
HHT (alpha = -0.05) halves its step from T/16, Radau tightens rtol by 10 from 1e-4 until the
target is met; BDF at rtol 1e-5, DOP853 at rtol 1e-6 (SciPy runs stopped after
{STIFF_LIMIT:g} s). Each cell: setting, wall time, error,
Newton iterations per step. "check": HHT alpha = 0 at T/512 against the reference (its error
should be 4x the reference's difference, far below the target).

{table(["case"] + names + ["check"], cost_rows)}

**Statics with the default Newton tolerance** ({D.NEWTON_TOL:g}, relative to the force scale)
continued to u = 5:

{table(["elements", "Pi0", "statics.continuation"], brk)}

{breaks_text}
""")


# =========================================================================== 5. extreme cases


L_SEGMENTS = """[
  {{ kind = "straight", length = {a!r}, elements = {na} }},
  {{ kind = "arc", radius = {r!r}, angle = 90.0, elements = {nb} }},
  {{ kind = "straight", length = {a!r}, elements = {na} }},
]"""


def scene_text(title: str, analyses: str, *, per: int = 4, radius: float | None = None,
               beta: float = 0.5, Pi0: float = 1e4, u: float = 5.0, numerics: str = "",
               excitation: str = "") -> str:
    """A scene file's text: the L-pipe (per elements per segment, the arc's radius), the
    parameters, numerics, excitation and analyses given."""
    r = 2.0 / (3.0 * math.pi) if radius is None else radius
    a = (1.0 - r * math.pi / 2) / 2
    segs = L_SEGMENTS.format(a=a, r=r, na=per, nb=per)
    return f"""title = "{title}"
[geometry]
start = [0.0, 0.0]
heading = -90.0
segments = {segs}
[supports]
start = "clamped"
end = "free"
[parameters]
beta = {beta!r}
Pi0 = {Pi0!r}
u = {u!r}
{excitation}
{numerics}
{analyses}
"""


def extreme_scenes() -> list[tuple[str, str]]:
    """(label, scene text) of every extreme case of section 5."""
    resp = "[analysis.response]\nt_end = {t}\nrecord_from = {r}\nperturb_tip = [0.0, 0.001]\n"
    exc = "[excitation]\nd0 = {d}\nomega = {w}\ndirection = \"x\"\n"
    st = "[analysis.static]\nu = {u}\n"
    return [
        ("statics to u = 20",
         scene_text("statics to 20", st.format(u="[5.0, 10.0, 15.0, 20.0]"))),
        ("stability to u = 30",
         scene_text("stability to 30", "[analysis.stability]\nu_max = 30.0\n")),
        ("dynamics at u = 12", scene_text("u 12", resp.format(t=20.0, r=10.0), u=12.0)),
        ("dynamics at u = 20", scene_text("u 20", resp.format(t=20.0, r=10.0), u=20.0)),
        ("base excitation d0 = 0.1, omega = 100",
         scene_text("d0 0.1", "[analysis.response]\nt_end = 10.0\nrecord_from = 5.0\n",
                    excitation=exc.format(d=0.1, w=100.0))),
        ("tight bend, radius 0.02",
         scene_text("tight bend", st.format(u="[3.0, 8.0]")
                    + "[analysis.modes]\nu = 5.0\n[analysis.stability]\nu_max = 12.0\n",
                    radius=0.02)),
        ("96 elements (32 + 32 + 32)",
         scene_text("96 elements", st.format(u="[3.0, 8.0]")
                    + "[analysis.modes]\nu = 5.0\n[analysis.stability]\nu_max = 9.0\n", per=32)),
        ("beta = 0.01", scene_text("beta 0.01", "[analysis.stability]\nu_max = 15.0\n"
                                   "[analysis.modes]\nu = 5.0\n", beta=0.01)),
        ("beta = 0.99", scene_text("beta 0.99", "[analysis.stability]\nu_max = 15.0\n"
                                   "[analysis.modes]\nu = 5.0\n", beta=0.99)),
        ("Pi0 = 1e8", scene_text("Pi0 1e8", st.format(u="[3.0]") + "[analysis.modes]\nu = 5.0\n"
                                 + "[analysis.response]\nt_end = 1.0\nperturb_tip = [0.0, 0.001]\n",
                                 Pi0=1e8)),
    ] + [
        (f"gauss_points = {g}", scene_text(f"gauss {g}", st.format(u="[3.0]")
                                           + "[analysis.modes]\nu = 5.0\n",
                                           numerics=f"[numerics]\ngauss_points = {g}\n"))
        for g in (1, 2, 3)
    ] + [
        ("HHT step 1.0", scene_text("hht 1.0", resp.format(t=20.0, r=10.0), u=8.0,
                                    numerics="[numerics]\nintegrator = \"hht\"\ndt = 1.0\n")),
    ]


def _num(x) -> float | None:
    """The largest number in an error field (a number or nested lists), None if it is a
    sentence (not estimated) or missing."""
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return abs(float(x))
    if isinstance(x, list):
        vals = [v for v in (_num(y) for y in x) if v is not None]
        return max(vals) if vals else None
    return None


def _digest(summary: dict) -> str:
    """A short line of the results in a summary.json, each with the error its summary states
    (+- the discretisation error where estimated, else the Newton or temporal one named)."""
    parts = []
    for name, s in summary.get("analyses", {}).items():
        e = s.get("error") or {}
        if name == "static":
            tips = s.get("tip_displacement") or []
            if tips:
                d = e.get("tip_discretisation")
                d = _num(d[-1]) if isinstance(d, list) and d else None
                err = (f" +- {fmt(d, 2)} (mesh)" if d is not None else
                       f" +- {fmt(_num(e.get('tip_newton')), 2)} (Newton only)")
                parts.append(f"static: tip displacement at u = {s['u'][-1]:g}: "
                             f"[{tips[-1][0]:.4g}, {tips[-1][1]:.4g}]{err}")
        elif name == "stability":
            d = _num(e.get("u_cr"))
            err = (f" +- {fmt(d, 2)} (mesh)" if d is not None else
                   f" +- {fmt(_num(e.get('u_cr_bisection')), 2)} (bisection only)"
                   if s.get("u_cr") is not None else "")
            parts.append(f"u_cr = {fmt(s.get('u_cr'), 5)}{err} ({s.get('type')}, "
                         f"mode {s.get('mode')})")
        elif name == "modes":
            w = s.get("omega") or []
            d = _num(e.get("omega"))
            parts.append("modes: w = " + ", ".join(f"{a:.4g}{b:+.3g}i" for a, b in w[:3])
                         + (f" +- {fmt(d, 2)} (mesh)" if d is not None else ""))
        elif name == "response":
            half = e.get("dt_half") if isinstance(e.get("dt_half"), dict) else {}
            rng = _num(half.get("tip_x_range")) if half else None
            rng = rng if rng is not None else _num(e.get("tip_x_range"))
            horizon = e.get("horizon")
            err = (f", range error {fmt(rng, 2)} (rel)" if rng is not None else
                   f", frequency error {fmt(_num(e.get('frequency')), 2)} (rel, linearised)"
                   if _num(e.get("frequency")) is not None else ", error not estimated")
            if horizon is not None:
                err += f", predictability horizon {fmt(horizon, 3)}"
            cls = (s.get("classification") or {}).get("class")
            parts.append(f"response: tip X in [{fmt(s['tip_min'][0], 4)}, "
                         f"{fmt(s['tip_max'][0], 4)}], omega = {fmt(s.get('dominant_omega'), 4)}"
                         f", dt = {fmt(s.get('dt'), 3)}{err}"
                         + (f", {cls}" if cls else ""))
    return "; ".join(parts)


EXTREME_TIMEOUT = 300.0  # s per command-line run
CHEAP_ONLY = ("96 elements (32 + 32 + 32)",)  # extreme cases run without --error-estimate


def extreme_section(quick: bool, timeout: float = EXTREME_TIMEOUT) -> list:
    """Run each extreme scene through the command line in a subprocess: (label, exit code or
    None on timeout, result digest or last stderr line, wall time, NaN seen, traceback seen)."""
    exe = Path(sys.executable).with_name("ancfpipe")
    rows = []
    scenes = extreme_scenes()
    if quick:
        scenes = [s for s in scenes if "96" not in s[0] and "1e8" not in s[0]]
    with tempfile.TemporaryDirectory(prefix="ancfpipe-report-") as tmp:
        for k, (label, text) in enumerate(scenes):
            path = Path(tmp) / f"case{k:02d}.toml"
            path.write_text(text, encoding="utf-8")
            log(f"extreme: {label}")
            t0 = time.perf_counter()
            # every result with its error; the 96-element case with the cheap estimates only
            # (its second mesh, 192 elements, would take minutes)
            flag = [] if label in CHEAP_ONLY else ["--error-estimate"]
            try:
                p = subprocess.run([str(exe), "run", str(path), "-o", str(Path(tmp) / f"out{k}"),
                                    "--json", "-q"] + flag, capture_output=True, text=True,
                                   timeout=timeout)
                code, out, err = p.returncode, p.stdout, p.stderr
            except subprocess.TimeoutExpired as e:
                code, out, err = None, e.stdout or "", f"no result within {timeout:g} s (killed)"
            wall = time.perf_counter() - t0
            nan = "NaN" in (out or "") or "Infinity" in (out or "")
            tb = "Traceback" in (err or "")
            if code == 0:
                try:
                    what = _digest(json.loads(out))
                except ValueError:
                    what = "unreadable JSON"
            else:
                lines = [ln for ln in (err or "").strip().splitlines() if ln.strip()]
                what = lines[-1] if lines else "(no message)"
            rows.append((label, code, what, wall, nan, tb))
    return rows


# =========================================================================== 6. reading


def cheapest(runs: list, measure: str, target: float, family: str | None = None):
    """The run of least wall time whose error of ``measure`` is <= target (None: none)."""
    ok = [r for r in runs if r.status == "ok" and r.errors.get(measure, math.inf) <= target
          and (family is None or _family(r.integrator) == family)]
    return min(ok, key=lambda r: r.wall) if ok else None


def _describe(r, family: str = "") -> str:
    if r is None:
        return f"none of the {family + ' ' if family else ''}runs"
    unit = {"RK4": "dt", "HHT": "dt", "genalpha": "tolerance"}.get(_family(r.integrator), "rtol")
    return f"{r.integrator} at {unit} = {fmt(r.setting)} ({fmt(r.wall, 2)} s)"


def reading(rep: "Report", wp: dict, stiff: dict, spatial: dict, checks: list) -> list[str]:
    """The written reading: the cheapest run per target, and judgements that the driver checks
    against this run's numbers (a contradicted one is marked as such)."""
    targets = (1e-3, 1e-6)
    rows = []
    for key, measure in (("limit_cycle", "tip-X range"), ("limit_cycle", "frequency"),
                         ("forced", "amplitude"), ("forced", "stroboscopic X"),
                         ("chaotic", "tip at t=5")):
        if key not in wp:
            continue
        for tgt in targets:
            c = cheapest(wp[key]["runs"], measure, tgt)
            rows.append([f"{key}: {measure}", fmt(tgt), c.integrator if c else "none",
                         fmt(c.setting) if c else "-", fmt(c.wall, 2) if c else "-",
                         fmt(c.errors[measure], 2) if c else "-"])
    judgements = []

    def judge(text: str, holds: bool) -> None:
        judgements.append(text if holds else f"**Contradicted by this run:** {text}")

    def rk4_at(key: str, fraction: float = 0.8):
        rs = [r for r in wp[key]["runs"] if r.integrator == "RK4" and r.status == "ok"]
        lim = wp[key]["case"].limit
        return min(rs, key=lambda r: abs(r.setting / lim - fraction)) if rs else None

    if "limit_cycle" in wp:
        runs = wp["limit_cycle"]["runs"]
        any3 = cheapest(runs, "tip-X range", 1e-3)
        judge("For engineering accuracy (1e-3) of a limit cycle's amplitude an implicit "
              "integrator (HHT or the adaptive generalized-alpha) is the cheapest choice, its "
              "step being set by accuracy, not by the axial modes: the cheapest run meeting 1e-3 "
              f"is {_describe(any3)}.",
              any3 is not None and _family(any3.integrator) in ("HHT", "genalpha"))
        r = rk4_at("limit_cycle")
        if r is not None:
            judge("RK4 at (about 0.8 of) its stability limit is far more accurate than a summary "
                  f"needs: {fmt(r.errors['tip-X range'], 2)} relative on the tip-X range at "
                  f"dt = {fmt(r.setting)}, {fmt(r.wall, 2)} s.", r.errors["tip-X range"] < 1e-6)
        h6 = cheapest(runs, "tip-X range", 1e-6)
        judge("For 1e-6 or better on the limit cycle, the compiled fixed-step integrators beat "
              f"SciPy's adaptive ones (Python overhead per step): cheapest {_describe(h6)}.",
              h6 is not None and _family(h6.integrator) in ("RK4", "HHT"))
    if "forced" in wp:
        runs = wp["forced"]["runs"]
        c = cheapest(runs, "stroboscopic X", 1e-6)
        judge("For a forced steady state (stroboscopic samples to 1e-6) HHT at a step dividing "
              f"the period is the cheapest: {_describe(c)}.",
              c is not None and _family(c.integrator) == "HHT")
    for key in ("limit_cycle", "forced"):
        g = [r for r in wp.get(key, {}).get("runs", []) if r.integrator == "genalpha"
             and r.status == "ok" and r.setting == 1e-3]
        if g:
            true = tolerance_met(wp[key]["case"], wp[key], g[0])
            judge(f"numerics.tolerance = 1e-3 is met on the {key.replace('_', ' ')} case: true "
                  "errors " + ", ".join(f"{n} {fmt(v, 2)}" for n, v in true.items())
                  + f" ({fmt(g[0].wall, 2)} s with its estimate run, {g[0].steps} steps).",
                  max(true.values()) <= 1e-3)
    dop = [(k, r) for k in wp for r in wp[k]["runs"] if r.integrator == "DOP853"]
    done = [(k, r) for k, r in dop if r.status == "ok"]
    if dop:
        slower = [k for k, r in done if rk4_at(k) is not None and r.wall > rk4_at(k).wall]
        loose = [(k, r) for k, r in done if r.setting == max(x.setting for _, x in dop)]
        ratios = [wp[k]["case"].t_end / r.steps / wp[k]["case"].limit for k, r in loose]
        judge("At a loose tolerance DOP853's step is held near the explicit stability limit "
              "(mean step / RK4 limit at its loosest rtol: "
              f"{', '.join(f'{x:.2g}' for x in ratios)}), and with 12 stages per step plus "
              "SciPy's overhead it is slower than the compiled RK4 at 0.8 of its limit on "
              f"every case ({len(slower)} of {len(done)} finished runs slower; "
              f"{len(dop) - len(done)} stopped by the time limit).",
              bool(ratios) and all(0.5 <= x <= 3.0 for x in ratios)
              and len(slower) == len(done))
    bdf = {k: [r for r in wp[k]["runs"] if r.integrator == "BDF"] for k in wp}
    radau = {k: [r for r in wp[k]["runs"] if r.integrator == "Radau" and r.status == "ok"]
             for k in wp}
    worse = all(all(b.status != "ok" or not radau[k] or b.wall > min(x.wall for x in radau[k])
                    for b in bdf[k]) for k in wp)
    n_limit = sum(1 for k in wp for b in bdf[k] if b.status != "ok")
    judge("BDF suits this problem badly: the stiff modes are undamped oscillations (eigenvalues "
          "on the imaginary axis), outside the stability region of BDF of orders 3-5, so it "
          "creeps at small steps; every BDF run is slower than the fastest Radau run of its "
          f"case or stopped by the time limit ({n_limit} stopped).", worse)
    if "chaotic" in wp:
        ch = wp["chaotic"]
        r = rk4_at("chaotic")
        if r is not None:
            e5 = r.errors.get("tip at t=5", math.nan)
            horizons = [x.horizon for x in ch["runs"] if x.status == "ok"]
            judge("In the chaotic case pointwise accuracy is lost within a few units of time "
                  f"whatever the step: RK4 at dt = {fmt(r.setting)} is off by {fmt(e5, 2)} at "
                  "t = 5 and parts from the reference at "
                  f"t = {fmt(r.horizon)}; the reference itself is trustworthy only to about "
                  f"t = {fmt(ch['ref_horizon'])}.",
                  e5 > 1e-8 and all(h is not None for h in horizons))
    st = stiff.get("limits", [])
    if st:
        devs = [d for *_, d, _w in st]
        judge("The predicted RK4 limit (timestep.rk4_step_limit from the eigenvalues) is the "
              "real one: every measured limit is within 20 % of it (largest deviation "
              f"{100 * max(abs(d) for d in devs):.2g} %).",
              all(math.isfinite(d) and abs(d) <= 0.2 for d in devs))
    fine = spatial.get("ref_order_raw", {})
    coarse = {k: v[1] for k, v in spatial.get("orders", {}).items() if len(v) > 1}
    if fine and coarse:
        pmin = min(fine.values())
        k0 = 2 ** acc.SPATIAL_ORDER / (2 ** acc.SPATIAL_ORDER - 1)
        factor = k0 / (2 ** pmin / (2 ** pmin - 1)) if pmin > 0 else math.nan
        judge("The spatial order falls from about 4 on coarse meshes (6-12-24: "
              + ", ".join(f"{k} {o:.2g}" for k, o in coarse.items())
              + f") to 1-2.5 on the finest ({spatial['ref_meshes']}: "
              + ", ".join(f"{k} {o:.2g}" for k, o in fine.items())
              + f"); the estimators' SPATIAL_ORDER = {acc.SPATIAL_ORDER:g} then gives at "
              f"least {factor:.2g} of the Richardson estimate with the lowest observed order, "
              "and at most 1.25 times it for order 4: honest in both regimes.",
              all(o >= 3.0 for o in coarse.values())
              and all(1.0 <= o <= 2.5 for o in fine.values()) and factor >= 1 / HONEST)
    fails = [(k, r) for k in wp for r in wp[k]["runs"]
             if _family(r.integrator) == "HHT" and r.status != "ok"]
    if fails:
        largest_ok = {}
        for k in wp:
            oks = [r.setting for r in wp[k]["runs"] if _family(r.integrator) == "HHT"
                   and r.status == "ok"]
            largest_ok[k] = max(oks) if oks else None
        listing = "; ".join(f"{k}: {r.integrator} at dt = {fmt(r.setting)}" for k, r in fails)
        judge("HHT's Newton iteration (at most 12 iterations, from the previous acceleration) "
              "fails at large steps before its accuracy would: " + listing + ". Largest HHT "
              "step that ran: " + ", ".join(f"{k} {fmt(v)}" for k, v in largest_ok.items())
              + ". The message (reduce numerics.dt) names the fix.", True)
    n_ok, n_all = sum(c[0][0] for c in checks), sum(c[0][1] for c in checks)
    unresolved = sum(c[1] for c in checks)
    others = n_all - n_ok
    judge(f"The error estimators are honest wherever the mesh resolves the quantity: {n_ok} of "
          f"the {n_all} estimates given are within a factor {HONEST:g} of the true error"
          + (f"; the other {others} {'is' if others == 1 else 'are'} of quantities whose true "
             "error exceeds 30 % of their value (section 2)." if others else "."),
          others == unresolved)
    # meshes: errors at 12 elements, and the first mesh meeting 1e-4 everywhere
    ser = spatial["series"]
    at12 = {k: v[1][list(v[0]).index(12)] for k, v in ser.items() if 12 in v[0]}
    ns = ser["u_cr"][0]
    need = next((int(n) for i, n in enumerate(ns)
                 if all(v[1][i] <= 1e-4 for v in ser.values())), None)
    lc = wp.get("limit_cycle", {}).get("runs", [])
    fo = wp.get("forced", {}).get("runs", [])
    advice = [
        "**Periodic responses and sweeps** (limit cycles, forced steady states): "
        "`numerics.tolerance` with the adaptive generalized-alpha, which meets it and reports "
        "its own error (tip-X range to 1e-3: "
        f"{_describe(cheapest(lc, 'tip-X range', 1e-3, 'genalpha'), 'genalpha')}; forced "
        f"amplitude to 1e-3: {_describe(cheapest(fo, 'amplitude', 1e-3, 'genalpha'), 'genalpha')}"
        "), or HHT at a fixed step that meets the accuracy wanted, checked by step doubling "
        "(`--error-estimate`). Measured: tip-X range to 1e-3 "
        f"{_describe(cheapest(lc, 'tip-X range', 1e-3, 'HHT'), 'HHT')}, to 1e-6 "
        f"{_describe(cheapest(lc, 'tip-X range', 1e-6, 'HHT'), 'HHT')}; forced amplitude to "
        f"1e-3 {_describe(cheapest(fo, 'amplitude', 1e-3, 'HHT'), 'HHT')}, stroboscopic "
        f"samples to 1e-6 {_describe(cheapest(fo, 'stroboscopic X', 1e-6, 'HHT'), 'HHT')}.",
        "**References and transients where every digit counts**: RK4 at 0.8 of its limit (the "
        "default); it cannot take a larger step, and a smaller one buys nothing a summary shows.",
        "**Chaotic motion**: report statistics (bifurcation samples, spectra), not pointwise "
        "values, beyond the predictability horizon that step doubling gives.",
        "**SciPy's solvers** are for cross-checks (see the judgements above for which).",
        "**Meshes**: at 12 elements (4 per segment) the errors are "
        + ", ".join(f"{k} {fmt(v, 2)}" for k, v in at12.items())
        + f"; all are below 1e-4 from {need if need else 'more than 48'} elements on. "
        "accuracy.static_estimate, modes_estimate and critical_velocity_estimate give the error "
        "of a mesh at the cost of the same computation on twice the elements. On an axially "
        "soft pipe (small Pi0) use `clamped-free-stretch` where the clamp's tangent lies along "
        "X or Y: the paper's clamp converges at first order there (section 1).",
    ]
    rep.add(f"""
## 6. Reading: which integrator, which step, which mesh

Cheapest run meeting each error (from the work-precision tables; errors relative for ranges,
frequencies and amplitudes, absolute for positions):

{table(["case: quantity", "error <=", "cheapest", "setting", "wall (s)", "its error"], rows)}

Judgements, each checked by the driver against this run's numbers (a contradicted one is
marked):

""" + "\n".join(f"- {j}" for j in judgements) + "\n\nAdvice:\n\n"
            + "\n".join(f"- {a}" for a in advice) + "\n")
    return judgements


# =========================================================================== driver


class Report:
    """The page's Markdown, one part per section, in order."""
    def __init__(self) -> None:
        self.parts: list[str] = []

    def add(self, text: str) -> None:
        """Append a part (surrounding blank lines dropped)."""
        self.parts.append(text.strip("\n") + "\n")


def blas_threads_effect() -> tuple[float, float] | None:
    """Wall time of 20 dense 384 x 384 solves with 1 and with 2 OpenBLAS threads (subprocess)."""
    code = ("import numpy as np, scipy.linalg as s, time\n"
            "A = np.random.default_rng(0).random((384, 384)); b = A[0]\n"
            "t = time.perf_counter()\nfor _ in range(20): s.solve(A, b)\n"
            "print(time.perf_counter() - t)\n")
    out = []
    for threads in ("1", "2"):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=threads)
        try:
            p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               env=env, timeout=120)
            out.append(float(p.stdout.strip()))
        except (subprocess.TimeoutExpired, ValueError):
            return None
    return out[0], out[1]


def write_set(docs: Path, rep: Report, figs: Figures) -> None:
    """docs/accuracy.md and docs/accuracy/*.png as one set; older PNGs of the set removed."""
    docs.mkdir(parents=True, exist_ok=True)
    old = sorted(f"accuracy/{p.name}" for p in (docs / "accuracy").glob("*.png")) \
        if (docs / "accuracy").is_dir() else []
    staging = atomic.staging_folder(docs)
    try:
        for name, data in figs.files.items():
            atomic.write_bytes(staging / name, data)
        atomic.write_text(staging / "accuracy.md", "\n".join(rep.parts))
        atomic.commit(docs, staging, [*figs.files, "accuracy.md"], "accuracy.md", stale=old)
    except BaseException:
        atomic.discard(staging)
        raise


def main(argv: Sequence[str] | None = None) -> int:
    """Measure every section, then write accuracy.md and its figures into ``--out``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"), help="folder of accuracy.md")
    ap.add_argument("--quick", action="store_true", help="coarser and shorter (a trial run)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    started = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    rep, figs = Report(), Figures()
    sections = {}

    def section(name, fn, *a):
        t0 = time.perf_counter()
        out = fn(*a)
        sections[name] = time.perf_counter() - t0
        log(f"{name}: {sections[name]:.0f} s")
        return out

    spatial = section("spatial convergence", spatial_section, rep, figs, args.quick)
    spatial["clamps"] = section("clamps", clamp_section, rep, args.quick)
    sp_est = section("spatial estimators", spatial_estimators, spatial, args.quick)
    wp = section("work-precision", work_precision, args.quick)
    tm_est = section("temporal estimators", temporal_estimators, wp, args.quick)
    windows = section("window estimators", window_report.study, args.quick)
    stiff = section("stiff cases", stiff_section, args.quick)
    extreme = section("extreme cases", extreme_section, args.quick)
    blas = blas_threads_effect()
    wall = time.perf_counter() - t_start
    quick = ("**Quick trial run (`--quick`): coarser meshes, shorter runs; not the report.**"
             if args.quick else "")
    took = ", ".join(f"{k} {v:.0f} s" for k, v in sections.items())
    page = Report()
    page.add(f"""<!-- Generated by `make report` (bench/report.py): do not edit by hand. -->
# Accuracy: error against run time

Every number on this page was measured by one run of `make report` started {started}:
{machine()}, Python {platform.python_version()}, NumPy {np.__version__}, SciPy {scipy.__version__},
ancfpipe {__version__}; OPENBLAS_NUM_THREADS = {os.environ.get("OPENBLAS_NUM_THREADS")}
({"given" if _BLAS_GIVEN is not None else "set by the driver"}; section 7).
{quick}
The whole run took **{wall / 60:.1f} minutes** ({took}).
All quantities are dimensionless (lengths / L, time tau of eq. 4). The machine is shared with
other work; wall times are what this run saw.
""")
    page.parts += rep.parts  # 1. spatial convergence
    checks = estimators_text(page, figs, sp_est, tm_est + windows.rows)  # 2.
    page.add(windows.text)  # 2., the windows of issue 16 (G07, G08)
    wp_text(page, figs, wp)  # 3.
    stiff_text(page, figs, stiff)  # 4.
    extreme_text(page, extreme)  # 5.
    reading(page, wp, stiff, spatial, checks)  # 6.
    if blas is not None:
        page.add(f"""
## 7. Notes

- **BLAS threads.** 20 dense solves of 384 unknowns (the 96-element static tangent) took
  {blas[0]:.3f} s with OPENBLAS_NUM_THREADS = 1 and {blas[1]:.3f} s with 2 on this machine in this
  run ({blas[1] / blas[0]:.0f}x): on a shared 2-core machine OpenBLAS's threads compete with the
  other processes. The driver runs with one thread.
""")
    write_set(Path(args.out), page, figs)
    log(f"wrote {Path(args.out) / 'accuracy.md'} and {len(figs.files)} figures "
        f"in {(time.perf_counter() - t_start) / 60:.1f} min")
    return 0


def extreme_text(rep: "Report", rows: list) -> None:
    """Section 5: the table of extreme_section's rows."""
    body = [[lb, "timeout" if c is None else str(c), w.replace("|", "/"), fmt(wl, 3),
             "yes" if n else "no", "yes" if t else "no"] for lb, c, w, wl, n, t in rows]
    rep.add(f"""
## 5. Extreme cases through the command line

Each case is a scene file written by the driver into a temporary folder (the paper's L-pipe, 4 +
4 + 4 elements, beta = 0.5, Pi0 = 1e4, u = 5 unless said), run as `ancfpipe run SCENE --json -q
--error-estimate` (the 96-element case without the flag: its second mesh would take minutes)
in a subprocess with a {EXTREME_TIMEOUT:g} s timeout. Exit 0: a result (digest of the summary,
each number with the error its summary states: "mesh" a second mesh and Richardson, "rel" the
relative temporal error of the tip-X range by step doubling); 1: a failed computation; 2:
refused input; otherwise the last line of stderr.

{table(["case", "exit", "result or message", "wall (s)", "NaN in output", "traceback"], body)}
""")


if __name__ == "__main__":
    sys.exit(main())
