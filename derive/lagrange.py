# SPDX-License-Identifier: MIT
"""The terms of the extended Lagrange equation (1) for one element, and the kernels by role.

Equation (1) (Irschik and Holl 2002), per element, with the residual convention of eq. (2):

    r = d/dt dT/dq_dot - dT/dq + [a beta U S^T v_F]_0^l - [a (dv_F/dq_dot - dv_P/dq_dot) T']_0^l
        + dV/dq + dD/dq_dot = M q_dd + C q_d + K q + N(q) - Q

with V the potential energies and D the dissipation functions of energies.py. The kernels
split r by role in eq. (5) (ROLES): r = M q_dd + f_pot(q) + f_nc(q, q_dot) + b g(p, t), the
mass from d/dq_dd, the time load from the base acceleration with its time law (LAWS), f_pot
from V and f_nc what remains (the flow and any dissipation); the runtime composes the roles.

Every density is written in *point quantities* (r', r'', v = S q_dot, r_dot' = S' q_dot,
a = S q_dd); derivatives with respect to the nodal coordinates follow by the chain rule
through the shape-function values, which stay symbols (N, dN, ddN) so that one quadrature
point's integrand is derived once and looped over in C (docs/model.md,
"Derivation at one quadrature point").
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from . import energies, shape
from . import kinematics as kin
from .params import symbols

P = symbols()
u, beta, d0, omega, ex, ey = (P[k] for k in ("u", "beta", "d0", "omega", "ex", "ey"))

# Point quantities (kinematics.py) and their definition through the element coordinates.
v, rpd, acc = kin.v, kin.rpd, kin.acc
r0, r0p, r0pp = kin.r0, kin.r0p, kin.r0pp
wbd = sp.Matrix(sp.symbols("wbdx wbdy", real=True))  # base velocity w_b_dot (a symbol)
wbdd = sp.Matrix(sp.symbols("wbddx wbddy", real=True))  # base acceleration w_b_ddot

# point symbol -> (coordinate group, shape-function group, component)
CHAIN: dict[sp.Symbol, tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], int]] = {}
for _c in range(2):
    CHAIN[kin.rp[_c]] = (kin.q, kin.dN, _c)
    CHAIN[kin.rpp[_c]] = (kin.q, kin.ddN, _c)
    CHAIN[v[_c]] = (kin.qd, kin.N, _c)
    CHAIN[rpd[_c]] = (kin.qd, kin.dN, _c)
    CHAIN[acc[_c]] = (kin.qdd, kin.N, _c)
for _c in range(2):
    CHAIN[kin.r[_c]] = (kin.q, kin.N, _c)

POINT_DEFINITIONS: list[tuple[sp.Symbol, sp.Expr]] = []
for _sym, (_coords, _shapes, _c) in CHAIN.items():
    POINT_DEFINITIONS.append((_sym, sum(_shapes[a] * _coords[2 * a + _c] for a in range(4))))
REFERENCE_DEFINITIONS = [
    (r0p[c], sum(kin.dN[a] * kin.q0[2 * a + c] for a in range(4))) for c in range(2)
] + [(r0pp[c], sum(kin.ddN[a] * kin.q0[2 * a + c] for a in range(4))) for c in range(2)] + [
    (r0[c], sum(kin.N[a] * kin.q0[2 * a + c] for a in range(4))) for c in range(2)]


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
        """E.g. curved_flow_none: the C prefix of the variant's kernels."""
        return "_".join(
            ("curved" if self.curved else "straight",
             "flow" if self.flow else "noflow",
             "base" if self.base else "none")
        )

    @property
    def reference(self) -> energies.Reference:
        """The reference geometry: curved or straight (g0 = 1, kappa0 = 0)."""
        return energies.CURVED if self.curved else energies.STRAIGHT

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
    potentials: dict[str, sp.Expr]  # potential energies per unit reference length (A.8, ...)
    inertia_rate: sp.Matrix  # J d/dt dT/dq_dot          eq. (1), term 1
    inertia_gradient: sp.Matrix  # J dT/dq              eq. (1), term 2
    potential_force: sp.Matrix  # d/dq (J sum V) = -Q   eq. (A.10) without the 1/2, eq. (1) term 5
    dissipation_force: sp.Matrix  # d/dq_dot (J sum D): Rayleigh dissipation (zero here)
    outflow_momentum_end: sp.Matrix  # beta U S^T v_F at x = l (a = +1)   eq. (A.7), term 3
    outflow_momentum_start: sp.Matrix  # the same at x = 0 (a = -1)
    outflow_energy: sp.Matrix  # (dv_F/dq_dot - dv_P/dq_dot): zero, so the 4th term vanishes
    base_velocity_residue: sp.Matrix  # int of all w_b_dot terms over the element: zero


