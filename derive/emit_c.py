# SPDX-License-Identifier: MIT
"""Lower the element kernels to C: CSE, a printer without pow(), one file per variant."""

from __future__ import annotations

import re
from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE

from . import kinematics as kin
from . import lagrange, shape
from .params import PARAMS

ARGS = ("out", "q", "qd", "qdd", "ref", "p", "t", "rule")


def c_names() -> dict[sp.Symbol, str]:
    """Symbol -> C expression for every kernel input."""
    names: dict[sp.Symbol, str] = {}
    for i in range(8):
        names[kin.q[i]] = f"q[{i}]"
        names[kin.qd[i]] = f"qd[{i}]"
        names[kin.qdd[i]] = f"qdd[{i}]"
        names[kin.q0[i]] = f"ref[{i}]"
    for prm in PARAMS:
        names[prm.symbol] = prm.name  # bound to a local const from p[AP_P_...]
    return names


class KernelPrinter(C99CodePrinter):
    """C99 printer that writes integer and half-integer powers as products and sqrt."""

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__()
        self._names = names

    def _print_Symbol(self, expr):  # noqa: N802 (SymPy's naming)
        return self._names.get(expr, super()._print_Symbol(expr))

    def _print_Pow(self, expr):  # noqa: N802
        base, e = expr.base, expr.exp
        b = self.parenthesize(base, PRECEDENCE["Mul"])
        if e.is_Integer and 1 <= abs(int(e)) <= 8:
            n = abs(int(e))
            prod = b if n == 1 else "(" + "*".join([b] * n) + ")"
            return prod if e > 0 else f"(1.0/{prod})"
        if e.is_Rational and e.q == 2 and abs(e.p) <= 9:
            k = (abs(e.p) - 1) // 2
            prod = "*".join([f"sqrt({self._print(base)})"] + [b] * k)
            prod = prod if k == 0 else f"({prod})"
            return prod if e > 0 else f"(1.0/{prod})"
        return super()._print_Pow(expr)


@dataclass(frozen=True)
class LoweredKernel:
    """C text of one kernel, its operation counts and the parameters it reads."""

    name: str
    code: str
    ops_before: int
    ops_after: int
    outputs: int
    params: tuple[str, ...] = ()  # the C enums of the p slots it reads, in slot order


def _used(symbols_in_code: set[sp.Symbol], defs: list[tuple[sp.Symbol, sp.Expr]]):
    """Definitions needed (transitively) by the given symbols, in definition order."""
    need = set(symbols_in_code)
    chosen = []
    for sym, expr in reversed(defs):
        if sym in need:
            chosen.append((sym, expr))
            need |= expr.free_symbols
    return list(reversed(chosen)), need


def _cse_block(exprs: list[sp.Expr], printer: KernelPrinter, prefix: str):
    """CSE a list of expressions; return (assignment lines, reduced exprs, ops after)."""
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), order="canonical")
    lines = [f"const double {s} = {printer.doprint(e)};" for s, e in reps]
    ops = sum(sp.count_ops(e) for _, e in reps) + sum(sp.count_ops(e) for e in reduced)
    return lines, reduced, ops, reps


