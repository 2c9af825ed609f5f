# SPDX-License-Identifier: MIT
"""Check of issue 18 item 3: the classified Fig. 8(c) sweep without the exponent.

    .venv/bin/python bench/lattice_fig8c.py [-o out/lattice_fig8c]

Runs runtime/scenes/fig8c_u5_d005.toml as shipped (HHT, tau = 50 dropped, 40 strobe
samples, no Lyapunov exponent; checkpointed under the folder, so a rerun reuses the points)
and prints, value by value, the class the record alone gives (period-n by recurrence,
quasi-periodic by the lattice test of runtime/classify.py, else unresolved) with its
evidence, against the classes with the exponent at every value that docs/dynamics.md
("The classified Fig. 8(c) sweep") reports (EXPONENT_CLASSES). For the values left
unresolved it also gives the best lattice fit with the chance criterion off, for the forcing
frequency as f1 and for omega / 2 (the period-2 orbit's frequency) as f1. About 14 min on the
project's loaded 2 cores; not a test.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import ancfpipe
import numpy as np
from ancfpipe import classify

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


def best_fit(samples: np.ndarray, omega: float, f1: float) -> dict | None:
    """classify.lattice of the sample sequence's lines with f1, the chance criterion off."""
    lines = classify.spectral_lines(samples, 2 * math.pi / omega, count=classify.LATTICE_LINES)
    kept, classify.LATTICE_CHANCE = classify.LATTICE_CHANCE, math.inf
    try:
        return classify.lattice(lines, f1, omega / samples.size, 8)
    finally:
        classify.LATTICE_CHANCE = kept


def main() -> None:
    """Run (or reuse) the sweep and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="out/lattice_fig8c")
    out = Path(parser.parse_args().output)
    res = ancfpipe.load(SCENE).run(out).bifurcation
    s = res.summary
    same, changed = 0, []
    for value, c, samples in zip(s["values"], s["classes"], res.samples):
        ref = with_exponent(value)
        same += c["class"] == ref
        if c["class"] != ref:
            changed.append((value, ref, c, samples))
    print(f"{len(s['values'])} values; the class with the exponent: {same}; counts "
          f"{s['class_counts']}")
    print("omega | with exponent | record alone | lines (rad/time) | lattice evidence | best fit "
          "f1 = omega | best fit f1 = omega / 2")
    for value, ref, c, samples in changed:
        with np.load(Path(s["checkpoints"]) / f"point_{s['values'].index(value):06d}.npz") as d:
            info = json.loads(str(d["info"]))
        lattice = (info.get("spectrum") or {}).get("lattice")
        fits = []
        for f1 in (value, value / 2):
            fit = best_fit(np.asarray(samples), value, f1)
            fits.append("none" if fit is None else
                        f"f2 {fit['bases'][1]:.3f}, order {fit['order']}, residual "
                        f"{fit['residual']:.2f}, chance {fit['chance']:.2g}")
        print(f"{value:g} | {ref} | {c['class']} | {c.get('lines')} | {lattice} | "
              f"{fits[0]} | {fits[1]}")


if __name__ == "__main__":
    main()
