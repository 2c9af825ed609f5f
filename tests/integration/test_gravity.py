# SPDX-License-Identifier: MIT
"""Gravity (issue 17, item 1): the potential -gamma g.r of derive/energies.py against
solutions written here independently of the ANCF code: the linear cantilever's gamma/8, the
large-deflection heavy elastica (scipy's solve_bvp), Greenhill's buckling under self-weight
and the hanging cantilever's flutter velocity by a Galerkin solution of the classical linear
equation (Paidoussis, Fluid-Structure Interactions vol. 1, ch. 3):

    eta'''' + [u^2 - gamma (1 - x)] eta'' + gamma eta' + 2 sqrt(beta) u eta_dot' + eta_ddot = 0.

Geometry: the straight pipe heads along -Y from its clamp at node 0 (geometry.straight_pipe);
gravity's unit direction (gx, gy) defaults to (0, -1): hanging.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import eigen, statics
from ancfpipe.geometry import straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support
from scipy.integrate import solve_bvp
from scipy.optimize import brentq


def cantilever(elements: int, Pi0: float = 1e4, **gravity) -> Model:
    return Model(straight_pipe(1.0, elements), (Support(0, "clamped"),),
                 Parameters(beta=0.2, Pi0=Pi0).replace(**gravity))


def test_small_weight_across_the_pipe_deflects_the_tip_by_gamma_over_8():
    """Gravity across the pipe (along +X): the linear cantilever's w_tip = q L^4 / (8 EI),
    i.e. gamma / 8, to 1e-3 at gamma = 1e-3 (measured 2e-8: the cubic term is exact per
    element, what is left is the gamma^2 nonlinearity)."""
    m = cantilever(8, gamma=1e-3, gx=1.0, gy=0.0)
    tip = m.tip(statics.equilibrium(m)) - m.tip(m.q0)
    assert tip[0] == pytest.approx(1e-3 / 8, rel=1e-3)
    assert abs(tip[1]) < 1e-6  # second order: the tip rises by about (gamma/8)^2


def heavy_elastica(gamma: float) -> tuple[float, float]:
    """Tip (across, along) of the inextensible heavy cantilever: theta'' = -gamma (1 - s)
    cos(theta), theta(0) = 0, theta'(1) = 0 (theta the slope's angle from the clamp's
    direction towards gravity), x = int sin(theta), y = int cos(theta); the weight raised
    in steps, each solve from the last."""
    s = np.linspace(0.0, 1.0, 401)
    y = np.zeros((2, s.size))
    for g in np.linspace(0.0, gamma, 1 + int(math.ceil(gamma)))[1:]:  # raised in steps
        sol = solve_bvp(lambda s, y, g=g: np.vstack([y[1], -g * (1.0 - s) * np.cos(y[0])]),
                        lambda a, b: np.array([a[0], b[1]]), s, y, tol=1e-10,
                        max_nodes=100_000)
        assert sol.success
        y = sol.sol(s)
    fine = np.linspace(0.0, 1.0, 20_001)
    th = sol.sol(fine)[0]
    w = np.full(fine.size, 1.0 / (fine.size - 1))
    w[[0, -1]] *= 0.5
    return float(w @ np.sin(th)), float(w @ np.cos(th))


@pytest.mark.parametrize("gamma", [1.0, 10.0, 50.0])
def test_large_weight_follows_the_heavy_elastica(gamma):
    """gamma = 1..50 across the pipe: the tip of the ANCF cantilever (16 elements, Pi0 =
    1e7: nearly inextensible) against the elastica's, within 1e-3 of the length. The load is
    raised in steps (each Newton from the last equilibrium)."""
    m = cantilever(16, Pi0=1e5, gx=1.0, gy=0.0)
    q = m.q0[m.free]
    for g in np.linspace(0.0, gamma, 1 + int(math.ceil(gamma)))[1:]:
        q = statics.newton(m.at(gamma=float(g)), q)[0]
    tip = m.tip(m.full(q)) - m.tip(m.q0)
    across, along = heavy_elastica(gamma)
    # the tip moves across by x and towards the clamp (+Y) by 1 - y
    np.testing.assert_allclose(tip, [across, 1.0 - along], rtol=0, atol=1e-3)


def test_the_standing_cantilever_buckles_under_its_own_weight_at_greenhill():
    """Gravity along +Y compresses the pipe that stands on its clamp: the straight state loses
    stability by divergence (a real eigenvalue crosses zero) at gamma = 7.837 (Greenhill;
    the Bessel root of the classical equation), within 0.5 % (8 elements)."""
    m = cantilever(8, gx=0.0, gy=1.0)

    def unstable(gamma: float) -> bool:
        at = m.at(gamma=gamma)
        q = statics.equilibrium(at)
        lam = eigen.spectrum(at, q[m.free]).lam
        return bool(lam.real.max() > 1e-8 * max(1.0, np.abs(lam).max()))

    lo, hi = 7.0, 8.5
    assert not unstable(lo) and unstable(hi)
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    assert 0.5 * (lo + hi) == pytest.approx(7.837, rel=5e-3)


# --------------------------------------------------------------------------- Galerkin
def _beam_roots(n: int) -> np.ndarray:
    """Clamped-free beam: 1 + cos(l) cosh(l) = 0, scaled as cos(l) + 1/cosh(l) = 0."""
    f = lambda x: math.cos(x) + 1.0 / math.cosh(x)  # noqa: E731
    return np.array([brentq(f, max(1.0, (k + 0.5) * math.pi - 1.0), (k + 0.5) * math.pi + 1.0,
                            xtol=1e-14) for k in range(n)])


def _beam_modes(lam: np.ndarray, x: np.ndarray):
    """phi, phi', phi'' of the clamped-free modes, in a form stable for large lam:
    cos - sigma sin - (cosh - sigma sinh), the hyperbolic part as exponentials."""
    out = []
    for k in lam:
        sig = (math.cos(k) + math.cosh(k)) / (math.sin(k) + math.sinh(k))
        se = (math.sin(k) - math.cos(k) - math.exp(-k)) / ((math.sin(k) + math.sinh(k))
                                                           * math.exp(-k))
        a, b = se * np.exp(k * (x - 1.0)), (1 + sig) * np.exp(-k * x)  # (1 - sig) e^kx, ...
        c, s = np.cos(k * x), np.sin(k * x)
        out.append((c - sig * s - 0.5 * (a + b), k * (-s - sig * c - 0.5 * (a - b)),
                    k * k * (-c + sig * s - 0.5 * (a + b))))
    return [np.array(z) for z in zip(*out)]


def galerkin_u_cr(beta: float, gamma: float, modes: int = 12) -> float:
    """u_cr of the classical linear equation (module docstring) by a Galerkin solution on
    the clamped-free beam modes (orthonormal: M = I, int phi phi'''' = lambda^4)."""
    xg, wg = np.polynomial.legendre.leggauss(400)
    x, w = (xg + 1) / 2, wg / 2
    lam = _beam_roots(modes)
    P, D1, D2 = _beam_modes(lam, x)
    norm = np.sqrt((P**2 * w).sum(1))[:, None]
    P, D1, D2 = P / norm, D1 / norm, D2 / norm
    B, Bx, Cd = (P * w) @ D2.T, (P * w * (1 - x)) @ D2.T, (P * w) @ D1.T

    def growth(u: float) -> float:
        K = np.diag(lam**4) + u**2 * B - gamma * Bx + gamma * Cd
        C = 2 * math.sqrt(beta) * u * Cd
        A = np.block([[np.zeros((modes, modes)), np.eye(modes)], [-K, -C]])
        return float(np.linalg.eigvals(A).real.max())

    us = np.arange(0.25, 30.0, 0.25)
    i = next(k for k, u in enumerate(us) if growth(u) > 1e-9)
    return brentq(lambda u: growth(u) - 1e-12, us[i - 1], us[i], xtol=1e-10)


def test_the_galerkin_reference_has_the_known_values():
    """The reference itself: beta = 0.2, gamma = 0 gives the classical 5.59 (MODEL.md row 18:
    5.5916; gamma = 10: 6.3401)."""
    assert galerkin_u_cr(0.2, 0.0) == pytest.approx(5.5916, abs=2e-4)
    assert galerkin_u_cr(0.2, 10.0) == pytest.approx(6.3401, abs=2e-4)


@pytest.mark.parametrize("gamma", [0.0, 10.0, 100.0])
def test_the_hanging_cantilevers_flutter_velocity_rises_with_gravity_as_galerkin_says(gamma):
    """beta = 0.2, hanging (gravity along the pipe, away from the clamp): eigen.stability's
    u_cr of the 12-element ANCF pipe within 1 % of the Galerkin solution (measured: 0.003 %,
    0.06 %, 0.33 % at gamma = 0, 10, 100; what is left at 100 is the axial stretch under the
    weight, gamma / Pi0 = 1 % at the clamp, which the linear equation leaves out)."""
    st = eigen.stability(cantilever(12, gamma=gamma), u_max=14.0, tol=1e-5)
    assert st.kind == "flutter"
    assert st.u_cr == pytest.approx(galerkin_u_cr(0.2, gamma), rel=1e-2)


def test_scene_keys_dimensionless_and_physical(tmp_path):
    """[parameters] gamma, gx, gy (the generated names) in a dimensionless scene, and
    [physical] g (m/s^2) with g_direction (degrees) in a physical one, converted to gamma =
    (M + m) g L^3 / EI: a static analysis of the horizontal heavy cantilever gives gamma / 8;
    a direction that is not a unit vector is refused, naming the key."""
    import ancfpipe
    import tomllib
    from ancfpipe.errors import InputError
    from ancfpipe.scene import parse_scene
    from ancfpipe.units import Physical, to_dimensionless

    head = """[geometry]
segments = [{ kind = "straight", length = 1.0, elements = 8 }]
"""
    dimless = head + """[parameters]
beta = 0.2
Pi0 = 1e4
gamma = 1e-3
gx = 1.0
gy = 0.0
[analysis.static]
u = 0.0
"""
    path = tmp_path / "g.toml"
    path.write_text(dimless)
    tip = ancfpipe.load(path).run().static.tip_displacement[0]
    assert tip[0] == pytest.approx(1e-3 / 8, rel=1e-3)
    with pytest.raises(InputError, match=r"parameters.gx: \(gx, gy\) = \(1, 1\) is not a unit"):
        parse_scene(tomllib.loads(dimless.replace("gy = 0.0", "gy = 1.0")))
    wall = dict(E=210e9, rho_pipe=7800.0, rho_fluid=1000.0, d_outer=0.1, d_inner=0.09)
    physical = head.replace("length = 1.0", "length = 2.0") + "[physical]\n" + "".join(
        f"{k} = {v!r}\n" for k, v in wall.items()) + "g = 9.81\ng_direction = 0.0\n"
    scene = parse_scene(tomllib.loads(physical))
    d = to_dimensionless(Physical(**wall), 2.0)
    gamma = (d.M + d.m) * 9.81 * 2.0**3 / d.EI
    p = scene.params().values()
    assert p["gamma"] == pytest.approx(gamma, rel=1e-12) and (p["gx"], p["gy"]) == (1.0, 0.0)
