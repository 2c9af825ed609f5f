# SPDX-License-Identifier: MIT
"""Benchmark: the generated C kernels against a NumPy lambdify of the same SymPy expressions.

Run from the repository root with the project's environment:

    .venv/bin/python bench/bench_kernels.py [--quick]

Prints Markdown: per-element times of residual, jac_q, potential_force and potential_tangent
through ``_core.element_kernel`` (Python call included) and through ``_core.Assembly`` on a
12-element L-like mesh (per element), the same quantities through ``sympy.lambdify`` (numpy,
cse=True) of the ``lagrange.kernels`` expressions evaluated on the 5 Gauss points at once,
the speed-ups, the operation counts of generated/MANIFEST.json, the derivation time and the
compile time of the largest generated file. Not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np
from ancfpipe import _core

REPO = Path(__file__).resolve().parents[1]
GENERATED = REPO / "generated"
_GIVEN = {"u": 6.3, "beta": 0.5, "Pi0": 1.0e4, "d0": 0.02, "omega": 17.5, "ex": 0.6, "ey": 0.8}
# bound by the generated names (any further parameter at its generated default)
P = np.array([_GIVEN.get(name, default) for name, default, _ in _core.parameters()])
T_EVAL = 0.37
R_BEND = 2 / (3 * np.pi)  # arc of length 1/3: 4 elements per quarter circle, l = 1/12
KERNELS = ("residual", "jac_q", "potential_force", "potential_tangent")
VARIANTS = ("straight_flow_none", "curved_flow_none")


def gauss5() -> tuple[np.ndarray, np.ndarray]:
    """The 5-point Gauss-Legendre rule on [0, 1]: (points, weights summing to 1)."""
    x, w = np.polynomial.legendre.leggauss(5)
    return np.ascontiguousarray((x + 1) / 2), np.ascontiguousarray(w / 2)


# --- the L-like mesh: 4 straight, 4 arc (quarter circle), 4 straight elements of l = 1/12 ----

def l_mesh(n_side: int = 4):
    """(variants, refs (n_el, 9), dofs (n_el, 8), n, nodes (n_el + 1, 4)) of the L-like pipe."""
    l = 1 / (3 * n_side)
    nodes = [np.array([a * l, 0.0, 1.0, 0.0]) for a in range(n_side + 1)]  # along +X
    centre = np.array([1 / 3, R_BEND])
    for a in range(1, n_side + 1):  # bend to the left by pi/2, radius R_BEND
        th = a * (np.pi / 2) / n_side
        nodes.append(np.r_[centre + R_BEND * np.array([np.sin(th), -np.cos(th)]),
                           np.cos(th), np.sin(th)])
    corner = nodes[-1][:2]
    nodes += [np.r_[corner + np.array([0.0, a * l]), 0.0, 1.0] for a in range(1, n_side + 1)]
    nodes = np.array(nodes)
    n_el = len(nodes) - 1
    variants = ["straight_flow_none"] * n_side + ["curved_flow_none"] * n_side
    variants += ["straight_flow_none"] * n_side
    refs = np.ascontiguousarray([np.r_[nodes[e], nodes[e + 1], l] for e in range(n_el)])
    dofs = np.ascontiguousarray([np.arange(4 * e, 4 * e + 8) for e in range(n_el)],
                                dtype=np.intp)
    return variants, refs, dofs, 4 * (n_el + 1), nodes


# --- the lambdify path ---------------------------------------------------------------------

def lambdified(variant_name: str, names=KERNELS):
    """{kernel: evaluate(q, qd, qdd, ref, p, t, x, w) -> 8 or (8, 8)} via sympy.lambdify."""
    import sympy as sp
    from ancfpipe.derive import kinematics as kin
    from ancfpipe.derive import lagrange, shape
    from ancfpipe.derive.params import PARAMS

    # lagrange.point_to_coordinates + shapes_to_polynomials as one simultaneous xreplace
    # (identical expressions, tests/derive/test_lambdify.py; subs takes ~35 s per tangent)
    shapes = {s: f for s, f in zip(kin.N, shape.hermite())}
    shapes |= {s: f for s, f in zip(kin.dN, shape.hermite_dx(1))}
    shapes |= {s: f for s, f in zip(kin.ddN, shape.hermite_dx(2))}
    points = dict(lagrange.POINT_DEFINITIONS + lagrange.REFERENCE_DEFINITIONS)
    subs = {s: e.xreplace(shapes) for s, e in points.items()} | shapes
    variant = next(v for v in lagrange.VARIANTS if v.name == variant_name)
    args = [kin.q, kin.qd, kin.qdd, kin.q0, shape.l, [prm.symbol for prm in PARAMS], kin.t,
            shape.xi]
    out = {}
    for k in lagrange.kernels(variant):
        if k.name not in names:
            continue
        interior = list(k.interior.xreplace(subs))
        bound = list((k.end + k.start).xreplace(subs))
        dep = [i for i, e in enumerate(interior) if shape.xi in e.free_symbols]
        const = [i for i, e in enumerate(interior) if e != 0 and shape.xi not in e.free_symbols]
        bnd = [i for i, e in enumerate(bound) if e != 0]
        # one flat list: lambdify(cse=True) silently skips the CSE for nested lists
        f = sp.lambdify(args, [interior[i] for i in dep] + [interior[i] for i in const]
                        + [bound[i] for i in bnd], "numpy", cse=True)
        out[k.name] = _evaluator(f, k.size, np.array(dep, dtype=int),
                                 np.array(const, dtype=int), np.array(bnd, dtype=int))
    return out


def _evaluator(f, size, dep, const, bnd):
    shape8 = (8, 8) if size == 64 else (8,)
    nd, nc = dep.size, const.size

    def evaluate(q, qd, qdd, ref, p, t, x, w):
        l = ref[8]
        vals = f(q, qd, qdd, ref[:8], l, p, t, x)
        r = np.zeros(size)
        if dep.size:
            r[dep] = np.array(vals[:nd]) @ (w * l)
        if const.size:
            r[const] = np.array(vals[nd:nd + nc]) * (w.sum() * l)
        if bnd.size:
            r[bnd] += np.array(vals[nd + nc:])
        return r.reshape(shape8)

    return evaluate


# --- timing helpers ------------------------------------------------------------------------

def best_us(fn, repeat: int = 5) -> float:
    """Best CPU time of one call, in microseconds (timeit, autoranged number of loops).

    Process CPU time, not wall time: on a machine shared with other jobs wall time measures
    the load as much as the code."""
    timer = timeit.Timer(fn, timer=time.process_time)
    number, _ = timer.autorange()
    return min(timer.repeat(repeat=repeat, number=number)) / number * 1e6


def states(ref: np.ndarray, rng: np.random.Generator):
    """Random (q, qd, qdd) of one element: q near its reference ``ref`` (q0, l)."""
    scale = np.tile([ref[8], ref[8], 1.0, 1.0], 2)
    return (ref[:8] + 1e-3 * scale * rng.standard_normal(8), rng.standard_normal(8),
            rng.standard_normal(8))


def machine() -> str:
    """The processor, CPU count and operating system, for the report's header."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = f"{cpu} ({line.split(':', 1)[1].strip()})"
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}"


