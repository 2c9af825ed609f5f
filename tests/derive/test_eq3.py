# SPDX-License-Identifier: MIT
"""The linear matrices of the C kernels against the paper's printed eq. (3) (Zhou et al. 2021).

Eq. (3) integrates over the element parameter x (dx); the derivation integrates the energy
densities over the reference arc length, ds0 = sqrt(g0) dx, g0 = |S' q0|^2. Per element
(dimensionless, L = 1):

    eq. (3):  M = int S^T S dx
              C = u sqrt(beta) [int (S^T S' - S'^T S) / sqrt(g0) dx + [S^T S]_0^l]
              K_u = -u^2 int S'^T S' / g0 dx + u^2 [S^T S' / sqrt(g0)]_0^l
    ours:     M = int S^T S sqrt(g0) dx
              C = u sqrt(beta) [int (S^T S' - S'^T S) dx + [S^T S]_0^l]
              K_u = -u^2 int S'^T S' / sqrt(g0) dx + u^2 [S^T S' / sqrt(g0)]_0^l

They agree when g0 = 1 (straight element with unit slopes) and differ by the measure on a
curved one. ``ours`` comes from the C kernels, by role: the mass (M), and the Jacobians of the
non-conservative force in q_dot (C) and in q (K_u).
"""

from __future__ import annotations

import numpy as np
import pytest
from ancfpipe import _core
from element_cases import CASES, SLOT, P, arc_ref, states, straight_ref

U, BETA = P[SLOT["u"]], P[SLOT["beta"]]
E = P[[SLOT["ex"], SLOT["ey"]]]  # unit excitation direction
#: The kernels of M, C and K_u, by role (mass; d f_nc/dq_dot and d f_nc/dq: the flow's).
KERNELS = {"M": _core.kernel_name("mass", "qdd"), "C": _core.kernel_name("nonconservative", "qd"),
           "K_u": _core.kernel_name("nonconservative", "q")}
ROUNDOFF = 1e-13  # relative, max-norm


# --- NumPy forms -----------------------------------------------------------------------------

def shapes(xi: np.ndarray, l: float) -> tuple[np.ndarray, np.ndarray]:
    """S and S' = dS/dx (each (n, 2, 8)) of the cubic Hermite element at the points xi."""
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    N = np.array([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, l * (xi**3 - xi**2)])
    dN = np.array([6 * xi**2 - 6 * xi, l * (1 - 4 * xi + 3 * xi**2), 6 * xi - 6 * xi**2,
                   l * (3 * xi**2 - 2 * xi)]) / l
    S, Sp = np.zeros((xi.size, 2, 8)), np.zeros((xi.size, 2, 8))
    for a in range(4):
        for c in range(2):
            S[:, c, 2 * a + c] = N[a]
            Sp[:, c, 2 * a + c] = dN[a]
    return S, Sp


def sqrt_g0(Sp: np.ndarray, q0: np.ndarray) -> np.ndarray:
    return np.linalg.norm(Sp @ q0, axis=1)


def integral(f, ref, rule) -> np.ndarray:
    """int_0^l f(S, S', sqrt(g0)) dx with the rule (n points on [0, 1]), f batched over points."""
    x, w = rule
    S, Sp = shapes(x, ref[8])
    return np.einsum("g,g...->...", w * ref[8], f(S, Sp, sqrt_g0(Sp, ref[:8])))


def boundary(f, ref) -> np.ndarray:
    """[f(S, S', sqrt(g0))]_0^l."""
    S, Sp = shapes(np.array([0.0, 1.0]), ref[8])
    v = f(S, Sp, sqrt_g0(Sp, ref[:8]))
    return v[1] - v[0]


def T(A):  # batched transpose
    return np.swapaxes(A, -1, -2)


def _j(J, n=2):
    return J[:, None, None] if n == 2 else J[:, None]


