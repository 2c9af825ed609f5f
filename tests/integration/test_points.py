# SPDX-License-Identifier: MIT
"""Point terms at nodes (issue 17, item 4): springs to ground and lumped masses of
derive/points.py against solutions written here independently of the ANCF code.

- The Euler-Bernoulli cantilever with end conditions for a tip mass mu, rotary inertia j and a
  rotational spring k_theta (dimensionless: w'''' = lambda^4 w, w(0) = w'(0) = 0,
  w''(1) = (j lambda^4 - k_theta) w'(1), w'''(1) = -mu lambda^4 w(1)), solved here as the
  determinant of its 4 x 4 boundary matrix.
- The classical linear equation of a cantilevered pipe conveying fluid with a translational
  spring k at the free end, eta'''' + u^2 eta'' + 2 sqrt(beta) u eta_dot' + eta_ddot = 0 plus
  the spring's energy k eta(1)^2 / 2, by a 12-mode Galerkin (Rayleigh-Ritz) solution on the
  clamped-free beam modes.
- The L-pipe's assembled matrices with the spring and mass added by hand to the right
  diagonal entries, solved with scipy.
- A free vibration in the time integrators against the exact beam's frequency.

Geometry: the straight pipe heads along -Y from its clamp at node 0, so X is across it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from ancfpipe import eigen, statics
from ancfpipe.dynamics import simulate
from ancfpipe.geometry import paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.points import PointTerm
from ancfpipe.stepping import Options
from ancfpipe.supports import Support
from scipy.optimize import brentq


def cantilever(elements: int, *terms: PointTerm, **params) -> Model:
    pipe = straight_pipe(1.0, elements)
    return Model(pipe, (Support(0, "clamped"),),
                 Parameters(beta=0.2, Pi0=1e4).replace(**params) if params
                 else Parameters(beta=0.2, Pi0=1e4), points=terms)


def tip(elements: int, **values) -> PointTerm:
    return PointTerm(elements, **values)


def lowest_lambdas(model: Model, count: int = 2) -> np.ndarray:
    """lambda_k = sqrt(w_k) of the lowest modes at rest (u = 0)."""
    w = eigen.spectrum(model, model.q0[model.free], count=count + 1).w.real
    return np.sqrt(np.sort(w[w > 1e-6])[:count])


# --------------------------------------------------------------------------- exact beam
def boundary_determinant(lam: float, mu: float = 0.0, j: float = 0.0,
                         k_theta: float = 0.0) -> float:
    """det of the end conditions for w = A cos + B sin + C cosh + D sinh (of lam x), scaled
    by e^-lam (the hyperbolic columns grow like e^lam)."""
    c, s, ch, sh = math.cos(lam), math.sin(lam), math.cosh(lam), math.sinh(lam)
    l2, l3, l4 = lam**2, lam**3, lam**4
    w1 = [c, s, ch, sh]  # w(1)
    d1 = [-lam * s, lam * c, lam * sh, lam * ch]  # w'(1)
    d2 = [-l2 * c, -l2 * s, l2 * ch, l2 * sh]  # w''(1)
    d3 = [l3 * s, -l3 * c, l3 * sh, l3 * ch]  # w'''(1)
    moment = [a - (j * l4 - k_theta) * b for a, b in zip(d2, d1)]  # w'' = (j l^4 - k_t) w'
    shear = [a + mu * l4 * b for a, b in zip(d3, w1)]  # w''' = -mu l^4 w
    A = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, lam, 0.0, lam], moment, shear])
    A[:, 2:] *= math.exp(-lam)  # det times e^(-2 lam) > 0: the same roots
    return float(np.linalg.det(A))


def first_root(**ends) -> float:
    """The smallest lam > 0.1 with a vanishing boundary determinant (bracketed on a grid)."""
    grid = np.arange(0.1, 6.0, 0.01)
    f = [boundary_determinant(g, **ends) for g in grid]
    i = next(k for k in range(len(f) - 1) if f[k] * f[k + 1] < 0)
    return brentq(lambda g: boundary_determinant(g, **ends), grid[i], grid[i + 1], xtol=1e-13)


def test_the_exact_beam_reference_has_the_classical_values():
    """The reference itself: the cantilever's 1.87510, a tip mass of ratio 1 gives 1.24792
    (the root of 1 + cos cosh + mu lam (cos sinh - sin cosh) = 0 too), and a huge rotary
    inertia makes the end a guided one (tan + tanh = 0: 2.36502)."""
    assert first_root() == pytest.approx(1.87510407, abs=1e-7)
    lam = first_root(mu=1.0)
    assert lam == pytest.approx(1.24792, abs=1e-5)
    closed = (1 + math.cos(lam) * math.cosh(lam)
              + lam * (math.cos(lam) * math.sinh(lam) - math.sin(lam) * math.cosh(lam)))
    assert abs(closed) < 1e-10
    assert first_root(j=1e6) == pytest.approx(2.36502, abs=1e-4)


def test_tip_mass_of_ratio_one_gives_lambda1_1_24792():
    """Tip mass / (pipe and fluid mass) = 1, no rotary inertia, u = 0, 10 elements: lambda1
    within 1e-3 of 1.24792 and of this file's own root (measured 1.247917: 3e-6)."""
    lam = lowest_lambdas(cantilever(10, tip(10, mass=1.0)))[0]
    assert lam == pytest.approx(1.24792, abs=1e-3)
    assert lam == pytest.approx(first_root(mu=1.0), abs=1e-3)


