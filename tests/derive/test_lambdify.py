# SPDX-License-Identifier: MIT
"""Generated C kernels against NumPy lambdifications of SymPy expressions (the PyDy pattern).

Two references, both integrated with the same Gauss rule as the C:

1. An *independent* residual written straight from the energies in the 8 nodal coordinates:
   T = kinetic(v_P, v_F), V = the sum of every entry of ``energies.POTENTIALS`` and D of every
   entry of ``energies.DISSIPATIONS``, each density evaluated at the point quantities written
   in coordinates (r = S q, r' = S' q, r'' = S'' q, v = S q_dot, r_dot' = S' q_dot), with
   v_P = S q_dot + w_b_dot(t), v_F = v_P + U r'/|r0'|, differentiated with
   ``sympy.diff`` by the coordinates themselves (no chain rule through point quantities, no
   variant specialisation: the general curved/flow/base model, evaluated with u = 0 or d0 = 0
   for the specialised variants). It keeps the base-velocity terms that the derivation drops
   because they cancel over an element, so it also checks that cancellation numerically.
2. ``lagrange.kernels``' own (un-CSE'd) expressions, substituted to coordinates and Hermite
   polynomials: checks the C lowering (CSE, printer, quadrature loop, boundary terms) for every
   kernel of every variant.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from ancfpipe import _core
from element_cases import (
    CASES,
    P_ALL_TERMS,
    RESIDUAL_JACOBIANS,
    SLOT,
    P,
    masked,
    parameters,
    states,
)

sp = pytest.importorskip("sympy")

from ancfpipe.derive import energies, lagrange, shape  # noqa: E402
from ancfpipe.derive import kinematics as kin  # noqa: E402
from ancfpipe.derive.params import PARAMS  # noqa: E402

pytestmark = pytest.mark.derive

TOL = 1e-12  # max |C - ref| <= TOL * max |ref|
T_EVAL = 0.37  # omega t = 6.475: sin and cos of the base motion both clearly non-zero
PSYM = [prm.symbol for prm in PARAMS]
VARIANTS = {v.name: v for v in lagrange.VARIANTS}
#: The time load of the base motion (the one time_load kernel of the generated tables).
(TIME_LOAD,) = {k["name"] for v in _core.variant_names() for k in _core.kernel_table(v)
                if k["role"] == "time_load"}
#: What the independent reference computes -> the kernel that must equal it, by role.
INDEPENDENT = {"r": "residual", "dr/dq": RESIDUAL_JACOBIANS["q"],
               "dr/dqd": RESIDUAL_JACOBIANS["qd"], "dr/dqdd": RESIDUAL_JACOBIANS["qdd"],
               "dr/du": _core.kernel_name("residual", "u"), "b": TIME_LOAD}


def usable(variant: str, case: str) -> bool:
    """Straight kernels assume a straight reference with unit slopes."""
    return variant.startswith("curved") or case == "straight"


PARAMETRISATION = [(v, c, far) for v in VARIANTS for c in sorted(CASES) if usable(v, c)
                   for far in (False, True)]


def c_kernel(variant, name, y, ref, p, rule):
    return _core.element_kernel(variant, name, *y, ref, p, T_EVAL, *rule)


def assert_close(c: np.ndarray, r: np.ndarray, what: str) -> None:
    err, scale = np.abs(c - r).max(), np.abs(r).max()
    assert scale > 0, f"{what}: the reference is identically zero"
    assert err <= TOL * scale, f"{what}: max|C - ref| = {err:.3e} > {TOL:g} * {scale:.3e}"


def _broadcast(values, n: int) -> np.ndarray:
    """Lambdified lists mix scalars (constant entries) and arrays (n points): stack as (m, n)."""
    return np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in values])


# --- shape-function values from derive.shape (evaluated numerically) ------------------------

@functools.lru_cache(maxsize=None)
def _shape_function():
    polys = shape.hermite() + shape.hermite_dx(1) + shape.hermite_dx(2)
    return sp.lambdify([shape.xi, shape.l], polys, "numpy")


def shape_values(xi: np.ndarray, l: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N, dN/dx, d2N/dx2 (each (4, n)) of derive.shape at the points xi."""
    vals = _broadcast(_shape_function()(xi, l), xi.size)
    return vals[0:4], vals[4:8], vals[8:12]


