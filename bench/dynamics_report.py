# SPDX-License-Identifier: MIT
"""Report: the steady motions of the paper's L-pipe classified with their evidence.

    .venv/bin/python bench/dynamics_report.py [-o docs/dynamics.md] [--json out.json]
        [--reuse out.json] [--sweep-dir out/dynamics_report]

The 12-element L-pipe (beta 0.5, Pi0 1e4) forced along X from its static state at rest:
u = 5, d0 = 0.05 at omega = 17.5, 35, 70.5, 76.5 and u = 8, d0 = 0.01 at omega = 41.5;
then the unforced u = 8 limit cycle by shooting, with its Floquet multipliers, and the
limit-cycle branch continued from the Hopf point to u = 8. Each forced
case: tau = 50 dropped (whole forcing periods), 50 recorded, the largest exponent over 30
more (runtime/classify.py steady_motion). Then the forced period-1 branch continued in
omega (u = 5, d0 = 0.05, omega 24..36: where it loses stability, located) and the
classified Fig. 8(c) sweep (runtime/scenes/fig8c_u5_d005.toml with the exponent at every
value; checkpointed under --sweep-dir, so an interrupted run resumes) compared with the
paper's reading of section 4.2, with its coloured diagram docs/dynamics_fig8c.png. The
first part takes a few minutes, the branch about 8, the sweep about 15 on two cores; not a
test (the tests check the same machinery on coarse models). ``--reuse`` takes the parts a
previous ``--json`` holds instead of recomputing them.
"""

from __future__ import annotations

import argparse
import json
import time
from itertools import groupby
from pathlib import Path

import ancfpipe
import numpy as np
from ancfpipe import eigen
from ancfpipe.classify import steady_motion
from ancfpipe.continuation import forced_branch, hopf_fit, limit_cycle_branch
from ancfpipe.dynamics import simulate, tip_perturbation
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.shooting import orbit_tip, shoot
from ancfpipe.statics import continuation
from ancfpipe.stepping import Options
from ancfpipe.supports import Support

CASES = [  # (u, d0, omega, the paper's reading, what the model is expected to give)
    (5.0, 0.05, 17.5, "period-1", "period-1"),
    (5.0, 0.05, 35.0, "period-1 (corrected reading, Sec. 4.2)", "period-2"),
    (5.0, 0.05, 70.5, "chaotic", "chaotic"),
    (5.0, 0.05, 76.5, "period-2", "period-2"),
    (8.0, 0.01, 41.5, "quasi-periodic", "quasi-periodic"),
]


def l_pipe(u: float, d0: float = 0.0, omega: float = 10.0) -> Model:
    """The 12-element paper L-pipe (beta 0.5, Pi0 1e4), clamped, with flow; base motion if d0."""
    return Model(paper_l_pipe(4), (Support(0, "clamped"),),
                 Parameters(u=u, beta=0.5, Pi0=1e4, d0=d0, omega=omega), flow=True,
                 base=d0 != 0.0)


def forced_cases() -> list[dict]:
    """Each of CASES from its static state at rest, classified (steady_motion) with its CPU time."""
    rows = []
    for u, d0, omega, paper, expected in CASES:
        m = l_pipe(u, d0, omega)
        q = continuation(m, [u]).q[0][m.free]
        t = time.process_time()
        verdict, _ = steady_motion(m, np.r_[q, np.zeros(m.n_free)], 50.0, 50.0, 30.0)
        verdict.update(u=u, d0=d0, omega=omega, paper=paper, expected=expected,
                       cpu_s=time.process_time() - t)
        rows.append(verdict)
        print(f"u = {u}, d0 = {d0}, omega = {omega}: {verdict['class']} "
              f"({verdict['reason']}) {verdict['cpu_s']:.0f} s", flush=True)
    return rows


