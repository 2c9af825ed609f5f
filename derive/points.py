# SPDX-License-Identifier: MIT
"""Point terms at one node: springs to ground and a lumped rigid body, as point energies.

A point term is one more kind of term of eq. (1): not an integrand over an element but an
energy at one node, V(q_n) and T(q_n, q_n_dot), with q_n = [x, y, x', y'] the node's four
coordinates (position and slope). Its kernels have the element signature and the same roles
(mass, potential, time_load, residual) and names as the element kernels, so the runtime
composes them like the rest: a point is assembled as one more "element" whose coordinates
are those of its node (slots 0..3; slots 4..7 of the outputs are zero). Its ``ref`` holds the
node's reference coordinates q0_n (slots 0..3) and its constants (slots 4..8, POINT_CONSTANTS),
all dimensionless after eq. (4): stiffness in EI/L^3, rotational stiffness in EI/L, mass in
(M + m) L (pipe and fluid), rotary inertia in (M + m) L^3.

Energies (docs/model.md, "Point terms"):

    V = k_x (x - x0)^2/2 + k_y (y - y0)^2/2 + k_theta phi^2/2 - m gamma g.r
    phi = atan2(r0' x r', r0' . r')                 (the slope's rotation, any size)
    T = m |r_dot + w_b_dot|^2/2 + J |r_dot'|^2 / (2 g0),   g0 = |r0'|^2

The springs are to the ground of the moving frame (the base). phi, the signed angle between
the reference slope r0' and the slope r', is exact for rotations of any size below pi and
invariant to the stretch |r'|; a small-angle form (r0' x r' / |r0'|^2) would stiffen and then
soften with the rotation. The lumped mass is a rigid body at the node: it carries no fluid
(the fluid's momentum flux stays that of the pipe elements) and feels the frame's inertial load
and gravity like the pipe. Its rotary inertia is that of a director d = r'/|r0'|:
J |d_dot|^2/2 = J/2 (f^2 theta_dot^2 + f_dot^2) with f = |r'|/|r0'| the stretch, instead of
the exact J theta_dot^2/2 (``exact_rotary_kinetic``), which would make the mass matrix depend
on q (J n n^T/|r'|^4, n normal to r') and add velocity-quadratic forces. The difference is
J/2 ((f^2 - 1) theta_dot^2 + f_dot^2): relative 2 eps in the rotary term (eps the Green strain
at the node, about 1e-4 for Pi0 = 1e4) and an inertia on the stretch rate, which only the
axial modes feel; the mass matrix stays constant and the model stays valid for large rotation.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from . import kinematics as kin
from .lagrange import LAWS, Law, base_motion
from .params import symbols

P = symbols()
NODE = 4  # coordinates of a node: x, y, x', y'
q, qd, qdd, q0 = (c[:NODE] for c in (kin.q, kin.qd, kin.qdd, kin.q0))
wbd = sp.Matrix(sp.symbols("wbdx wbdy", real=True))  # base velocity (drops out, as for elements)
wbdd = sp.Matrix(sp.symbols("wbddx wbddy", real=True))


@dataclass(frozen=True)
class Constant:
    """A constant of a point term: its slot in ``ref``, name, unit scale and meaning."""

    slot: int
    name: str
    latex: str
    scale: str
    meaning: str

    @property
    def symbol(self) -> sp.Symbol:
        """The SymPy symbol of the constant (real)."""
        return sp.Symbol(f"pt_{self.name}", real=True)

    @property
    def c_enum(self) -> str:
        """The C enum constant naming the slot, e.g. ``AP_PT_KX``."""
        return "AP_PT_" + self.name.upper()


#: The slots of a point term's ref: the node's reference coordinates, then its constants.
REFERENCE_NAMES = ("x0", "y0", "x0p", "y0p")
POINT_CONSTANTS: tuple[Constant, ...] = (
    Constant(4, "kx", "k_x", "EI/L^3", "translational spring to ground along X"),
    Constant(5, "ky", "k_y", "EI/L^3", "translational spring to ground along Y"),
    Constant(6, "k_theta", r"k_\theta", "EI/L", "rotational spring on the slope's angle"),
    Constant(7, "mass", "m_p", "(M+m) L", "lumped mass (a rigid body, no fluid)"),
    Constant(8, "rotary_inertia", "J_p", "(M+m) L^3", "rotary inertia of the lumped mass"),
)
C = {c.name: c.symbol for c in POINT_CONSTANTS}
kx, ky, k_theta, m_p, J_p = (C[n] for n in ("kx", "ky", "k_theta", "mass", "rotary_inertia"))

r, rp = sp.Matrix(q[:2]), sp.Matrix(q[2:])
v, rpd = sp.Matrix(qd[:2]), sp.Matrix(qd[2:])
r0, r0p = sp.Matrix(q0[:2]), sp.Matrix(q0[2:])
g0 = kin.metric(r0p)


def rotation() -> sp.Expr:
    """phi = atan2(r0' x r', r0' . r'): the slope's signed rotation from the reference, exact
    for |phi| < pi and independent of the stretch |r'|."""
    return sp.atan2(kin.cross(r0p, rp), (r0p.T * rp)[0, 0])


def potential() -> sp.Expr:
    """V of the point: springs to ground and the weight of the lumped mass."""
    d = r - r0
    springs = kx * d[0] ** 2 / 2 + ky * d[1] ** 2 / 2 + k_theta * rotation() ** 2 / 2
    weight = -m_p * P["gamma"] * (P["gx"] * r[0] + P["gy"] * r[1])  # as gravity_density
    return springs + weight