def test_shape_polynomials_are_the_cubic_hermite_basis():
    """Nodal interpolation of the basis used by the reference (value and slope at both ends)."""
    l = 0.3
    N, dN, _ = shape_values(np.array([0.0, 1.0]), l)
    np.testing.assert_allclose(N.T, [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(dN.T, [[0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-14)


# --- 1. the independent reference -----------------------------------------------------------

@functools.lru_cache(maxsize=None)
def independent_reference():
    """Lambdified (interior density, outflow term) of the general model, in coordinates.

    The shape-function values are symbols n_a, dn_a, ddn_a (constants for d/dq and d/dt);
    the functions take (q, qd, qdd, q0, p, t, n, dn, ddn). Outputs, concatenated:
    residual (8), d/dq (64), d/dq_dot (64), d/dq_dd (64), d/du (8), d/d(d0) (8).
    """
    u, beta, d0, omega, ex, ey = (sp.Symbol(k, real=True)
                                  for k in ("u", "beta", "d0", "omega", "ex", "ey"))
    assert all(PSYM[SLOT[str(s)]] == s for s in (u, beta, d0, omega, ex, ey))
    n = sp.symbols("n0:4", real=True)
    dn = sp.symbols("dn0:4", real=True)
    ddn = sp.symbols("ddn0:4", real=True)
    S, Sp, Spp = (shape.S_matrix(list(s)) for s in (n, dn, ddn))
    q, qd, qdd, X = (sp.Matrix(c) for c in (kin.q, kin.qd, kin.qdd, kin.q0))
    t = kin.t
    rp, rpp = Sp * q, Spp * q
    ref = energies.Reference(Sp * X, Spp * X, S * X)
    jac = sp.sqrt(((Sp * X).T * (Sp * X))[0, 0])  # ds0/dx = |r0'| = sqrt(g0)
    wb = d0 * sp.sin(omega * t) * sp.Matrix([ex, ey])
    wb_dot = wb.diff(t)
    vP = S * qd + wb_dot
    vF = vP + energies.U * rp / jac
    T = energies.kinetic(vP, vF)  # U eliminated: beta U -> u sqrt(beta), beta U^2 -> u^2
    point = energies.Point(S * q, ref.r, rp, rpp, S * qd, Sp * qd, kin.green_strain(rp, ref.g0),
                           kin.signed_curvature(rp, rpp), ref.kappa0)
    V = sp.Add(*(e.density(point) for e in energies.POTENTIALS))  # U_el (A.8) and any other
    D = sp.Add(*(e.density(point) for e in energies.DISSIPATIONS))
    assert energies.U not in T.free_symbols

    def total_time_derivative(F):
        return (sum(F.diff(a) * b for a, b in zip(kin.q, kin.qd))
                + sum(F.diff(a) * b for a, b in zip(kin.qd, kin.qdd)) + F.diff(t))

    dens = sp.Matrix([total_time_derivative(T.diff(kin.qd[i])) - T.diff(kin.q[i])
                      + V.diff(kin.q[i]) + D.diff(kin.qd[i]) for i in range(8)]) * jac
    flux = u * sp.sqrt(beta) * S.T * vP + u**2 * S.T * rp / jac  # beta U S^T v_F

    def outputs(vec):
        out = list(vec)
        for coords in (kin.q, kin.qd, kin.qdd):
            out += list(vec.jacobian(list(coords)))  # row-major, J[i, j] = d vec_i / d y_j
        return out + list(vec.diff(u)) + list(vec.diff(d0))

    args = [kin.q, kin.qd, kin.qdd, kin.q0, PSYM, t, n, dn, ddn]
    cse = functools.partial(sp.cse, order="none")
    return (sp.lambdify(args, outputs(dens), "numpy", cse=cse),
            sp.lambdify(args, outputs(flux), "numpy", cse=cse))


def evaluate_reference(y, ref, p, rule, t: float = T_EVAL) -> dict[str, np.ndarray]:
    """The independent reference integrated over the element: residual and derivatives.

    ``b`` is d r/d(d0) / (-omega^2 sin(omega t)): the residual is linear in d0 and the C's
    base term is the time load b times its law w_b_dd(t).
    """
    f_int, f_bnd = independent_reference()
    x, w = rule
    q0, l = ref[:8], ref[8]
    common = (*y, q0, p, t)
    N, dN, ddN = shape_values(x, l)
    interior = _broadcast(f_int(*common, N, dN, ddN), x.size) @ (w * l)
    ends = []
    for xi in (1.0, 0.0):
        Nb, dNb, ddNb = (a[:, 0] for a in shape_values(np.array([xi]), l))
        ends.append(np.asarray(f_bnd(*common, Nb, dNb, ddNb), dtype=float))
    total = interior + ends[0] - ends[1]
    out, k = {}, 0
    for name, size in (("r", 8), ("dr/dq", 64), ("dr/dqd", 64), ("dr/dqdd", 64),
                       ("dr/du", 8), ("dr/dd0", 8)):
        out[name] = total[k:k + size].reshape(8, 8) if size == 64 else total[k:k + size]
        k += size
    omega = p[SLOT["omega"]]
    wbdd_per_d0 = -omega ** 2 * np.sin(omega * t)
    out["b"] = out.pop("dr/dd0") / wbdd_per_d0 if abs(wbdd_per_d0) > 1e-3 else None
    return out


@pytest.mark.parametrize("variant,case,far", PARAMETRISATION)
def test_kernels_match_independent_reference(variant, case, far, rng, rule):
    """C residual and its derivatives by q, q_dot, q_dd (jac_q, the non-conservative
    Jacobian in q_dot, the mass), and d/du and the time load, against the reference."""
    ref = CASES[case]
    y = states(ref, rng, far)
    p = masked(variant, P_ALL_TERMS)  # every term added in derive/ on
    expect = evaluate_reference(y, ref, p, rule)
    checked = 0
    for what_of, name in INDEPENDENT.items():
        if what_of == "dr/du" and "noflow" in variant:
            continue  # d/du is not defined by a variant without flow
        if what_of == "b" and variant.endswith("none"):
            continue  # the load per unit base acceleration is not kept without excitation
        what = f"{variant}/{case}/{'far' if far else 'near'}/{what_of} ({name})"
        if not _core.available(variant, name):
            # a NULL slot must be identically zero in the reference too (here: d/dq_dot at u = 0)
            scale = np.abs(expect["dr/dqdd"]).max()
            assert np.abs(expect[what_of]).max() <= TOL * scale, what
            continue
        assert_close(c_kernel(variant, name, y, ref, p, rule), expect[what_of], what)
        checked += 1
    assert checked >= 3


def test_base_velocity_terms_cancel_numerically(rng, rule):
    """The reference keeps w_b_dot; it integrates to zero: the residual at t where w_b_dd = 0
    (sin(omega t) = 0, cos = 1: only w_b_dot is non-zero) equals the one without excitation."""
    ref = CASES["curved"]
    y = states(ref, rng, far=True)
    p0 = parameters(P, d0=0.0)
    t = 2 * np.pi / P[SLOT["omega"]]  # omega t = 2 pi: w_b_dot = d0 omega e, w_b_dd = 0
    with_base = evaluate_reference(y, ref, P, rule, t)["r"]
    without = evaluate_reference(y, ref, p0, rule, t)["r"]
    assert np.abs(with_base - without).max() > 0  # the w_b_dot terms were really there
    scale = np.abs(without).max()
    assert np.abs(with_base - without).max() <= TOL * scale


# --- 2. lagrange.kernels' own expressions ---------------------------------------------------

def _coordinate_substitution() -> dict:
    """One simultaneous map: point quantities and shape symbols -> coordinates and polynomials.

    The same definitions as lagrange.point_to_coordinates + lagrange.shapes_to_polynomials,
    applied with xreplace (sympy's subs takes ~35 s on each 64-entry tangent; see
    test_substitution_equals_lagrange_helpers for the equality).
    """
    shapes = {s: f for s, f in zip(kin.N, shape.hermite())}
    shapes |= {s: f for s, f in zip(kin.dN, shape.hermite_dx(1))}
    shapes |= {s: f for s, f in zip(kin.ddN, shape.hermite_dx(2))}
    points = dict(lagrange.POINT_DEFINITIONS + lagrange.REFERENCE_DEFINITIONS)
    return {s: e.xreplace(shapes) for s, e in points.items()} | shapes


def to_coordinates(m):
    return m.xreplace(_coordinate_substitution())


@functools.lru_cache(maxsize=None)
def lagrange_kernels(variant: str):
    return tuple(lagrange.kernels(VARIANTS[variant]))


@functools.lru_cache(maxsize=None)
def _lambdify_entries(entries: tuple, n_interior: int):
    """f(q, qd, qdd, q0, l, p, t, xi) -> the entries; cached by expression, so a kernel that is
    the same in several variants (e.g. potential_tangent) is lambdified once."""
    args = [kin.q, kin.qd, kin.qdd, kin.q0, shape.l, PSYM, kin.t, shape.xi]
    f = sp.lambdify(args, list(entries), "numpy", cse=functools.partial(sp.cse, order="none"))
    return f, n_interior


@functools.lru_cache(maxsize=None)
def lambdified_kernels(variant: str):
    """[(name, size, f)]: f gives the interior entries (per unit x) then the boundary ones."""
    out = []
    for k in lagrange_kernels(variant):
        interior = tuple(to_coordinates(k.interior))
        boundary = tuple(to_coordinates(k.end + k.start))
        out.append((k.name, k.size, _lambdify_entries(interior + boundary, len(interior))[0]))
    return out


def evaluate_kernels(variant, y, ref, p, rule) -> dict[str, np.ndarray]:
    """Each lambdified kernel integrated with the rule: sum w l f(x) + end + start."""
    x, w = rule
    l = ref[8]
    out = {}
    for name, size, f in lambdified_kernels(variant):
        vals = f(*y, ref[:8], l, p, T_EVAL, x)
        flat = _broadcast(vals[:size], x.size) @ (w * l) + _broadcast(vals[size:], 1)[:, 0]
        out[name] = flat.reshape(8, 8) if size == 64 else flat
    return out


def test_substitution_equals_lagrange_helpers():
    """xreplace with the combined map gives exactly point_to_coordinates + shapes_to_polynomials."""
    for k in lagrange_kernels("straight_flow_base"):
        if k.name in ("jac_q", "potential_tangent", "residual"):
            continue  # 1-35 s each with subs; the same definitions as the others
        ours = to_coordinates(k.interior)
        theirs = lagrange.shapes_to_polynomials(lagrange.point_to_coordinates(k.interior))
        assert ours == theirs, k.name
        assert to_coordinates(k.end) == lagrange.point_to_coordinates(k.end), k.name


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_symbolic_kernels_match_compiled_slots(variant):
    """lagrange.kernels lists exactly the kernels whose C slot is not NULL."""
    names = {k.name for k in lagrange_kernels(variant)}
    assert names == {k for k in _core.KERNELS if _core.available(variant, k)}


@pytest.mark.parametrize("variant,case,far", PARAMETRISATION)
def test_kernels_match_lambdified_derivation(variant, case, far, rng, rule):
    """Every kernel of every variant equals its lambdified lagrange.kernels expression (every
    term added in derive/ on)."""
    ref = CASES[case]
    y = states(ref, rng, far)
    expect = evaluate_kernels(variant, y, ref, P_ALL_TERMS, rule)
    for name, value in expect.items():
        got = c_kernel(variant, name, y, ref, P_ALL_TERMS, rule)
        assert got.shape == value.shape
        assert_close(got, value, f"{variant}/{case}/{'far' if far else 'near'}/{name}")
