# SPDX-License-Identifier: MIT
"""Physical values where only self-consistency was checked before (issue 7, item 10).

1. Bifurcation-sweep samples against the directly computed linear periodic response.
2. Large stretch (separates the strain measures) and the large-deflection elastica.
3. (tests/derive/test_paper_reference.py: the kernels against Appendix A, without derive/.)
4. omega_cr of the straight cantilevers and the L-pipe against references with provenance.
5. Quadrature and mesh convergence at the default settings.
6. The constant load of the clamped slope coordinates in the time integrators.
All quantities dimensionless (eq. 4).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import cases
import numpy as np
import pytest
import scipy.linalg as sla
import tomllib
from ancfpipe import analyses, dynamics, eigen, scenes, statics
from ancfpipe.analyses import sweep_point
from ancfpipe.geometry import paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.scene import BifurcationAnalysis, Numerics, load_scene
from ancfpipe.stepping import Options
from ancfpipe.supports import Support
from scipy.optimize import brentq
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc

REFS = tomllib.loads((Path(__file__).parent.parent / "data" / "benchmarks.toml").read_text())
BENCH = {b["id"]: b for b in REFS["benchmark"]}


def tip_slots(model: Model) -> tuple[int, int]:
    """Positions of the tip's X and Y coordinates among the free coordinates."""
    i = 4 * model.pipe.tip_node
    return int(np.searchsorted(model.free, i)), int(np.searchsorted(model.free, i + 1))


# --- 1. sweep samples against the linear forced response -------------------------------------

SWEEP_U, SWEEP_D0 = 5.0, 1e-3
SWEEP_OMEGAS = (10.0, 16.0, 50.0)  # below, at (broad, zeta = 0.44) and between resonances
# Odd part (d0 and -d0) against the linear response, relative to the larger tip amplitude:
# RK4 measured <= 1.3e-4 (what is left is the cubic nonlinearity), HHT <= 1.8e-3 (its period
# error at 40 steps per period and its numerical damping).
ODD_TOL = {"rk4": 5e-4, "hht": 5e-3}
RAW_TOL = 0.03  # one sign of d0: the quadratic nonlinearity, measured <= 1.6% at d0 = 1e-3


@lru_cache(maxsize=None)
def sweep_equilibrium():
    """The coarse (2 + 2 + 2) L-pipe and its equilibrium at u = 5 (free coordinates)."""
    model = cases.l_cantilever(0.5, per_segment=2, d0=SWEEP_D0, omega=SWEEP_OMEGAS[0])
    q = statics.continuation(model, [SWEEP_U]).q[0][model.free]
    return model, q


def linear_response(model: Model, q: np.ndarray, omega: float, d0: float) -> np.ndarray:
    """Complex amplitude X (free coordinates) of the forced linearised system about q:
    M x'' + C x' + K x = -b w_b'' with w_b = d0 sin(omega t), so x = Im(X exp(i omega t)) and
    (K - omega^2 M + i omega C) X = b d0 omega^2 (eqs. 5, 8)."""
    model = model.at(u=SWEEP_U, omega=omega)
    M, C, K = model.linearised(q)
    b = model.time_load()[model.free]
    return np.linalg.solve(K - omega**2 * M + 1j * omega * C, b * d0 * omega**2)