@pytest.mark.parametrize("ends", [dict(mu=1.0, j=0.05), dict(mu=0.2, j=0.01),
                                  dict(k_theta=5.0), dict(mu=0.5, k_theta=20.0)],
                         ids=["mass_inertia", "light_mass_inertia", "rot_spring",
                              "mass_rot_spring"])
def test_tip_rotary_inertia_and_rotational_spring_follow_the_exact_beam(ends):
    """Rotary inertia (the director form of derive/points.py, exact in the linear theory) and
    a rotational spring at the tip: lambda1 within 1e-3 relative of the exact beam (12
    elements; measured <= 4e-7)."""
    term = tip(12, mass=ends.get("mu", 0.0), rotary_inertia=ends.get("j", 0.0),
               k_theta=ends.get("k_theta", 0.0))
    lam = lowest_lambdas(cantilever(12, term))[0]
    assert lam == pytest.approx(first_root(**ends), rel=1e-3)


# --------------------------------------------------------------------------- Galerkin
def _beam_roots(n: int) -> np.ndarray:
    """Clamped-free beam: 1 + cos(l) cosh(l) = 0, scaled as cos(l) + 1/cosh(l) = 0."""
    return np.array([brentq(lambda x: math.cos(x) + 1.0 / math.cosh(x),
                            max(1.0, (k + 0.5) * math.pi - 1.0), (k + 0.5) * math.pi + 1.0,
                            xtol=1e-14) for k in range(n)])


def _beam_modes(lam: np.ndarray, x: np.ndarray):
    """phi, phi', phi'' of the clamped-free modes, the hyperbolic part as exponentials."""
    out = []
    for k in lam:
        sig = (math.cos(k) + math.cosh(k)) / (math.sin(k) + math.sinh(k))
        se = (math.sin(k) - math.cos(k) - math.exp(-k)) / ((math.sin(k) + math.sinh(k))
                                                           * math.exp(-k))
        a, b = se * np.exp(k * (x - 1.0)), (1 + sig) * np.exp(-k * x)
        c, s = np.cos(k * x), np.sin(k * x)
        out.append((c - sig * s - 0.5 * (a + b), k * (-s - sig * c - 0.5 * (a - b)),
                    k * k * (-c + sig * s - 0.5 * (a + b))))
    return [np.array(z) for z in zip(*out)]


