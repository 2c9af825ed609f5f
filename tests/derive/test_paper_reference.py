# SPDX-License-Identifier: MIT
"""The compiled element kernels against the paper's Appendix A, written here without derive/.

Nothing of ``ancfpipe.derive`` is imported: the shape functions, kinematics, energies and the
Lagrange terms below are written again from Zhou et al. (2021), Appendix A, with the settled
fixes of docs/model.md, "Bending term of (A.10)", "Signed curvature", "Integration measure",
"Outflow terms" and "Base-velocity terms":

    r = S q + w_b e,  v_P = S q_dot + w_b_dot e                          (A.1, A.2)
    v_F = v_P + U f tau = v_P + U r'/|r0'|                               (A.3, A.4)
    T   = (1 - beta) |v_P|^2 / 2 + beta |v_F|^2 / 2   per unit ds0       (A.5)
    T'  = |v_F|^2 / 2   (per unit fluid mass)                             (A.6)
    U_el = Pi0 eps^2 / 2 + (kappa - kappa0)^2 / 2     per unit ds0       (A.8)
    eps = (f^2 - 1) / 2,  kappa = (r' x r'')_z / |r'|^3 (signed)         (A.9)
    r_e = int (d/dt dT/dq_dot - dT/dq + dU_el/dq) ds0 + [beta U dT'/dq_dot]_0^l      (1), (A.7)

with ds0 = |r0'| dx (reference arc length), Q = -dU_el/dq (no 1/2 in A.10), beta U = u
sqrt(beta) and beta U^2 = u^2 (eq. 4). The expressions are SymPy in the 8 element coordinates
q, q_dot, q_dd (the shape-function values at a point are constants), differentiated directly
by those coordinates, integrated with the same Gauss rule as the C, and compared with every
kernel through ``ancfpipe._core.element_kernel``. The tolerance is round-off: 1e-11 of the
largest entry (the C and NumPy evaluate the same sums in a different order).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from ancfpipe import _core
from element_cases import CASES, RESIDUAL_JACOBIANS, SLOT, P, masked, parameters, states

sp = pytest.importorskip("sympy")

#: What the reference computes -> the compiled kernel, found by its role in eq. (5) and its
#: derivative in the generated tables (the one place that names the kernels).
KERNEL = {
    "residual": "residual",  # r_e(q, q_dot, q_dd, t), eq. (1)
    "dr_dq": RESIDUAL_JACOBIANS["q"],
    "dr_dqd": RESIDUAL_JACOBIANS["qd"],  # C: d f_nc/dq_dot (only f_nc depends on q_dot)
    "dr_dqdd": RESIDUAL_JACOBIANS["qdd"],  # M
    "dr_du": _core.kernel_name("residual", "u"),
    "dU_dq": _core.kernel_name("potential"),  # dU_el/dq = -Q, (A.10): the potential force
    "d2U_dq2": _core.kernel_name("potential", "q"),  # its tangent
    "K_u": _core.kernel_name("nonconservative", "q"),  # K_u = dr/dq - the potential tangent
    "dr_dwbdd": next(k["name"] for k in _core.kernel_table("curved_flow_base")
                     if k["role"] == "time_load"),  # dr / d(w_b_dd): the base motion's load
}
MATRIX_ROLES = ("dr_dq", "dr_dqd", "dr_dqdd", "d2U_dq2", "K_u")
#: The parameters of Appendix A, in the order appendix_a() takes them.
APPENDIX_PARAMETERS = ("u", "beta", "Pi0", "d0", "omega", "ex", "ey")

ROUNDOFF = 1e-11  # max |C - reference| <= ROUNDOFF * max |reference|
T_EVAL = 0.37  # omega t = 6.475: both sin and cos of the base motion clearly non-zero
GAUSS = (5, 7)  # the runtime default and a finer rule (the C takes the rule at run time)


# --- the cubic Hermite element (NumPy; Gerstmayr's planar gradient-deficient ANCF element) ----

def hermite(xi: np.ndarray, l: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N, dN/dx, d2N/dx2 at the points xi = x / l, each (4, n); r = sum_a N_a (r_a, r_a', r_b,
    r_b')_a, the element coordinates being [r_a, r_a', r_b, r_b'] (8)."""
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    N = np.array([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, l * (xi**3 - xi**2)])
    dN = np.array([(6 * xi**2 - 6 * xi) / l, 1 - 4 * xi + 3 * xi**2,
                   (6 * xi - 6 * xi**2) / l, 3 * xi**2 - 2 * xi])
    ddN = np.array([(12 * xi - 6) / l**2, (6 * xi - 4) / l, (6 - 12 * xi) / l**2,
                    (6 * xi - 2) / l])
    return N, dN, ddN