def paper_matrices(ref, rule) -> dict[str, np.ndarray]:
    """M, C, K_u of the printed eq. (3)."""
    ub = U * np.sqrt(BETA)
    M = integral(lambda S, Sp, J: T(S) @ S, ref, rule)
    C = ub * (integral(lambda S, Sp, J: (T(S) @ Sp - T(Sp) @ S) / _j(J), ref, rule)
              + boundary(lambda S, Sp, J: T(S) @ S, ref))
    K = (-U**2 * integral(lambda S, Sp, J: T(Sp) @ Sp / _j(J) ** 2, ref, rule)
         + U**2 * boundary(lambda S, Sp, J: T(S) @ Sp / _j(J), ref))
    return {"M": M, "C": C, "K_u": K}


def arc_length_matrices(ref, rule) -> dict[str, np.ndarray]:
    """M, C, K_u with the reference arc-length measure (what the derivation integrates)."""
    ub = U * np.sqrt(BETA)
    M = integral(lambda S, Sp, J: T(S) @ S * _j(J), ref, rule)
    C = ub * (integral(lambda S, Sp, J: T(S) @ Sp - T(Sp) @ S, ref, rule)
              + boundary(lambda S, Sp, J: T(S) @ S, ref))
    K = (-U**2 * integral(lambda S, Sp, J: T(Sp) @ Sp / _j(J), ref, rule)
         + U**2 * boundary(lambda S, Sp, J: T(S) @ Sp / _j(J), ref))
    return {"M": M, "C": C, "K_u": K}


def kernel_matrices(variant, ref, rng, rule) -> dict[str, np.ndarray]:
    """M, C, K_u from the C kernels (all three are independent of the state: checked)."""
    out = {}
    for name, kernel in KERNELS.items():
        vals = [_core.element_kernel(variant, kernel, *states(ref, rng, far), ref, P, 0.3, *rule)
                for far in (False, True)]
        np.testing.assert_allclose(vals[0], vals[1], rtol=0,
                                   atol=ROUNDOFF * np.abs(vals[0]).max())
        out[name] = vals[0]
    return out


