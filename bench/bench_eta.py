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
(sweep_cost, the chunks' cuts). At the end the real remaining time of each logged moment
is known; printed (Markdown) at 10, 20, 30, 50 and 80 % of the points: the ETAs and their
ratio to the real remaining time. The issue's target: within 30 % after 20 % of the points.
A shared machine's load moves the wall-clock rate (no ETA foresees another user's job), so
the bar is also replayed on a CPU-time clock: each point's process time, measured in its
worker, the chunks run side by side (``replay``). Also the budget model's estimate of the
whole sweep against its wall time. Not a test: wall times.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from ancfpipe import budget, progress, scenes
from ancfpipe import pool as pools
from ancfpipe.analyses.sweep_point import step_cost, worker_model
from ancfpipe.scene import load_scene
from ancfpipe.sweeps import _blocks, run_sweep
from bench_workers import sweep


class CpuTimed:
    """The sweep's task, its info noting the worker's CPU time of the point (process time:
    what the point costs, whatever else the machine runs)."""

    def __init__(self, task):
        self.task = task

    def __call__(self, value, warm):
        """The task's point, with info["cpu_seconds"]."""
        c0 = time.process_time()
        samples, state, info = self.task(value, warm)
        return samples, state, {**info, "cpu_seconds": time.process_time() - c0}


def replay(cpu: np.ndarray, weights: np.ndarray, cost: np.ndarray, workers: int) -> list:
    """The bar fed on a CPU-time clock: each chunk (sweeps' cuts by ``cost``) on its own
    worker, its points finishing at their measured CPU times one after another. Rows
    (points done, real remaining, the bar's ETA) at 10 .. 80 % of the points."""
    chunks = [list(map(int, b)) for b in _blocks(cpu.size, workers, cost) if b.size]
    finish = {}
    for chunk in chunks:
        t = 0.0
        for i in chunk:
            t += cpu[i]
            finish[i] = t
    end = max(finish.values())
    clock = [0.0]
    real_clock = progress.time.monotonic
    progress.time.monotonic = lambda: clock[0]
    try:
        bar = progress.Bar("replay", cpu.size, weights)
        bar.start(chunks=chunks, workers=workers)
        rows, order = [], sorted(finish, key=finish.get)
        for k, i in enumerate(order, start=1):
            clock[0] = finish[i]
            bar.update(order[:k])
            rows.append((k, end - finish[i], bar.eta()))
    finally:
        progress.time.monotonic = real_clock
    return rows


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
        result = run_sweep(values, CpuTimed(task), checkpoint_dir=folder, key=key, cost=cost,
                           with_info=True,
                           eta_cost=steps,  # as analyses.bifurcation gives it with a bar
                           progress=lambda done, total: None)  # the bar polls the disk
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
    cpu = np.array([i["cpu_seconds"] for i in result.info])
    workers = pools.workers()
    print(f"\nThe same on a CPU-time clock (each point's measured process time in its worker, "
          f"{cpu.sum():.1f} s in all, {cpu.min():.2f} .. {cpu.max():.2f} s per point; the "
          f"{workers} chunks each on a worker of its own; no other load): the bar's ETA "
          "with the time-step weights, and with the simulated-time weights\n")
    print("| points done | real remaining (CPU s) | ETA, time steps (s) | ratio "
          "| ETA, simulated time (s) | ratio |")
    print("|---|---|---|---|---|---|")
    a, b = replay(cpu, steps, cost, workers), replay(cpu, cost, cost, workers)
    for share in (0.1, 0.2, 0.3, 0.5, 0.8):
        k = next(j for j, r in enumerate(a) if r[0] >= share * n)
        (done, real, eta), (_, _, eta_b) = a[k], b[k]
        print(f"| {done}/{n} | {real:.1f} | {eta:.1f} | {eta / real:.2f} | {eta_b:.1f} | "
              f"{eta_b / real:.2f} |")


if __name__ == "__main__":
    main()