def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1) / 2, w / 2


# --- Appendix A in SymPy ----------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def appendix_a():
    """Lambdified (interior density per unit x, outflow term) in the element coordinates.

    Both take (q, qd, qdd, q0, p, wd, wdd, n, dn, ddn): p the values of
    APPENDIX_PARAMETERS [u, beta, Pi0, d0, omega, ex, ey], wd and wdd the base velocity and
    acceleration along e,
    n, dn, ddn the shape-function values at the point. Each returns, concatenated: the residual
    (8), d/dq, d/dq_dot, d/dq_dd (64 each), d/du (8), d/d(w_b_dd) (8), and for the interior
    also dU_el/dq (8) and its Hessian (64).
    """
    q, qd, qdd, q0 = (sp.Matrix(sp.symbols(f"{k}0:8", real=True)) for k in ("q", "qd", "qdd", "X"))
    u, beta, Pi0, d0, omega, ex, ey = sp.symbols("u beta Pi0 d0 omega ex ey", real=True)
    U = sp.Symbol("U", positive=True)
    wd, wdd = sp.symbols("wd wdd", real=True)
    n, dn, ddn = (sp.symbols(f"{k}0:4", real=True) for k in ("n", "dn", "ddn"))

    def S(values):  # 2 x 8, S = [N1 I, N2 I, N3 I, N4 I]
        return sp.Matrix(2, 8, lambda i, j: values[j // 2] if j % 2 == i else 0)

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    e = sp.Matrix([ex, ey])
    rp, rpp, r0p, r0pp = S(dn) * q, S(ddn) * q, S(dn) * q0, S(ddn) * q0
    ds0 = sp.sqrt(r0p.dot(r0p))  # ds0 / dx = |r0'|
    vP = S(n) * qd + wd * e  # (A.2)
    vF = vP + U * rp / ds0  # (A.3), (A.4): U f tau = U r' / |r0'|
    T = (1 - beta) * vP.dot(vP) / 2 + beta * vF.dot(vF) / 2  # (A.5), per unit ds0
    T_fluid = vF.dot(vF) / 2  # (A.6), per unit fluid mass
    f2 = rp.dot(rp) / r0p.dot(r0p)
    eps = (f2 - 1) / 2  # (A.9): Green strain
    kappa = cross(rp, rpp) / rp.dot(rp) ** sp.Rational(3, 2)  # signed curvature
    kappa0 = cross(r0p, r0pp) / r0p.dot(r0p) ** sp.Rational(3, 2)
    U_el = Pi0 * eps**2 / 2 + (kappa - kappa0) ** 2 / 2  # (A.8), per unit ds0, EI -> 1

    def d_dt(F):  # total time derivative along (q, qd, wd)
        return (sum(F.diff(a) * b for a, b in zip(q, qd))
                + sum(F.diff(a) * b for a, b in zip(qd, qdd)) + F.diff(wd) * wdd)

    def eq4(expr):  # beta U -> u sqrt(beta), beta U^2 -> u^2
        return sp.expand(sp.expand(expr).subs(U, u / sp.sqrt(beta)))

    # The 4th term of (1): v_F - v_P does not depend on q_dot (paper, after A.4).
    assert (vF - vP).jacobian(list(qd)).is_zero_matrix
    elastic = sp.Matrix([(U_el * ds0).diff(c) for c in q])
    inertial = sp.Matrix([eq4(d_dt(T.diff(qd[i])) - T.diff(q[i])) for i in range(8)]) * ds0
    outflow = sp.Matrix([eq4(beta * U * T_fluid.diff(c)) for c in qd])  # (A.7), flux beta U

    def derivatives(vec):
        out = list(vec)
        for coords in (q, qd, qdd):
            out += list(vec.jacobian(list(coords)))  # row-major: J[i, j] = d vec_i / d y_j
        return out + list(vec.diff(u)) + list(vec.diff(wdd))

    args = [q, qd, qdd, q0, [u, beta, Pi0, d0, omega, ex, ey], wd, wdd, n, dn, ddn]
    cse = functools.partial(sp.cse, order="none")
    interior = derivatives(inertial + elastic) + list(elastic) + list(elastic.jacobian(list(q)))
    return (sp.lambdify(args, interior, "numpy", cse=cse),
            sp.lambdify(args, derivatives(outflow), "numpy", cse=cse))


def _stack(values, n: int) -> np.ndarray:
    """Lambdified lists mix scalars (constant entries) and arrays (n points): (entries, n)."""
    return np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in values])


