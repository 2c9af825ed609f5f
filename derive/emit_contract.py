# SPDX-License-Identifier: MIT
"""The contract between the generated C and the runtime, emitted for both sides from one table.

- ``ancfpipe_kernels.h``: C declarations (enums, types, the variant registry);
- ``ancfpipe_kernels.pxd``: the same declarations for Cython (runtime/_core.pyx cimports it);
- ``ap_registry.c``: the parameter table, role names, time laws, shape functions and registry;
- ``ancfpipe_kernels.c``: one translation unit including every generated source, the only C
  file the build names (pyproject.toml), so adding a variant or a file needs no build edit.
"""

from __future__ import annotations

from . import emit_c, emit_points, lagrange, points
from .params import PARAMS

# The structs of the contract as C declarations, one field a line; the Cython declarations are
# the same lines without the comments (struct fields carry no restrict).
STRUCTS: dict[str, str] = {
    "ap_rule": """
        int n; /* number of points */
        const double *x; /* points on [0, 1] */
        const double *w; /* weights (sum w = 1) */""",
    "ap_param": """
        const char *name; /* the name the runtime binds by */
        const char *meaning; /* what it is (dimensionless, eq. 4) */
        double default_value; /* bound when none is given (0: term off) */""",
    "ap_kernel_info": """
        const char *name; /* kernel name, e.g. potential_force */
        int role; /* AP_ROLE_*: its place in eq. (5) */
        int wrt; /* AP_WRT_*: what it differentiates by */
        int param; /* parameter slot for AP_WRT_PARAM, else -1 */
        int size; /* outputs: 8, or 64 row-major */
        int linear; /* 1: a matrix constant in the state; a vector linear in (q, qd), no offset */
        ap_kernel *fn; /* the kernel */
        ap_law *law; /* AP_ROLE_TIME_LOAD: load = fn() * law(p, t); else NULL */""",
    "ap_variant": """
        const char *name; /* e.g. curved_flow_none */
        int curved; /* reference: curved (1) or straight with g0 = 1 (0) */
        int flow; /* u kept (1) or set to 0 (0) */
        int base; /* d0 kept (1) or set to 0 (0) */
        int static_even_u; /* 1: the static residual f_pot(q) + f_nc(q, 0) is even in u (derived) */
        int nparam; /* length of p */
        const ap_param *params; /* p's slots, in order */
        int nkernels; /* length of kernels */
        const ap_kernel_info *kernels; /* the non-zero kernels */
        const char *derive_hash; /* MANIFEST.json inputs_sha256[:16] */""",
}


def _fields(name: str, comments: bool) -> list[str]:
    """The declarations of one struct, with or without their comments (and semicolons)."""
    lines = [line.strip() for line in STRUCTS[name].strip().splitlines()]
    return lines if comments else [line.split(";")[0] for line in lines]


_IN = ("const double *restrict", "const double *")  # (C, Cython) type of an input array
# (C type, Cython type, name) of the arguments of every kernel and of every time law
KERNEL_ARGS = (("double *restrict", "double *", "out"), (*_IN, "q"), (*_IN, "qd"), (*_IN, "qdd"),
               (*_IN, "ref"), (*_IN, "p"), ("double", "double", "t"),
               ("const ap_rule *restrict", "const ap_rule *", "rule"))
LAW_ARGS = ((*_IN, "p"), ("double", "double", "t"))


def _enums() -> list[tuple[str, list[tuple[str, int, str]]]]:
    """(comment, [(constant, value, comment)]) of every enum of the contract."""
    return [
        ("parameter slots of p (dimensionless, eq. 4)",
         [(p.c_enum, i, p.meaning) for i, p in enumerate(PARAMS)]
         + [("AP_NPARAM", len(PARAMS), "")]),
        ("element size", [("AP_NDOF", 8, "coordinates"), ("AP_NREF", 9, "reference: q0, l")]),
        ("roles of eq. (5): r = M qdd + f_pot(q) + f_nc(q, qd) + sum b g(p, t)",
         [(f"AP_ROLE_{name.upper()}", i, doc) for i, (name, doc) in enumerate(lagrange.ROLES)]
         + [("AP_NROLES", len(lagrange.ROLES), "")]),
        ("what a kernel differentiates by",
         [(f"AP_WRT_{w.upper()}", i, "") for i, w in enumerate(lagrange.WRT)]
         + [("AP_NWRT", len(lagrange.WRT), "")]),
        ("variants in the registry", [("AP_NVARIANTS", len(lagrange.VARIANTS), "")]),
        ("slots of a point term's ref (derive/points.py): the node's reference, then its "
         "constants", [(f"AP_PT_{n.upper()}", i, "") for i, n in enumerate(points.REFERENCE_NAMES)]
         + [(c.c_enum, c.slot, f"{c.meaning}, in {c.scale}") for c in points.POINT_CONSTANTS]),
        ("point variants (ap_point_variants)",
         [("AP_NPOINT_VARIANTS", len(points.POINT_VARIANTS), "")]),
    ]