def lower(variant: lagrange.Variant, k: lagrange.KernelExpr,
          prefix: str | None = None) -> LoweredKernel:
    """One kernel to a C function ap_<prefix>_<name>: zero out, loop over the rule, add the
    boundary terms. The prefix is the variant's name unless the kernel is shared."""
    names = c_names()
    printer = KernelPrinter(names)
    cols = k.interior.cols
    flat = [(i, j) for i in range(k.interior.rows) for j in range(cols)]
    inner = [(i * cols + j, k.interior[i, j]) for i, j in flat if k.interior[i, j] != 0]
    bound = [(i * cols + j, k.end[i, j] + k.start[i, j]) for i, j in flat
             if (k.end[i, j] + k.start[i, j]) != 0]
    ops_before = sum(sp.count_ops(e) for _, e in inner + bound)

    body: list[str] = []
    ops_after = 0
    param_syms: set[sp.Symbol] = set()
    if inner:
        lines, reduced, ops, reps = _cse_block([e for _, e in inner], printer, "t")
        ops_after += ops
        free = set().union(*(e.free_symbols for e in reduced), *(e.free_symbols for _, e in reps))
        point_defs = lagrange.REFERENCE_DEFINITIONS + lagrange.POINT_DEFINITIONS
        points, need = _used(free, point_defs)
        shapes = _shape_lines(need, printer)
        param_syms |= need
        body.append("for (int g = 0; g < rule->n; ++g) {")
        body.append("    const double xi = rule->x[g];")
        body.append("    const double wl = rule->w[g] * l;")
        body += ["    " + s for s in shapes]
        body += [f"    const double {printer.doprint(s)} = {printer.doprint(e)};"
                 for s, e in points]
        body += ["    " + s for s in lines]
        body += [f"    out[{idx}] += wl * ({printer.doprint(e)});" for (idx, _), e in
                 zip(inner, reduced)]
        body.append("}")
    if bound:
        lines, reduced, ops, reps = _cse_block([e for _, e in bound], printer, "b")
        ops_after += ops
        for _, e in bound:
            param_syms |= e.free_symbols
        body.append("/* outflow terms, eq. (A.7): a = +1 at x = l, a = -1 at x = 0 */")
        body += lines
        body += [f"out[{idx}] += {printer.doprint(e)};" for (idx, _), e in zip(bound, reduced)]

    used_args = {a for a in ARGS
                 if any(re.search(rf"\b{a}(\[|->)", line) for line in body)}
    needs_l = any("wl" in s or "l" in _words(s) for s in body)
    if needs_l:
        used_args.add("ref")
    params = [p for p in PARAMS if p.symbol in param_syms]
    if params:
        used_args.add("p")
    if any(kin.t in e.free_symbols for _, e in inner + bound):
        used_args.add("t")
    head = [f"/* {k.name}: {k.doc}; eq. {k.eq}. out[{k.size}]"
            + (", row-major: out[8*i + j] = d r_i / d y_j */" if cols > 1 else " */")]
    sig = (f"void ap_{prefix or variant.name}_{k.name}(double *restrict out, "
           "const double *restrict q, const double *restrict qd,\n"
           "    const double *restrict qdd, const double *restrict ref, const double *restrict p, "
           "double t,\n    const ap_rule *restrict rule)")
    pro = [f"(void){a};" for a in ARGS[1:] if a not in used_args]
    if needs_l:
        pro.append("const double l = ref[8];")
        if any("il" in _words(line) for line in body):
            pro.append("const double il = 1.0 / l;")
    pro += [f"const double {p.name} = p[{p.c_enum}];" for p in params]
    pro.append(f"for (int i = 0; i < {k.size}; ++i) out[i] = 0.0;")
    text = "\n".join(head + [sig, "{"] + ["    " + s for s in pro + body] + ["}"]) + "\n"
    return LoweredKernel(k.name, text, int(ops_before), int(ops_after), len(inner) + len(bound),
                         tuple(p.c_enum for p in params))


def _words(s: str) -> set[str]:
    return set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", s))


def _shape_lines(need: set[sp.Symbol], printer: KernelPrinter) -> list[str]:
    """Shape-function values at xi, in Horner form with il = 1/l (no division in the loop)."""
    groups = ((kin.N, shape.hermite()), (kin.dN, shape.hermite_dx(1)),
              (kin.ddN, shape.hermite_dx(2)))
    il = sp.Symbol("il", positive=True)
    p = KernelPrinter({shape.xi: "xi", shape.l: "l", il: "il"})
    lines = []
    for syms, polys in groups:
        for s, f in zip(syms, polys):
            if s in need:
                g = sp.expand(f.subs(shape.l, 1 / il))
                lines.append(f"const double {s} = {p.doprint(sp.horner(g, wrt=shape.xi))};")
    del printer
    return lines


def reference_name(curved: bool) -> str:
    """'curved' or 'straight': the prefix of kernels shared by all variants of a reference."""
    return "curved" if curved else "straight"


def _by_name(curved: bool) -> dict[str, list[tuple[str, lagrange.KernelExpr]]]:
    """Kernel name -> [(variant name, kernel)] over the variants of one reference."""
    found: dict[str, list[tuple[str, lagrange.KernelExpr]]] = {}
    for v in lagrange.VARIANTS:
        if v.curved == curved:
            for k in lagrange.kernels(v):
                found.setdefault(k.name, []).append((v.name, k))
    return found


def _same(a: lagrange.KernelExpr, b: lagrange.KernelExpr) -> bool:
    return a.interior == b.interior and a.end == b.end and a.start == b.start


def shared(curved: bool) -> dict[str, lagrange.KernelExpr]:
    """Kernels identical in every variant of one reference that has them (elastic, mass, base
    inertia, the flow's terms): emitted once, in generated/ap_<reference>_shared.c."""
    out = {}
    for name, found in _by_name(curved).items():
        first = found[0][1]
        if len(found) > 1 and all(_same(k, first) for _, k in found[1:]):
            out[name] = first
    return out


def _parameters(slots: set[str]) -> str:
    """``p[AP_P_U], p[AP_P_BETA]`` in slot order, or "no parameter"."""
    named = [f"p[{p.c_enum}]" for p in PARAMS if p.c_enum in slots]
    return ", ".join(named) if named else "no parameter"


def shared_file(curved: bool, banner: str):
    """Text of generated/ap_<reference>_shared.c and its lowered kernels; its head says which
    variants use each kernel and which parameters each reads."""
    ref = reference_name(curved)
    variant = lagrange.Variant(curved=curved, flow=True, base=True)
    lowered = [lower(variant, k, prefix=ref) for k in shared(curved).values()]
    users = {name: [v for v, _ in found] for name, found in _by_name(curved).items()}
    every = sorted({v.name for v in lagrange.VARIANTS if v.curved == curved})
    width = max(len(k.name) for k in lowered)
    rows = [f"   {k.name:<{width}}  {_parameters(set(k.params))}; "
            + (f"every {ref} variant" if sorted(users[k.name]) == every
               else ", ".join(users[k.name]))
            for k in lowered]
    parts = [banner, f"/* Kernels shared by the {ref}-reference variants: each is the same "
             "function in every variant that has it,\n   so it is emitted once here and named "
             "in those variants' tables. Each kernel, the slots of p it reads\n   and the "
             "variants that use it:", *rows, "*/",
             '#include <math.h>', '#include "ancfpipe_kernels.h"', ""]
    parts += [k.code for k in lowered]
    return "\n".join(parts), lowered