def limit_cycle() -> dict:
    """The unforced u = 8 limit cycle: its period and tip-X range from a run, then shot
    (shooting.shoot) from the run's end, with its Floquet multipliers."""
    m = l_pipe(8.0)
    q = continuation(m, [8.0]).q[0][m.free]
    y0 = np.r_[tip_perturbation(m, q, (0.0, 0.001)), np.zeros(m.n_free)]
    run = simulate(m, y0, 60.0, Options(record_from=40.0))
    x = run.tip[:, 0] - m.tip(m.q0)[0]
    xm = x - 0.5 * (x.min() + x.max())
    i = np.flatnonzero((xm[:-1] < 0) & (xm[1:] >= 0))
    tc = run.t[i] - xm[i] / (xm[i + 1] - xm[i]) * (run.t[i + 1] - run.t[i])
    T_run = float(np.diff(tc).mean())
    orbit = shoot(m, run.y, t0=run.t_final, period=T_run)
    _, tip = orbit_tip(m, orbit)
    xo = tip[:, 0] - m.tip(m.q0)[0]
    return {"period_run": T_run, "period_shooting": orbit.period,
            "range_run": [float(x.min()), float(x.max())],
            "range_shooting": [float(xo.min()), float(xo.max())],
            "iterations": orbit.iterations, "residual": orbit.residual,
            "floquet": orbit.floquet,
            "multipliers": [abs(z) for z in orbit.multipliers[:6]]}


def branch() -> dict:
    """The limit-cycle branch continued from the Hopf point to u = 8, with its Hopf fit."""
    m = l_pipe(0.0)
    st = eigen.stability(m, u_max=8.0, tol=1e-6)
    b = limit_cycle_branch(m, st.u_cr, st.omega_cr, u_stop=8.0)
    out = b.to_dict()
    out["fit"] = hopf_fit(b)
    at8 = [p for p in b.points if abs(p.u - 8.0) < 1e-9]
    if at8:
        out["at_u8"] = {"period": at8[0].period, "amplitude": at8[0].amplitude}
    return out


FIG8C = Path(__file__).resolve().parents[1] / "runtime" / "scenes" / "fig8c_u5_d005.toml"
#: Section 4.2 on Fig. 8(c): the first reading, then the corrected one (omega ranges).
PAPER_FIRST = [(0.0, 27.5, "period-1"), (28.0, 64.0, "period-n"), (64.5, 74.5, "chaotic"),
               (75.0, 77.0, "period-n"), (77.5, 100.0, "period-1")]
PAPER_CORRECTED = [(0.0, 64.0, "period-1"), (64.5, 74.5, "chaotic"), (75.0, 77.0, "period-n"),
                   (77.5, 100.0, "period-1")]
LYAPUNOV_TIME = 20.0  # averaging time of the exponent at every sweep value


def paper_class(omega: float, reading=PAPER_CORRECTED) -> str:
    """The paper's class at omega in one reading of section 4.2 ("-" outside its ranges)."""
    return next((c for a, b, c in reading if a <= omega <= b), "-")


def agrees(model: str, paper: str) -> bool:
    """period-n of the paper is any period-k, k >= 2."""
    if paper == "period-n":
        return model.startswith("period-") and model != "period-1"
    return model == paper


def forced_omega_branch() -> dict:
    """The forced period-1 branch in omega (u = 5, d0 = 0.05) from 24 to 36, with its CPU time."""
    m = l_pipe(5.0, 0.05, 24.0)
    q = continuation(m, [5.0]).q[0][m.free]
    t = time.process_time()
    b = forced_branch(m, q, 24.0, 36.0, 0.5, progress=print)
    out = b.to_dict()
    out["cpu_s"] = time.process_time() - t
    return out


def fig8c_sweep(folder: Path) -> dict:
    """The Fig. 8(c) scene with the largest exponent at every value and Poincare sections,
    run into ``folder`` (checkpointed there): its classes, samples and wall time."""
    text = FIG8C.read_text().replace(
        "[analysis.bifurcation]\n",
        f"[analysis.bifurcation]\nlyapunov = true\nlyapunov_time = {LYAPUNOV_TIME}\n"
        "poincare_at = [17.5, 35.0, 70.5, 76.5]\n")
    folder.mkdir(parents=True, exist_ok=True)
    scene_path = folder / "fig8c_classified.toml"
    scene_path.write_text(text)
    t = time.time()
    res = ancfpipe.load(scene_path).run(folder / "out").bifurcation
    s = res.summary
    return {"classes": s["classes"], "class_counts": s["class_counts"],
            "values": s["values"], "samples": s["samples"], "wall_s": time.time() - t,
            "png": str(folder / "out" / "bifurcation.png")}