def swept(integrator: str, omega: float, d0: float):
    """One value of a stroboscopic omega sweep (sweep_point.sweep_point), cold start.

    Returns (samples of the tip X minus its static value, complex tip amplitude (X, Y) from
    the final state, which is also at a sampling instant: q - q_eq = Im X, qd = omega Re X)."""
    model, q = sweep_equilibrium()
    a = BifurcationAnalysis("omega", omega, omega, 1.0, samples=3, t_transient=10.0, periods=1,
                            t_record=10.0, sampling="stroboscopic", warm_start=False, record="x")
    params = replace(model.params, u=SWEEP_U, d0=d0, omega=omega)
    spec = sweep_point.PointSpec(f"physical-values-{integrator}-{d0}", model.pipe,
                              tuple(model.supports), params, True, True, model.gauss_points, a,
                              Numerics(integrator=integrator),
                              analyses.bifurcation.SWEEP_PERTURBATION, q)
    samples, state = sweep_point.sweep_point(spec, omega, None)
    n = model.n_free
    tip = np.array(tip_slots(model))
    yq, yv = state[1 + n:1 + 2 * n], state[1 + 2 * n:]
    static_x = model.full(q)[4 * model.pipe.tip_node] - model.q0[4 * model.pipe.tip_node]
    return samples - static_x, yv[tip] / omega + 1j * (yq[tip] - q[tip])


@pytest.mark.parametrize("integrator", ["rk4", "hht"])
@pytest.mark.parametrize("omega", SWEEP_OMEGAS)
def test_sweep_samples_are_the_linear_periodic_response(integrator, omega):
    """At u = 5, d0 = 0.001 the stroboscopic samples (phase sin(omega t) = 0) are Im X of the
    linear response and the state there gives Re X: amplitude and phase of the tip both."""
    model, q = sweep_equilibrium()
    X = linear_response(model, q, omega, SWEEP_D0)[list(tip_slots(model))]
    scale = np.abs(X).max()
    plus, minus = swept(integrator, omega, SWEEP_D0), swept(integrator, omega, -SWEEP_D0)
    samples, amp = plus
    assert samples.size == 3
    assert np.abs(samples - X[0].imag).max() <= RAW_TOL * scale, (samples, X[0].imag)
    assert np.abs(amp - X).max() <= RAW_TOL * scale, (amp, X)
    # the part odd in d0 (even-order nonlinear terms cancel) against the linear prediction
    odd_samples = (plus[0] - minus[0]) / 2
    odd_amp = (plus[1] - minus[1]) / 2
    tol = ODD_TOL[integrator] * scale
    assert np.abs(odd_samples - X[0].imag).max() <= tol, (odd_samples, X[0].imag)
    assert np.abs(odd_amp - X).max() <= tol, (odd_amp, X)


# --- 2. large stretch and the elastica -------------------------------------------------------

def loaded_equilibrium(model: Model, load: np.ndarray, steps: int = 10) -> np.ndarray:
    """Newton on static_residual(q) = load (dead load on the free coordinates), in equal load
    steps from the reference; converged at max |r| <= 1e-12 max |K| (relative: round-off).
    Returns the full coordinates."""
    q = model.q0[model.free].copy()
    for k in range(1, steps + 1):
        target = load * k / steps
        for _ in range(30):
            r = model.static_residual(q) - target
            K = model.static_tangent(q)
            if np.abs(r).max() <= 1e-12 * np.abs(K).max():
                break
            q -= sla.solve(K, r)
        else:
            raise AssertionError(f"Newton failed at load step {k}: residual {np.abs(r).max():.2e}")
    return model.full(q)


def green_stretch(P_over_Pi0: float) -> float:
    """Stretch lambda of a rod under the axial dead load P with U_el = Pi0 eps^2 / 2 and
    Green's eps = (lambda^2 - 1)/2 (A.8, A.9): dU/dlambda = Pi0 (lambda^2 - 1) lambda / 2 = P."""
    return brentq(lambda lam: (lam**2 - 1) * lam / 2 - P_over_Pi0, 1.0, 3.0, xtol=1e-15)


STRETCH_PI0, STRETCH_LOAD = 10.0, 5.0  # P / Pi0 = 0.5: lambda = 1.3247 (engineering: 1.5)


def test_green_stretch_closed_form():
    lam = green_stretch(STRETCH_LOAD / STRETCH_PI0)
    assert lam == pytest.approx(1.324717957244746, rel=1e-14)  # the real root of l^3 = l + 1
    assert abs(lam - (1 + STRETCH_LOAD / STRETCH_PI0)) > 0.15  # engineering strain: 1.5


