# SPDX-License-Identifier: MIT
"""Benchmark: one reduced sweep on 1 and 2 local workers, process pool and Dask LocalCluster.

    .venv/bin/python bench/bench_workers.py [--values N] [--repeat R]

The sweep: the Fig. 8(c) scene (the paper's L-pipe, 12 elements, u = 5, d0 = 0.05, HHT) over
N values of omega from 20 (step 0.5), each with a transient of 10 and 10 strobe samples (the
shipped scene: 200 values, a transient of 50, 40 samples). Each configuration runs the whole
sweep into a fresh checkpoint folder through sweeps.run_sweep, as the bifurcation analysis
does (same task, same cost-balanced chunks, one per worker):

* serial: in this process (run_sweep without an executor on one core), the reference T1;
* pool 1, pool 2: a ProcessPoolExecutor (pool.process_pool) of 1 and 2 workers;
* dask 1, dask 2: a LocalCluster of 1 and 2 single-threaded worker processes
  (cluster.executor("local:N"), started before the clock starts; its start-up is printed
  apart).

Printed (Markdown): wall time (best of R), whether the samples equal those of the first
configuration with as many chunks (bit for bit), parallel efficiency T1 / (n T_n), and the overhead
per chunk, (T_n - T1 / n) / chunks per worker (= 1 here): what shipping a chunk, starting
its worker's model and gathering its points costs beyond the work itself. Then the CPU time
of every process per sweep (this one and its reaped workers, the cluster's start included:
what the executor adds in work, which the load hardly moves). Then the round trip
of an empty task (the executor's own cost, mean of 40), and the serial run's CPU time per
point (process time). Last, the CPU time per point at the paper's resolution (every 10th
value of the shipped Fig. 8(c) sweep, serial) and from it what a (u, omega) atlas of
100 x 200 points costs on 2, 64 and 1024 cores (docs/scaling.md). Wall times on a
shared 2-core machine move with its load, which is printed too: compare the rows of one run,
not runs; at a load above the cores the efficiencies measure the machine's share, not the
code. Not a test.
"""

from __future__ import annotations

import argparse
import functools
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from ancfpipe import cluster, scenes
from ancfpipe import pool as pools
from ancfpipe.analyses import bifurcation as bif
from ancfpipe.analyses.common import equilibrium, scene_u
from ancfpipe.analyses.sweep_point import PointSpec, classified_point, sweep_cost
from ancfpipe.scene import load_scene
from ancfpipe.sweeps import run_sweep, sweep_key


def sweep(values: int | None, name: str = "fig8c_u5_d005") -> tuple:
    """(values, task, cost, key) of the shipped scene's sweep, reduced to ``values`` values
    of omega from 20 with a transient of 10 and 10 samples (None: the sweep as shipped)."""
    from dataclasses import replace

    scene = load_scene(scenes.path(name))
    a = scene.analyses["bifurcation"]
    if values is not None:
        a = replace(a, start=20.0, stop=20.0 + 0.5 * (values - 1), t_transient=10.0,
                    samples=10)
    model = scene.model()
    u0 = scene_u(scene, model)
    q_eq = equilibrium(scene, model, u0, None)[model.free]
    model = model.at(u=u0, omega=scene.excitation.omega)
    perturb = bif._sweep_perturbation(scene, model)
    key = sweep_key(a.parameter, bif._sweep_settings(scene, model, a, perturb))
    spec = PointSpec(token=key, pipe=model.pipe, supports=tuple(model.supports),
                     params=model.params, flow=model.flow, base=model.base,
                     gauss_points=model.gauss_points, analysis=a, numerics=scene.numerics,
                     perturb=perturb, q_eq=q_eq)
    vals = a.values()
    return vals, functools.partial(classified_point, spec), sweep_cost(a, vals), key


def timed(values, task, cost, key, executor, n_chunks) -> tuple[float, list, float]:
    """Wall time of the whole sweep into a fresh folder, its samples, and this process's
    CPU time (the whole work when the sweep runs here, serial)."""
    folder = Path(tempfile.mkdtemp(prefix="bench-workers-"))
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        result = run_sweep(values, task, checkpoint_dir=folder, executor=executor,
                           n_chunks=n_chunks, key=key, cost=cost, with_info=True)
        return time.perf_counter() - t0, result.samples, time.process_time() - c0
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _nothing() -> int:
    return 0


def round_trip(executor, count: int = 40) -> float:
    """Mean seconds of submitting an empty task and getting its result, one at a time."""
    executor.submit(_nothing).result()  # warm
    t0 = time.perf_counter()
    for _ in range(count):
        executor.submit(_nothing).result()
    return (time.perf_counter() - t0) / count


