# SPDX-License-Identifier: MIT
"""generated/DERIVATION.md: the audit trail of every derived term, in LaTeX."""

from __future__ import annotations

import sympy as sp

from . import emit_points, energies, lagrange, shape
from . import kinematics as kin
from .params import OTHER_SYMBOLS, PARAMS


def _latex_names() -> dict:
    """Readable LaTeX for the point quantities (r', r'', v, ...)."""
    names = {}
    for c, ax in enumerate("xy"):
        names[kin.r[c]] = f"r_{ax}"
        names[kin.r0[c]] = f"r_{{0{ax}}}"
        names[kin.rp[c]] = f"r'_{ax}"
        names[kin.rpp[c]] = f"r''_{ax}"
        names[lagrange.v[c]] = f"v_{ax}"
        names[lagrange.rpd[c]] = f"\\dot r'_{ax}"
        names[lagrange.acc[c]] = f"a_{ax}"
        names[lagrange.r0p[c]] = f"r'_{{0{ax}}}"
        names[lagrange.r0pp[c]] = f"r''_{{0{ax}}}"
        names[lagrange.wbd[c]] = f"\\dot w_{{b{ax}}}"
        names[lagrange.wbdd[c]] = f"\\ddot w_{{b{ax}}}"
        names[V_P[c]] = f"v_{{P{ax}}}"
        names[V_F[c]] = f"v_{{F{ax}}}"
    for i in range(8):
        names[kin.q[i]] = f"q_{{{i}}}"
        names[kin.qd[i]] = f"\\dot q_{{{i}}}"
        names[kin.qdd[i]] = f"\\ddot q_{{{i}}}"
        names[kin.q0[i]] = f"q_{{0,{i}}}"
    return {k: "{" + v + "}" for k, v in names.items()}  # braces: r'_x^2 is ambiguous


# Named intermediate quantities, printed instead of their expansion.
V_P = sp.Matrix(sp.symbols("vPx vPy", real=True))
V_F = sp.Matrix(sp.symbols("vFx vFy", real=True))
G0 = sp.Symbol("g_0", positive=True)
_NAMES = _latex_names()


def _tex(e) -> str:
    return sp.latex(e, mul_symbol=None, symbol_names=_NAMES)


def _named(m: sp.Matrix) -> sp.Matrix:
    """g0 = |r0'|^2 of the curved reference printed as g_0 (and sqrt(g0) as sqrt(g_0))."""
    return m.applyfunc(sp.factor_terms).xreplace({lagrange.GENERAL.reference.g0: G0})


def _block_form(vec: sp.Matrix) -> str:
    """Write an 8-vector  f  as  S^T f_N + S'^T f_dN + S''^T f_ddN  (exact, from node a)."""
    vec = _named(vec)
    parts = []
    for syms, label in ((kin.N, r"\mathbf{S}^T"), (kin.dN, r"\mathbf{S}'^T"),
                        (kin.ddN, r"\mathbf{S}''^T")):
        comp = sp.Matrix([sp.diff(vec[c], syms[0]) for c in range(2)])
        if comp != sp.zeros(2, 1):
            parts.append(label + _tex(comp.applyfunc(sp.factor_terms)))
    return " + ".join(parts) if parts else "0"


def _boundary_form(vec: sp.Matrix) -> str:
    nz = [(i, e) for i, e in enumerate(vec) if e != 0]
    return ", ".join(f"$y_{{{i}}}$: ${_tex(e)}$" for i, e in nz) if nz else "0"