@pytest.mark.parametrize("elements", [1, 4])
def test_axial_load_stretches_by_the_green_strain_closed_form(elements):
    """Pinned-sliding rod along X (low Pi0 = 10, no flow), dead axial tip load P = Pi0/2: the
    stretch is uniform, which cubic Hermite elements represent exactly, so the tip moves to
    lambda L to round-off and the slopes are lambda everywhere."""
    pipe = straight_pipe(1.0, elements, heading=0.0)
    model = Model(pipe, (Support(0, "pinned"), Support(pipe.tip_node, "sliding-x")),
                  Parameters(Pi0=STRETCH_PI0))
    load = np.zeros(model.n_free)
    load[tip_slots(model)[0]] = STRETCH_LOAD
    q = loaded_equilibrium(model, load).reshape(-1, 4)
    lam = green_stretch(STRETCH_LOAD / STRETCH_PI0)
    np.testing.assert_allclose(q[-1, 0], lam, rtol=1e-12)
    np.testing.assert_allclose(q[:, 2], lam, rtol=1e-12)  # x' = lambda at every node
    np.testing.assert_allclose(q[:, [1, 3]], 0.0, atol=1e-12)  # stays on the axis


def test_clamped_cantilever_stretch_under_axial_load():
    """The clamped cantilever (16 elements): the clamp fixes r' = the unit tangent, so the
    stretch at the root is 1 and rises to lambda within the first element; beyond it the
    stretch is lambda (tip slope to 1e-10) and the tip lags lambda L by about 0.042 / n_el."""
    model = Model(straight_pipe(1.0, 16, heading=0.0), (Support(0, "clamped"),),
                  Parameters(Pi0=STRETCH_PI0))
    load = np.zeros(model.n_free)
    load[tip_slots(model)[0]] = STRETCH_LOAD
    q = loaded_equilibrium(model, load).reshape(-1, 4)
    lam = green_stretch(STRETCH_LOAD / STRETCH_PI0)
    assert q[-1, 2] == pytest.approx(lam, rel=1e-10)
    assert -0.004 < q[-1, 0] - lam < -0.0015  # the root's boundary layer: -0.00266 at 16


def elastica(alpha: float) -> tuple[float, float, float]:
    """Inextensible cantilever under a transverse dead tip load, alpha = P L^2 / EI (Bisshopp
    and Drucker 1945): tip slope theta0, tip deflection along the load and shortening along
    the original axis, each / L. With k^2 = (1 + sin theta0)/2, sin phi1 = 1/(k sqrt 2):
        sqrt(alpha) = K(k) - F(phi1, k),  delta_v = 1 - 2 (E(k) - E(phi1, k)) / sqrt(alpha),
        delta_h = 1 - sqrt(2 sin(theta0) / alpha)."""
    def parts(theta0):
        m = (1 + math.sin(theta0)) / 2
        return m, math.asin(1 / math.sqrt(2 * m))

    def mismatch(theta0):
        m, phi1 = parts(theta0)
        return ellipk(m) - ellipkinc(phi1, m) - math.sqrt(alpha)

    theta0 = brentq(mismatch, 1e-9, math.pi / 2 - 1e-12, xtol=1e-15)
    m, phi1 = parts(theta0)
    dv = 1 - 2 * (ellipe(m) - ellipeinc(phi1, m)) / math.sqrt(alpha)
    return theta0, dv, 1 - math.sqrt(2 * math.sin(theta0) / alpha)


# The 4-digit tip deflections quoted from Bisshopp and Drucker (1945): alpha -> (dv, dh).
BISSHOPP_DRUCKER = {1.0: (0.3017, 0.0564), 2.0: (0.4935, 0.1606), 3.0: (0.6033, 0.2544),
                    10.0: (0.8106, 0.5550)}


