# SPDX-License-Identifier: MIT
"""Benchmark: a whole ``ancfpipe run --json --no-plots`` process, and where its time goes.

    .venv/bin/python bench/bench_end_to_end.py

The case of issue 8 item 6: the paper's L-pipe (12 elements) at u = 8, t_end = 50, recorded
30..50 (the flutter limit cycle), ``numerics.integrator = "genalpha"`` with
``numerics.tolerance = 1e-3`` (the target: at most 0.35 s). Prints the best of 3 whole
processes (wall time), the same with plots, ``import ancfpipe.cli`` alone, and an
in-process breakdown (wall time, best of 3 per stage): imports, scene and model, statics,
step choice, integration, classification; it checks that no SciPy module was imported (the
run's linear algebra is compiled). Prints Markdown. Not a test.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "runtime" / "scenes" / "l_pipe.toml"
RESPONSE = """[numerics]
integrator = "genalpha"
tolerance = 1e-3

[analysis.response]
t_end = 50.0
record_from = 30.0
perturb_tip = [0.0, 0.001]
"""
#: Run in a fresh interpreter: wall time of each stage of the run (seconds).
STAGES = """
import sys, time
t = [time.perf_counter()]
import ancfpipe.cli
t.append(time.perf_counter())
from ancfpipe import timestep
from ancfpipe import analyses as an, dynamics
from ancfpipe.scene import load_scene
scene = load_scene(sys.argv[1])
model = scene.model()
an.preflight(scene, model)
t.append(time.perf_counter())
a = scene.analyses["response"]
q = an.common.equilibrium(scene, model, a.u, None)
t.append(time.perf_counter())
model = model.at(u=a.u)
y0 = dynamics.start_state(model, q[model.free], a.perturb_tip)
step = timestep.step_for(scene.numerics, model, q[model.free], None)
t.append(time.perf_counter())
r = dynamics.simulate_with(scene.numerics, model, y0, a.t_end, step, record_from=a.record_from)
t.append(time.perf_counter())
from ancfpipe.classify import classify_response
classify_response(model, r.t, r.tip[:, 0], r.y, r.t_final)
t.append(time.perf_counter())
assert not any(m == "scipy" or m.startswith("scipy.") for m in sys.modules), "scipy imported"
print(" ".join(f"{b - a:.4f}" for a, b in zip(t, t[1:])))
"""
STAGE_NAMES = ("import ancfpipe.cli", "scene, model, preflight", "statics to u = 8",
               "step choice (eigen analysis)",
               "integration 0..50 (genalpha, tolerance 1e-3, both runs)",
               "classification of the response (analyses.response)")


def scene_text() -> str:
    """The L-pipe scene with only the u = 8 response, generalized-alpha at tolerance 1e-3."""
    head = SCENE.read_text(encoding="utf-8").split("[analysis.")[0]
    return head + RESPONSE


def best_wall(command: list[str], repeat: int = 3) -> float:
    """Best wall time of ``repeat`` runs of ``command`` (s); each must exit 0."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, timeout=600)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    """Time the whole processes, then the stages in process, and print the Markdown tables."""
    python = sys.executable
    cli = [python, "-m", "ancfpipe"]
    with tempfile.TemporaryDirectory(prefix="ancfpipe-bench-") as tmp:
        scene = Path(tmp) / "u8_genalpha.toml"
        scene.write_text(scene_text(), encoding="utf-8")
        out = os.fspath(Path(tmp) / "out")
        run = [*cli, "run", os.fspath(scene), "--json", "-q", "-o", out]
        no_plots = best_wall(run + ["--no-plots"])
        plots = best_wall(run)
        imports = best_wall([python, "-c", "import ancfpipe.cli"])
        floor = best_wall([python, "-c", "import numpy"])
        runs = [[float(x) for x in subprocess.run(
            [python, "-c", STAGES, os.fspath(scene)], check=True, capture_output=True,
            text=True, timeout=600).stdout.split()] for _ in range(3)]
        stages = [min(column) for column in zip(*runs)]
    print(f"## End to end: L-pipe u = 8, t_end = 50 (generalized-alpha, tolerance 1e-3), "
          f"load {os.getloadavg()[0]:.1f}\n")
    print("| run | wall time |\n|---|---|")
    print(f"| `ancfpipe run --json --no-plots` (whole process, best of 3) | {no_plots:.2f} s |")
    print(f"| `ancfpipe run --json` with plots (whole process, best of 3) | {plots:.2f} s |")
    print(f"| `python -c \"import ancfpipe.cli\"` (best of 3) | {imports:.2f} s |")
    print(f"| `python -c \"import numpy\"` (best of 3: the floor of any NumPy program) | "
          f"{floor:.2f} s |")
    print("\n| stage (in-process run, best of 3 per stage) | wall time |\n|---|---|")
    for name, seconds in zip(STAGE_NAMES, stages):
        print(f"| {name} | {seconds * 1e3:.0f} ms |")
    print(f"| all but the integration | {(sum(stages) - stages[-2]) * 1e3:.0f} ms |")


if __name__ == "__main__":
    main()
