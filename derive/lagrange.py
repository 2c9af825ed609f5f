# SPDX-License-Identifier: MIT
"""The terms of the extended Lagrange equation (1) for one element, and the element kernels.

Equation (1) (Irschik and Holl 2002), per element, with the residual convention of eq. (2):

    r = d/dt dT/dq_dot - dT/dq + [a beta U S^T v_F]_0^l - [a (dv_F/dq_dot - dv_P/dq_dot) T']_0^l
        + dU_el/dq = M q_dd + C q_d + K q + N(q) - Q

Every density is written in *point quantities* (r', r'', v = S q_dot, r_dot' = S' q_dot,
a = S q_dd); derivatives with respect to the nodal coordinates follow by the chain rule
through the shape-function values, which stay symbols (N, dN, ddN) so that one quadrature
point's integrand is derived once and looped over in C (docs/model.md row 16).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from . import energies, shape
from . import kinematics as kin
from .params import symbols

P = symbols()
u, beta, d0, omega, ex, ey = (P[k] for k in ("u", "beta", "d0", "omega", "ex", "ey"))

# Point quantities (symbols) and their definition through the element coordinates.
v = sp.Matrix(sp.symbols("vx vy", real=True))  # S q_dot
rpd = sp.Matrix(sp.symbols("rpdx rpdy", real=True))  # S' q_dot
acc = sp.Matrix(sp.symbols("ax ay", real=True))  # S q_dd
r0p = sp.Matrix(sp.symbols("r0px r0py", real=True))  # S' q0
r0pp = sp.Matrix(sp.symbols("r0ppx r0ppy", real=True))  # S'' q0
wbd = sp.Matrix(sp.symbols("wbdx wbdy", real=True))  # base velocity w_b_dot (a symbol)
wbdd = sp.Matrix(sp.symbols("wbddx wbddy", real=True))  # base acceleration w_b_ddot

# point symbol -> (coordinate group, shape-function group)
CHAIN: dict[sp.Symbol, tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], int]] = {}
for _c in range(2):
    CHAIN[kin.rp[_c]] = (kin.q, kin.dN, _c)
    CHAIN[kin.rpp[_c]] = (kin.q, kin.ddN, _c)
    CHAIN[v[_c]] = (kin.qd, kin.N, _c)
    CHAIN[rpd[_c]] = (kin.qd, kin.dN, _c)
    CHAIN[acc[_c]] = (kin.qdd, kin.N, _c)

POINT_DEFINITIONS: list[tuple[sp.Symbol, sp.Expr]] = []
for _sym, (_coords, _shapes, _c) in CHAIN.items():
    POINT_DEFINITIONS.append((_sym, sum(_shapes[a] * _coords[2 * a + _c] for a in range(4))))
REFERENCE_DEFINITIONS = [
    (r0p[c], sum(kin.dN[a] * kin.q0[2 * a + c] for a in range(4))) for c in range(2)
] + [(r0pp[c], sum(kin.ddN[a] * kin.q0[2 * a + c] for a in range(4))) for c in range(2)]


def grad(expr: sp.Expr, coords: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """d expr / d coords (8): explicit partials plus the chain rule through point quantities."""
    out = sp.Matrix([sp.diff(expr, c) for c in coords])
    for sym, (group, shapes, c) in CHAIN.items():
        if group is not coords:
            continue
        d = sp.diff(expr, sym)
        if d == 0:
            continue
        for a in range(4):
            out[2 * a + c] += d * shapes[a]
    return out


def jacobian(vec: sp.Matrix, coords: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """d vec / d coords (8 x 8), row-major: J[i, j] = d vec_i / d coords_j."""
    return sp.Matrix.hstack(*[grad(vec[i], coords) for i in range(vec.rows)]).T


def time_derivative(expr: sp.Expr) -> sp.Expr:
    """d/dt of a function of the point quantities and the base velocity."""
    rates = {kin.rp[c]: rpd[c] for c in range(2)} | {v[c]: acc[c] for c in range(2)}
    rates |= {wbd[c]: wbdd[c] for c in range(2)}
    return sum(sp.diff(expr, s) * r for s, r in rates.items())


@dataclass(frozen=True)
class Variant:
    """Which parts of the model an element kernel keeps (the rest is exactly zero)."""

    curved: bool
    flow: bool
    base: bool

    @property
    def name(self) -> str:
        return "_".join(
            ("curved" if self.curved else "straight",
             "flow" if self.flow else "noflow",
             "base" if self.base else "none")
        )

    @property
    def reference(self) -> energies.Reference:
        return energies.Reference(r0p, r0pp) if self.curved else energies.STRAIGHT

    def specialise(self, expr):
        """Set what the variant leaves out to zero (u = 0, base motion = 0)."""
        subs = {}
        if not self.flow:
            subs[u] = 0
        if not self.base:
            subs |= {d0: 0}
        return expr.subs(subs) if subs else expr


GENERAL = Variant(curved=True, flow=True, base=True)


@dataclass
class Terms:
    """The named terms of eq. (1) at one point, as unexpanded densities (per unit x)."""

    variant: Variant
    T: sp.Expr  # kinetic energy per unit reference length (A.5)
    T_fluid: sp.Expr  # fluid kinetic energy per unit fluid mass per length (A.6)
    U_el: sp.Expr  # strain energy per unit reference length (A.8)
    inertia_rate: sp.Matrix  # J d/dt dT/dq_dot          eq. (1), term 1
    inertia_gradient: sp.Matrix  # J dT/dq              eq. (1), term 2
    elastic_force: sp.Matrix  # J dU_el/dq = -Q         eq. (A.10) without the 1/2
    outflow_momentum_end: sp.Matrix  # beta U S^T v_F at x = l (a = +1)   eq. (A.7)
    outflow_momentum_start: sp.Matrix  # the same at x = 0 (a = -1)
    outflow_energy: sp.Matrix  # (dv_F/dq_dot - dv_P/dq_dot): zero, so the 4th term vanishes
    base_velocity_residue: sp.Matrix  # int of all w_b_dot terms over the element: zero
    extras: dict = field(default_factory=dict)


def derive_terms(variant: Variant = GENERAL) -> Terms:
    """Derive each term of eq. (1) from T, T' and U_el (A.5-A.8) for one variant."""
    ref = variant.reference
    J = ref.jacobian
    vP = energies.pipe_velocity(v, wbd)  # (A.2)
    vF = energies.fluid_velocity(vP, kin.rp, ref)  # (A.3)
    T = variant.specialise(energies.kinetic(vP, vF))  # (A.5)
    T_fluid = energies.fluid_kinetic(vF)  # (A.6)
    U_el = energies.strain_energy(kin.rp, kin.rpp, ref)  # (A.8)

    dT_dqd = grad(T, kin.qd)
    inertia_rate = J * dT_dqd.applyfunc(time_derivative)  # eq. (1), term 1
    inertia_gradient = J * grad(T, kin.q)  # eq. (1), term 2
    elastic_force = grad(J * U_el, kin.q)  # -Q, eq. (A.10)

    # eq. (A.7): da.(v_F - v_P) = a A_F U (mass flux beta U), dT'/dq_dot = S^T v_F.
    flux_momentum = sp.Matrix([energies._eliminate_U(beta * energies.U * e)
                               for e in grad(T_fluid, kin.qd)])
    flux_momentum = variant.specialise(flux_momentum)
    end, start = _at_boundary(flux_momentum, 1), _at_boundary(flux_momentum, 0)
    # eq. (1), term 4: v_F - v_P = U r'/|r0'| does not depend on q_dot.
    outflow_energy = sp.Matrix([grad((vF - vP)[c], kin.qd).T for c in range(2)])

    terms = Terms(variant, T, T_fluid, U_el, inertia_rate, inertia_gradient, elastic_force,
                  end, -start, outflow_energy, sp.zeros(8, 1))
    terms.base_velocity_residue = _base_velocity_residue(terms)
    return terms