def test_elastica_closed_form_reproduces_the_table_and_a_shooting_solution():
    """The closed form above against the quoted values and against theta'' = -alpha cos(theta)
    (theta(0) = 0, theta'(1) = 0) integrated by shooting: agreement to 1e-9."""
    from scipy.integrate import solve_ivp

    def rhs(s, y):  # theta, theta', x, y along the arc length
        return [y[1], -alpha * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])]

    def shoot(k0):
        return solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-12, atol=1e-12).y[:, -1]

    for alpha, (dv, dh) in BISSHOPP_DRUCKER.items():
        theta0, v, h = elastica(alpha)
        assert (v, h) == pytest.approx((dv, dh), abs=6e-5), alpha
        end = shoot(brentq(lambda k0: shoot(k0)[1], 0.0, alpha, xtol=1e-14))
        assert (end[0], end[3], 1 - end[2]) == pytest.approx((theta0, v, h), abs=1e-9), alpha


@pytest.mark.parametrize("alpha", [1.0, 3.0, 10.0])
def test_large_deflection_matches_the_elastica(alpha):
    """Clamped cantilever along X, 24 elements, Pi0 = 1e4, transverse dead tip load alpha:
    tip deflection, shortening (/ L) and slope (rad) against the inextensible elastica. The
    axial strain is at most P / (EA) = alpha / Pi0, so the extensible pipe's tip differs by
    O(alpha / Pi0): measured <= 1.5 alpha / Pi0, allowed 3 alpha / Pi0 (the mesh adds < 1e-5
    at 24 elements)."""
    Pi0 = 1e4
    model = Model(straight_pipe(1.0, 24, heading=0.0), (Support(0, "clamped"),),
                  Parameters(Pi0=Pi0))
    load = np.zeros(model.n_free)
    load[tip_slots(model)[1]] = -alpha
    tip = loaded_equilibrium(model, load, steps=max(4, int(2 * alpha)))[-4:]
    theta0, dv, dh = elastica(alpha)
    tol = 3 * alpha / Pi0
    assert -tip[1] == pytest.approx(dv, abs=tol)
    assert 1 - tip[0] == pytest.approx(dh, abs=tol)
    assert math.atan2(-tip[3], tip[2]) == pytest.approx(theta0, abs=tol)


# --- 4. omega_cr ------------------------------------------------------------------------------

def classical_root(u: float, beta: float, w0: complex) -> complex:
    """Complex frequency w near w0 of the classical cantilever (Gregory and Paidoussis 1966,
    exact analysis): eta'''' + u^2 eta'' + 2 sqrt(beta) u eta_dot' + eta_dd = 0, eta = eta' = 0
    at the clamp, eta'' = eta''' = 0 at the free end, eta = sum A_j exp(i (z_j x + w t)) with
    z^4 - u^2 z^2 - 2 sqrt(beta) u w z - w^2 = 0; the 4 x 4 determinant of the boundary
    conditions vanishes (secant iteration in complex w)."""
    def det(w):
        z = np.roots([1.0, 0.0, -u * u, -2.0 * math.sqrt(beta) * u * w, -w * w])
        e = np.exp(1j * z)
        return np.linalg.det(np.array([np.ones(4), z, z**2 * e, z**3 * e]))

    a, b = complex(w0), complex(w0) * (1 + 1e-4)
    fa, fb = det(a), det(b)
    for _ in range(100):
        a, fa, b = b, fb, b - fb * (b - a) / (fb - fa)
        fb = det(b)
        if abs(b - a) <= 1e-13 * abs(b):
            return b
    raise AssertionError(f"no classical root near {w0}")


def classical_flutter(beta: float, u_guess: float, w_guess: float) -> tuple[float, float]:
    """(u_cr, omega_cr) of the classical cantilever: Im w of the branch through w_guess = 0."""
    u = brentq(lambda v: classical_root(v, beta, w_guess).imag, u_guess - 0.1, u_guess + 0.1,
               xtol=1e-12)
    return u, classical_root(u, beta, w_guess).real