def convergence(png: Path) -> dict:
    """The running largest exponent at u = 5, d0 = 0.05, omega = 17.5 (period-1) and 70.5
    (chaotic): tau = 50 dropped, then 30 averaged (as the table's), drawn with the 95 %
    interval (plots_dynamics.exponent_convergence)."""
    from ancfpipe import plots_dynamics
    from ancfpipe.lyapunov import lyapunov

    runs, labels, out = [], [], {}
    for omega in (17.5, 70.5):
        m = l_pipe(5.0, 0.05, omega)
        q = continuation(m, [5.0]).q[0][m.free]
        T = 2 * np.pi / omega
        r = simulate(m, np.r_[q, np.zeros(m.n_free)], np.ceil(50.0 / T) * T,
                     Options(record_from=np.ceil(50.0 / T) * T, period=T))
        est, _, _ = lyapunov(m, r.y, 30.0, t0=r.t_final)
        runs.append((est.times, est.running[:, 0], est.largest, float(est.half_width[0])))
        labels.append(f"omega = {omega:g}")
        out[str(omega)] = {"value": est.largest, "half_width": float(est.half_width[0]),
                           "final_running": float(est.running[-1, 0])}
    plots_dynamics.exponent_convergence(png, runs, labels,
                                        title="u = 5, d0 = 0.05: largest exponent")
    return out


def sweep_markdown(sw: dict) -> list[str]:
    """The sweep's section: runs of one class against both readings of the paper."""
    cls = sw["classes"]
    runs = []
    for name, grp in groupby(cls, key=lambda c: c["class"]):
        grp = list(grp)
        runs.append((grp[0]["value"], grp[-1]["value"], name, len(grp)))
    out = ["## The classified Fig. 8(c) sweep (u = 5, d0 = 0.05, omega 0.5 .. 100 step 0.5)",
           "", "runtime/scenes/fig8c_u5_d005.toml (HHT, tau = 50 dropped, 40 strobe samples) "
           f"with the largest exponent at every value (RK4 with the exact tangent over "
           f"{LYAPUNOV_TIME:g} from the final state, 95 % batch-means interval); classes by "
           "runtime/classify.py (classify_samples). Wall time "
           f"{sw['wall_s']:.0f} s. Counts: "
           + ", ".join(f"{k} {v}" for k, v in sw["class_counts"].items()) + ".", "",
           "![classified Fig. 8(c)](dynamics_fig8c.png)", "",
           "| omega range (model) | model class | values | paper, first reading | "
           "paper, corrected reading |", "|---|---|---|---|---|"]
    for a, b, name, n in runs:
        first = sorted({paper_class(c["value"], PAPER_FIRST) for c in cls
                        if a <= c["value"] <= b})
        corr = sorted({paper_class(c["value"]) for c in cls if a <= c["value"] <= b})
        out.append(f"| {a:g} .. {b:g} | {name} | {n} | {', '.join(first)} | "
                   f"{', '.join(corr)} |")
    qp = [c for c in cls if c["class"] == "quasi-periodic"]
    if qp:
        out += ["", "Quasi-periodic here means: no recurrence up to period 8, incommensurate "
                "lines and an exponent zero within its interval; over "
                f"{LYAPUNOV_TIME:g} time units the intervals are wide (half-widths "
                f"{min(c['half_width'] for c in qp):.2f} .. "
                f"{max(c['half_width'] for c in qp):.2f}), so these values are not shown to be "
                "non-chaotic: a longer lyapunov_time decides (the first table's omega = 70.5 "
                "is over 30)."]
    bad = [c for c in cls if not agrees(c["class"], paper_class(c["value"]))]
    out += ["", f"Disagreements with the corrected reading (period-1 0..64, chaotic "
            f"64.5..74.5, period-n 75..77, period-1 77.5..100): {len(bad)} of {len(cls)} "
            "values; each with its evidence (Poincare clusters and spread relative to the "
            "motion, the sample sequence's leading lines, the exponent):", ""]
    for c in bad:
        ev = [f"clusters {c['clusters']}" if c["clusters"] else "no recurrence up to 8"]
        if c.get("spread") is not None:
            ev.append(f"spread {c['spread']:.1e}")
        if c.get("lines"):
            ev.append("lines " + ", ".join(f"{f:.3g}" for f in c["lines"][:3])
                      + (" (commensurate)" if c.get("commensurate") else " (incommensurate)"))
        if c.get("exponent") is not None:
            ev.append(f"exponent {c['exponent']:.3f} +- {c['half_width']:.3f}")
        out.append(f"- omega = {c['value']:g}: model {c['class']}, paper "
                   f"{paper_class(c['value'])}; " + "; ".join(ev))
    return out + [""]