def variant_file(variant: lagrange.Variant, banner: str, derive_hash: str):
    """Text of generated/ap_<variant>.c (own kernels, the kernel table and the variant) and
    the lowered kernels (shared ones not repeated); returns (text, lowered, {kernel: C name})."""
    common = shared(variant.curved)
    ref = reference_name(variant.curved)
    have: dict[str, str] = {}
    own = []
    ks = lagrange.kernels(variant)
    for k in ks:
        same = next((c for c in common.values() if k.interior == c.interior and
                     k.end == c.end and k.start == c.start), None)
        if same is not None:  # e.g. jac_q = potential_tangent without flow
            have[k.name] = f"ap_{ref}_{same.name}"
        else:
            own.append(k)
    lowered = [lower(variant, k) for k in own]
    have |= {k.name: f"ap_{variant.name}_{k.name}" for k in lowered}
    reads = _parameters({s for k in lowered for s in k.params})
    parts = [banner, f'/* Element kernels, variant "{variant.name}": reference '
             f'{"curved" if variant.curved else "straight (g0 = 1, kappa0 = 0)"}, '
             f'{"with flow" if variant.flow else "no flow (u = 0)"}, '
             f'{"base excitation" if variant.base else "no excitation"}.\n   The kernels '
             f'of this file read {reads};\n   those named ap_{ref}_* are in '
             f'ap_{ref}_shared.c, which lists what each of them reads. */',
             '#include <math.h>', '#include <stddef.h>', '#include "ancfpipe_kernels.h"', ""]
    parts += [k.code for k in lowered]
    rows = ",\n".join("    " + kernel_info(k, have[k.name]) for k in ks)
    parts.append(f"static const ap_kernel_info ap_{variant.name}_kernels[{len(ks)}] = {{\n"
                 f"{rows},\n}};\n")
    parts.append(
        f"const ap_variant ap_{variant.name} = {{\n    .name = \"{variant.name}\",\n"
        f"    .curved = {int(variant.curved)}, .flow = {int(variant.flow)}, "
        f".base = {int(variant.base)},\n"
        f"    .static_even_u = {int(lagrange.static_even_in_u(variant))},\n"
        f"    .nparam = AP_NPARAM, .params = ap_params,\n"
        f"    .nkernels = {len(ks)}, .kernels = ap_{variant.name}_kernels,\n"
        f"    .derive_hash = \"{derive_hash}\",\n}};\n")
    return "\n".join(parts), lowered, have


def kernel_info(k: lagrange.KernelExpr, function: str) -> str:
    """One ap_kernel_info initialiser: the kernel's role, output size and flags (C)."""
    param = next(p.c_enum for p in PARAMS if p.name == k.param) if k.param else "-1"
    law = law_function(k.law) if k.law else "NULL"
    return (f'{{.name = "{k.name}", .role = AP_ROLE_{k.role.upper()}, '
            f".wrt = AP_WRT_{k.wrt.upper()}, .param = {param},\n     .size = {k.size}, "
            f".linear = {int(k.linear)}, .fn = {function}, .law = {law}}}")


def law_function(law: lagrange.Law) -> str:
    """The C name of a time law's function, ap_law_<name>."""
    return f"ap_law_{law.name}"


def lower_law(law: lagrange.Law) -> str:
    """C text of one time law: double ap_law_<name>(p, t)."""
    printer = KernelPrinter(c_names())
    params = [p for p in PARAMS if p.symbol in law.expr.free_symbols]
    body = [f"    const double {p.name} = p[{p.c_enum}];" for p in params]
    if kin.t not in law.expr.free_symbols:
        body.insert(0, "    (void)t;")
    return "\n".join([f"/* {law_function(law)}: {law.doc} (the factor of the time_load kernels "
                      "that name it) */",
                      f"double {law_function(law)}(const double *restrict p, double t)", "{"]
                     + body + [f"    return {printer.doprint(law.expr)};", "}"]) + "\n"


def lower_shape() -> str:
    """C text of ap_shape: the Hermite shape functions N_a(xi) of an element of length l."""
    printer = KernelPrinter({shape.xi: "xi", shape.l: "l"})
    lines = [f"    N[{a}] = {printer.doprint(sp.horner(sp.expand(n), wrt=shape.xi))};"
             for a, n in enumerate(shape.hermite())]
    return "\n".join(["/* ap_shape: N_1..N_4 at xi = x/l (A.1): r = N[0] r_a + N[1] r_a' "
                       "+ N[2] r_b + N[3] r_b' */",
                       "void ap_shape(double xi, double l, double *restrict N)", "{"]
                      + lines + ["}"]) + "\n"