class Galerkin:
    """The classical linear equation with an end spring k on ``modes`` beam modes:
    M q_dd + 2 sqrt(beta) u D q_d + (Lambda^4 + u^2 B + k phi(1) phi(1)^T) q = 0."""

    def __init__(self, modes: int = 12):
        xg, wg = np.polynomial.legendre.leggauss(400)
        x, w = (xg + 1) / 2, wg / 2
        self.lam = _beam_roots(modes)
        P, D1, D2 = _beam_modes(self.lam, x)
        self.M, self.B, self.D = (P * w) @ P.T, (P * w) @ D2.T, (P * w) @ D1.T
        self.end = _beam_modes(self.lam, np.array([1.0]))[0][:, 0]
        self.n = modes

    def eigenvalues(self, k: float, u: float, beta: float = 0.2) -> np.ndarray:
        """Eigenvalues lambda of the first-order system (e^(lambda t))."""
        K = np.diag(self.lam**4) + u**2 * self.B + k * np.outer(self.end, self.end)
        C = 2 * math.sqrt(beta) * u * self.D
        Z, I = np.zeros((self.n, self.n)), np.eye(self.n)
        A = np.block([[Z, I], [-np.linalg.solve(self.M, K), -np.linalg.solve(self.M, C)]])
        return np.linalg.eigvals(A)

    def lambda1(self, k: float) -> float:
        """sqrt of the lowest frequency at u = 0."""
        w = np.abs(self.eigenvalues(k, 0.0).imag)
        return float(math.sqrt(w[w > 1e-9].min()))

    def critical(self, k: float, beta: float = 0.2) -> tuple[float, str]:
        """(u_cr, "flutter" or "divergence") of the first loss of stability."""
        def growth(u):
            return float(self.eigenvalues(k, u, beta).real.max())
        us = np.arange(0.25, 12.0, 0.25)
        i = next(j for j, u in enumerate(us) if growth(u) > 1e-9)
        u_cr = brentq(lambda u: growth(u) - 1e-12, us[i - 1], us[i], xtol=1e-10)
        lam = self.eigenvalues(k, u_cr + 1e-6, beta)
        kind = "flutter" if abs(lam[lam.real.argmax()].imag) > 1e-3 else "divergence"
        return u_cr, kind


GALERKIN = Galerkin()


def test_the_galerkin_reference_has_the_known_limits():
    """Without the spring 5.5916 (flutter, as tests/integration/test_gravity.py's); a stiff
    spring tends to the clamped-pinned beam's 3.92660 and the divergence of the
    clamped-pinned pipe at u = 4.4934 (tan u = u; 12 modes: 4.4962 at k = 1e4)."""
    assert GALERKIN.critical(0.0) == (pytest.approx(5.5916, abs=2e-4), "flutter")
    assert GALERKIN.lambda1(1e4) == pytest.approx(3.92660, rel=1e-3)
    u_cr, kind = GALERKIN.critical(1e4)
    assert kind == "divergence" and u_cr == pytest.approx(4.4934, rel=1e-3)


@pytest.mark.parametrize("k", [1.0, 10.0, 100.0, 1e4])
def test_an_end_spring_moves_the_first_frequency_toward_clamped_pinned(k):
    """lambda1 of the 12-element pipe at u = 0 with a spring across the free end, within
    1e-3 relative of the Galerkin solution (measured <= 6e-5), growing with k from the
    cantilever's 1.8751 toward the clamped-pinned 3.92660."""
    lam = lowest_lambdas(cantilever(12, tip(12, k=(k, 0.0))))[0]
    assert lam == pytest.approx(GALERKIN.lambda1(k), rel=1e-3)
    assert 1.8751 < lam < 3.92660


@pytest.mark.parametrize("k,kind", [(10.0, "flutter"), (30.0, "flutter"),
                                    (100.0, "divergence"), (1e4, "divergence")])
