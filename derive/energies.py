# SPDX-License-Identifier: MIT
"""Energies per unit reference arc length, dimensionless (A.5, A.6, A.8 scaled by eq. 4).

All densities are per unit *reference arc length* s0; the element integral is
int_0^l (.) sqrt(g0) dx, with sqrt(g0) = |r0'| (docs: the integration measure).
Mass and stiffness are scaled by (m + M) and EI: the pipe carries (1 - beta), the fluid beta.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import kinematics as kin
from .params import symbols

P = symbols()
u, beta, Pi0 = P["u"], P["beta"], P["Pi0"]
U = sp.Symbol("U", positive=True)  # u / sqrt(beta): fluid speed in units of L/T0, eliminated below


@dataclass(frozen=True)
class Reference:
    """Reference geometry at the point: r0', r0'', g0 = |r0'|^2 and kappa0 (eq. A.8)."""

    r_p: sp.Matrix
    r_pp: sp.Matrix

    @property
    def g0(self) -> sp.Expr:
        return kin.metric(self.r_p)

    @property
    def jacobian(self) -> sp.Expr:
        """ds0/dx = sqrt(g0)."""
        return sp.sqrt(self.g0)

    @property
    def kappa0(self) -> sp.Expr:
        return kin.signed_curvature(self.r_p, self.r_pp)


STRAIGHT = Reference(sp.Matrix([1, 0]), sp.Matrix([0, 0]))  # g0 = 1, kappa0 = 0


def pipe_velocity(v_rel: sp.Matrix, wb_dot: sp.Matrix) -> sp.Matrix:
    """v_P = S q_dot + w_b_dot (A.2): the frame moves with the base."""
    return v_rel + wb_dot


def fluid_velocity(vP: sp.Matrix, r_p: sp.Matrix, ref: Reference) -> sp.Matrix:
    """v_F = v_P + U f tau = v_P + U r'/|r0'| (A.3, A.4)."""
    return vP + U * r_p / ref.jacobian


def _eliminate_U(expr: sp.Expr) -> sp.Expr:
    """Replace beta U by u sqrt(beta) and beta U^2 by u^2 (eq. 4) after expanding."""
    return sp.expand(sp.expand(expr).subs(U, u / sp.sqrt(beta)))


def kinetic(vP: sp.Matrix, vF: sp.Matrix) -> sp.Expr:
    """T per unit reference length: (1-beta)|v_P|^2/2 + beta|v_F|^2/2 (A.5)."""
    return _eliminate_U((1 - beta) * (vP.T * vP)[0, 0] / 2 + beta * (vF.T * vF)[0, 0] / 2)


def fluid_kinetic(vF: sp.Matrix) -> sp.Expr:
    """T' of the fluid per unit fluid mass-per-length, |v_F|^2 / 2 (A.6, rho_F A_F -> beta)."""
    return (vF.T * vF)[0, 0] / 2


def strain_energy(r_p: sp.Matrix, r_pp: sp.Matrix, ref: Reference) -> sp.Expr:
    """U_el per unit reference length: Pi0 eps^2/2 + (kappa - kappa0)^2/2 (A.8, EI -> 1)."""
    eps = kin.green_strain(r_p, ref.g0)
    kappa = kin.signed_curvature(r_p, r_pp)
    return Pi0 * eps**2 / 2 + (kappa - ref.kappa0) ** 2 / 2