def main(argv=None) -> int:
    """Time the kernels both ways (``--quick``: fewer repeats, no derivation) and print them."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, skip the derivation")
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else 7
    import sympy

    x, w = gauss5()
    rng = np.random.default_rng(20211115)
    variants, refs, dofs, n, nodes = l_mesh()
    one = {"straight_flow_none": refs[1], "curved_flow_none": refs[5]}  # a typical element
    ys = {v: states(one[v], rng) for v in VARIANTS}

    print("# ancfpipe kernel benchmark\n")
    print(f"- machine: {machine()}")
    print(f"- python {platform.python_version()}, numpy {np.__version__}, "
          f"sympy {sympy.__version__}, gcc: {_gcc_version()}")
    print(f"- 5-point Gauss rule; times are the best of {repeat} timeit repeats of process CPU "
          "time, per element, "
          "in microseconds\n")

    # (a) C: element_kernel and Assembly
    c_elem = {}
    for v in VARIANTS:
        q, qd, qdd = ys[v]
        for k in KERNELS:
            c_elem[v, k] = best_us(lambda v=v, k=k, q=q, qd=qd, qdd=qdd: _core.element_kernel(
                v, k, q, qd, qdd, one[v], P, T_EVAL, x, w), repeat)
    asm = _core.Assembly(variants, refs, dofs, n, P.copy(), x, w)
    qg = nodes.ravel() + 1e-3 * rng.standard_normal(n) * np.tile([1 / 12, 1 / 12, 1, 1], n // 4)
    n_el = len(variants)
    c_asm = {"potential_force": best_us(lambda: asm.vector("potential_force", qg), repeat) / n_el,
             "potential_tangent": best_us(lambda: asm.matrix("potential_tangent", qg), repeat)
             / n_el}

    # (b) the lambdify path, checked against the C before timing
    t0 = time.process_time()
    lam = {v: lambdified(v) for v in VARIANTS}
    t_lambdify = time.process_time() - t0
    py = {}
    for v in VARIANTS:
        q, qd, qdd = ys[v]
        for k in KERNELS:
            fn = lam[v][k]
            ref_c = _core.element_kernel(v, k, q, qd, qdd, one[v], P, T_EVAL, x, w)
            got = fn(q, qd, qdd, one[v], P, T_EVAL, x, w)
            err = np.abs(got - ref_c).max() / np.abs(ref_c).max()
            assert err < 1e-11, (v, k, err)
            py[v, k] = best_us(lambda fn=fn, q=q, qd=qd, qdd=qdd, r=one[v]: fn(
                q, qd, qdd, r, P, T_EVAL, x, w), repeat)
    share = {v: variants.count(v) / n_el for v in VARIANTS}
    py_mesh = {k: sum(share[v] * py[v, k] for v in VARIANTS) for k in c_asm}

    print("## Per-element times (µs)\n")
    print("| kernel | variant | C `element_kernel` | C `Assembly` / 12 | NumPy lambdify "
          "| lambdify / C element | lambdify / C assembly |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for k in KERNELS:
        for v in VARIANTS:
            print(f"| {k} | {v} | {c_elem[v, k]:.2f} | — | {py[v, k]:.1f} "
                  f"| {py[v, k] / c_elem[v, k]:.0f}× | — |")
        if k in c_asm:
            print(f"| {k} | L-mesh (8 straight + 4 arc) | — | {c_asm[k]:.2f} | {py_mesh[k]:.1f} "
                  f"| — | {py_mesh[k] / c_asm[k]:.0f}× |")
    print(f"\nLambdify set-up (lagrange.kernels + substitution + lambdify, cse=True, "
          f"{len(VARIANTS)} variants x {len(KERNELS)} kernels): {t_lambdify:.1f} s. "
          "Assembly times include allocating the dense n x n output "
          f"(n = {n}).\n")

    # operation counts
    man = json.loads((GENERATED / "MANIFEST.json").read_text(encoding="utf-8"))
    counts = man["operation_counts"]
    names = list(counts)
    print("## Operation counts (sympy count_ops, before CSE → after CSE; MANIFEST.json)\n")
    print("| kernel | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for k in _core.KERNELS:
        cells = [f"{counts[v][k]['ops_before']} → {counts[v][k]['ops_after']}"
                 if k in counts[v] else "—" for v in names]
        print(f"| {k} | " + " | ".join(cells) + " |")

    # derivation and compile times
    print("\n## Build times\n")
    if args.quick:
        print("- derivation: skipped (--quick)")
    else:
        from ancfpipe.derive import __main__ as derive_main

        t0 = time.process_time()
        files = derive_main.render()
        dt = time.process_time() - t0
        same = all((GENERATED / name).read_text(encoding="utf-8") == text
                   for name, text in files.items())
        print(f"- derivation (`derive.__main__.render()`, {len(files)} files, in process): "
              f"{dt:.1f} s; identical to generated/: {same}")
    largest = max(GENERATED.glob("*.c"), key=lambda p: p.stat().st_size)
    ct = _compile_time(largest)
    print(f"- compile `gcc -std=c99 -O2 -c {largest.name}` ({largest.stat().st_size} bytes): "
          + (f"{ct:.2f} s (best of 3)" if ct is not None else "gcc not found"))
    return 0


def _gcc_version() -> str:
    gcc = shutil.which("gcc")
    if gcc is None:
        return "not found"
    return subprocess.run([gcc, "-dumpfullversion"], capture_output=True, text=True).stdout.strip()


def _compile_time(path: Path) -> float | None:
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    best = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([gcc, "-std=c99", "-O2", f"-I{GENERATED}", "-c", "-o",
                            str(Path(tmp) / "x.o"), str(path)], check=True)
            best = min(best, time.perf_counter() - t0)
    return best


if __name__ == "__main__":
    sys.exit(main())