def _c_args(args) -> str:
    return ", ".join(f"{c}{'' if c.endswith('*') else ' '}{name}" for c, _, name in args)


def _cy_args(args) -> str:
    return ", ".join(f"{cy}{'' if cy.endswith('*') else ' '}{name}" for _, cy, name in args)


def header(banner: str) -> str:
    """Text of generated/ancfpipe_kernels.h."""
    enums = []
    for comment, items in _enums():
        body = "\n".join(f"    {c} = {v},{f' /* {doc} */' if doc else ''}" for c, v, doc in items)
        enums.append(f"/* {comment} */\nenum {{\n{body}\n}};")
    structs = {name: "\n".join(f"    {f}" for f in _fields(name, True)) for name in STRUCTS}
    externs = "\n".join(f"extern const ap_variant ap_{v.name};" for v in lagrange.VARIANTS)
    externs += "\n" + "\n".join(f"extern const ap_variant ap_{name};  /* {emit_points.FILE} */"
                                for name in emit_points.variant_names())
    commons = "\n".join(f"ap_kernel ap_{emit_c.reference_name(c)}_{name};  /* ap_"
                        f"{emit_c.reference_name(c)}_shared.c */"
                        for c in (False, True) for name in emit_c.shared(c))
    laws = "\n".join(f"ap_law {emit_c.law_function(law)};  /* {law.doc} */"
                     for law in lagrange.LAWS)
    return f"""{banner}
/* The contract between the generated element kernels and the ancfpipe runtime (the same
   declarations for Cython are in ancfpipe_kernels.pxd; both are generated by derive/).

   One element: 2 nodes, 8 coordinates y = [x_a, y_a, x_a', y_a', x_b, y_b, x_b', y_b']
   (position and slope d r/d x of each node). Every kernel has the same signature:

     out   result, overwritten: 8 values, or 64 row-major (out[8*i + j] = d r_i / d y_j)
     q     coordinates (8), qd their rates (8), qdd their accelerations (8)
     ref   the element's reference: q0 (8, the stress-free coordinates) then l (ref[8])
     p     parameters, slots AP_P_* below (dimensionless, eq. 4)
     t     dimensionless time tau
     rule  quadrature on [0, 1]: n points x[] and weights w[] (sum w = 1)

   Kernels by role in eq. (5), residual convention of eq. (2):
     r = M qdd + f_pot(q) + f_nc(q, qd) + sum_j b_j g_j(p, t)
   mass (M, constant), potential (every conservative force and its tangent), nonconservative
   (velocity-dependent and follower forces and their Jacobians), time_load (a state-
   independent b_j with its time law g_j) and residual (all of r, and dr/dq, dr/du, for checks
   and continuation). A variant lists only its non-zero kernels. Integrals are over reference
   arc length, ds0 = |r0'| dx (generated/DERIVATION.md). */
#ifndef ANCFPIPE_KERNELS_H
#define ANCFPIPE_KERNELS_H

{chr(10).join(enums)}

typedef struct ap_rule {{
{structs["ap_rule"]}
}} ap_rule;

typedef void ap_kernel({_c_args(KERNEL_ARGS)});
typedef double ap_law({_c_args(LAW_ARGS)});

typedef struct ap_param {{
{structs["ap_param"]}
}} ap_param;

typedef struct ap_kernel_info {{
{structs["ap_kernel_info"]}
}} ap_kernel_info;

typedef struct ap_variant {{
{structs["ap_variant"]}
}} ap_variant;

{externs}
extern const ap_variant *const ap_variants[AP_NVARIANTS];
/* point terms at one node (springs, lumped masses): the same kernel signature and roles, the
   node's coordinates in slots 0..3 of q, ref = [q0 of the node, AP_PT_* constants] */
extern const ap_variant *const ap_point_variants[AP_NPOINT_VARIANTS];
extern const char *const ap_point_ref_names[AP_NREF];
extern const ap_param ap_params[AP_NPARAM];
extern const char *const ap_role_names[AP_NROLES];
extern const char *const ap_wrt_names[AP_NWRT];

/* time laws of the time_load kernels (ap_registry.c) */
{laws}

/* Hermite shape functions (ap_registry.c) */
void ap_shape(double xi, double l, double *restrict N);

/* kernels shared by all variants of one reference */
{commons}

#endif
"""


