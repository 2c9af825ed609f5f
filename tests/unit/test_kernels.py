# SPDX-License-Identifier: MIT
"""Generated kernels: Jacobians against finite differences, invariants, variants, model slips."""

from __future__ import annotations

import numpy as np
import pytest
from ancfpipe import _core, stepping
from ancfpipe.integrators import step_of
from ancfpipe.stepping import Options
from element_cases import (
    CASES,
    DEFAULT,
    P_ALL_TERMS,
    RESIDUAL_JACOBIANS,
    SLOT,
    P,
    masked,
    parameters,
    rotate,
    states,
)

VARIANTS = _core.variant_names()
EPS = np.finfo(float).eps


def kernel(variant, name, q, qd, qdd, ref, p, t, rule):
    return _core.element_kernel(variant, name, q, qd, qdd, ref, p, t, *rule)


def usable(variant: str, case: str) -> bool:
    """Straight kernels assume a straight reference with unit slopes."""
    return variant.startswith("curved") or case == "straight"


def fd_jacobian(f, x: np.ndarray) -> np.ndarray:
    """Central differences, step eps^(1/3) times the scale of x."""
    J = np.empty((8, x.size))
    for j in range(x.size):
        h = EPS ** (1 / 3) * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (f(xp) - f(xm)) / (2 * h)
    return J


JACOBIANS = {RESIDUAL_JACOBIANS[wrt]: slot for slot, wrt in enumerate(("q", "qd", "qdd"))}
POTENTIAL_FORCE = _core.kernel_name("potential")
POTENTIAL_TANGENT = _core.kernel_name("potential", "q")
MASS = _core.kernel_name("mass", "qdd")


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("far", [False, True])
def test_jacobians_match_central_differences(variant, case, far, rng, rule):
    if not usable(variant, case):
        pytest.skip("straight kernels need a straight reference")
    ref = CASES[case]
    y = list(states(ref, rng, far))
    t = 0.37
    for name, slot in JACOBIANS.items():
        if not _core.available(variant, name):
            continue

        def res(x, slot=slot):
            args = list(y)
            args[slot] = x
            return kernel(variant, "residual", *args, ref, P_ALL_TERMS, t, rule)

        J = kernel(variant, name, *y, ref, P_ALL_TERMS, t, rule)
        Jfd = fd_jacobian(res, y[slot])
        err = np.abs(J - Jfd).max() / np.abs(J).max()
        assert err <= 1e-6, (name, err)
    jac_u = _core.kernel_name("residual", "u")
    if _core.available(variant, jac_u):
        def res_u(uu):
            return kernel(variant, "residual", *y, ref, parameters(P_ALL_TERMS, u=uu), t, rule)
        h, u = 1e-5, P_ALL_TERMS[SLOT["u"]]
        fd = (res_u(u + h) - res_u(u - h)) / (2 * h)
        ju = kernel(variant, jac_u, *y, ref, P_ALL_TERMS, t, rule)
        assert np.abs(ju - fd).max() <= 1e-6 * np.abs(ju).max()


@pytest.mark.parametrize("case", sorted(CASES))
def test_taylor_remainder_slopes(case, rng, rule):
    """|r(q + h dq) - r(q) - h J dq| = O(h^2): slope 2 (Devito's Taylor test)."""
    variant = "curved_flow_base" if case != "straight" else "straight_flow_base"
    ref, p = CASES[case], P_ALL_TERMS
    q, qd, qdd = states(ref, rng, far=True)
    dq = rng.standard_normal(8) * np.tile([ref[8], ref[8], 1, 1], 2)
    r0 = kernel(variant, "residual", q, qd, qdd, ref, p, 0.0, rule)
    J = kernel(variant, "jac_q", q, qd, qdd, ref, p, 0.0, rule)
    hs = 1e-2 * 2.0 ** -np.arange(5)
    rem = [np.linalg.norm(kernel(variant, "residual", q + h * dq, qd, qdd, ref, p, 0.0, rule)
                          - r0 - h * J @ dq) for h in hs]
    slopes = np.diff(np.log(rem)) / np.diff(np.log(hs))
    assert np.allclose(slopes, 2.0, rtol=0.1), slopes
    rem1 = [np.linalg.norm(kernel(variant, "residual", q + h * dq, qd, qdd, ref, p, 0.0, rule)
                           - r0) for h in hs]
    assert np.allclose(np.diff(np.log(rem1)) / np.diff(np.log(hs)), 1.0, rtol=0.1)


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("phi", [0.0, 0.9, np.pi, -2.5])
def test_no_potential_force_in_reference_or_rigid_motion(case, phi, rule):
    """The conservative force vanishes in the reference and under any rigid motion (strain and
    curvature unchanged; every further potential at its generated default)."""
    ref = CASES[case]
    variant = "curved_noflow_none" if case != "straight" else "straight_noflow_none"
    z = np.zeros(8)
    q = rotate(ref[:8], phi, (0.7, -1.3))
    f = kernel(variant, POTENTIAL_FORCE, q, z, z, ref, P, 0.0, rule)
    scale = P[SLOT["Pi0"]] * ref[8]  # Pi0 times length: the size of a unit-strain force
    assert np.abs(f).max() <= 1e3 * EPS * scale