def rel_max(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


# --- (a) straight, (b) curved ----------------------------------------------------------------

@pytest.mark.parametrize("variant", ["straight_flow_none", "straight_flow_base",
                                     "curved_flow_none", "curved_flow_base"])
@pytest.mark.parametrize("l", [1 / 12, 0.4])
def test_straight_element_equals_eq3(variant, l, rng, rule):
    """g0 = 1: the C matrices are eq. (3) to roundoff (also the curved kernels on a line)."""
    ref = straight_ref(l=l, angle=0.7)
    paper, ours = paper_matrices(ref, rule), kernel_matrices(variant, ref, rng, rule)
    np.testing.assert_allclose(sqrt_g0(shapes(rule[0], l)[1], ref[:8]), 1.0, rtol=1e-15)
    for name in paper:
        assert rel_max(ours[name], paper[name]) <= ROUNDOFF, name
    # and both with the arc-length forms (identical when g0 = 1)
    for name, m in arc_length_matrices(ref, rule).items():
        assert rel_max(m, paper[name]) <= ROUNDOFF, name


# Relative Frobenius difference |ours - eq.(3)|_F / |eq.(3)|_F on the paper's arc element
# (R = 2/(3 pi), 4 elements per quarter circle, sweep pi/8), 5-point rule: computed values
# M 3.40e-5, C 2.19e-5, K_u 2.81e-5, with max |sqrt(g0) - 1| = 4.7e-5 at the Gauss points
# (sqrt(g0) - 1 is O(sweep^4) for a Hermite arc with unit end slopes). The bands (about a
# factor 1.5 either side) pin the documented difference: neither roundoff nor a lost term.
BANDS = {"M": (2.5e-5, 4.5e-5), "C": (1.5e-5, 3e-5), "K_u": (2e-5, 4e-5)}


@pytest.mark.parametrize("case", ["curved", "curved_cw"])
def test_curved_element_differs_from_eq3_by_the_measure(case, rng, rule):
    ref = CASES[case]
    ours = kernel_matrices("curved_flow_none", ref, rng, rule)
    arc, paper = arc_length_matrices(ref, rule), paper_matrices(ref, rule)
    J = sqrt_g0(shapes(rule[0], ref[8])[1], ref[:8])
    assert 1e-6 < np.abs(J - 1).max() < 1e-3  # the reference is not arc-length parametrised
    for name in ours:
        assert rel_max(ours[name], arc[name]) <= ROUNDOFF, name
        diff = np.linalg.norm(ours[name] - paper[name]) / np.linalg.norm(paper[name])
        lo, hi = BANDS[name]
        assert lo <= diff <= hi, f"{name}: relative Frobenius difference {diff:.3e}"


def test_curved_difference_vanishes_with_the_sweep(rng, rule):
    """Finer arcs: sqrt(g0) -> 1 and the difference from eq. (3) falls like sweep^4."""
    diffs = []
    for sweep in (np.pi / 4, np.pi / 8, np.pi / 16):
        ref = arc_ref(sweep=sweep)
        ours = kernel_matrices("curved_flow_none", ref, rng, rule)
        paper = paper_matrices(ref, rule)
        diffs.append(np.linalg.norm(ours["M"] - paper["M"]) / np.linalg.norm(paper["M"]))
    rates = np.log2(np.array(diffs[:-1]) / np.array(diffs[1:]))
    assert np.all((rates > 3.5) & (rates < 4.5)), rates


# --- (c) base-velocity terms -----------------------------------------------------------------

@pytest.mark.parametrize("case", ["straight", "curved", "curved_cw"])
def test_base_velocity_terms_cancel(case, rule):
    """Derived: -u sqrt(beta) int S'^T dx e + u sqrt(beta) [S^T]_0^l e = 0 (Galilean)."""
    ref = CASES[case]
    ub = U * np.sqrt(BETA)
    interior = -ub * integral(lambda S, Sp, J: T(Sp) @ E, ref, rule)
    outflow = ub * boundary(lambda S, Sp, J: T(S) @ E, ref)
    assert np.abs(interior + outflow).max() <= ROUNDOFF * np.abs(outflow).max()


def printed_base_velocity(ref, rule) -> tuple[np.ndarray, np.ndarray]:
    """(interior, outflow) of eq. (3)'s printed base-velocity terms for one element, times e."""
    ub = U * np.sqrt(BETA)
    interior = -ub * integral(lambda S, Sp, J: T(S) @ E / _j(J, 1), ref, rule)
    outflow = ub * boundary(lambda S, Sp, J: T(S) @ E / _j(J, 1), ref)
    return interior, outflow


@pytest.mark.parametrize("l", [1 / 12, 1 / 24])
def test_printed_base_velocity_term_does_not_cancel(l, rule):
    """Eq. (3)'s printed form (S^T / sqrt(g0) in the interior) does not vanish on an element.

    Per element the outflow part u sqrt(beta) [S^T/sqrt(g0)]_0^l e = u sqrt(beta) (-e, 0, e, 0)
    is O(1) and telescopes between neighbours; the interior part -u sqrt(beta) int S^T/sqrt(g0)
    dx e is O(l) and is what is left: the spurious load O(l) per element (next test).
    """
    ub = U * np.sqrt(BETA)
    for ref in (straight_ref(l=l), arc_ref(sweep=l / (2 / (3 * np.pi)))):
        interior, outflow = printed_base_velocity(ref, rule)
        assert np.linalg.norm(interior + outflow) >= ub  # far from roundoff: ~ sqrt(2) ub
        np.testing.assert_allclose(np.linalg.norm(outflow), np.sqrt(2) * ub, rtol=1e-3)
        # |int S^T e dx| = l sqrt(1/2 + l^2/72) when g0 = 1 (to O(sweep^4) on the arc)
        np.testing.assert_allclose(np.linalg.norm(interior) / (ub * l), np.sqrt(0.5), rtol=2e-3)


@pytest.mark.parametrize("n_el", [12, 24])
def test_printed_base_velocity_term_loads_a_straight_pipe(n_el, rule):
    """Assembled over a straight pipe the printed form leaves -u sqrt(beta) l e at every
    interior node (a uniform load u sqrt(beta) per unit length); the derived form leaves 0."""
    ub, l = U * np.sqrt(BETA), 1.0 / n_el
    t = np.array([np.cos(-0.4), np.sin(-0.4)])
    printed, derived = np.zeros(4 * (n_el + 1)), np.zeros(4 * (n_el + 1))
    for e in range(n_el):
        ref = straight_ref(l=l, angle=-0.4, start=e * l * t)
        printed[4 * e:4 * e + 8] += sum(printed_base_velocity(ref, rule))
        derived[4 * e:4 * e + 8] += (-ub * integral(lambda S, Sp, J: T(Sp) @ E, ref, rule)
                                     + ub * boundary(lambda S, Sp, J: T(S) @ E, ref))
    nodes = printed.reshape(-1, 4)[1:-1]  # interior nodes: position, slope
    np.testing.assert_allclose(nodes[:, :2], np.tile(-ub * l * E, (n_el - 1, 1)), rtol=1e-12)
    np.testing.assert_allclose(nodes[:, 2:], 0.0, atol=1e-13 * ub * l)
    assert np.abs(derived).max() <= ROUNDOFF * ub


@pytest.mark.derive
def test_derivation_base_velocity_residue_is_zero():
    pytest.importorskip("sympy")
    from ancfpipe.derive import lagrange

    for variant in (lagrange.GENERAL, lagrange.Variant(curved=False, flow=True, base=True)):
        residue = lagrange.derive_terms(variant).base_velocity_residue
        assert residue.shape == (8, 2)
        assert residue.is_zero_matrix


# --- (d) a straight pipe is not loaded by the flow --------------------------------------------

def assemble(mats: list[np.ndarray], n_el: int) -> np.ndarray:
    K = np.zeros((4 * (n_el + 1),) * 2)
    for e, m in enumerate(mats):
        K[4 * e:4 * e + 8, 4 * e:4 * e + 8] += m
    return K


@pytest.mark.parametrize("angle", [0.0, -0.4, 2.0])
def test_the_flow_does_not_load_a_straight_cantilever(angle, rule):
    """K_u (eq. 3, straight elements) assembled over a straight cantilever times q0 is zero."""
    n_el, L = 12, 1.0
    l = L / n_el
    t = np.array([np.cos(angle), np.sin(angle)])
    refs = [straight_ref(l=l, angle=angle, start=e * l * t) for e in range(n_el)]
    q0 = np.concatenate([np.r_[a * l * t, t] for a in range(n_el + 1)])
    K = assemble([paper_matrices(r, rule)["K_u"] for r in refs], n_el)
    free = np.arange(4, q0.size)  # clamped at node 0
    scale = np.abs(K).max() * np.abs(q0).max()
    assert np.abs(K @ q0).max() <= ROUNDOFF * scale
    assert np.abs(K[np.ix_(free, free)] @ q0[free] + K[free, :4] @ q0[:4]).max() <= ROUNDOFF * scale
    # the compiled d f_nc/dq (the flow's stiffness) assembled the same way: also no load
    x, w = rule
    dofs = np.array([np.arange(4 * e, 4 * e + 8) for e in range(n_el)], dtype=np.intp)
    asm = _core.Assembly(["straight_flow_none"] * n_el, np.array(refs), dofs, q0.size, P.copy(),
                         x, w)
    Kc = asm.part("nonconservative", "q", q0)
    np.testing.assert_allclose(Kc, K, rtol=0, atol=ROUNDOFF * np.abs(K).max())
    assert np.abs(Kc @ q0).max() <= ROUNDOFF * scale
