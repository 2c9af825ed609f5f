# SPDX-License-Identifier: MIT
"""Lower the point kernels (derive/points.py) to C: generated/ap_points.c, one function per
distinct kernel (CSE, the element printer), the kernel tables and the two point variants."""

from __future__ import annotations

import re

import sympy as sp

from . import emit_c, points
from . import kinematics as kin
from .params import PARAMS

FILE = "ap_points.c"


def _names() -> dict[sp.Symbol, str]:
    """Symbol -> C for the point kernels: the element inputs and the ref slots 4..8."""
    return emit_c.c_names() | {c.symbol: c.name for c in points.POINT_CONSTANTS}


def lower(k: points.PointKernel, prefix: str) -> emit_c.LoweredKernel:
    """One point kernel to C: ap_<prefix>_<name>, no quadrature loop (the rule is unused)."""
    printer = emit_c.KernelPrinter(_names())
    flat = [(i, e) for i, e in enumerate(k.expr) if e != 0]
    ops_before = sum(sp.count_ops(e) for _, e in flat)
    lines, reduced, ops_after, reps = emit_c._cse_block([e for _, e in flat], printer, "t")
    body = lines + [f"out[{i}] = {printer.doprint(e)};" for (i, _), e in zip(flat, reduced)]
    free = set().union(*(e.free_symbols for _, e in flat)) if flat else set()
    consts = [c for c in points.POINT_CONSTANTS if c.symbol in free]
    params = [p for p in PARAMS if p.symbol in free]
    used = {a for a in emit_c.ARGS if any(re.search(rf"\b{a}\[", s) for s in body)}
    if consts:
        used.add("ref")
    if params:
        used.add("p")
    if kin.t in free:
        used.add("t")
    head = (f"/* {k.name}: {k.doc}; eq. {k.eq}. out[{k.size}]"
            + (", row-major: out[8*i + j] = d r_i / d y_j */" if k.expr.cols > 1 else " */"))
    sig = (f"void ap_{prefix}_{k.name}(double *restrict out, const double *restrict q, "
           "const double *restrict qd,\n    const double *restrict qdd, const double *restrict "
           "ref, const double *restrict p, double t,\n    const ap_rule *restrict rule)")
    pro = [f"(void){a};" for a in emit_c.ARGS[1:] if a not in used]
    pro += [f"const double {c.name} = ref[{c.c_enum}];" for c in consts]
    pro += [f"const double {p.name} = p[{p.c_enum}];" for p in params]
    pro.append(f"for (int i = 0; i < {k.size}; ++i) out[i] = 0.0;")
    text = "\n".join([head, sig, "{"] + ["    " + s for s in pro + body] + ["}"]) + "\n"
    return emit_c.LoweredKernel(k.name, text, int(ops_before), int(ops_after), len(flat),
                                tuple(p.c_enum for p in params))


def _info(k: points.PointKernel, function: str) -> str:
    law = emit_c.law_function(k.law) if k.law else "NULL"
    return (f'{{.name = "{k.name}", .role = AP_ROLE_{k.role.upper()}, '
            f".wrt = AP_WRT_{k.wrt.upper()}, .param = -1,\n     .size = {k.size}, "
            f".linear = {int(k.linear)}, .fn = {function}, .law = {law}}}")