@pytest.mark.parametrize("case", sorted(CASES))
def test_mass_matrix_symmetric_positive_definite(case, rule):
    ref = CASES[case]
    variant = "curved_noflow_none" if case != "straight" else "straight_noflow_none"
    z = np.zeros(8)
    M = kernel(variant, MASS, z, z, z, ref, P, 0.0, rule)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=10 * EPS * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0
    ones = np.tile([1.0, 0.0, 0.0, 0.0], 2)  # uniform X translation: u^T M u = element mass
    # = length of the interpolated centre line: exact when straight, O(l^4) off the arc
    np.testing.assert_allclose(ones @ M @ ones, ref[8], rtol=1e-12 if case == "straight" else 1e-4)


def test_potential_tangent_symmetric(rng, rule):
    ref = CASES["curved"]
    q, _, _ = states(ref, rng, far=True)
    z = np.zeros(8)
    K = kernel("curved_noflow_none", POTENTIAL_TANGENT, q, z, z, ref, P_ALL_TERMS, 0.0, rule)
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e3 * EPS * np.abs(K).max())


@pytest.mark.parametrize("case", sorted(CASES))
def test_specialised_variants_equal_the_general_kernel(case, rng, rule):
    """Every variant equals curved_flow_base where its assumptions hold (u = 0, d0 = 0,
    kappa0 = 0)."""
    ref = CASES[case]
    y = states(ref, rng, far=True)
    for variant in VARIANTS:
        if not usable(variant, case):
            continue
        p = masked(variant, P_ALL_TERMS)
        roles = {k["name"]: k for k in _core.kernel_table("curved_flow_base")}
        for name in _core.KERNELS:
            if not _core.available("curved_flow_base", name):
                continue
            general = kernel("curved_flow_base", name, *y, ref, p, 0.81, rule)
            if _core.available(variant, name):
                special = kernel(variant, name, *y, ref, p, 0.81, rule)
            else:  # a missing kernel must be zero there
                special = np.zeros_like(general)
            k = roles[name]
            if k["wrt"] == "u" and "noflow" in variant:
                continue  # derivatives in u are not defined by a variant without u
            if k["role"] == "time_load" and variant.endswith("none"):
                continue  # the load per unit base acceleration is not used without excitation
            scale = max(np.abs(general).max(), 1.0)
            assert np.abs(special - general).max() <= 1e4 * EPS * scale, (variant, name)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("case", sorted(CASES))
