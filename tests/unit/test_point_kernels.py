# SPDX-License-Identifier: MIT
"""Point terms (runtime/points.py, generated/ap_points.c): the kernels' Jacobians and roles,
the assembly (a scene without point terms is assembled exactly as before), the lumped mass's
weight and base load, and the [[points]] scene keys with their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomllib
from ancfpipe import _core, statics
from ancfpipe.errors import InputError
from ancfpipe.geometry import paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.points import PointTerm
from ancfpipe.scene import parse_scene
from ancfpipe.supports import Support
from ancfpipe.units import Physical, to_dimensionless
from element_cases import P_ALL_TERMS, parameters

EPS = np.finfo(float).eps
VARIANTS = _core.point_variant_names()
NAMES = _core.point_ref_names()


def point_ref(x0=(0.3, -0.2), t0=(0.6, 0.8), kx=3.0, ky=7.0, k_theta=2.5, mass=0.4,
              rotary_inertia=0.02) -> np.ndarray:
    """A point term's ref by the generated slot names (node reference, then constants)."""
    values = dict(zip(NAMES[:4], (*x0, *t0))) | dict(
        kx=kx, ky=ky, k_theta=k_theta, mass=mass, rotary_inertia=rotary_inertia)
    return np.array([values[n] for n in NAMES])


def state(rng, ref: np.ndarray, rotation: float) -> tuple[np.ndarray, ...]:
    """(q, qd, qdd) of the node (slots 0..3; 4..7 random too: they must not matter): the
    slope turned by ``rotation`` and stretched by 3 %."""
    c, s = math.cos(rotation), math.sin(rotation)
    slope = 1.03 * np.array([[c, -s], [s, c]]) @ ref[2:4]
    q = np.r_[ref[:2] + 0.1 * rng.standard_normal(2), slope, rng.standard_normal(4)]
    return q, rng.standard_normal(8), rng.standard_normal(8)


def kernel(variant, name, q, qd, qdd, ref, p, t, rule):
    return _core.element_kernel(variant, name, q, qd, qdd, ref, p, t, *rule)


P = parameters(P_ALL_TERMS, gamma=0.7, gx=0.6, gy=-0.8)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("rotation", [0.01, 1.2, -2.6])
def test_point_jacobians_match_central_differences(variant, rotation, rng, rule):
    """jac_q and potential_tangent against central differences of the residual and of the
    potential force, the mass against d r/d qdd; up to rotations of 2.6 rad."""
    ref = point_ref()
    q, qd, qdd = state(rng, ref, rotation)
    for jac, of, slot in (("jac_q", "residual", 0), ("potential_tangent", "potential_force", 0),
                          ("mass", "residual", 2)):
        y = [q, qd, qdd]
        J = kernel(variant, jac, *y, ref, P, 0.3, rule)
        fd = np.zeros((8, 8))
        for j in range(8):
            h = EPS ** (1 / 3) * max(1.0, abs(y[slot][j]))
            yp, ym = [a.copy() for a in y], [a.copy() for a in y]
            yp[slot][j] += h
            ym[slot][j] -= h
            fd[:, j] = (kernel(variant, of, *yp, ref, P, 0.3, rule)
                        - kernel(variant, of, *ym, ref, P, 0.3, rule)) / (2 * h)
        assert np.abs(J - fd).max() <= 1e-7 * np.abs(J).max(), (jac, rotation)
        assert not J[4:].any() and not J[:, 4:].any()  # only the node's own slots


@pytest.mark.parametrize("variant", VARIANTS)
def test_point_residual_is_the_sum_of_the_roles(variant, rng, rule):
    """r = M qdd + f_pot + b g(t) (eq. 5) for the point kernels, taken by role."""
    ref = point_ref()
    q, qd, qdd = state(rng, ref, 0.8)
    t = 0.81
    total = np.zeros(8)
    for k in _core.kernel_table(variant):
        value = kernel(variant, k["name"], q, qd, qdd, ref, P, t, rule)
        if k["role"] == "mass":
            total += value @ qdd
        elif k["role"] == "time_load":
            total += value * _core.time_law(variant, k["name"], P, t)
        elif k["role"] == "potential" and k["wrt"] == "none":
            total += value
    r = kernel(variant, "residual", q, qd, qdd, ref, P, t, rule)
    assert np.abs(total - r).max() <= 1e3 * EPS * np.abs(r).max()
    assert {k["role"] for k in _core.kernel_table(variant)} <= set(_core.ROLES)
    assert "nonconservative" not in {k["role"] for k in _core.kernel_table(variant)}


