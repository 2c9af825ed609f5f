# SPDX-License-Identifier: MIT
"""Benchmark: generalized-alpha with error control against HHT and RK4 (dynamics.simulate).

    .venv/bin/python bench/bench_integrators.py

The paper's 12-element L-pipe at u = 8 (beta = 0.5, Pi0 = 1e4), tip perturbation (0, 1e-3)
from the equilibrium, t = 0..50, tip recorded over 30..50 (the limit cycle). Each row: steps,
rejected steps, Newton iterations, factorisations, process CPU time (best of 3; robust on a
shared machine) and the true relative error of the tip-X range and the dominant frequency
against RK4 at dt = 2e-4 (its own estimate is printed: below 1e-8). Prints Markdown. Not a test.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ancfpipe import dynamics, statics, stepping, timestep  # noqa: E402
from ancfpipe.defaults import RECORD_SPACING  # noqa: E402
from ancfpipe.geometry import paper_l_pipe  # noqa: E402
from ancfpipe.model import Model, Parameters  # noqa: E402
from ancfpipe.stepping import Options  # noqa: E402
from ancfpipe.supports import Support  # noqa: E402
from bench_kernels import machine  # noqa: E402

T_END, RECORD_FROM = 50.0, 30.0


def best_cpu(fn, repeat: int = 3):
    """(best process CPU time in s, the last result)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


def main() -> int:
    """Run each integrator setting on the u = 8 case and print its row against the RK4 reference."""
    model = Model(paper_l_pipe(4), (Support(0, "clamped"),),
                  Parameters(beta=0.5, Pi0=1e4, u=8.0), flow=True)
    q = statics.continuation(model, [8.0]).q[0][model.free]
    y0 = np.r_[dynamics.tip_perturbation(model, q, (0.0, 1e-3)), np.zeros(model.n_free)]
    window = dict(record_from=RECORD_FROM, every=RECORD_SPACING)
    ref = dynamics.simulate(model, y0, T_END, Options(dt=2e-4, estimate=True, **window))
    Q = ref.quantities

    def true(r):
        return (abs(r.quantities["tip_x_range"] / Q["tip_x_range"] - 1.0),
                abs(r.quantities["frequency"] / Q["frequency"] - 1.0))

    rows = []

    def row(name, fn, note=""):
        cpu, r = best_cpu(fn)
        e_range, e_freq = true(r)
        est = r.error.get("max") if r.error else None
        work = r.work or {"steps": r.steps, "rejected": r.rejected, "newton": r.newton,
                          "factorisations": r.factorisations}
        rows.append((name, work["steps"], work["rejected"], work["newton"], work["factorisations"],
                     cpu, e_range, e_freq, est, note))
        return r

    r = row("genalpha, tolerance 1e-3 (with its error estimate)",
            lambda: dynamics.simulate(model, y0, T_END, Options(
                method="genalpha", tolerance=1e-3, estimate=True, record_from=RECORD_FROM)),
            "two runs: the estimate's and the reported")
    atol = r.local_tolerance
    row("genalpha, the reported run alone (same local tolerance)",
        lambda: _single(model, y0, atol), f"atol = {atol:.3g}")
    row("genalpha, the reported run alone, full Newton",
        lambda: _single(model, y0, atol, newton="full"), "tangent every iteration")
    row("HHT, default step (timestep.choose_step), modified Newton",
        lambda: dynamics.simulate(model, y0, T_END, Options(method="hht", **window)),
        "alpha = -0.05, as the analyses run it")
    row("HHT, default step, full Newton (the former FirstOrder.hht)",
        lambda: dynamics.simulate(model, y0, T_END, Options(method="hht", newton="full",
                                                            **window)),
        "alpha = -0.05, full Newton to 1e-10")
    row("RK4, default step (0.8 of the stability limit)",
        lambda: dynamics.simulate(model, y0, T_END, Options(**window)), "the paper's scheme")
    print(f"# ancfpipe integrators benchmark\n\nmachine: {machine()}\n")
    print(f"12-element L-pipe, u = 8, t = 0..{T_END:g}, record {RECORD_FROM:g}..{T_END:g}; "
          f"reference RK4 dt = 2e-4: tip-X range {Q['tip_x_range']:.6f}, omega "
          f"{Q['frequency']:.5f} (its estimate {ref.error['max']:.1e})\n")
    print("| run | steps | rejected | Newton its | factorisations | CPU s | range err | "
          "freq err | estimate | note |\n|---|---|---|---|---|---|---|---|---|---|")
    for name, st, rej, it, fa, cpu, er, ef, est, note in rows:
        e = f"{est:.1e}" if est is not None else "-"
        print(f"| {name} | {st} | {rej} | {it} | {fa} | {cpu:.3f} | {er:.1e} | {ef:.1e} | "
              f"{e} | {note} |")
    return 0


def _single(model, y0, atol, newton="modified"):
    """One adaptive run at a given local tolerance, without the estimate's second run."""
    options = Options(method="genalpha", record_from=RECORD_FROM, every=RECORD_SPACING,
                      newton=newton)
    step = timestep.choose_step(model, y0[:model.n_free], integrator="genalpha")
    return stepping.check(stepping.run(model.first_order(), model, y0, 0.0, T_END, options,
                                       step, atol=atol))


if __name__ == "__main__":
    sys.exit(main())