def test_residual_is_the_sum_of_the_roles(variant, case, rng, rule):
    """r = M qdd + f_pot(q) + f_nc(q, qd) + b g(p, t) (eq. 5): the kernels by role add up to the
    derived residual kernel, in every variant; and the Jacobians in q of the roles add up to
    the residual's (jac_q = potential tangent + d f_nc/dq). Every kernel is taken from the
    variant's table by its role. Roundoff: the sums reassociate ~100 terms of size |r|."""
    if not usable(variant, case):
        pytest.skip("straight kernels need a straight reference")
    ref = CASES[case]
    y = states(ref, rng, far=True)
    t = 0.81
    table = {k["name"]: k for k in _core.kernel_table(variant)}

    def value(name):
        return kernel(variant, name, *y, ref, P_ALL_TERMS, t, rule)

    parts = [k for k in table.values() if k["role"] != "residual"]  # in the table's order
    total = np.zeros(8)
    for k in parts:
        if k["role"] == "mass":
            total = total + value(k["name"]) @ y[2]
        elif k["role"] == "time_load":
            total = total + value(k["name"]) * _core.time_law(variant, k["name"], P_ALL_TERMS, t)
        elif k["wrt"] == "none":
            total = total + value(k["name"])
    r = kernel(variant, "residual", *y, ref, P_ALL_TERMS, t, rule)
    assert np.abs(total - r).max() <= 1e3 * EPS * np.abs(r).max()
    J = sum(value(k["name"]) for k in parts if k["wrt"] == "q")
    Jr = kernel(variant, _core.kernel_name("residual", "q"), *y, ref, P_ALL_TERMS, t, rule)
    assert np.abs(J - Jr).max() <= 1e3 * EPS * np.abs(Jr).max()
    assert all(table[k]["linear"] for k in ("mass", "nonconservative_force",
                                            "nonconservative_jac_q") if k in table)
    assert not table["potential_force"]["linear"]  # the conservative force is nonlinear


def test_time_law_is_the_base_acceleration():
    """g(p, t) of the base motion's load = d^2/dt^2 (d0 sin(omega t)) = -d0 omega^2 sin(omega t)."""
    d0, om = P[SLOT["d0"]], P[SLOT["omega"]]
    for t in (0.0, 0.37, 1.9):
        g = _core.time_law("curved_flow_base", "time_load", P, t)
        np.testing.assert_allclose(g, -d0 * om**2 * np.sin(om * t), rtol=1e-14, atol=1e-15)


def strain_energy(q: np.ndarray, ref: np.ndarray, Pi0: float, n: int = 40) -> float:
    """Independent NumPy U_el of (A.8) with signed curvature, over reference arc length."""
    x, w = np.polynomial.legendre.leggauss(n)
    xi, w = (x + 1) / 2, w / 2
    l = ref[8]
    dN = np.array([6 * xi**2 - 6 * xi, l * (3 * xi**2 - 4 * xi + 1), 6 * xi - 6 * xi**2,
                   l * (3 * xi**2 - 2 * xi)]) / l
    ddN = np.array([12 * xi - 6, l * (6 * xi - 4), 6 - 12 * xi, l * (6 * xi - 2)]) / l**2

    def interp(D, c):
        return np.array([D.T @ c[0::2], D.T @ c[1::2]])

    rp, rpp = interp(dN, q), interp(ddN, q)
    r0p, r0pp = interp(dN, ref[:8]), interp(ddN, ref[:8])
    g, g0 = (rp**2).sum(0), (r0p**2).sum(0)
    kappa = (rp[0] * rpp[1] - rp[1] * rpp[0]) / g**1.5
    kappa0 = (r0p[0] * r0pp[1] - r0p[1] * r0pp[0]) / g0**1.5
    eps = (g / g0 - 1) / 2
    return float(np.sum(w * l * np.sqrt(g0) * (Pi0 * eps**2 / 2 + (kappa - kappa0) ** 2 / 2)))


def test_bending_force_is_gradient_of_energy(rng):
    """Q = -dU_el/dq with U_el of (A.8): no factor 1/2 before the bending term (A.10 slip).
    The potential force is that of every potential: U_el alone with any further one at its
    generated default (zero: a term switched off)."""
    ref = CASES["curved"]
    q, _, _ = states(ref, rng, far=True)
    x, w = np.polynomial.legendre.leggauss(40)
    rule40 = ((x + 1) / 2, w / 2)
    z = np.zeros(8)
    for Pi0 in (0.0, 1e4):  # Pi0 = 0 isolates the bending term
        p = parameters(P, Pi0=Pi0)
        f = kernel("curved_noflow_none", POTENTIAL_FORCE, q, z, z, ref, p, 0.0, rule40)
        g = fd_jacobian(lambda qq: np.array([strain_energy(qq, ref, Pi0)] * 8), q)[0]
        np.testing.assert_allclose(f, g, rtol=0, atol=1e-6 * np.abs(f).max())