def test_an_end_spring_turns_flutter_into_clamped_pinned_divergence(k, kind):
    """beta = 0.2: the spring first raises the flutter velocity (5.59 -> 6.28 at k = 10,
    6.87 at 30), then the pipe diverges instead, from 4.72 at k = 100 toward the
    clamped-pinned 4.4934: eigen.stability of the 12-element pipe against the Galerkin
    model with the spring, same kind, u_cr within 1 % (measured <= 0.2 %)."""
    st = eigen.stability(cantilever(12, tip(12, k=(k, 0.0))), u_max=8.0, tol=1e-5)
    u_ref, kind_ref = GALERKIN.critical(k)
    assert kind_ref == kind and st.kind == kind
    assert st.u_cr == pytest.approx(u_ref, rel=1e-2)


# --------------------------------------------------------------------------- L-pipe
@pytest.mark.parametrize("u", [0.0, 4.0])
def test_a_spring_at_the_l_pipes_mid_node_is_its_stiffness_on_the_diagonal(u):
    """The paper's L-pipe (4 elements per segment) with springs kx = 50, ky = 20 and a mass
    0.3 at its middle node: the model's spectrum about its equilibrium equals the eigenvalues
    of the model without the point term's matrices there with k added to K's and 0.3 to M's
    diagonal entries of the node's x and y (scipy, dense; measured: equal to the last bit);
    the frequencies have moved (|w| 4.20, 13.59, 54.55 -> 6.05, 13.46, 52.09 at u = 0)."""
    pipe = paper_l_pipe(4)
    node = pipe.n_nodes // 2
    params = Parameters(beta=0.5, Pi0=1e4, u=u)
    term = PointTerm(node, k=(50.0, 20.0), mass=0.3)
    bare = Model(pipe, (Support(0, "clamped"),), params, flow=True)
    held = Model(pipe, (Support(0, "clamped"),), params, flow=True, points=(term,))
    q = statics.equilibrium(held, u)[held.free]
    M, C, K = bare.linearised(q)
    pos = {int(g): i for i, g in enumerate(bare.free)}
    for c, k in enumerate(term.k):
        i = pos[4 * node + c]
        K[i, i] += k
        M[i, i] += term.mass
    A = np.block([[np.zeros_like(M), np.eye(len(M))], [-sla.solve(M, K), -sla.solve(M, C)]])
    expect = sla.eigvals(A)
    got = eigen.spectrum(held, q).lam
    scale = np.abs(expect).max()
    dist = np.abs(got[:, None] - expect[None, :])  # each one's nearest in the other set
    assert max(dist.min(0).max(), dist.min(1).max()) <= 1e-8 * scale
    w_held = np.sort(np.abs(eigen.spectrum(held, q).w))[:3]
    w_bare = np.sort(np.abs(eigen.spectrum(bare, q).w))[:3]
    assert np.abs(w_held / w_bare - 1).max() > 0.05  # the spring and mass do change them


@pytest.mark.parametrize("method,rtol", [("rk4", 1e-5), ("hht", 1e-4)])
def test_free_vibration_with_a_tip_body_swings_at_the_exact_frequency(method, rtol):
    """The point mass and rotary inertia in the time integrators: started in mode 1 (10
    elements, mu = 1, j = 0.05, amplitude 1e-3), the tip crosses zero at the exact beam's
    w1 = lambda1^2 = 1.49106 (measured: RK4 1.5e-8, HHT's default step 2.2e-6 relative)."""
    m = cantilever(10, tip(10, mass=1.0, rotary_inertia=0.05))
    sp = eigen.spectrum(m, m.q0[m.free], with_modes=True)
    i = int(np.argmin(np.where(sp.w.real > 1e-6, sp.w.real, np.inf)))
    q = m.q0 + 1e-3 * sp.modes[:, i].real
    w1 = first_root(mu=1.0, j=0.05) ** 2
    run = simulate(m, np.r_[q[m.free], np.zeros(m.n_free)], 3 * 2 * math.pi / w1,
                   Options(method=method))
    x, t = run.tip[:, 0], run.t
    s = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))  # upward crossings, interpolated
    crossings = t[s] - x[s] * (t[s + 1] - t[s]) / (x[s + 1] - x[s])
    assert len(crossings) >= 2
    assert 2 * math.pi / np.diff(crossings).mean() == pytest.approx(w1, rel=rtol)
