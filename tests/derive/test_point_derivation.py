# SPDX-License-Identifier: MIT
"""The point terms' derivation (derive/points.py) and their C kernels against a reference
written here from the energies in the node's coordinates (the PyDy pattern), and the
rotary-inertia choice: the director form J |r_dot'|^2 / (2 g0) against the exact
J theta_dot^2 / 2 (docs/model.md, "Point terms")."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from ancfpipe import _core
from element_cases import P_ALL_TERMS, SLOT, parameters

sp = pytest.importorskip("sympy")

from ancfpipe.derive import points  # noqa: E402
from ancfpipe.derive.params import PARAMS  # noqa: E402

pytestmark = pytest.mark.derive

P = parameters(P_ALL_TERMS, gamma=0.7, gx=0.6, gy=-0.8)
T_EVAL = 0.37


def test_director_inertia_differs_from_the_exact_one_by_the_stretch_terms():
    """With r' = f (cos theta, sin theta) (any f(t), theta(t)) and |r0'| = 1: the kinetic
    energy of derive/points.py's rotary inertia is J/2 (f^2 theta_dot^2 + f_dot^2), the exact
    one J theta_dot^2/2; so they differ by J/2 ((f^2 - 1) theta_dot^2 + f_dot^2), which is 0
    at f = 1, f_dot = 0 (the linear theory about a stress-free state) and relative 2 eps
    (eps = (f^2 - 1)/2, the Green strain) in the rotary term otherwise."""
    t = sp.Symbol("t", real=True)
    f, th = sp.Function("f")(t), sp.Function("theta")(t)
    J = points.J_p
    slope = [f * sp.cos(th), f * sp.sin(th)]
    subs = {points.rp[0]: slope[0], points.rp[1]: slope[1],
            points.rpd[0]: sp.diff(slope[0], t), points.rpd[1]: sp.diff(slope[1], t),
            points.r0p[0]: 1, points.r0p[1]: 0}
    rotary = points.kinetic().subs(points.m_p, 0).subs(subs)
    exact = points.exact_rotary_kinetic().subs(subs)
    fd, thd = sp.diff(f, t), sp.diff(th, t)
    assert sp.simplify(rotary - J / 2 * (f**2 * thd**2 + fd**2)) == 0
    assert sp.simplify(exact - J / 2 * thd**2) == 0
    assert sp.simplify(rotary - exact - J / 2 * ((f**2 - 1) * thd**2 + fd**2)) == 0


def test_the_point_mass_matrix_is_constant_and_the_exact_one_is_not():
    """The reason for the choice: d2/dqd2 of the director form is constant; of the exact
    J theta_dot^2/2 it is J n n^T / |r'|^4 (n = (-r'_y, r'_x)), which depends on q."""
    qd = points.rpd
    director = sp.hessian(points.kinetic(), list(qd))
    exact = sp.hessian(points.exact_rotary_kinetic(), list(qd))
    assert not director.free_symbols & set(points.q)
    n = sp.Matrix([-points.rp[1], points.rp[0]])
    expect = points.J_p * n * n.T / (points.rp.T * points.rp)[0, 0] ** 2
    assert (exact - expect).applyfunc(sp.simplify) == sp.zeros(2, 2)


@functools.lru_cache(maxsize=None)
def reference():
    """Lambdified residual (4), d/dq (4 x 4), d/dqdd (4 x 4) of the node, written here:
    V = kx (x - x0)^2/2 + ky (y - y0)^2/2 + k_theta phi^2/2 - m gamma (gx x + gy y), phi the
    angle from r0' to r' (atan2 of cross and dot), T = m |v + w_b_dot|^2/2
    + J |r_dot'|^2/(2 |r0'|^2), w_b = d0 sin(omega t) e, eq. (1) by sympy.diff in the
    coordinates and the total time derivative (w_b_dot kept: it must drop out)."""
    t = sp.Symbol("t", real=True)
    q = sp.symbols("a0:4", real=True)
    qd = sp.symbols("b0:4", real=True)
    qdd = sp.symbols("c0:4", real=True)
    X = sp.symbols("X0:4", real=True)
    kx, ky, kt, m, J = sp.symbols("kx ky kt m J", real=True)
    p = {prm.name: sp.Symbol(prm.name, real=True) for prm in PARAMS}
    cross = X[2] * q[3] - X[3] * q[2]
    dot = X[2] * q[2] + X[3] * q[3]
    V = (kx * (q[0] - X[0]) ** 2 / 2 + ky * (q[1] - X[1]) ** 2 / 2
         + kt * sp.atan2(cross, dot) ** 2 / 2 - m * p["gamma"] * (p["gx"] * q[0] + p["gy"] * q[1]))
    wb = [p["d0"] * sp.sin(p["omega"] * t) * p[c] for c in ("ex", "ey")]
    T = (m * ((qd[0] + sp.diff(wb[0], t)) ** 2 + (qd[1] + sp.diff(wb[1], t)) ** 2) / 2
         + J * (qd[2] ** 2 + qd[3] ** 2) / (2 * (X[2] ** 2 + X[3] ** 2)))

    def ddt(F):
        return (sum(sp.diff(F, a) * b for a, b in zip(q, qd))
                + sum(sp.diff(F, a) * b for a, b in zip(qd, qdd)) + sp.diff(F, t))

    r = sp.Matrix([ddt(sp.diff(T, qd[i])) - sp.diff(T, q[i]) + sp.diff(V, q[i])
                   for i in range(4)])
    out = list(r) + list(r.jacobian(q)) + list(r.jacobian(qdd))
    args = [q, qd, qdd, X, (kx, ky, kt, m, J), [p[prm.name] for prm in PARAMS], t]
    return sp.lambdify(args, out, "numpy")


def _ref_values(q, qd, qdd, ref, p):
    f = reference()
    vals = np.array(f(q[:4], qd[:4], qdd[:4], ref[:4], ref[4:9], p, T_EVAL), dtype=float)
    return vals[:4], vals[4:20].reshape(4, 4), vals[20:36].reshape(4, 4)


@pytest.mark.parametrize("variant", _core.point_variant_names())
@pytest.mark.parametrize("rotation", [0.3, 2.4, -1.7])
def test_point_kernels_match_the_reference(variant, rotation, rng, rule):
    """residual, jac_q and mass of the C point kernels against the reference (1e-12), with
    the base load only in point_base (d0 = 0 in the reference for point_none)."""
    names = _core.point_ref_names()
    values = dict(x0=0.2, y0=-0.4, x0p=0.28, y0p=0.96, kx=2.0, ky=5.0, k_theta=3.0, mass=0.7,
                  rotary_inertia=0.05)
    ref = np.array([values[n] for n in names])
    c, s = math.cos(rotation), math.sin(rotation)
    q = np.r_[ref[:2] + 0.2 * rng.standard_normal(2),
              1.1 * np.array([[c, -s], [s, c]]) @ ref[2:4], np.zeros(4)]
    qd, qdd = rng.standard_normal(8), rng.standard_normal(8)
    p = P if variant == "point_base" else parameters(P, d0=0.0)
    assert p[SLOT["d0"]] != 0 or variant == "point_none"
    r, dq, dqdd = _ref_values(q, qd, qdd, ref, p)
    for name, expect in (("residual", r), ("jac_q", dq), ("mass", dqdd)):
        got = _core.element_kernel(variant, name, q, qd, qdd, ref, p, T_EVAL, *rule)
        got = got[:4] if got.ndim == 1 else got[:4, :4]
        assert np.abs(got - expect).max() <= 1e-12 * np.abs(expect).max(), (variant, name)