def l_pipe(per_segment: int = 4, gauss_points: int | None = None, beta: float = 0.5) -> Model:
    """The paper's L-pipe at u = 0 (Pi0 = 1e4), with the Model's default rule unless given."""
    kw = {} if gauss_points is None else {"gauss_points": gauss_points}
    return Model(paper_l_pipe(per_segment), (Support(0, "clamped"),),
                 Parameters(beta=beta, Pi0=1e4), flow=True, **kw)


@lru_cache(maxsize=None)
def critical(case: str, beta: float, per_segment: int = 4, gauss_points: int | None = None):
    """eigen.stability of a benchmark case (12 elements unless said) near its u_cr."""
    if case == "l_pipe":
        model = l_pipe(per_segment, gauss_points, beta)
        u_min, u_max = 6.5, 8.0
    else:
        model = cases.straight_cantilever(beta)
        u_min, u_max = {0.2: (4.5, 6.5), 0.5: (8.5, 10.0)}[beta]
    tol_newton = 1e-8 if model.pipe.n_elements > 24 else 1e-10  # round-off grows with the mesh
    return eigen.stability(model, u_max, u_min=u_min, u_step=0.25, tol=1e-6,
                           newton_tol=tol_newton)


def test_classical_cantilever_frequencies_at_zero_flow():
    """The determinant above at u -> 0 gives the beam's lambda_n^2 (1.8751^2, 4.6941^2)."""
    for w0, expect in ((3.5, 1.875104069**2), (22.0, 4.694091133**2)):
        assert classical_root(1e-6, 0.2, w0).real == pytest.approx(expect, rel=1e-8)


@pytest.mark.parametrize("bid", ["straight_cantilever_beta02_omega_cr",
                                 "straight_cantilever_beta05_omega_cr"])
def test_straight_cantilever_omega_cr(bid):
    """omega_cr (12 elements) against the exact classical value, which is recomputed here."""
    b = BENCH[bid]
    s = critical("straight_cantilever", b["beta"])
    assert (s.kind, s.mode) == (b["kind"], b["mode"])
    assert s.omega_cr == pytest.approx(b["value"], rel=b["rtol"]), b["source"]
    u_exact, w_exact = classical_flutter(b["beta"], s.u_cr, b["value"])
    assert w_exact == pytest.approx(b["value"], abs=5e-5)  # the stored value is the exact one
    assert s.u_cr == pytest.approx(u_exact, rel=b["rtol"])


def test_l_pipe_omega_cr():
    """The paper's L-pipe (4 + 4 + 4): omega_cr against the converged 48-element value."""
    b = BENCH["l_pipe_omega_cr"]
    s = critical("l_pipe", b["beta"])
    assert (s.kind, s.mode) == (b["kind"], b["mode"])
    assert s.omega_cr == pytest.approx(b["value"], rel=b["rtol"]), b["source"]


@pytest.mark.slow
def test_l_pipe_omega_cr_reference_is_the_48_element_value():
    """Recomputes the stored reference: 16 + 16 + 16 elements, 17 spectra of order 784
    (10-40 s on a shared machine)."""
    b = BENCH["l_pipe_omega_cr"]
    s = eigen.stability(l_pipe(16), 7.5, u_min=7.25, u_step=0.25, tol=1e-5, newton_tol=1e-8)
    assert s.kind == "flutter"
    assert s.omega_cr == pytest.approx(b["value"], abs=5e-5)


# --- 5. quadrature and mesh convergence at the default settings -------------------------------

def default_models() -> dict[str, Model]:
    """The 12-element L-pipe with each default Gauss rule the runtime has: the Model's, the
    scene's without [numerics] (scene.Numerics()) and with [numerics] but no gauss_points."""
    out = {"Model": l_pipe()}
    for name in ("l_pipe", "fig8a_u5_d0001"):
        model = load_scene(scenes.path(name)).model()
        model = model.at(u=0.0)
        out[name] = model
    return out