def kinetic() -> sp.Expr:
    """T of the lumped rigid body: translation with the frame, rotary inertia of the
    director r'/|r0'| (constant mass; see the module docstring)."""
    return m_p * kin.norm2(v + wbd) / 2 + J_p * kin.norm2(rpd) / (2 * g0)


def exact_rotary_kinetic() -> sp.Expr:
    """J theta_dot^2/2 with theta_dot = (r' x r_dot')/|r'|^2 (not used: q-dependent mass)."""
    return J_p * (kin.cross(rp, rpd) / kin.metric(rp)) ** 2 / 2


def _time_derivative(expr: sp.Expr) -> sp.Expr:
    """d/dt of a function of the node's coordinates, rates and the base velocity."""
    out = sum(sp.diff(expr, a) * b for a, b in zip(q, qd))
    out += sum(sp.diff(expr, a) * b for a, b in zip(qd, qdd))
    return out + sum(sp.diff(expr, wbd[c]) * wbdd[c] for c in range(2))


def _pad(vec: list[sp.Expr]) -> sp.Matrix:
    """A node's 4 entries as the 8 outputs of an element kernel (slots 4..7 zero)."""
    return sp.Matrix(list(vec) + [0] * (8 - NODE))


def _jac(vec: sp.Matrix, coords) -> sp.Matrix:
    """d vec/d coords on the node's slots, padded to 8 x 8 (row-major d r_i/d y_j)."""
    J = sp.zeros(8, 8)
    for i in range(NODE):
        for j in range(NODE):
            J[i, j] = sp.diff(vec[i], coords[j])
    return J


@dataclass(frozen=True)
class PointVariant:
    """A point term with (base) or without the frame's inertial load."""

    base: bool

    @property
    def name(self) -> str:
        """point_base or point_none: the C prefix of the variant's own kernels."""
        return "point_base" if self.base else "point_none"


@dataclass(frozen=True)
class PointKernel:
    """One point kernel: role and derivative as the element kernels' (lagrange.ROLES)."""

    name: str
    role: str
    wrt: str
    doc: str
    eq: str
    expr: sp.Matrix
    law: Law | None = None  # the time law of a time_load kernel

    @property
    def size(self) -> int:
        """8 or 64 outputs."""
        return self.expr.rows * self.expr.cols

    @property
    def constant(self) -> bool:
        """Independent of the state and of t."""
        state = set(kin.q) | set(kin.qd) | set(kin.qdd) | {kin.t}
        return not any(e.free_symbols & state for e in self.expr)

    @property
    def linear(self) -> bool:
        """As lagrange.KernelExpr.linear: a constant matrix (vectors here are not linear)."""
        return self.expr.cols > 1 and self.constant


def lagrange_terms(variant: PointVariant) -> tuple[sp.Matrix, sp.Matrix]:
    """(d/dt dT/dq_dot - dT/dq, dV/dq) of the node, eq. (1), with w_b_dot = 0 (it drops out:
    T is linear in it through m r_dot.w_b_dot, whose Lagrange term is m w_b_dd) and w_b_dd the
    base motion's (zero without excitation)."""
    T, V = kinetic(), potential()
    inertial = [_time_derivative(sp.diff(T, b)) - sp.diff(T, a) for a, b in zip(q, qd)]
    _, wbdd_t = base_motion()
    motion = {wbd[c]: 0 for c in range(2)}
    motion |= {wbdd[c]: (wbdd_t[c] if variant.base else 0) for c in range(2)}
    inertial = sp.Matrix([sp.expand(e.subs(motion)) for e in inertial])
    return inertial, sp.Matrix([sp.diff(V, a) for a in q])


@lru_cache(maxsize=None)
def kernels(variant: PointVariant) -> tuple[PointKernel, ...]:
    """The point kernels of one variant, by role (names as the element kernels')."""
    inertial, force = lagrange_terms(variant)
    tangent = _jac(force, q)
    mass = _jac(inertial, qdd)
    out = [
        PointKernel("residual", "residual", "none", "r = M q_dd + dV/dq (+ m w_b_dd e) at the "
                    "node: the point's part of eq. (2)", "(1), (2)", _pad(inertial + force)),
        PointKernel("jac_q", "residual", "q", "dr/dq = d2V/dq2 at the node", "(9)", tangent),
        PointKernel("mass", "mass", "qdd", "M: diag(m, m, J/g0, J/g0), constant", "(1)", mass),
        PointKernel("potential_force", "potential", "none", "dV/dq: springs and weight",
                    "(1)", _pad(force)),
        PointKernel("potential_tangent", "potential", "q", "d2V/dq2: symmetric", "(9)",
                    tangent),
    ]
    if variant.base:
        e = sp.Matrix([P["ex"], P["ey"]])
        raw = [_time_derivative(sp.diff(kinetic(), b)) for b in qd]
        load = [sum(sp.diff(raw[i], wbdd[c]) * e[c] for c in range(2)) for i in range(NODE)]
        out.append(PointKernel("time_load", "time_load", "none", "b = m e: the lumped mass's "
                               "load per unit base acceleration along e", "(A.5)", _pad(load),
                               law=LAWS[0]))
    for k in out:
        assert k.role != "mass" or k.constant, "the point's mass matrix must be constant"
        assert k.role != "time_load" or k.constant
        assert k.role == "residual" or kin.t not in set().union(*(e.free_symbols
                                                                 for e in k.expr))
    return tuple(out)


POINT_VARIANTS: tuple[PointVariant, ...] = (PointVariant(base=False), PointVariant(base=True))