def test_curvature_sign(rule):
    """A mirrored arc bends the other way: with the signed kappa it is loaded, with |kappa| not."""
    ref = CASES["curved"]
    mirror = CASES["curved_cw"]
    z = np.zeros(8)
    e_signed = strain_energy(mirror[:8], ref, Pi0=0.0)
    R = 2 / (3 * np.pi)
    # kappa = -1/R against kappa0 = +1/R: U = (2/R)^2/2 * l (Hermite arcs: to 1e-3)
    np.testing.assert_allclose(e_signed, 0.5 * (2 / R) ** 2 * ref[8], rtol=2e-3)
    p = parameters(P, Pi0=0.0)
    f = kernel("curved_noflow_none", POTENTIAL_FORCE, mirror[:8], z, z, ref, p, 0.0, rule)
    assert np.abs(f).max() > 1.0 / R  # clearly loaded


# --- the runtime side of the contract: parameters by name, the composer's two paths --------

def _l_pipe(**kw):
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.supports import Support

    return Model(paper_l_pipe(2), (Support(0, "clamped"),), Parameters(beta=0.5, **kw),
                 flow=True, base=True)


def test_parameters_bind_by_generated_name():
    """Parameters.vector() puts each value in the slot the generated table names, the
    generated default where none is given; an unknown name is refused with the fix."""
    from ancfpipe.errors import InputError
    from ancfpipe.model import Parameters

    p = Parameters(u=6.3, beta=0.5, d0=0.02, omega=17.5, direction=(0.6, 0.8))
    vec = p.vector()
    expect = {"u": 6.3, "beta": 0.5, "Pi0": 1e4, "d0": 0.02, "omega": 17.5, "ex": 0.6, "ey": 0.8}
    assert {n: vec[i] for n, i in SLOT.items()} == DEFAULT | expect  # any further: its default
    np.testing.assert_array_equal(vec, P)  # the element cases bind by the same names
    assert p.replace(u=2.0).u == 2.0 and p.replace(u=2.0).extra == ()
    with pytest.raises(InputError, match=r"parameters\.k_x: is not a parameter.*regenerate"):
        p.replace(k_x=1.0).vector()


@pytest.mark.parametrize("integrator", ["rhs", "rk4", "hht"])
def test_kernel_path_equals_band_path(integrator):
    """FirstOrder without the precomputed bands (f_nc from its kernels at every step, the path
    a nonlinear non-conservative term takes) gives the banded path's F, steps and Newton
    iterates: agreement to roundoff (1e-10 relative over 200 steps)."""
    m = _l_pipe(u=7.0, d0=0.05, omega=12.0)
    banded = m.first_order()
    assert banded.banded and m._asm.nc_linear and m._asm.has_nc
    kernels = _core.FirstOrder(m._asm, np.array(m.free), m.full(m.q0[m.free]), m._mass_chol,
                               np.ascontiguousarray(banded_mass_band(m)))
    assert not kernels.banded
    rng = np.random.default_rng(3)
    y = np.r_[m.q0[m.free] + 1e-4 * rng.standard_normal(m.n_free),
              1e-2 * rng.standard_normal(m.n_free)]
    if integrator == "rhs":
        a, b = banded(0.4, y), kernels(0.4, y)
    else:
        dt = 1e-4 if integrator == "rk4" else 2e-3
        options = Options(method=integrator, hht_alpha=-0.05, dt=dt, every=10 * dt,
                          watch=(0, 1, 2, 3), newton="full")
        step = step_of(m, y, options)
        ra, rb = (stepping.run(fo, m, y, 0.0, 200 * dt, options, step) for fo in (banded, kernels))
        assert ra.steps == rb.steps == 200 and ra.status is rb.status is stepping.Status.OK
        a, b = ra.watched, rb.watched
    assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max()


def banded_mass_band(m):
    from ancfpipe.model import band_width, to_band

    f = m.free
    return to_band(m.mass()[np.ix_(f, f)], band_width(m.pipe, f))