DEVIATIONS = (
    ("Bending term of (A.10) has no factor 1/2: Q = -dU_el/dq with U_el of (A.8).",
     "tests/unit/test_kernels.py::test_bending_force_is_gradient_of_energy; "
     "tests/integration/test_benchmarks.py (straight cantilever u_cr)"),
    ("Curvature is signed, kappa = (r' x r'')_z/|r'|^3, as eq. (3) uses; (A.9) prints |.|.",
     "tests/unit/test_kernels.py::test_curvature_sign"),
    ("Time scale tau = sqrt(EI/(M+m)) t / L^2 (eq. 4 prints /L); the factors L on the "
     "boundary terms of eq. (3) drop out likewise.", "tests/unit/test_units.py"),
    ("Base-excitation velocity term: -dT/dq gives S'^T (fluid moves along the tangent), not "
     "S^T/sqrt(g0) as eq. (3) prints; with S'^T it cancels the outflow term exactly, so the "
     "w_b_dot terms vanish identically and only the inertial load M_b w_b_ddot remains.",
     "derive asserts the cancellation; tests/derive/test_eq3.py::test_base_velocity_terms_cancel"),
    ("Integrals over reference arc length ds0 = sqrt(g0) dx (eq. 3 integrates over dx). "
     "Changes M and the u^2 term on curved elements by O(g0 - 1) and makes the cancellation "
     "above exact on curved elements.",
     "tests/derive/test_eq3.py::test_curved_element_differs_from_eq3_by_the_measure"),
    ("Outflow mass flux is beta U (A.7: da.(v_F - v_P) = a A_F U), the fluid's reference-"
     "length flux; the fourth term of eq. (1) vanishes since v_F - v_P is independent of "
     "q_dot.", "derive asserts it"),
)


def _functions(table: dict, kernel: str) -> str:
    """The C functions that carry a kernel, over all variants (MANIFEST.json variants)."""
    names = sorted({fns[kernel] for fns in table.values() if kernel in fns})
    return ", ".join(f"`{n}`" for n in names)


def _energies() -> list[str]:
    """Each energy of the model in its named, unexpanded form, with its role of eq. (5)."""
    vF = energies.fluid_velocity(V_P, kin.rp, sp.sqrt(G0))
    out = ["## Energies per unit reference length (A.5, A.6, A.8)", "",
           "Written in named quantities (their definitions above and here); `derive/energies.py` "
           "holds each as one function of these quantities.", "",
           f"- pipe and fluid velocity (A.2-A.4): $\\mathbf v_P = "
           f"{_tex(energies.pipe_velocity(lagrange.v, lagrange.wbd))}$, "
           f"$\\mathbf v_F = {_tex(vF)}$, $U = u/\\sqrt\\beta$",
           f"- kinetic energy (A.5): $\\hat T = {_tex(energies.kinetic_density(V_P, V_F))}$; "
           "expanded with $\\beta U = u\\sqrt\\beta$, $\\beta U^2 = u^2$ (eq. 4) it feeds the "
           "terms 1 and 2 of eq. (1)",
           f"- fluid kinetic energy per unit fluid mass (A.6): $\\hat T' = "
           f"{_tex(energies.fluid_kinetic(V_F))}$ (term 3 of eq. 1)", "",
           "Potential energies $\\hat V$ (`energies.POTENTIALS`; their sum's gradient is the "
           "role `potential`):", ""]
    pt = energies.named_point()
    for e in energies.POTENTIALS:
        out.append(f"- `{e.name}` {e.eq}: $\\hat V_{{\\mathrm{{{e.name}}}}} = "
                   f"{_tex(e.density(pt))}$ ({e.meaning})")
    out += ["", "Dissipation functions $\\hat D$ (`energies.DISSIPATIONS`; the gradient in "
            "$\\dot q$ joins the role `nonconservative`): "
            + ("; ".join(f"`{e.name}` {e.eq}: $\\hat D = {_tex(e.density(pt))}$"
                         for e in energies.DISSIPATIONS) or "none in this model") + ".", ""]
    return out


