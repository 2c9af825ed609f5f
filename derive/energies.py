# SPDX-License-Identifier: MIT
"""Energies per unit reference arc length, dimensionless (A.5, A.6, A.8 scaled by eq. 4).

All densities are per unit *reference arc length* s0; the element integral is
int_0^l (.) sqrt(g0) dx, with sqrt(g0) = |r0'| (docs: the integration measure).
Mass and stiffness are scaled by (m + M) and EI: the pipe carries (1 - beta), the fluid beta.

A new term of the model is one entry here: a potential energy density in POTENTIALS (it
reaches the conservative force and its tangent, hence statics, eigen analysis and dynamics) or
a Rayleigh dissipation density in DISSIPATIONS (the non-conservative force). Each is written in
the named point quantities of ``Point`` (docs/extending.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy as sp

from . import kinematics as kin
from .params import symbols

P = symbols()
u, beta, Pi0 = P["u"], P["beta"], P["Pi0"]
U = sp.Symbol("U", positive=True)  # u / sqrt(beta): fluid speed in units of L/T0, eliminated below


@dataclass(frozen=True)
class Reference:
    """Reference geometry at the point: r0', r0'', g0 = |r0'|^2, kappa0 and r0 (eq. A.8)."""

    r_p: sp.Matrix
    r_pp: sp.Matrix
    r: sp.Matrix = field(default_factory=lambda: kin.r0)  # S q0, a point quantity in every variant

    @property
    def g0(self) -> sp.Expr:
        """|r0'|^2, the reference metric."""
        return kin.metric(self.r_p)

    @property
    def jacobian(self) -> sp.Expr:
        """ds0/dx = sqrt(g0)."""
        return sp.sqrt(self.g0)

    @property
    def kappa0(self) -> sp.Expr:
        """The signed reference curvature."""
        return kin.signed_curvature(self.r_p, self.r_pp)


STRAIGHT = Reference(sp.Matrix([1, 0]), sp.Matrix([0, 0]))  # g0 = 1, kappa0 = 0
CURVED = Reference(kin.r0p, kin.r0pp)


@dataclass(frozen=True)
class Point:
    """The named quantities at one point that an energy density may use.

    r, r0: current and reference position; rp, rpp: r', r''; v, rpd: S q_dot and S' q_dot
    (velocity relative to the moving frame and its slope rate); eps: Green strain; kappa,
    kappa0: signed curvature now and in the reference (A.4, A.9).
    """

    r: sp.Matrix
    r0: sp.Matrix
    rp: sp.Matrix
    rpp: sp.Matrix
    v: sp.Matrix
    rpd: sp.Matrix
    eps: sp.Expr
    kappa: sp.Expr
    kappa0: sp.Expr


def point(ref: Reference) -> Point:
    """The point quantities of the derivation (symbols chained to the coordinates)."""
    return Point(kin.r, ref.r, kin.rp, kin.rpp, kin.v, kin.rpd, kin.green_strain(kin.rp, ref.g0),
                 kin.signed_curvature(kin.rp, kin.rpp), ref.kappa0)


def named_point() -> Point:
    """The same quantities as plain symbols, to print a density in its named form."""
    eps, kappa, kappa0 = sp.symbols("varepsilon kappa kappa_0", real=True)
    return Point(kin.r, kin.r0, kin.rp, kin.rpp, kin.v, kin.rpd, eps, kappa, kappa0)


@dataclass(frozen=True)
class Energy:
    """One energy density per unit reference length, written in the quantities of ``Point``."""

    name: str
    eq: str
    meaning: str
    density: Callable[[Point], sp.Expr]


def elastic_density(p: Point) -> sp.Expr:
    """U_el per unit reference length: Pi0 eps^2/2 + (kappa - kappa0)^2/2 (A.8, EI -> 1)."""
    return Pi0 * p.eps**2 / 2 + (p.kappa - p.kappa0) ** 2 / 2


def gravity_density(p: Point) -> sp.Expr:
    """Weight of pipe and fluid: -gamma g.r per unit reference length, g the unit direction
    of gravity (the mass per length M + m is the unit of mass, eq. 4)."""
    return -P["gamma"] * (P["gx"] * p.r[0] + P["gy"] * p.r[1])


# Every conservative term: the potential force is d/dq of their sum (integrated over ds0).
POTENTIALS: tuple[Energy, ...] = (
    Energy("elastic", "(A.8)", "strain energy: axial Pi0 eps^2/2 and bending (kappa - kappa0)^2/2",
           elastic_density),
    Energy("gravity", "(docs/model.md)", "weight of pipe and fluid: -gamma g.r", gravity_density),
)
# Rayleigh dissipation densities: the force is d/dq_dot of their sum (none in the paper's model).
DISSIPATIONS: tuple[Energy, ...] = ()


def pipe_velocity(v_rel: sp.Matrix, wb_dot: sp.Matrix) -> sp.Matrix:
    """v_P = S q_dot + w_b_dot (A.2): the frame moves with the base."""
    return v_rel + wb_dot


def fluid_velocity(vP: sp.Matrix, r_p: sp.Matrix, jacobian: sp.Expr) -> sp.Matrix:
    """v_F = v_P + U f tau = v_P + U r'/|r0'| (A.3, A.4); jacobian = |r0'| = sqrt(g0)."""
    return vP + U * r_p / jacobian


def _eliminate_U(expr: sp.Expr) -> sp.Expr:
    """Replace beta U by u sqrt(beta) and beta U^2 by u^2 (eq. 4) after expanding."""
    return sp.expand(sp.expand(expr).subs(U, u / sp.sqrt(beta)))


def kinetic_density(vP: sp.Matrix, vF: sp.Matrix) -> sp.Expr:
    """T per unit reference length, unexpanded: (1-beta)|v_P|^2/2 + beta|v_F|^2/2 (A.5)."""
    return (1 - beta) * kin.norm2(vP) / 2 + beta * kin.norm2(vF) / 2


def kinetic(vP: sp.Matrix, vF: sp.Matrix) -> sp.Expr:
    """T of (A.5) expanded, with U eliminated (eq. 4)."""
    return _eliminate_U(kinetic_density(vP, vF))


def fluid_kinetic(vF: sp.Matrix) -> sp.Expr:
    """T' of the fluid per unit fluid mass-per-length, |v_F|^2 / 2 (A.6, rho_F A_F -> beta)."""
    return kin.norm2(vF) / 2


def strain_energy(r_p: sp.Matrix, r_pp: sp.Matrix, ref: Reference) -> sp.Expr:
    """U_el of (A.8) at the point from r', r'' and the reference."""
    return elastic_density(Point(kin.r, ref.r, r_p, r_pp, kin.v, kin.rpd,
                                 kin.green_strain(r_p, ref.g0), kin.signed_curvature(r_p, r_pp),
                                 ref.kappa0))
