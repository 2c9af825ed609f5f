# SPDX-License-Identifier: MIT
"""Benchmark: is the progress bar's ETA honest? Measured on a shipped sweep.

    .venv/bin/python bench/bench_eta.py [--scene fig8c_u5_d005]

Runs the shipped scene's bifurcation sweep as shipped (Fig. 8(c): 200 values of omega,
0.5 .. 100, a transient of 50 and 40 strobe samples each, 12 elements, HHT) through
sweeps.run_sweep on the process pool (all cores, cost-balanced chunks), as ``ancfpipe run``
does, into a fresh checkpoint folder. Every update of its progress.Bar is logged: the time,
the points done, the bar's ETA (chunk by chunk, each point weighted by its time steps,
sweep_point.step_cost) and, for comparison, the plain-rate ETA (elapsed x points left /
points done) and one weighted by the simulated time over all points as one pool
(sweep_cost, the chunks' cuts). At the end the real remaining time of each logged moment is known;
printed (Markdown) at 10, 20, 30, 50 and 80 % of the points: both ETAs and their ratio to
the real remaining time. The issue's target: within 30 % after 20 % of the points. Also the
budget model's estimate of the whole sweep against its wall time. Not a test: wall times.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from ancfpipe import budget, progress, scenes
from ancfpipe.analyses.sweep_point import step_cost, worker_model
from ancfpipe.scene import load_scene
from ancfpipe.sweeps import run_sweep
from bench_workers import sweep


def main() -> None:
    """Run the sweep, log the bar, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="fig8c_u5_d005", help="a shipped scene's name")
    args = parser.parse_args()
    values, task, cost, key = sweep(None, args.scene)
    spec = task.args[0]
    steps = step_cost(worker_model(spec), spec.analysis, spec.numerics, spec.q_eq, values)
    estimate = budget.estimate(load_scene(scenes.path(args.scene)), ["bifurcation"])
    log: list[tuple[float, int, float | None, float | None]] = []
    update = progress.Bar.update

    def logged(self, finished) -> None:
        update(self, finished)
        fresh = len(self.done) - len(self.known)
        plain = (self.elapsed() * (self.total - len(self.done)) / fresh) if fresh else None
        w = cost[sorted(self.done)].sum() / cost.sum()  # the simulated time, one pool
        simulated = self.elapsed() * (1 - w) / w if fresh else None
        log.append((time.monotonic(), len(self.done), self.eta(), plain, simulated))

    progress.Bar.update = logged
    folder = Path(tempfile.mkdtemp(prefix="bench-eta-"))
    load0 = os.getloadavg()[0]
    try:
        t0 = time.monotonic()
        run_sweep(values, task, checkpoint_dir=folder, key=key, cost=cost, with_info=True,
                  eta_cost=steps,  # as analyses.bifurcation gives it when a bar is drawn
                  progress=lambda done, total: None)  # followed: the bar polls the disk
        t_end = time.monotonic()
    finally:
        progress.Bar.update = update
        shutil.rmtree(folder, ignore_errors=True)
    n = values.size
    print(f"\n{args.scene}: {n} values of omega ({values[0]:g} .. {values[-1]:g}), "
          f"{t_end - t0:.1f} s wall time on {os.cpu_count()} cores (load average "
          f"{load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end); the budget "
          f"model's estimate of the bifurcation: {estimate.costs[-1].seconds:.1f} s\n")
    print("| points done | elapsed (s) | real remaining (s) | the bar's ETA (s) | ratio "
          "| plain rate (s) | ratio | simulated time, one pool (s) | ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    for share in (0.1, 0.2, 0.3, 0.5, 0.8):
        t, done, *etas = next(r for r in log if r[1] >= share * n)
        real = t_end - t
        cells = " | ".join("- | -" if x is None else f"{x:.1f} | {x / real:.2f}" for x in etas)
        print(f"| {done}/{n} ({100 * done / n:.0f} %) | {t - t0:.1f} | {real:.1f} | {cells} |")


if __name__ == "__main__":
    main()