def _audit(g: lagrange.Terms, table: dict) -> list[str]:
    """Each term of eq. (1) -> the roles of eq. (5) it feeds -> the kernels and C functions."""
    kernels = {k.name: k for v in lagrange.VARIANTS for k in lagrange.kernels(v)}
    by_role = {role: [n for n, k in kernels.items() if k.role == role] for role, _ in
               lagrange.ROLES}
    boundary = g.outflow_momentum_end + g.outflow_momentum_start
    rows = [("1", "$\\frac{d}{dt}\\frac{\\partial T}{\\partial \\dot q}$", "inertia_rate",
             lagrange.roles_of(g.inertia_rate)),
            ("2", "$-\\frac{\\partial T}{\\partial q}$", "inertia_gradient",
             lagrange.roles_of(-g.inertia_gradient)),
            ("3", "$[a\\,\\beta U\\,\\mathbf S^T \\mathbf v_F]_0^l$ (A.7)", "outflow_momentum",
             lagrange.roles_of(boundary)),
            ("4", "$-[a\\,(\\partial v_F/\\partial\\dot q - \\partial v_P/\\partial\\dot q)\\,"
             "T']_0^l$", "outflow_energy", ())]
    rows += [("5", f"$\\partial \\hat V_{{\\mathrm{{{e.name}}}}}/\\partial q$ {e.eq}",
              f"potential `{e.name}`", ("potential",)) for e in energies.POTENTIALS]
    rows += [("6", f"$\\partial \\hat D_{{\\mathrm{{{e.name}}}}}/\\partial \\dot q$ {e.eq}",
              f"dissipation `{e.name}`", ("nonconservative",)) for e in energies.DISSIPATIONS]
    out = ["## From the terms of eq. (1) to the kernels", "",
           "Eq. (5) by role: $r = M\\ddot q + f_{pot}(q) + f_{nc}(q, \\dot q) + "
           "\\sum_j b_j\\,g_j(p, t)$. Each term of eq. (1) (integrated over $ds_0$, "
           "`derive/lagrange.py::derive_terms`) is split by `lagrange.kernels`: its part in "
           "$a$ is the mass, its part in $\\ddot w_b$ a time load, the rest at rest the "
           "non-conservative force; the potential energies give the potential force. The "
           "residual kernels (`residual`, `jac_q`, `jac_u`) carry every term.", "",
           "| term of eq. (1) | | printed below as | roles of eq. (5) | kernels |",
           "|---|---|---|---|---|"]
    for num, tex, name, roles in rows:
        ks = ", ".join(f"`{n}`" for r in roles for n in by_role[r]) or "none (vanishes)"
        out.append(f"| {num} | {tex} | {name} | {', '.join(roles) or '-'} | {ks} |")
    out += ["", "| role | kernel | d/d | outputs | linear | C functions |",
            "|---|---|---|---|---|---|"]
    for role, doc in lagrange.ROLES:
        for n in by_role[role]:
            k = kernels[n]
            wrt = k.param if k.wrt == "param" else k.wrt
            out.append(f"| {role} | `{n}` | {wrt} | {k.size} | {'yes' if k.linear else 'no'} | "
                       f"{_functions(table, n)} |")
    out += ["", "Time laws (`lagrange.LAWS`, C `ap_law_<name>` in `ap_registry.c`): "
            + "; ".join(f"`{law.name}`: $g = {_tex(law.expr)}$ ({law.doc})"
                        for law in lagrange.LAWS) + ".", "",
            "`linear`: a matrix constant in the state, or a force linear in $(q, \\dot q)$ "
            "with no constant part; the runtime then steps $f_{nc} = K q + C\\dot q$ from "
            "band storage (`runtime/_core.pyx`, `FirstOrder`).", "",
            "Static residual $f_{pot}(q) + f_{nc}(q, 0)$ even in $u$ (`static_even_u` of each "
            "variant, `lagrange.static_even_in_u`: $r(q, u) - r(q, -u) = 0$ at rest, "
            "symbolically): " + _even_variants() + ". Where it is, the runtime continues a "
            "static path in $|u|$ (`statics.path`); elsewhere at the signed $u$.", ""]
    return out


def _even_variants() -> str:
    """Which variants have a static residual even in u, in words."""
    odd = [v.name for v in lagrange.VARIANTS if not lagrange.static_even_in_u(v)]
    if not odd:
        return "every variant"
    return "every variant but " + ", ".join(f"`{name}`" for name in odd)