def _at_boundary(expr: sp.Matrix, xi_value: int) -> sp.Matrix:
    """Evaluate a point expression at x = 0 or x = l (shape values exact)."""
    expr = point_to_coordinates(expr)
    vals = shape.values_at(xi_value)
    subs = {s: vals["N"][a] for a, s in enumerate(kin.N)}
    subs |= {s: vals["dN"][a] for a, s in enumerate(kin.dN)}
    subs |= {s: vals["ddN"][a] for a, s in enumerate(kin.ddN)}
    return expr.subs(subs)


def point_to_coordinates(expr):
    """Replace point quantities by their sums over nodal coordinates (reference included)."""
    return expr.subs(dict(POINT_DEFINITIONS + REFERENCE_DEFINITIONS))


def shapes_to_polynomials(expr):
    """Replace the shape-function symbols by the Hermite polynomials in xi and l."""
    subs = {s: f for s, f in zip(kin.N, shape.hermite())}
    subs |= {s: f for s, f in zip(kin.dN, shape.hermite_dx(1))}
    subs |= {s: f for s, f in zip(kin.ddN, shape.hermite_dx(2))}
    return expr.subs(subs)


def _base_velocity_residue(terms: Terms) -> sp.Matrix:
    """int_0^l (w_b_dot terms of the interior) dx + [w_b_dot terms of the outflow]_0^l.

    The interior terms come from -dT/dq (fluid momentum along the tangent, S'^T: docs/model.md
    row 6); they integrate exactly to the outflow terms, so a uniform frame velocity does
    not load the pipe (Galilean invariance). Returns the exact residue (zero).
    """
    interior = terms.inertia_rate - terms.inertia_gradient
    coeff = sp.Matrix([[sp.diff(interior[i], wbd[c]) for c in range(2)] for i in range(8)])
    bound = terms.outflow_momentum_end + terms.outflow_momentum_start
    bcoeff = sp.Matrix([[sp.diff(bound[i], wbd[c]) for c in range(2)] for i in range(8)])
    integrand = shapes_to_polynomials(point_to_coordinates(coeff))
    integral = integrand.applyfunc(lambda e: shape.l * sp.integrate(sp.expand(e), (shape.xi, 0, 1)))
    return (integral + bcoeff).applyfunc(sp.simplify)