def test_rotational_spring_is_exact_for_large_rotation(rule):
    """The rotational spring's force on the slope is k_theta phi dphi/dr' with phi the exact
    angle: turning the slope by 2.5 rad (stretched 1.5) gives |f| = k_theta 2.5 / |r'|,
    perpendicular to r'; the spring's energy is unchanged by the stretch alone."""
    ref = point_ref(kx=0.0, ky=0.0, mass=0.0, rotary_inertia=0.0, k_theta=4.0)
    c, s = math.cos(2.5), math.sin(2.5)
    q = np.r_[ref[:2], 1.5 * np.array([[c, -s], [s, c]]) @ ref[2:4], np.zeros(4)]
    z = np.zeros(8)
    f = kernel("point_none", "potential_force", q, z, z, ref, P, 0.0, rule)[2:4]
    assert np.linalg.norm(f) == pytest.approx(4.0 * 2.5 / 1.5, rel=1e-13)
    assert abs(f @ q[2:4]) <= 1e-14 * np.linalg.norm(f)
    stretched = np.r_[ref[:2], 1.7 * ref[2:4], np.zeros(4)]
    f = kernel("point_none", "potential_force", stretched, z, z, ref, P, 0.0, rule)
    assert np.abs(f).max() == 0.0


def test_point_mass_matrix(rule):
    """diag(m, m, J/g0, J/g0), constant (g0 = |r0'|^2 = 1 here)."""
    ref = point_ref(mass=0.4, rotary_inertia=0.02)
    z = np.zeros(8)
    M = kernel("point_none", "mass", z, z, z, ref, P, 0.0, rule)
    np.testing.assert_array_equal(np.diag(M)[:4], [0.4, 0.4, 0.02, 0.02])
    assert np.count_nonzero(M) == 4


# --------------------------------------------------------------------------- assembly
def l_model(*points, **kw) -> Model:
    return Model(paper_l_pipe(3), (Support(0, "clamped"),),
                 Parameters(beta=0.5, Pi0=1e4, u=5.0, d0=0.01, omega=17.5), points=points, **kw)


def test_without_point_terms_nothing_changes():
    """No point term: the assembly is the elements' alone (no extra work). A point term whose
    values are all 0 adds exact zeros: every matrix and force is the same to the last bit
    (its scatter adds 0.0)."""
    bare, zero = l_model(), l_model(PointTerm(5))
    assert bare._asm.n_el == bare.pipe.n_elements
    assert zero._asm.n_el == bare.pipe.n_elements + 1
    rng = np.random.default_rng(3)
    q = bare.q0 + 1e-2 * rng.standard_normal(bare.q0.size)
    qd = rng.standard_normal(bare.q0.size)
    for name in ("mass",):
        np.testing.assert_array_equal(getattr(bare, name)(), getattr(zero, name)())
    for name in ("potential_force", "potential_tangent", "static_jacobian"):
        np.testing.assert_array_equal(getattr(bare, name)(q), getattr(zero, name)(q))
    np.testing.assert_array_equal(bare.residual(q, qd, qd, 0.3), zero.residual(q, qd, qd, 0.3))
    np.testing.assert_array_equal(bare.time_load(), zero.time_load())
    f_bare, f_zero = bare.first_order(), zero.first_order()
    y = np.r_[q[bare.free], qd[bare.free]]
    np.testing.assert_array_equal(f_bare(0.37, y), f_zero(0.37, y))


def test_lumped_mass_carries_the_base_load_and_keeps_the_model_immutable():
    """With base excitation the lumped mass adds m e to the time load on its node's x and y
    (the frame's inertial load; no fluid in it); ``at`` keeps the point terms."""
    term = PointTerm(4, mass=0.25)
    bare, held = l_model(), l_model(term)
    d = held.time_load() - bare.time_load()
    e = np.array(held.params.direction)
    np.testing.assert_allclose(d[16:18], 0.25 * e, rtol=0, atol=1e-15)
    assert np.abs(np.delete(d, [16, 17])).max() <= 1e-15
    moved = held.at(u=6.0)
    assert moved.points == (term,) and held.params.u == 5.0


def test_weight_of_a_tip_mass_deflects_the_tip_by_mu_gamma_over_3():
    """A horizontal cantilever (gravity across it) with a tip mass mu: the linear tip
    deflection gamma/8 (own weight) + mu gamma/3 (the tip load mu gamma in EI/L^2), to 1e-3
    at gamma = 1e-3."""
    pipe = straight_pipe(1.0, 8)
    m = Model(pipe, (Support(0, "clamped"),),
              Parameters(beta=0.2, Pi0=1e4).replace(gamma=1e-3, gx=1.0, gy=0.0),
              points=(PointTerm(pipe.tip_node, mass=2.0),))
    tip = m.tip(statics.equilibrium(m)) - m.tip(m.q0)
    assert tip[0] == pytest.approx(1e-3 / 8 + 2.0 * 1e-3 / 3, rel=1e-3)