def points_file(banner: str, derive_hash: str):
    """Text of generated/ap_points.c, {variant: [lowered kernels]} and {variant: {kernel: C
    function}}. A kernel the same in both variants is emitted once, as ap_point_<name>."""
    by_variant = {v.name: points.kernels(v) for v in points.POINT_VARIANTS}
    parts = [banner, "/* Point kernels (derive/points.py): springs to ground and a lumped "
             "rigid body at one node.\n   The node's coordinates are slots 0..3 of q; ref = "
             "[x0, y0, x0', y0', kx, ky, k_theta, mass,\n   rotary_inertia] (AP_PT_*); "
             "outputs 4..7 are zero; the quadrature rule is not read. */",
             "#include <math.h>", "#include <stddef.h>", '#include "ancfpipe_kernels.h"', ""]
    emitted: dict[tuple, str] = {}
    lowered: dict[str, list[emit_c.LoweredKernel]] = {}
    table: dict[str, dict[str, str]] = {}
    for v in points.POINT_VARIANTS:
        lowered[v.name], table[v.name] = [], {}
        for k in by_variant[v.name]:
            key = (k.name, tuple(k.expr))
            if key not in emitted:
                same = all(any(o.name == k.name and o.expr == k.expr for o in ks)
                           for ks in by_variant.values())
                prefix = "point" if same else v.name
                low = lower(k, prefix)
                parts.append(low.code)
                lowered[v.name].append(low)
                emitted[key] = f"ap_{prefix}_{k.name}"
            table[v.name][k.name] = emitted[key]
    for v in points.POINT_VARIANTS:
        ks = by_variant[v.name]
        rows = ",\n".join("    " + _info(k, table[v.name][k.name]) for k in ks)
        parts.append(f"static const ap_kernel_info ap_{v.name}_kernels[{len(ks)}] = {{\n"
                     f"{rows},\n}};\n")
        parts.append(
            f"const ap_variant ap_{v.name} = {{\n    .name = \"{v.name}\",\n"
            f"    .curved = 0, .flow = 0, .base = {int(v.base)},\n"
            f"    .static_even_u = 1,\n"
            f"    .nparam = AP_NPARAM, .params = ap_params,\n"
            f"    .nkernels = {len(ks)}, .kernels = ap_{v.name}_kernels,\n"
            f"    .derive_hash = \"{derive_hash}\",\n}};\n")
    return "\n".join(parts), lowered, table


def variant_names() -> list[str]:
    """The point variants' names, in registry order."""
    return [v.name for v in points.POINT_VARIANTS]


def ref_names() -> list[str]:
    """Names of the 9 slots of a point term's ref."""
    return list(points.REFERENCE_NAMES) + [c.name for c in points.POINT_CONSTANTS]



def markdown(tex) -> list[str]:
    """The point terms' section of generated/DERIVATION.md (``tex`` prints an expression)."""
    names = {c.symbol: sp.Symbol(c.latex) for c in points.POINT_CONSTANTS}
    inertial, force = points.lagrange_terms(points.PointVariant(base=True))
    out = ["## Point terms at a node (derive/points.py)", "",
           "Springs to ground and a lumped rigid body at one node, energies of the node's "
           "coordinates $q_n = [x, y, x', y']$ (slots 0..3 of a kernel's `q`; `ref` = "
           "$[q_{0n}, k_x, k_y, k_\\theta, m_p, J_p]$, slots `AP_PT_*`):", "",
           "| slot | symbol | unit | meaning |", "|---|---|---|---|"]
    out += [f"| `{c.c_enum}` | ${c.latex}$ | {c.scale} | {c.meaning} |"
            for c in points.POINT_CONSTANTS]
    out += ["", f"- $\\varphi = {tex(points.rotation().xreplace(names))}$: the slope's "
            "rotation from the reference, exact for $|\\varphi| < \\pi$ and independent of "
            "the stretch",
            f"- $V_p = {tex(points.potential().xreplace(names))}$",
            f"- $T_p = {tex(points.kinetic().xreplace(names))}$ (the director form of the "
            "rotary inertia)",
            f"- exact rotary energy, not used: $J_p\\dot\\theta^2/2 = "
            f"{tex(points.exact_rotary_kinetic().xreplace(names))}$; the difference is "
            "$\\frac{J_p}{2}((f^2 - 1)\\dot\\theta^2 + \\dot f^2)$, $f = |r'|/|r_0'|$ "
            '(docs/model.md, "Point terms"; tests/derive/test_point_derivation.py)', "",
            "Eq. (1) at the node, $\\dot w_b$ dropping out as for the elements:", "",
            f"- $\\frac{{d}}{{dt}}\\frac{{\\partial T_p}}{{\\partial \\dot q_n}} - "
            f"\\frac{{\\partial T_p}}{{\\partial q_n}} = "
            f"{tex(inertial.xreplace(names).T)}^T$",
            f"- $\\frac{{\\partial V_p}}{{\\partial q_n}} = {tex(force.xreplace(names).T)}^T$",
            "", "The lumped mass carries no fluid; the runtime assembles a point as one more "
            "element on its node's coordinates (runtime/points.py). Kernels: "
            f"`generated/{FILE}`, variants {', '.join(variant_names())}.", ""]
    return out