def pxd(banner: str) -> str:
    """Text of generated/ancfpipe_kernels.pxd: the header's declarations for Cython."""
    lines = [f"# {banner[3:-3].strip()}",
             "# The C contract (ancfpipe_kernels.h) for Cython: runtime/_core.pyx cimports it.",
             "", 'cdef extern from "ancfpipe_kernels.h" nogil:']
    for comment, items in _enums():
        lines += [f"    # {comment}", "    enum:"] + [f"        {c}" for c, _, _ in items]
    lines += ["", "    ctypedef struct ap_rule:"]
    lines += [f"        {f}" for f in _fields("ap_rule", False)]
    lines += ["", f"    ctypedef void ap_kernel({_cy_args(KERNEL_ARGS)}) noexcept nogil",
              f"    ctypedef double ap_law({_cy_args(LAW_ARGS)}) noexcept nogil"]
    for name in ("ap_param", "ap_kernel_info", "ap_variant"):
        lines += ["", f"    ctypedef struct {name}:"]
        lines += [f"        {f}" for f in _fields(name, False)]
    lines += ["", "    const ap_variant *ap_variants[]",
              "    const ap_variant *ap_point_variants[]",
              "    const char *ap_point_ref_names[]", "    const ap_param ap_params[]",
              "    const char *ap_role_names[]", "    const char *ap_wrt_names[]",
              "    void ap_shape(double xi, double l, double *N)"]
    return "\n".join(lines) + "\n"


def registry(banner: str) -> str:
    """Text of generated/ap_registry.c: parameter table, role names, laws, shape, variants."""
    rows = ",\n".join(f"    &ap_{v.name}" for v in lagrange.VARIANTS)
    params = ",\n".join(f'    {{.name = "{p.name}", .meaning = "{p.meaning}", '
                        f".default_value = {float(p.default)!r}}}" for p in PARAMS)
    roles = ", ".join(f'"{name}"' for name, _ in lagrange.ROLES)
    wrt = ", ".join(f'"{w}"' for w in lagrange.WRT)
    laws = "\n".join(emit_c.lower_law(law) for law in lagrange.LAWS)
    pts = ",\n".join(f"    &ap_{name}" for name in emit_points.variant_names())
    pnames = ", ".join(f'"{n}"' for n in emit_points.ref_names())
    return (f'{banner}\n#include <math.h>\n#include <stddef.h>\n#include "ancfpipe_kernels.h"\n\n'
            f"const ap_param ap_params[AP_NPARAM] = {{\n{params},\n}};\n\n"
            f"const char *const ap_role_names[AP_NROLES] = {{{roles}}};\n"
            f"const char *const ap_wrt_names[AP_NWRT] = {{{wrt}}};\n\n"
            f"{laws}\n{emit_c.lower_shape()}\n"
            f"const ap_variant *const ap_variants[AP_NVARIANTS] = {{\n{rows},\n}};\n"
            f"const ap_variant *const ap_point_variants[AP_NPOINT_VARIANTS] = {{\n{pts},\n}};\n"
            f"const char *const ap_point_ref_names[AP_NREF] = {{{pnames}}};\n")


def unity(banner: str, sources: list[str]) -> str:
    """Text of generated/ancfpipe_kernels.c: every generated C source in one translation unit."""
    includes = "\n".join(f'#include "{name}"' for name in sources)
    return (f"{banner}\n/* The one C file the build compiles (pyproject.toml): every generated "
            f"source, so the build\n   needs no list of them. */\n{includes}\n")