def reference(y, ref, p, rule, t: float = T_EVAL) -> dict[str, np.ndarray]:
    """Every kernel role of one element from Appendix A: sum_g w_g l f(x_g) + [outflow]_0^l."""
    interior_f, outflow_f = appendix_a()
    x, w = rule
    q0, l = ref[:8], ref[8]
    d0, omega = p[SLOT["d0"]], p[SLOT["omega"]]
    wd, wdd = d0 * omega * np.cos(omega * t), -d0 * omega**2 * np.sin(omega * t)
    common = (*y, q0, [p[SLOT[name]] for name in APPENDIX_PARAMETERS], wd, wdd)
    total = _stack(interior_f(*common, *hermite(x, l)), x.size) @ (w * l)
    ends = [np.asarray(outflow_f(*common, *(a[:, 0] for a in hermite(xi, l))), dtype=float)
            for xi in (1.0, 0.0)]
    total[:ends[0].size] += ends[0] - ends[1]
    out, k = {}, 0
    for role, size in (("residual", 8), ("dr_dq", 64), ("dr_dqd", 64), ("dr_dqdd", 64),
                       ("dr_du", 8), ("dr_dwbdd", 8), ("dU_dq", 8), ("d2U_dq2", 64)):
        out[role] = total[k:k + size].reshape(8, 8) if size == 64 else total[k:k + size]
        k += size
    out["K_u"] = out["dr_dq"] - out["d2U_dq2"]
    return out


# --- cases ------------------------------------------------------------------------------------

def roles(variant: str) -> list[str]:
    """Roles the variant defines: d/du needs flow, the base load needs excitation."""
    out = [r for r in KERNEL if not (r in ("dr_du", "K_u") and "noflow" in variant)]
    return [r for r in out if not (r == "dr_dwbdd" and variant.endswith("none"))]


CASES_OF = {v: (sorted(CASES) if v.startswith("curved") else ["straight"])
            for v in _core.variant_names()}  # straight kernels assume g0 = 1, kappa0 = 0
PARAMETRISATION = [(v, c, far, g) for v, cases in CASES_OF.items() for c in cases
                   for far in (False, True) for g in GAUSS]


def assert_close(c: np.ndarray, r: np.ndarray, what: str) -> None:
    err, scale = np.abs(c - r).max(), np.abs(r).max()
    assert scale > 0, f"{what}: the reference is identically zero"
    assert err <= ROUNDOFF * scale, f"{what}: max|C - ref| = {err:.3e} > {ROUNDOFF:g} * {scale:.3e}"


# --- tests ------------------------------------------------------------------------------------

def test_hermite_values_interpolate_nodes_and_slopes():
    """The basis above is the cubic Hermite one: nodal values and slopes at x = 0 and x = l."""
    N, dN, ddN = hermite(np.array([0.0, 1.0]), 0.3)
    np.testing.assert_allclose(N.T, [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(dN.T, [[0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(ddN.T, [[-6 / 0.09, -4 / 0.3, 6 / 0.09, -2 / 0.3],
                                       [6 / 0.09, 2 / 0.3, -6 / 0.09, 4 / 0.3]], rtol=1e-14)


@pytest.mark.parametrize("variant,case,far,points", PARAMETRISATION)
def test_kernels_match_appendix_a(variant, case, far, points, rng):
    """Every kernel of every variant equals the Appendix A expressions, the potential force
    included (U_el: any further potential at its generated default, zero)."""
    ref = CASES[case]
    y = states(ref, rng, far)
    p = masked(variant)
    rule = gauss(points)
    expect = reference(y, ref, p, rule)
    where = f"{variant}/{case}/{'far' if far else 'near'}/{points} points"
    for role in roles(variant):
        name = KERNEL[role]
        if not _core.available(variant, name):  # a NULL slot: identically zero in the model
            assert np.abs(expect[role]).max() <= ROUNDOFF * np.abs(expect["dr_dqdd"]).max(), \
                f"{where}/{role}: the C has no {name} but the reference is not zero"
            continue
        got = _core.element_kernel(variant, name, *y, ref, p, T_EVAL, *rule)
        assert got.shape == ((8, 8) if role in MATRIX_ROLES else (8,))
        assert_close(got, expect[role], f"{where}/{role}")


@pytest.mark.parametrize("case", ["straight", "curved"])
def test_strain_energy_force_is_not_trivially_small(case, rng):
    """The comparison above is meaningful: far from the reference the stretch term dominates
    (Pi0 eps with eps ~ 0.05) and the bending term is still far above round-off."""
    ref = CASES[case]
    y = states(ref, rng, far=True)
    full = reference(y, ref, P, gauss(5))["dU_dq"]
    bending = reference(y, ref, parameters(P, Pi0=0.0), gauss(5))["dU_dq"]  # Pi0 = 0: bending
    assert np.abs(full).max() > 10.0
    assert 1e-3 * np.abs(full).max() < np.abs(bending).max() < 0.5 * np.abs(full).max()
