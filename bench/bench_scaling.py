# SPDX-License-Identifier: MIT
"""Benchmark: the cost of each building block against the number of elements (issue 8 item 7).

    .venv/bin/python bench/bench_scaling.py [--elements 12 24 48 96]

The paper's L-pipe (beta = 0.5, Pi0 = 1e4) at u = 8 with 12, 24, 48 and 96 elements (equal
thirds). Per mesh: one right-hand side (compiled, and the NumPy lambdify baseline of
bench_runtime.numpy_rhs in the same process), one RK4 step (compiled loop per step, and four
baseline right-hand sides), one implicit step (generalized-alpha, fixed step, rho_inf = 0.9,
modified Newton; per step of a 200-step run), one static continuation step (u = 7.75 -> 8 from
the equilibrium, Newton with the path-tangent predictor), one eigen analysis about the u = 8
equilibrium (the lowest 6 modes, eigen.spectrum(count=6), and every eigenvalue, the dense
solve: its "baseline"), and the u = 8 limit-cycle run at tolerance 1e-3 (dynamics.simulate,
t = 0..50, recorded 30..50, both runs of its error estimate). Times are process CPU time
(best of several; robust on a shared machine), the runs once; one BLAS thread, as the
command line runs. The last row fits
cost ~ n_el^p over the meshes (least squares in log-log) for each column. Prints Markdown.
Not a test.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as ancfpipe/__init__.py, before NumPy

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ancfpipe import dynamics, eigen, statics, timestep  # noqa: E402
from ancfpipe.geometry import paper_l_pipe  # noqa: E402
from ancfpipe.model import Model, Parameters  # noqa: E402
from ancfpipe.stepping import Options  # noqa: E402
from ancfpipe.supports import Support  # noqa: E402
from bench_kernels import best_us, machine  # noqa: E402
from bench_runtime import numpy_rhs, numpy_rk4_step  # noqa: E402

U = 8.0


def once(fn) -> float:
    """CPU seconds of one call."""
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def measure(n_el: int) -> dict:
    """Every cost of the table for one mesh (microseconds, the limit-cycle run in seconds)."""
    model = Model(paper_l_pipe(n_el // 3), (Support(0, "clamped"),),
                  Parameters(beta=0.5, Pi0=1e4), flow=True)
    path = statics.continuation(model, [U - 0.25, U])
    q_prev, q = path.q[0][model.free], path.q[1][model.free]
    model = model.at(u=U)
    y = np.r_[dynamics.tip_perturbation(model, q, (0.0, 1e-3)), np.zeros(model.n_free)]
    fo = model.first_order()
    base = numpy_rhs(model)
    out = {"n_free": model.n_free}
    out["rhs"] = best_us(lambda: fo(0.0, y))
    out["rhs_np"] = best_us(lambda: base(y), repeat=3)
    rk = timestep.choose_step(model, q)
    steps = max(200, 40000 // n_el)
    rk4 = Options(step=rk, every=100 * rk.dt, watch=(0,))
    out["rk4"] = min(once(lambda: dynamics.simulate(model, y, steps * rk.dt, rk4))
                     for _ in range(3)) / steps * 1e6

    out["rk4_np"] = best_us(lambda: numpy_rk4_step(base, y, rk.dt), repeat=3)
    step = timestep.choose_step(model, q, integrator="genalpha")
    n_imp = 200
    implicit_options = Options(method="genalpha", rho_inf=0.9, step=step, every=0.0,
                               watch=(0, model.n_free))

    def implicit() -> None:  # a failed run is not a fast step: simulate raises
        dynamics.simulate(model, y, n_imp * step.dt, implicit_options)

    out["implicit"] = min(once(implicit) for _ in range(3)) / n_imp * 1e6

    def continuation_step():
        statics.continuation(model, [U], u_start=U - 0.25, q_start=q_prev,
                             start_converged=True)

    out["static"] = best_us(continuation_step, repeat=3)
    model = model.at(u=U)
    out["eig_low"] = best_us(lambda: eigen.spectrum(model, q, count=6), repeat=3)
    out["eig_full"] = best_us(lambda: eigen.spectrum(model, q), repeat=3 if n_el < 96 else 1)
    low = eigen.spectrum(model, q, count=6).w[:6]
    full = eigen.spectrum(model, q).w[:6]
    out["eig_agree"] = float(np.max(np.abs(low - full) / np.abs(full)))
    y0 = np.r_[dynamics.tip_perturbation(model, q, (0.0, 1e-3)), np.zeros(model.n_free)]
    res = {}

    def cycle():
        res["r"] = dynamics.simulate(model, y0, 50.0, Options(
            method="genalpha", tolerance=1e-3, record_from=30.0, estimate=True))

    out["cycle"] = once(cycle)
    out["cycle_err"] = res["r"].error.get("max", math.nan)
    out["cycle_steps"] = res["r"].steps
    return out


COLUMNS = (("rhs", "rhs_np", "right-hand side, us"), ("rk4", "rk4_np", "RK4 step, us"),
           ("implicit", None, "implicit step, us"), ("static", None, "continuation step, us"),
           ("eig_low", "eig_full", "eigen, lowest 6 modes, us"),
           ("eig_full", None, "eigen, all (dense), us"),
           ("cycle", None, "u = 8 cycle at tol 1e-3, s"))


def growth(n: list[int], values: list[float]) -> float:
    """Exponent p of the least-squares fit values ~ n^p (log-log)."""
    return float(np.polyfit(np.log(n), np.log(values), 1)[0])


def main() -> int:
    """Measure every mesh of ``--elements`` and print the table with the fitted exponents."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, nargs="+", default=[12, 24, 48, 96])
    args = ap.parse_args()
    load = os.getloadavg()[0]
    rows = {n: measure(n) for n in args.elements}
    print(f"## Cost against the number of elements (L-pipe, u = {U:g})\n")
    print(f"machine: {machine()}; load average at the start {load:.1f}, at the end "
          f"{os.getloadavg()[0]:.1f}\n")
    print("Each cell: compiled cost (ratio baseline / compiled, where the baseline exists: "
          "NumPy lambdify for the right-hand side and the RK4 step, the dense solve for the "
          "lowest modes).\n")
    print("| elements (free coords) | " + " | ".join(c[2] for c in COLUMNS) + " |")
    print("|---" * (len(COLUMNS) + 1) + "|")
    for n, r in rows.items():
        cells = []
        for key, ref, _ in COLUMNS:
            v = r[key]
            text = f"{v:.3g}"
            if ref is not None:
                text += f" ({r[ref] / v:.0f}x)" if r[ref] / v >= 10 else f" ({r[ref] / v:.1f}x)"
            cells.append(text)
        print(f"| {n} ({r['n_free']}) | " + " | ".join(cells) + " |")
    ns = list(rows)
    if len(ns) >= 2:
        fits = [f"{growth(ns, [rows[n][key] for n in ns]):.2f}" for key, _, _ in COLUMNS]
        print("| growth exponent p (cost ~ n^p) | " + " | ".join(fits) + " |")
        base = [f"{growth(ns, [rows[n][ref] for n in ns]):.2f}" if ref else "-"
                for _, ref, _ in COLUMNS]
        print("| baseline's exponent | " + " | ".join(base) + " |")
    print("\n| elements | lowest vs dense (max relative difference of the 6 lowest w) | "
          "cycle: steps of the reported run, estimated error |\n|---|---|---|")
    for n, r in rows.items():
        print(f"| {n} | {r['eig_agree']:.1e} | {r['cycle_steps']}, {r['cycle_err']:.1e} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