def derivation_md(banner: str, counts: dict, table: dict) -> str:
    """The Markdown text; ``table`` is {variant: {kernel: C function}} (MANIFEST.json)."""
    g = lagrange.derive_terms(lagrange.GENERAL)
    ref = lagrange.GENERAL.reference
    out = [f"<!-- {banner[3:-3].strip()} -->", "", "# Derivation of the ancfpipe element", "",
           "Planar gradient-deficient ANCF pipe element (2 nodes, 8 coordinates), curved "
           "reference (Sugiyama et al. 2010), fluid velocity along the deformed axis and the "
           "extended Lagrange equations for non-material volumes (Irschik and Holl 2002), "
           "after Zhou et al., Nonlinear Dyn. 2021. Everything below is printed by "
           "`derive/emit_md.py` from the same SymPy objects that `derive/emit_c.py` lowers "
           "to C.", "", "## Parameters (dimensionless, eq. 4)", "",
           "| slot | symbol | unit | meaning | eq. | default |", "|---|---|---|---|---|---|"]
    out += [f"| `{p.c_enum}` | ${p.latex}$ | {p.unit} | {p.meaning} | {p.eq} | {p.default:g} |"
            for p in PARAMS]
    out += ["", "The runtime binds them by name (`ancfpipe.model.Parameters`); `default` is "
            "bound where none is given.", "", "| symbol | meaning |", "|---|---|"]
    out += [f"| ${tex}$ | {meaning} |" for _, tex, meaning in OTHER_SYMBOLS]
    out += ["", "## Shape functions", "",
            r"$\mathbf{r}(x) = \mathbf{S}(x)\,\mathbf{q}$, "
            r"$\mathbf{S} = [N_1\mathbf{I}, N_2\mathbf{I}, N_3\mathbf{I}, N_4\mathbf{I}]$, "
            r"$\xi = x/l$ (C: `ap_shape`):", ""]
    out += [f"- $N_{a + 1} = {_tex(n)}$" for a, n in enumerate(shape.hermite())]
    out += ["", "Coordinates $\\mathbf{q} = [x_a, y_a, x_a', y_a', x_b, y_b, x_b', y_b']$; "
            "reference nodes lie on the exact centre line with unit tangents, and $l$ is the "
            "element's reference arc length.", "",
            "## Kinematics (A.4, A.9)", "",
            f"- $g_0 = {_tex(ref.g0)}$, $ds_0 = \\sqrt{{g_0}}\\,dx$",
            f"- $\\varepsilon = {_tex(kin.green_strain(kin.rp, G0))}$",
            f"- $\\kappa = {_tex(kin.signed_curvature(kin.rp, kin.rpp))}$ (signed), "
            f"$\\kappa_0 = {_tex(ref.kappa0)}$", "",
            "Point quantities: $r = Sq$ (`rx, ry`), $r' = S'q$ (`rpx, rpy`), $r'' = S''q$ "
            "(`rppx, rppy`), $v = S\\dot q$ (`vx, vy`), $\\dot r' = S'\\dot q$ (`rpdx, rpdy`), "
            "$a = S\\ddot q$ (`ax, ay`), $r_0 = Sq_0$, $r_0' = S'q_0$, $r_0'' = S''q_0$; base "
            "velocity $\\dot w_b$ (`wbdx, wbdy`) and acceleration $\\ddot w_b$ "
            "(`wbddx, wbddy`).", ""]
    out += _energies()
    out += _audit(g, table)
    out += ["## Terms of eq. (1), per unit x (integrate over $0 \\le x \\le l$)", "",
            "Each 8-vector is written as $S^T f_N + S'^T f_{N'} + S''^T f_{N''}$.", ""]
    terms = [("inertia_rate: $\\sqrt{g_0}\\,\\frac{d}{dt}\\frac{\\partial \\hat T}"
              "{\\partial \\dot q}$", g.inertia_rate),
             ("inertia_gradient: $\\sqrt{g_0}\\,\\frac{\\partial \\hat T}{\\partial q}$",
              g.inertia_gradient)]
    terms += [(f"potential `{e.name}`: $\\frac{{\\partial (\\sqrt{{g_0}}\\hat V_{{\\mathrm"
               f"{{{e.name}}}}})}}{{\\partial q}}$ {e.eq}"
               + (" = -Q (A.10, no factor 1/2)" if e.name == "elastic" else ""),
               lagrange.grad(ref.jacobian * g.potentials[e.name], kin.q))
              for e in energies.POTENTIALS]
    for name, vec in terms:
        out += [f"### {name}", "", f"$$ {_block_form(vec)} $$", ""]
    out += ["### outflow_momentum (A.7), nonzero entries", "",
            f"- at $x = l$ ($a = +1$): {_boundary_form(g.outflow_momentum_end)}",
            f"- at $x = 0$ ($a = -1$): {_boundary_form(g.outflow_momentum_start)}", "",
            "At interior nodes the end term of one element cancels the start term of the "
            "next on assembly; only the free (downstream) end keeps it. At a supported end it "
            "acts on fixed coordinates only.", "",
            "### outflow_energy (4th term of eq. 1)", "",
            f"$\\partial(v_F - v_P)/\\partial\\dot q = {_tex(g.outflow_energy)}$: "
            "the term vanishes.", "",
            "### Base velocity terms", "",
            "$\\int_0^l (\\text{all } \\dot w_b \\text{ terms}) dx + [\\dots]_0^l$ = "
            f"${_tex(g.base_velocity_residue.T)}^T$ (exact, for every reference shape): "
            "a uniform frame velocity does not load the pipe. The kernels keep only the "
            "inertial load $\\int S^T \\sqrt{g_0}\\,dx\\;\\ddot w_b$ with "
            "$w_b = d_0 \\sin(\\omega t)\\,e$ (the role `time_load`).", "",
            *emit_points.markdown(_tex),
            "## Deviations from the printed paper", "", "| deviation | pinned by |", "|---|---|"]
    out += [f"| {d} | {t} |" for d, t in DEVIATIONS]
    out += ["", "## Integration measure and quadrature", "",
            "Densities are per unit reference arc length and integrated over "
            "$ds_0 = \\sqrt{g_0}\\,dx$: mass and stiffness are per unit length of the "
            "undeformed pipe, and the base-velocity cancellation is exact on curved elements. "
            "Quadrature is Gauss-Legendre with the points and weights passed at run time "
            "(`ap_rule`), so the order changes without regenerating; the runtime default is 5 "
            "points (tests/integration/test_runtime.py::test_gauss_quadrature_converges: the "
            "complex frequencies at u = 7 change by < 1e-6 from 5 to 7 points).", "",
            "## Kernels", "",
            "Signature and conventions: `generated/ancfpipe_kernels.h` (for Cython: "
            "`generated/ancfpipe_kernels.pxd`). Inputs: "
            "`q[8]`, `qd[8]`, `qdd[8]` = $[x_a, y_a, x_a', y_a', x_b, y_b, x_b', y_b']$ and "
            "rates; `ref[9]` = $[q_0, l]$; `p[AP_NPARAM]` by the slots above; `t` = $\\tau$. "
            "Outputs are overwritten; matrices row-major. Each variant's kernel table "
            "(`ap_<variant>_kernels`) gives every kernel's role, size and flags.", "",
            "Operation counts (SymPy `count_ops`) per quadrature point plus boundary, before "
            "and after common-subexpression elimination:", "",
            "| variant | kernel | outputs | ops before CSE | ops after CSE |",
            "|---|---|---|---|---|"]
    for vname, ks in counts.items():
        for kname, c in ks.items():
            out.append(f"| {vname} | {kname} | {c['outputs']} | {c['ops_before']} | "
                       f"{c['ops_after']} |")
    return "\n".join(out) + "\n"