def main() -> None:
    """Run the configurations and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--values", type=int, default=16, help="values of omega (default 16)")
    parser.add_argument("--repeat", type=int, default=2, help="runs per configuration, best")
    parser.add_argument("--atlas-every", type=int, default=10,
                        help="the paper-resolution CPU time from every Nth Fig. 8(c) value "
                             "(0: skip)")
    args = parser.parse_args()
    values, task, cost, key = sweep(args.values)
    rows, trips, reference = [], {}, {}
    load0 = os.getloadavg()[0]

    def measure(name: str, executor, n: int) -> None:
        best = min((timed(values, task, cost, key, executor, n) for _ in range(args.repeat)),
                   key=lambda r: r[0])
        first = reference.setdefault(n, best[1])  # the same chunks: the same bits
        same = all(np.array_equal(a, b) for a, b in zip(best[1], first))
        rows.append((name, n, best[0], same, best[2]))

    cpu_all = {}  # configuration -> CPU seconds of every process per sweep (workers reaped)

    def cpu_now() -> float:
        t = os.times()
        return t.user + t.system + t.children_user + t.children_system

    measure("serial (in process)", None, 1)
    cpu_all["serial (in process)"] = rows[0][4]
    for n in (1, 2):
        c0 = cpu_now()
        with pools.process_pool(n) as ex:
            measure(f"process pool, {n} worker{'s' * (n > 1)}", ex, n)
            trips[f"process pool, {n}"] = round_trip(ex)
        cpu_all[rows[-1][0]] = (cpu_now() - c0) / args.repeat
    startup = {}
    try:
        cluster.installed()
        dask = True
    except Exception as err:  # noqa: BLE001 - reported, not fatal
        print(f"Dask rows skipped: {err}")
        dask = False
    if dask:
        for n in (1, 2):
            t0 = time.perf_counter()
            c0 = cpu_now()
            with cluster.executor(f"local:{n}") as ex:
                startup[n] = time.perf_counter() - t0
                measure(f"Dask LocalCluster, {n} worker{'s' * (n > 1)}", ex, n)
                trips[f"Dask LocalCluster, {n}"] = round_trip(ex)
            cpu_all[rows[-1][0]] = (cpu_now() - c0) / args.repeat
    t1 = rows[0][2]
    print(f"\nReduced Fig. 8(c) sweep: {values.size} values of omega "
          f"({values[0]:g} .. {values[-1]:g}), transient 10, 10 samples, 12 elements, HHT; "
          f"best of {args.repeat}; {os.cpu_count()} cores, load average "
          f"{load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end\n")
    print("| configuration | workers | wall time (s) | s per point | parallel efficiency "
          "| overhead per chunk (s) | samples = first run of n chunks |")
    print("|---|---|---|---|---|---|---|")
    for name, n, t, same, _ in rows:
        eff = t1 / (n * t)
        over = t - t1 / n
        print(f"| {name} | {n} | {t:.2f} | {t / values.size:.3f} | {eff:.2f} | "
              f"{over:+.2f} | {'yes' if same else 'NO'} |")
    print("\n| configuration | CPU s per sweep, all processes | CPU efficiency (serial / it) |")
    print("|---|---|---|")
    for name, c in cpu_all.items():
        print(f"| {name} | {c:.2f} | {cpu_all['serial (in process)'] / c:.2f} |")
    print("\n| executor | empty-task round trip (ms) |\n|---|---|")
    for name, t in trips.items():
        print(f"| {name} | {1e3 * t:.2f} |")
    cpu = rows[0][4] / values.size
    print(f"\nSerial CPU time per point (process time, little moved by the load): {cpu:.3f} s; "
          f"wall time per point serial: {t1 / values.size:.3f} s")
    for n, t in startup.items():
        print(f"\nLocalCluster of {n} worker{'s' * (n > 1)} started in {t:.2f} s")
    if args.atlas_every:
        atlas(args.atlas_every, rows, trips)


def atlas(every: int, rows: list, trips: dict) -> None:
    """The CPU time per point at the paper's resolution (every ``every``-th value of the
    shipped Fig. 8(c) sweep, serial, process time: its mean over omega 0.5 .. 100 is the
    mean over an atlas row), and from it a (u, omega) atlas of 100 x 200 points on 2, 64
    and 1024 cores: N c / (P E) + o, E the 2-worker efficiency measured above (pool and
    Dask), o the per-chunk overhead measured above (one chunk per worker)."""
    values, task, cost, key = sweep(None)
    values, cost = values[::every], cost[::every]
    t_wall, _, t_cpu = timed(values, task, cost, key, None, 1)
    c = t_cpu / values.size
    print(f"\nThe paper's resolution (Fig. 8(c) as shipped: transient 50, 40 strobe samples, "
          f"HHT, 12 elements), every {every}th of its 200 values of omega, serial: "
          f"{c:.3f} s of CPU per point ({t_wall / values.size:.3f} s wall)\n")
    found = {name: (n, t) for name, n, t, _, _ in rows}
    t1 = rows[0][2]
    points = 100 * 200
    print("| executor | E (2 workers) | o per chunk (s) | 2 cores | 64 cores | 1024 cores |")
    print("|---|---|---|---|---|---|")
    for label, name in (("process pool", "process pool, 2 workers"),
                        ("Dask", "Dask LocalCluster, 2 workers")):
        if name not in found:
            continue
        n, t = found[name]
        eff = min(t1 / (n * t), 1.0)
        over = max(t - t1 / n, 0.0)
        cells = [duration(points * c / (p * eff) + over) for p in (2, 64, 1024)]
        print(f"| {label} | {eff:.2f} | {over:.2f} | " + " | ".join(cells) + " |")


def duration(seconds: float) -> str:
    """Seconds as s, min or h."""
    if seconds >= 7200:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 60:.1f} min" if seconds >= 120 else f"{seconds:.0f} s"


if __name__ == "__main__":
    main()