# --------------------------------------------------------------------------- scene keys
HEAD = """[geometry]
start = [0.0, 0.0]
heading = -90.0
segments = [{ kind = "straight", length = 1.0, elements = 8 }]
"""
PARAMS = "[parameters]\nbeta = 0.2\nPi0 = 1e4\n"


def scene(points: str, head: str = HEAD, params: str = PARAMS):
    return parse_scene(tomllib.loads(head + points + params), "case.toml")


def test_scene_keys_give_the_point_terms():
    s = scene('[[points]]\nat = "tip"\nmass = 1.0\nrotary_inertia = 0.1\n'
              '[[points]]\ns = 0.5\nk = [10.0, 0.0]\nk_theta = 2.0\n'
              '[[points]]\nnode = 2\nk = [0.0, 3.0]\n')
    assert s.points == (PointTerm(8, mass=1.0, rotary_inertia=0.1),
                        PointTerm(4, k=(10.0, 0.0), k_theta=2.0), PointTerm(2, k=(0.0, 3.0)))
    assert s.model().points == s.points
    assert scene("").points == ()


@pytest.mark.parametrize("entry,field,words", [
    ("node = 9\nmass = 1.0", "points[0].node", "node 9 does not exist"),
    ("s = 0.3\nmass = 1.0", "points[0].s", "0.3 is not at a node"),
    ("s = 1.5\nmass = 1.0", "points[0].s", "must be in [0, 1]"),
    ('at = "middle"\nmass = 1.0', "points[0].at", "unknown value 'middle'"),
    ('node = 2\nat = "tip"\nmass = 1.0', "points[0].at", "give exactly one of node, at and s"),
    ("mass = 1.0", "points[0].node", "give exactly one of node, at and s; none is given"),
    ("node = 2\nk = [-1.0, 0.0]", "points[0].k[0]", "must be >= 0"),
    ("node = 2\nk_theta = -2.0", "points[0].k_theta", "must be in [0, inf)"),
    ("node = 2\nmass = -1.0", "points[0].mass", "must be in [0, inf)"),
    ("node = 2\nrotary_inertia = -1.0", "points[0].rotary_inertia", "must be in [0, inf)"),
    ("node = 2\nk = [1.0]", "points[0].k", "expected an array of two numbers"),
    ("node = 2", "points[0].k", "no spring and no mass"),
    ("node = 2\nspring = 1.0", "points[0].spring", "unknown key 'spring'"),
])
def test_scene_errors_name_the_key(entry, field, words):
    with pytest.raises(InputError) as info:
        scene(f"[[points]]\n{entry}\n")
    assert info.value.field == field and words in str(info.value), str(info.value)


def test_one_entry_per_node():
    with pytest.raises(InputError, match=r"points\[1\].node: node 8 already has the point "
                       r"term points\[0\]; give one \[\[points\]\] entry per node"):
        scene('[[points]]\nat = "tip"\nmass = 1.0\n[[points]]\nnode = 8\nk = [1.0, 1.0]\n')


def test_physical_scene_converts_si_to_the_pipe_scales():
    """k in N/m -> k L^3/EI, k_theta in N m/rad -> k_theta L/EI, mass in kg -> m/((M+m) L),
    rotary inertia in kg m^2 -> J/((M+m) L^3); s in m."""
    wall = dict(E=210e9, rho_pipe=7800.0, rho_fluid=1000.0, d_outer=0.1, d_inner=0.09)
    phys = "[physical]\n" + "".join(f"{k} = {v!r}\n" for k, v in wall.items())
    head = HEAD.replace("length = 1.0", "length = 2.0")
    s = scene("[[points]]\ns = 1.0\nk = [1e5, 2e5]\nk_theta = 3e4\nmass = 12.0\n"
              "rotary_inertia = 0.5\n", head, phys)
    d = to_dimensionless(Physical(**wall), 2.0)
    L, EI, mu = 2.0, d.EI, (d.M + d.m) * 2.0
    (t,) = s.points
    assert t.node == 4
    np.testing.assert_allclose([*t.k, t.k_theta, t.mass, t.rotary_inertia],
                               [1e5 * L**3 / EI, 2e5 * L**3 / EI, 3e4 * L / EI, 12.0 / mu,
                                0.5 / (mu * L**2)], rtol=1e-14)
