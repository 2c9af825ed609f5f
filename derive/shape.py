# SPDX-License-Identifier: MIT
"""Cubic Hermite shape functions of the 2-node planar gradient-deficient ANCF element."""

from __future__ import annotations

import sympy as sp

xi = sp.Symbol("xi", real=True)  # x / l, 0 <= xi <= 1
l = sp.Symbol("l", positive=True)  # element parameter length


def hermite() -> list[sp.Expr]:
    """N_1..N_4 in xi: r(x) = N1 r_a + N2 r_a' + N3 r_b + N4 r_b' (each times the 2x2 identity)."""
    return [
        1 - 3 * xi**2 + 2 * xi**3,
        l * (xi - 2 * xi**2 + xi**3),
        3 * xi**2 - 2 * xi**3,
        l * (-(xi**2) + xi**3),
    ]


def hermite_dx(order: int) -> list[sp.Expr]:
    """Derivatives of N_a with respect to the element parameter x = xi l."""
    return [sp.expand(sp.diff(n, xi, order) / l**order) for n in hermite()]


def S_matrix(N: list[sp.Expr]) -> sp.Matrix:
    """The 2x8 matrix S = [N1 I, N2 I, N3 I, N4 I] from four scalar values."""
    S = sp.zeros(2, 8)
    for a, n in enumerate(N):
        S[0, 2 * a] = n
        S[1, 2 * a + 1] = n
    return S


def values_at(xi_value: sp.Expr) -> dict[str, list[sp.Expr]]:
    """Exact N, N', N'' at one point (used for the boundary terms at x = 0 and x = l)."""
    return {
        "N": [sp.simplify(n.subs(xi, xi_value)) for n in hermite()],
        "dN": [sp.simplify(n.subs(xi, xi_value)) for n in hermite_dx(1)],
        "ddN": [sp.simplify(n.subs(xi, xi_value)) for n in hermite_dx(2)],
    }