def branch_markdown(fb: dict) -> list[str]:
    """The forced branch's section: its bifurcations and its stable and unstable stretches."""
    pts = fb["points"]
    out = ["## The forced period-1 branch in omega (u = 5, d0 = 0.05; continuation.forced_branch)",
           "", f"Pseudo-arclength on the RK4 period map ({fb['steps_per_period']} steps per "
           "period, fixed), from the orbit shot at omega = 24 to 36; the monodromy from the "
           f"variational equations; {len(pts)} points, {fb['cpu_s']:.0f} s CPU; "
           f"{fb['stop_reason']}.", "",
           "| bifurcation | omega | tip-X amplitude | crossing multiplier | test value | located |",
           "|---|---|---|---|---|---|"]
    for b in fb["bifurcations"]:
        mu = b.get("multiplier", [float("nan")] * 2)
        out.append(f"| {b['kind']} | {b['value']:.6f} | {b['amplitude']:.5f} | "
                   f"{mu[0]:.6f} {mu[1]:+.6f}i | {b.get('test', float('nan')):.1e} | "
                   f"{b['located']} |")
    if not fb["bifurcations"]:
        out.append("| none | | | | | |")
    runs = [(list(g), k) for k, g in groupby(pts, key=lambda p: p["stable"])]
    out += ["", "Along the branch (arclength order): " + ", ".join(
        f"{'stable' if k else 'unstable'} omega {g[0]['value']:.4f} .. {g[-1]['value']:.4f}"
        for g, k in runs) + ". The paper's first reading of Fig. 8(c) ends period-1 at "
        "27.5 < omega < 28 and its corrected one at 64.", ""]
    return out