def derive_terms(variant: Variant = GENERAL) -> Terms:
    """Derive each term of eq. (1) from T, T', the potentials and dissipations for one variant."""
    ref = variant.reference
    J = ref.jacobian
    vP = energies.pipe_velocity(v, wbd)  # (A.2)
    vF = energies.fluid_velocity(vP, kin.rp, J)  # (A.3)
    T = variant.specialise(energies.kinetic(vP, vF))  # (A.5)
    T_fluid = energies.fluid_kinetic(vF)  # (A.6)
    pt = energies.point(ref)
    potentials = {e.name: e.density(pt) for e in energies.POTENTIALS}  # (A.8), ...
    dissipation = sp.Add(*(e.density(pt) for e in energies.DISSIPATIONS))

    dT_dqd = grad(T, kin.qd)
    inertia_rate = J * dT_dqd.applyfunc(time_derivative)  # eq. (1), term 1
    inertia_gradient = J * grad(T, kin.q)  # eq. (1), term 2
    potential_force = grad(J * sp.Add(*potentials.values()), kin.q)  # -Q, eq. (A.10)
    dissipation_force = variant.specialise(grad(J * dissipation, kin.qd))

    # eq. (A.7): da.(v_F - v_P) = a A_F U (mass flux beta U), dT'/dq_dot = S^T v_F.
    flux_momentum = sp.Matrix([energies._eliminate_U(beta * energies.U * e)
                               for e in grad(T_fluid, kin.qd)])
    flux_momentum = variant.specialise(flux_momentum)
    end, start = _at_boundary(flux_momentum, 1), _at_boundary(flux_momentum, 0)
    # eq. (1), term 4: v_F - v_P = U r'/|r0'| does not depend on q_dot.
    outflow_energy = sp.Matrix([grad((vF - vP)[c], kin.qd).T for c in range(2)])

    terms = Terms(variant, T, T_fluid, potentials, inertia_rate, inertia_gradient,
                  potential_force, dissipation_force, end, -start, outflow_energy, sp.zeros(8, 1))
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

    The interior terms come from -dT/dq (fluid momentum along the tangent, S'^T: docs/model.md,
    "Base-velocity terms"); they integrate exactly to the outflow terms, so a uniform frame
    velocity does not load the pipe (Galilean invariance). Returns the exact residue (zero).
    """
    interior = terms.inertia_rate - terms.inertia_gradient
    coeff = sp.Matrix([[sp.diff(interior[i], wbd[c]) for c in range(2)] for i in range(8)])
    bound = terms.outflow_momentum_end + terms.outflow_momentum_start
    bcoeff = sp.Matrix([[sp.diff(bound[i], wbd[c]) for c in range(2)] for i in range(8)])
    integrand = shapes_to_polynomials(point_to_coordinates(coeff))
    integral = integrand.applyfunc(lambda e: shape.l * sp.integrate(sp.expand(e), (shape.xi, 0, 1)))
    return (integral + bcoeff).applyfunc(sp.simplify)


# ---------------------------------------------------------------------------------------------
# Element kernels, by their role in eq. (5):  r = M q_dd + f_pot(q) + f_nc(q, q_dot) + b g(t).
# What the C computes. Interior parts are integrated by Gauss quadrature over x in [0, l]
# (weight w l); boundary parts are added at x = l and x = 0.

ROLES: tuple[tuple[str, str], ...] = (
    ("residual", "the whole left side of eq. (2) and its derivatives (checks, continuation)"),
    ("mass", "M = dr/dq_dd, constant"),
    ("potential", "f_pot = dV/dq and its tangent: every conservative term (eq. 7, 9)"),
    ("nonconservative", "f_nc(q, q_dot) and its Jacobians: the flow's Coriolis and follower "
     "forces and any dissipation (eq. 3)"),
    ("time_load", "b g(p, t): a state-independent load b times a generated time law g"),
)
WRT: tuple[str, ...] = ("none", "q", "qd", "qdd", "param")  # what a kernel differentiates by

FRAME_AT_REST = {wbd[c]: 0 for c in range(2)}  # w_b_dot drops out exactly (derive_terms)
AT_REST = {acc[c]: 0 for c in range(2)} | {wbdd[c]: 0 for c in range(2)}
BASE_DISPLACEMENT = d0 * sp.sin(omega * kin.t)  # w_b = d0 sin(omega t) e, along e (A.1)


@dataclass(frozen=True)
class Law:
    """A generated time law g(p, t) of a time-dependent load (C: ap_law_<name>)."""

    name: str
    doc: str
    expr: sp.Expr


LAWS: tuple[Law, ...] = (
    Law("base_motion", "w_b_dd along e: d^2/dt^2 of d0 sin(omega t)",
        sp.diff(BASE_DISPLACEMENT, kin.t, 2)),
)


def base_motion() -> tuple[sp.Matrix, sp.Matrix]:
    """w_b_dot and w_b_ddot of w_b = d0 sin(omega t) e."""
    e = sp.Matrix([ex, ey])
    return e * sp.diff(BASE_DISPLACEMENT, kin.t), e * sp.diff(BASE_DISPLACEMENT, kin.t, 2)


@dataclass(frozen=True)
class KernelExpr:
    """One kernel: interior integrand (per unit x) and boundary contributions, all 8 or 8x8.

    role, wrt: its place in eq. (5) (ROLES, WRT); param: the parameter of wrt = "param";
    law: the time law of a time_load kernel (the load is the kernel's output times law(p, t)).
    A kernel has one name, the generated one: the runtime and the tests find it by role.
    """

    name: str
    role: str
    wrt: str
    doc: str
    eq: str
    interior: sp.Matrix
    end: sp.Matrix  # at x = l
    start: sp.Matrix  # at x = 0
    param: str | None = None
    law: Law | None = None

    @property
    def size(self) -> int:
        """Number of outputs: 8 (a vector) or 64 (a matrix, row-major)."""
        return self.interior.rows * self.interior.cols

    def _parts(self) -> tuple[list[sp.Expr], set[sp.Symbol]]:
        state = set(CHAIN) | set(kin.q) | set(kin.qd) | set(kin.qdd) | {kin.t}
        return [e for m in (self.interior, self.end, self.start) for e in m if e != 0], state

    @property
    def constant(self) -> bool:
        """Independent of the state (q, q_dot, q_dd) and of t."""
        parts, state = self._parts()
        return not any(e.free_symbols & state for e in parts)

    @property
    def linear(self) -> bool:
        """Linear in (q, q_dot) with no constant part: a matrix is then constant, a vector
        equals its Jacobians times the state (which the runtime may precompute)."""
        if self.interior.cols > 1:
            return self.constant
        parts, state = self._parts()
        for e in parts:
            gens = sorted(e.free_symbols & state, key=str)
            if not gens or not e.is_polynomial(*gens):
                return False
            poly = sp.Poly(e, *gens)
            if poly.total_degree() > 1 or poly.coeff_monomial(1) != 0:
                return False
        return True


@lru_cache(maxsize=None)
def kernels(variant: Variant) -> tuple[KernelExpr, ...]:
    """The element kernels of one variant by role (see generated/ancfpipe_kernels.h)."""
    terms = derive_terms(variant)
    assert terms.outflow_energy == sp.zeros(2, 8), "v_F - v_P must not depend on q_dot"
    assert terms.base_velocity_residue == sp.zeros(8, 2), "w_b_dot terms must cancel"
    _, wbdd_t = base_motion()
    # w_b_dot drops out exactly (shown above); w_b_ddot is the frame's inertial load.
    motion = {wbd[c]: 0 for c in range(2)} | {wbdd[c]: wbdd_t[c] for c in range(2)}

    def fix(m: sp.Matrix) -> sp.Matrix:
        return variant.specialise(m.subs(motion))

    raw = terms.inertia_rate - terms.inertia_gradient
    inertial = fix(raw).applyfunc(sp.expand)
    potential = terms.potential_force
    # f_nc: what the inertial terms leave without M a and the base load, plus dissipation
    nonconservative = (variant.specialise(raw.subs(FRAME_AT_REST).subs(AT_REST))
                       .applyfunc(sp.expand) + terms.dissipation_force)
    interior = inertial + potential + terms.dissipation_force
    end = fix(terms.outflow_momentum_end)
    start = fix(terms.outflow_momentum_start)
    zero8, zero64 = sp.zeros(8, 1), sp.zeros(8, 8)
    tangent = jacobian(potential, kin.q)

    out = [
        KernelExpr("residual", "residual", "none",
                   "r = M q_dd + C q_d + K q + N(q) - Q: the left side of eq. (2)", "(1), (2)",
                   interior, end, start),
        KernelExpr("jac_q", "residual", "q",
                   "dr/dq = K + K_T(q): tangent stiffness, with the flow's follower part", "(9)",
                   jacobian(inertial + terms.dissipation_force, kin.q) + tangent,
                   jacobian(end, kin.q), jacobian(start, kin.q)),
        KernelExpr("mass", "mass", "qdd", "M = dr/dq_dd: the constant mass matrix", "(3)",
                   jacobian(inertial, kin.qdd), zero64, zero64),
        KernelExpr("potential_force", "potential", "none",
                   "f_pot = dV/dq = -Q: every conservative force (the only nonlinear term)",
                   "(A.10)", potential, zero8, zero8),
        KernelExpr("potential_tangent", "potential", "q",
                   "d2V/dq2: symmetric tangent stiffness of the conservative forces", "(9)",
                   tangent, zero64, zero64),
        KernelExpr("nonconservative_force", "nonconservative", "none",
                   "f_nc(q, q_dot): the flow's Coriolis and follower forces", "(3), (A.7)",
                   nonconservative, end, start),
        KernelExpr("nonconservative_jac_q", "nonconservative", "q",
                   "d f_nc/dq = K_u: the flow's (follower) stiffness", "(3)",
                   jacobian(nonconservative, kin.q), jacobian(end, kin.q),
                   jacobian(start, kin.q)),
        KernelExpr("nonconservative_jac_qd", "nonconservative", "qd",
                   "d f_nc/dq_dot = dr/dq_dot = C: gyroscopic matrix of the flow", "(3)",
                   jacobian(nonconservative, kin.qd), jacobian(end, kin.qd),
                   jacobian(start, kin.qd)),
    ]
    if variant.flow:
        out.append(KernelExpr("jac_u", "residual", "param", "dr/du: for continuation in the "
                              "flow velocity", "(3)", interior.diff(u), end.diff(u),
                              start.diff(u), param="u"))
    law = LAWS[0]
    if variant.specialise(law.expr) != 0:
        out.append(KernelExpr("time_load", "time_load", "none",
                              "b = dr/d(w_b_dd) e: load per unit base acceleration along e",
                              "(A.5)", _base_direction(terms), zero8, zero8, law=law))
    out = tuple(k for k in out if not _is_zero(k))
    for k in out:
        assert k.role != "mass" or k.constant, "the mass matrix must be constant"
        assert k.role != "time_load" or k.constant, "a time-dependent load must not depend on q"
        assert k.role == "residual" or not any(kin.t in e.free_symbols for m in (
            k.interior, k.end, k.start) for e in m), f"{k.name}: t may enter only by a time law"
    return out


# q_dot = q_dd = 0 in the point quantities and the coordinates: the state at rest of eq. (7)
STATE_AT_REST = {s: 0 for s in (*v, *rpd, *acc, *kin.qd, *kin.qdd)}


def even_in(expr: sp.Expr, sym: sp.Symbol) -> bool:
    """expr(sym) - expr(-sym) == 0 identically (after expansion)."""
    if sym not in expr.free_symbols:
        return True
    return sp.expand(expr - expr.xreplace({sym: -sym})) == 0


@lru_cache(maxsize=None)
def static_even_in_u(variant: Variant) -> bool:
    """Whether the static residual r(q, u) = f_pot(q) + f_nc(q, 0) of eq. (7) is even in u:
    r(q, u) - r(q, -u) == 0 at rest (q_dot = q_dd = 0), checked on every interior and boundary
    part of the force kernels of the potential and non-conservative roles (the time loads do
    not enter the statics). Then the equilibria at -u are those at u, and the runtime may
    continue a static path in |u| (generated: ap_variant.static_even_u). True in the paper's
    model: the flow enters the statics as u^2 (centrifugal and follower terms), its Coriolis
    part u sqrt(beta) only with q_dot."""
    parts = [m for k in kernels(variant) if k.role in ("potential", "nonconservative")
             and k.wrt == "none" for m in (k.interior, k.end, k.start)]
    return all(even_in(e.xreplace(STATE_AT_REST), u) for m in parts for e in m)


def roles_of(density: sp.Matrix) -> tuple[str, ...]:
    """The roles of eq. (5) that a density of the kinetic terms of eq. (1) feeds, by the split
    kernels() makes: mass (terms in a), nonconservative (what is left at rest: a = w_b_dd = 0)
    and time_load (terms in w_b_dd)."""
    d = density.subs(FRAME_AT_REST)
    roles = []
    if any(sp.diff(e, acc[c]) != 0 for e in d for c in range(2)):
        roles.append("mass")
    if any(sp.expand(e) != 0 for e in d.subs(AT_REST)):
        roles.append("nonconservative")
    if any(sp.diff(e, wbdd[c]) != 0 for e in d for c in range(2)):
        roles.append("time_load")
    return tuple(roles)


def _base_direction(terms: Terms) -> sp.Matrix:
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