# ---------------------------------------------------------------------------------------------
# Element kernels: what the C computes. Interior parts are integrated by Gauss quadrature over
# x in [0, l] (weight w l); boundary parts are added at x = l and x = 0.


@dataclass(frozen=True)
class KernelExpr:
    """One kernel: interior integrand (per unit x) and boundary contributions, all 8 or 8x8."""

    name: str
    doc: str
    eq: str
    interior: sp.Matrix
    end: sp.Matrix  # at x = l
    start: sp.Matrix  # at x = 0

    @property
    def size(self) -> int:
        return self.interior.rows * self.interior.cols


def base_motion(t: sp.Symbol = kin.t) -> tuple[sp.Matrix, sp.Matrix]:
    """w_b_dot and w_b_ddot for w_b = d0 sin(omega t) e."""
    e = sp.Matrix([ex, ey])
    return d0 * omega * sp.cos(omega * t) * e, -d0 * omega**2 * sp.sin(omega * t) * e


@lru_cache(maxsize=None)
def kernels(variant: Variant) -> tuple[KernelExpr, ...]:
    """The element kernels of one variant, in ABI order (see generated/ancfpipe_kernels.h)."""
    terms = derive_terms(variant)
    assert terms.outflow_energy == sp.zeros(2, 8), "v_F - v_P must not depend on q_dot"
    assert terms.base_velocity_residue == sp.zeros(8, 2), "w_b_dot terms must cancel"
    wbd_t, wbdd_t = base_motion()
    # w_b_dot drops out exactly (shown above); w_b_ddot is the frame's inertial load.
    motion = {wbd[c]: 0 for c in range(2)} | {wbdd[c]: wbdd_t[c] for c in range(2)}

    def fix(m: sp.Matrix) -> sp.Matrix:
        return variant.specialise(m.subs(motion))

    inertial = fix(terms.inertia_rate - terms.inertia_gradient).applyfunc(sp.expand)
    elastic = terms.elastic_force
    interior = inertial + elastic
    end = fix(terms.outflow_momentum_end)
    start = fix(terms.outflow_momentum_start)
    zero8, zero64 = sp.zeros(8, 1), sp.zeros(8, 8)

    def jac(m: sp.Matrix, coords) -> sp.Matrix:
        return jacobian(m, coords)

    tangent = jacobian(elastic, kin.q)
    out = [
        KernelExpr("residual", "r = M q_dd + C q_d + K q + N(q) - Q: the left side of eq. (2)",
                   "(1), (2)", interior, end, start),
        KernelExpr("jac_q", "dr/dq = K + K_T(q): tangent stiffness, with the flow's follower part",
                   "(9)", jac(inertial, kin.q) + tangent, jac(end, kin.q), jac(start, kin.q)),
        KernelExpr("jac_qd", "dr/dq_dot = C: gyroscopic matrix of the flow", "(3)",
                   jac(inertial, kin.qd), jac(end, kin.qd), jac(start, kin.qd)),
        KernelExpr("jac_qdd", "dr/dq_dd = M: the constant mass matrix", "(3)",
                   jac(inertial, kin.qdd), zero64, zero64),
        KernelExpr("elastic_force", "dU_el/dq = -Q: elastic force (the only nonlinear term)",
                   "(A.10)", elastic, zero8, zero8),
        KernelExpr("elastic_tangent", "d2U_el/dq2: symmetric elastic tangent stiffness",
                   "(9)", tangent, zero64, zero64),
        KernelExpr("base_inertia", "dr/d(w_b_dd): load per unit base acceleration along e",
                   "(A.5)", _base_direction(terms, variant), zero8, zero8),
    ]
    if variant.flow:
        out += [
            KernelExpr("jac_u", "dr/du: for continuation in the flow velocity", "(3)",
                       interior.diff(u), end.diff(u), start.diff(u)),
            KernelExpr("flow_stiffness", "dr/dq - d2U_el/dq2: the flow's (follower) stiffness",
                       "(3)", jac(inertial, kin.q), jac(end, kin.q), jac(start, kin.q)),
        ]
    return tuple(k for k in out if not _is_zero(k) and (variant.base or k.name != "base_inertia"))


def _base_direction(terms: Terms, variant: Variant) -> sp.Matrix:
    e = sp.Matrix([ex, ey])
    inertial = terms.inertia_rate - terms.inertia_gradient
    return sp.Matrix([sum(sp.diff(inertial[i], wbdd[c]) * e[c] for c in range(2))
                      for i in range(8)])


def _is_zero(k: KernelExpr) -> bool:
    return all(m.is_zero_matrix for m in (k.interior, k.end, k.start))


VARIANTS: tuple[Variant, ...] = tuple(
    Variant(curved=c, flow=f, base=b) for c in (False, True) for f in (False, True)
    for b in (False, True)
)