def markdown(rows: list[dict], lc: dict, br: dict | None = None, fb: dict | None = None,
             sw: dict | None = None, cv: dict | None = None) -> str:
    """docs/dynamics.md: the forced cases' table, the limit cycle, its branch and the parts
    given (forced branch, Fig. 8(c) sweep, exponent convergence)."""
    out = ["<!-- SPDX-License-Identifier: MIT -->",
           "# Steady motions of the paper's L-pipe, classified (bench/dynamics_report.py)", "",
           "12 elements, beta 0.5, Pi0 1e4, base motion along X from the static state at rest; "
           "RK4 at 0.8 of its stability limit, the step dividing the forcing period; tau = 50 "
           "dropped, 50 recorded (tip X minus the reference tip's), the largest Lyapunov "
           "exponent over 30 more (Benettin, exact tangent, 95 % batch-means interval). "
           "Classes and evidence as in runtime/classify.py.", "",
           "| u | d0 | omega | class | Poincare points (tip X) | spread | lines (rad/time) "
           "| commensurate | largest exponent | paper |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = r["poincare"]
        pts = ", ".join(f"{v[0]:.4f}" for v in p["points"]) if p["points"] else "-"
        spread = f"{p['spread']:.1e}" if p["spread"] is not None else "-"
        lines = ", ".join(f"{f:.2f}" for f, _ in r["spectrum"]["lines"][:3])
        ly = r["lyapunov"]
        out.append(f"| {r['u']:g} | {r['d0']:g} | {r['omega']:g} | {r['class']} | {pts} | "
                   f"{spread} | {lines} | {r['spectrum']['commensurate']} | "
                   f"{ly['exponents'][0]:.3f} +- {ly['half_width'][0]:.3f} | {r['paper']} |")
    out += ["", "Disagreements with the paper's reading: "
            + ("; ".join(f"omega = {r['omega']:g} (u = {r['u']:g}): the model gives "
                         f"{r['class']} ({r['reason']}), the paper reads {r['paper']}"
                         for r in rows if not r["paper"].startswith(r["class"]))
               or "none") + ".",
            "", "## The unforced u = 8 limit cycle by shooting", "",
            f"- period: shooting {lc['period_shooting']:.8f}, long RK4 run (zero crossings, "
            f"tau = 40..60) {lc['period_run']:.8f}",
            f"- tip X range: shooting {lc['range_shooting'][0]:.5f} .. "
            f"{lc['range_shooting'][1]:.5f}, long run {lc['range_run'][0]:.5f} .. "
            f"{lc['range_run'][1]:.5f}",
            f"- Newton iterations {lc['iterations']}, relative residual {lc['residual']:.1e}",
            f"- trivial multiplier 1 to {lc['floquet']['trivial_error']:.1e}; largest other "
            f"|mu| = {lc['floquet']['max_modulus']:.4f} (stable)",
            f"- |mu| of the first six: {', '.join(f'{v:.4g}' for v in lc['multipliers'])}", ""]
    if br is not None:
        f = br["fit"]
        out += ["## The limit-cycle branch from the Hopf point (runtime/continuation.py)", "",
                f"Eigen analysis: u_cr = {br['u_cr']:.7f}, omega_cr = {br['omega_cr']:.6f}, "
                f"2 pi / omega_cr = {br['period_cr']:.7f}. Extrapolated from the first small "
                f"cycles (u = u0 + a A^2, T = T0 + b A^2): u0 = {f['u0']:.7f}, "
                f"T0 = {f['T0']:.7f}; A^2 / (u - u_cr) = "
                f"{', '.join(f'{r:.4g}' for r in f['A2_over_du'])} (constant: sqrt growth); "
                f"{f['criticality']} ({f['evidence']}).", "",
                "| u | period | tip-X amplitude | stable | max non-trivial abs(mu) |",
                "|---|---|---|---|---|"]
        out += [f"| {p['u']:.6f} | {p['period']:.7f} | {p['amplitude']:.5f} | {p['stable']} | "
                f"{p['max_modulus']:.5f} |" for p in br["points"]]
        out += ["", "Bifurcations on the branch: " + (", ".join(
            f"{b['kind']} near u = {b['u']:.4f}" for b in br["bifurcations"]) or "none") + "."]
        if "at_u8" in br:
            out += [f"At u = 8 on the branch: period {br['at_u8']['period']:.6f}, amplitude "
                    f"{br['at_u8']['amplitude']:.5f} (shooting at u = 8: "
                    f"{lc['period_shooting']:.6f}, "
                    f"{0.5 * (lc['range_shooting'][1] - lc['range_shooting'][0]):.5f})."]
        out.append("")
    if fb is not None:
        out += branch_markdown(fb)
    if sw is not None:
        out += sweep_markdown(sw)
    if cv is not None:
        out += ["## Convergence of the largest exponent", "",
                "![running largest exponent](dynamics_lyapunov.png)", "",
                "u = 5, d0 = 0.05, tau = 50 dropped, 30 averaged (the first tenth dropped), "
                "95 % batch-means band: " + "; ".join(
                    f"omega = {k}: {v['value']:.3f} +- {v['half_width']:.3f}"
                    for k, v in cv.items()) + ".", ""]
    return "\n".join(out)


def main() -> None:
    """Compute (or take from --reuse) every part and write the page and its pictures."""
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", "--output", default="docs/dynamics.md")
    ap.add_argument("--json", default=None)
    ap.add_argument("--reuse", default=None, help="a previous --json: its parts are kept")
    ap.add_argument("--sweep-dir", default="out/dynamics_report")
    args = ap.parse_args()
    old = json.loads(Path(args.reuse).read_text()) if args.reuse else {}
    parts = {"forced": forced_cases, "limit_cycle": limit_cycle, "branch": branch,
             "forced_branch": forced_omega_branch,
             "fig8c": lambda: fig8c_sweep(Path(args.sweep_dir)),
             "convergence": lambda: convergence(Path(args.output).parent
                                                / "dynamics_lyapunov.png")}
    got = {}
    for name, make in parts.items():
        got[name] = old[name] if name in old else make()
        if args.json:  # after every part: an interrupted run keeps what it has
            Path(args.json).write_text(json.dumps(got, indent=1, default=float))
    if "png" in got["fig8c"] and Path(got["fig8c"]["png"]).exists():
        import shutil

        shutil.copyfile(got["fig8c"]["png"], Path(args.output).parent / "dynamics_fig8c.png")
    Path(args.output).write_text(markdown(got["forced"], got["limit_cycle"], got["branch"],
                                          got["forced_branch"], got["fig8c"],
                                          got["convergence"]))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
