# SPDX-License-Identifier: MIT
"""Kinematics at one point of the element: r', r'', stretch, Green strain, signed curvature."""

from __future__ import annotations

import sympy as sp

# Values of the shape functions and their x-derivatives at the current quadrature point.
N = sp.symbols("N0:4", real=True)
dN = sp.symbols("dN0:4", real=True)
ddN = sp.symbols("ddN0:4", real=True)

# Element coordinates: current, rates, accelerations and the reference (stress-free) ones.
q = sp.symbols("q_0:8", real=True)
qd = sp.symbols("qd_0:8", real=True)
qdd = sp.symbols("qdd_0:8", real=True)
q0 = sp.symbols("X_0:8", real=True)  # the paper's q0
t = sp.Symbol("t", real=True)  # dimensionless time tau

# Point quantities: independent symbols at the point, chained to the coordinates by
# derive/lagrange.py (CHAIN). Position, slope and curvature vector of the current centre line,
# the velocity relative to the frame and its slope rate, the acceleration, and the reference.
r = sp.Matrix(sp.symbols("rx ry", real=True))  # S q
rp = sp.Matrix(sp.symbols("rpx rpy", real=True))  # S' q
rpp = sp.Matrix(sp.symbols("rppx rppy", real=True))  # S'' q
v = sp.Matrix(sp.symbols("vx vy", real=True))  # S q_dot
rpd = sp.Matrix(sp.symbols("rpdx rpdy", real=True))  # S' q_dot
acc = sp.Matrix(sp.symbols("ax ay", real=True))  # S q_dd
r0 = sp.Matrix(sp.symbols("r0x r0y", real=True))  # S q0
r0p = sp.Matrix(sp.symbols("r0px r0py", real=True))  # S' q0
r0pp = sp.Matrix(sp.symbols("r0ppx r0ppy", real=True))  # S'' q0


def cross(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    """Z component of the planar cross product a x b."""
    return a[0] * b[1] - a[1] * b[0]


def norm2(a: sp.Matrix) -> sp.Expr:
    """|a|^2 = a^T a."""
    return (a.T * a)[0, 0]


def metric(r_p: sp.Matrix) -> sp.Expr:
    """g = r'^T r' (for the reference, g0 = q0^T S'^T S' q0)."""
    return norm2(r_p)


def green_strain(r_p: sp.Matrix, g0: sp.Expr) -> sp.Expr:
    """epsilon = (f^2 - 1)/2 with the stretch f = |r'|/|r0'| (A.4, A.9)."""
    return (metric(r_p) / g0 - 1) / 2


def signed_curvature(r_p: sp.Matrix, r_pp: sp.Matrix) -> sp.Expr:
    """kappa = (r' x r'')_z / |r'|^3, signed (A.9 prints |.|, which is wrong: docs/model.md,
    "Signed curvature")."""
    return cross(r_p, r_pp) / metric(r_p) ** sp.Rational(3, 2)