def low_frequencies(model: Model) -> np.ndarray:
    """Re w of the four lowest modes at u = 0 (the undeformed state)."""
    return eigen.spectrum(model, model.q0[model.free]).w[:4].real


# Relative differences from the 7-point rule (12-element L-pipe), measured:
#   4 lowest frequencies at u = 0: 5 points 5e-9, 3 points 1.5e-4;
#   u_cr: 5 points 0 (same bisection), 3 points 2.5e-3 (absolute); omega_cr: 4e-8 and 2e-4.
FREQ_RTOL, UCR_ATOL, WCR_RTOL = 1e-6, 2e-5, 1e-5


def test_default_quadrature_is_converged():
    """The defaults agree with 7 Gauss points to tolerances that 3 points violate."""
    w7 = low_frequencies(l_pipe(gauss_points=7))
    diff = {name: float(np.abs(low_frequencies(model) / w7 - 1).max())
            for name, model in default_models().items()}
    assert all(d <= FREQ_RTOL for d in diff.values()), diff
    s, s7 = critical("l_pipe", 0.5), critical("l_pipe", 0.5, gauss_points=7)
    assert abs(s.u_cr - s7.u_cr) <= UCR_ATOL
    assert s.omega_cr == pytest.approx(s7.omega_cr, rel=WCR_RTOL)
    # the tolerances separate: a 3-point rule is outside them
    s3 = critical("l_pipe", 0.5, gauss_points=3)
    assert np.abs(low_frequencies(l_pipe(gauss_points=3)) / w7 - 1).max() > 10 * FREQ_RTOL
    assert abs(s3.u_cr - s7.u_cr) > 10 * UCR_ATOL
    assert abs(s3.omega_cr / s7.omega_cr - 1) > 10 * WCR_RTOL


def test_mesh_sequence_converges_with_the_observed_order():
    """6, 12 and 24 elements (default rule): u_cr and the 4 lowest frequencies at u = 0
    converge monotonically with the observed order log2(|f6 - f12| / |f12 - f24|) in [3.5, 5]
    (cubic Hermite elements: eigenvalue errors O(h^4); measured 4.1-4.5). omega_cr, taken at
    the mesh's own u_cr, converges faster still (measured order 5.3)."""
    values = {}
    for per in (2, 4, 8):
        s = critical("l_pipe", 0.5, per_segment=per)
        values[per] = np.r_[s.u_cr, low_frequencies(l_pipe(per)), s.omega_cr]
    d1, d2 = np.abs(values[2] - values[4]), np.abs(values[4] - values[8])
    order = np.log2(d1 / d2)
    assert np.all((order[:-1] >= 3.5) & (order[:-1] <= 5.0)), order
    assert order[-1] >= 3.5, order


# --- 6. the clamped-slope load in the time integrators ---------------------------------------

@pytest.mark.parametrize("integrator", ["rk4", "hht"])
def test_straight_cantilever_at_rest_stays_at_rest_under_flow(integrator):
    """docs/model.md, "Fixed coordinates": the clamp fixes the slope at the unit tangent;
    eliminating it leaves the load K_fc q_c, which balances the flow stiffness on the straight
    pipe. Started at its static state (straight, below u_cr = 5.59) with zero rates it stays
    there."""
    model = cases.straight_cantilever(0.2)
    model = model.at(u=4.0)
    q = model.q0[model.free]
    y0 = np.r_[q, np.zeros(model.n_free)]
    rate = model.first_order()(0.0, y0)
    assert np.abs(rate).max() <= 1e-6  # measured 2e-8: round-off through the stiff axial modes
    r = dynamics.simulate(model, y0, 1.0, Options(method=integrator))
    assert np.abs(r.y[:model.n_free] - q).max() <= 1e-12  # measured 2e-14
    assert np.abs(r.y[model.n_free:]).max() <= 1e-9  # measured 4e-11
    assert np.abs(r.tip - model.tip(model.q0)).max() <= 1e-12
