# SPDX-License-Identifier: MIT
"""Check of issue 18 item 3: the classified Fig. 8(c) sweep without the exponent.

    .venv/bin/python bench/lattice_fig8c.py [-o DIR] [--samples N] [--start W --stop W]

Runs runtime/scenes/fig8c_u5_d005.toml (HHT, tau = 50 dropped, no Lyapunov exponent;
checkpointed under the folder, so a rerun reuses the points) with its 40 strobe samples or
``--samples N``, over its omega range or ``--start``..``--stop``, and prints, value by value,
the class the record alone gives (period-n by recurrence, quasi-periodic by the lattice test
of runtime/classify.py, f1 = omega / q, else unresolved) with its evidence, against the
classes with the exponent that docs/dynamics.md ("The classified Fig. 8(c) sweep") reports
(EXPONENT_CLASSES). The whole shipped sweep: about 14 min on the project's loaded 2 cores;
``--samples 200 --start 60 --stop 78`` about 2 min. Not a test.
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path

import ancfpipe

SCENE = Path(__file__).resolve().parents[1] / "runtime" / "scenes" / "fig8c_u5_d005.toml"
#: docs/dynamics.md, "The classified Fig. 8(c) sweep": omega ranges (inclusive) and their
#: class with the exponent over 20 at every value (bench/dynamics_report.py).
EXPONENT_CLASSES = ((0.5, 27.5, "period-1"), (28.0, 64.0, "period-2"),
                    (64.5, 65.0, "quasi-periodic"), (65.5, 72.0, "chaotic"),
                    (72.5, 75.5, "quasi-periodic"), (76.0, 77.0, "period-2"),
                    (77.5, 100.0, "period-1"))


def with_exponent(omega: float) -> str:
    """The class docs/dynamics.md gives ``omega`` with the exponent."""
    return next(c for lo, hi, c in EXPONENT_CLASSES if lo - 1e-9 <= omega <= hi + 1e-9)


def scene_text(samples: int | None, start: float | None, stop: float | None) -> str:
    """The shipped scene, with its samples and omega range replaced where given."""
    head, section = SCENE.read_text(encoding="utf-8").split("[analysis.bifurcation]")
    for key, value in (("samples", samples), ("start", start), ("stop", stop)):
        if value is not None:  # in the sweep's table ([geometry] has a start too)
            section = re.sub(rf"^{key} = .*$", f"{key} = {value!r}", section, count=1,
                             flags=re.M)
    return head + "[analysis.bifurcation]" + section


def main() -> None:
    """Run (or reuse) the sweep and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="out/lattice_fig8c")
    parser.add_argument("--samples", type=int, help="strobe samples per value (scene: 40)")
    parser.add_argument("--start", type=float, help="first omega (scene: 0.5)")
    parser.add_argument("--stop", type=float, help="last omega (scene: 100)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fig8c.toml"
        path.write_text(scene_text(args.samples, args.start, args.stop), encoding="utf-8")
        res = ancfpipe.load(path).run(Path(args.output)).bifurcation
    s = res.summary
    same, counts = 0, {}
    print("omega | with exponent | record alone | evidence")
    for value, c in zip(s["values"], s["classes"]):
        ref = with_exponent(value)
        same += c["class"] == ref
        counts[(ref, c["class"])] = counts.get((ref, c["class"]), 0) + 1
        if c["class"] != ref or c["class"] == "quasi-periodic":
            lat = c.get("lattice")  # the brief of a sweep class (analyses.bifurcation)
            brief = lat if not isinstance(lat, dict) else (
                f"bases {lat['bases'][0]:.4g} (omega / {lat.get('subharmonic', 1)}), "
                f"{lat['bases'][1]:.4g}; order {lat['order']}; chance {lat['chance']:.2g}")
            print(f"{value:g} | {ref} | {c['class']} | {brief}")
    print(f"{len(s['values'])} values, {s['samples'][0].__len__()} samples each; the class "
          f"with the exponent at {same}; (with exponent, record alone): count = "
          + ", ".join(f"({a}, {b}): {n}" for (a, b), n in sorted(counts.items())))


if __name__ == "__main__":
    main()
