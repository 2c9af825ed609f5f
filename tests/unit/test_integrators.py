# SPDX-License-Identifier: MIT
"""Generalized-alpha with error control (runtime/integrators.py, runtime/_integrate.pxi)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import _core, dynamics, integrators, record, statics, timestep
from ancfpipe.errors import InputError
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support


def l_pipe(**kw) -> Model:
    """The paper's 12-element L-pipe (beta = 0.5, Pi0 = 1e4; runtime/scenes/l_pipe.toml)."""
    return Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4, **kw),
                 flow=True, base=kw.get("d0", 0) != 0)


def _start(model, u, dtip=(0.0, 1e-3)):
    q = statics.continuation(model, [u]).q[0][model.free]
    return np.r_[dynamics.tip_perturbation(model, q, dtip), np.zeros(model.n_free)]


@pytest.fixture(scope="module")
def limit_cycle():
    m = l_pipe()
    m.set(u=8.0)
    return m, _start(m, 8.0)


def test_hht_case_equals_first_order_hht(limit_cycle):
    """alpha_m = 0, alpha_f = -alpha with full Newton is FirstOrder.hht step for step."""
    m, y0 = limit_cycle
    fo = m.first_order()
    watch = np.array(record.tip_slots(m)[0], np.intp)
    h, n = 2e-3, 500
    _t, W, _S, y, _d, ok, _its = fo.hht(y0, 0.0, h, n, watch, 1, 0, 0, 1e6, -0.05)
    am, af, g, b = integrators.hht_parameters(-0.05)
    r = _core.genalpha(fo, y0, 0.0, n * h, h, am, af, g, b, watch, 0.0, h, modified=False,
                       extrapolate=False, consistent_force=False)  # hht's predictor and F_n
    assert ok and r["status"] == 0 and r["steps"] == n
    np.testing.assert_allclose(r["y"], y, rtol=0, atol=1e-13)  # round-off of 500 steps
    np.testing.assert_allclose(r["watched"][:n], W, rtol=0, atol=1e-13)
    # the defaults (extrapolated predictor, F_{n+1} from the step's equation) change only
    # where Newton stops (newton_tol 1e-10): 500 steps later the state agrees to 1e-9
    d = _core.genalpha(fo, y0, 0.0, n * h, h, am, af, g, b, watch, 0.0, h, modified=False)
    assert d["status"] == 0
    np.testing.assert_allclose(d["y"], y, rtol=0, atol=1e-9)


def _first_mode(m: Model, amplitude: float):
    """The L-pipe's lowest mode at u = 0 (undamped): omega_1, M, the mode (max 1) and a start
    y0 displaced by amplitude * mode at rest; the motion is linear to ~amplitude^2."""
    from scipy.linalg import eigh

    f = m.free
    M, _C, K = m.linearised(m.q0[f])
    w2, phi = eigh(K, M)
    mode = phi[:, 0] / np.abs(phi[:, 0]).max()
    return math.sqrt(w2[0]), M, mode, np.r_[m.q0[f] + amplitude * mode, np.zeros(m.n_free)]


def _modal(m: Model, r: dict, M, mode) -> np.ndarray:
    """Modal amplitude of recorded positions (all free q watched)."""
    return (r["watched"] - m.q0[m.free]) @ (M @ mode) / (mode @ M @ mode)


@pytest.mark.parametrize("rho_inf", [1.0, 0.8, 0.5, 0.0])
def test_second_order_on_linear_oscillator(rho_inf):
    """The compiled loop on the 1st mode (amplitude 1e-5, exact x = 1e-5 cos(omega t)):
    the largest error over two periods falls by 4 when h halves (order 2; 3.6..4.4 allows the
    next-order term at omega h = 0.2, 0.1)."""
    m = l_pipe()
    omega, M, mode, y0 = _first_mode(m, 1e-5)
    am, af, g, b = integrators.genalpha_parameters(rho_inf)
    n = m.n_free
    t_end = 2 * 2 * math.pi / omega
    errs = []
    for wh in (0.2, 0.1):
        h = wh / omega
        steps = int(round(t_end / h))
        r = _core.genalpha(m.first_order(), y0, 0.0, steps * h, h, am, af, g, b,
                           np.arange(n, dtype=np.intp), 0.0, h, modified=False,
                           newton_tol=1e-14)
        assert r["status"] == 0
        errs.append(np.abs(_modal(m, r, M, mode) - 1e-5 * np.cos(omega * r["t"])).max())
    assert 3.6 < errs[0] / errs[1] < 4.4


@pytest.mark.parametrize("rho_inf", [1.0, 0.8, 0.5, 0.0])
def test_spectral_radius_against_chung_hulbert(rho_inf):
    """rho(omega h -> inf) = rho_inf and rho -> 1 as omega h -> 0 (eq. 25 of Chung-Hulbert)."""
    # a (nearly) repeated eigenvalue at infinity: it converges slowly in omega h (8e-5 at 1e6)
    assert integrators.spectral_radius(rho_inf, 1e6) == pytest.approx(rho_inf, abs=2e-4)
    assert integrators.spectral_radius(rho_inf, 1e-3) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize(("rho_inf", "wh"), [(0.9, 1.0), (0.5, 1.0), (0.5, 3.0), (0.0, 1.5)])
def test_amplitude_decay_matches_spectral_radius(rho_inf, wh):
    """The compiled loop on the L-pipe's 1st mode at u = 0 (linear at amplitude 1e-5, no
    damping): the modal amplitude decays per step as the analytic spectral radius at
    omega_1 h = wh (fitted from x_{n+1} = p1 x_n + p2 x_{n-1}, rho = sqrt(-p2); 1e-4
    relative: the spurious root has died out after 20 steps; the fit stops where the amplitude
    falls by 1e-4, well above round-off)."""
    m = l_pipe()
    omega, M, mode, y0 = _first_mode(m, 1e-5)
    h = wh / omega
    n = m.n_free
    am, af, g, b = integrators.genalpha_parameters(rho_inf)
    steps = 200
    r = _core.genalpha(m.first_order(), y0, 0.0, steps * h, h, am, af, g, b,
                       np.arange(n, dtype=np.intp), 0.0, h, modified=False, newton_tol=1e-14)
    assert r["status"] == 0 and r["steps"] == steps
    rho = integrators.spectral_radius(rho_inf, wh)
    stop = min(steps, 20 + int(math.log(1e-4) / math.log(rho)))  # to 1e-4 of it
    x = _modal(m, r, M, mode)[20:stop]
    A = np.column_stack([x[1:-1], x[:-2]])
    p1, p2 = np.linalg.lstsq(A, x[2:], rcond=None)[0]
    assert math.sqrt(-p2) == pytest.approx(rho, rel=1e-4)
    assert rho < 1.0 - 1e-5 if rho_inf < 1.0 else True


def test_strobe_times_exact(limit_cycle):
    """Adaptive steps clipped onto t0 + k period, and a fixed dt (3e-3) cut to divide the
    period: every sample time is hit to round-off."""
    m, y0 = limit_cycle
    period = 2 * math.pi / 17.5
    r = integrators.integrate(m, y0, 3.0, tolerance=1e-2, strobe_period=period,
                              estimate=False)
    k = np.arange(r.strobe_t.size)
    assert r.strobe_t.size == int(3.0 / period) + 1
    np.testing.assert_allclose(r.strobe_t, k * period, rtol=0, atol=1e-12)
    assert r.steps > 0
    fixed = integrators.integrate(m, y0, 3.0, dt=3e-3, strobe_period=period, estimate=False)
    np.testing.assert_allclose(fixed.strobe_t, k * period, rtol=0, atol=1e-12)


def test_bad_input_named(limit_cycle):
    """Refusals name the key: rho_inf outside [0, 1]; a tolerance where the step control
    collapses (rho_inf 0.95 or 0, Newmark: 30 to 100 times the steps, tested by hand) or
    with RK4."""
    m, y0 = limit_cycle
    with pytest.raises(InputError, match="numerics.rho_inf"):
        integrators.genalpha_parameters(1.5)
    for kw, key in ((dict(rho_inf=0.95), "numerics.rho_inf"), (dict(rho_inf=0.0), "rho_inf"),
                    (dict(method="newmark"), "numerics.tolerance"),
                    (dict(method="hht", alpha=0.0), "numerics.hht_alpha"),
                    (dict(method="rk4"), "numerics.tolerance")):
        with pytest.raises(InputError, match=key):
            integrators.integrate(m, y0, 1.0, tolerance=1e-3, **kw)


@pytest.mark.slow
def test_tolerance_met_on_limit_cycle(limit_cycle):
    """u = 8, tip perturbation (0, 1e-3), record 30..50: tolerance 1e-3 gives true relative
    errors <= 1e-3 in tip-X range and frequency against RK4 at dt = 2e-4 (its error is
    below 1e-6), and the estimate is within a factor 3 of the true error."""
    m, y0 = limit_cycle
    ref = integrators.integrate(m, y0, 50.0, method="rk4", dt=2e-4, record_from=30.0,
                                estimate=False)
    r = integrators.integrate(m, y0, 50.0, tolerance=1e-3, record_from=30.0)
    for key in ("tip_x_range", "frequency"):
        true = abs(r.quantities[key] / ref.quantities[key] - 1.0)
        assert true <= 1e-3, key
        assert true / 3 <= r.error[key] <= 3 * true + 1e-6, key


@pytest.mark.slow
def test_tolerance_met_on_forced_case():
    """u = 5, d0 = 0.01, omega = 17.5: steady amplitude (tip-X range over t = 30..40) and the
    28 strobe samples within 1e-3 (relative to the range) of RK4 at dt = 2e-4, and the
    estimates within a factor 3 of those true errors."""
    m = l_pipe(d0=0.01, omega=17.5)
    m.set(u=5.0)
    y0 = _start(m, 5.0)
    period = 2 * math.pi / 17.5
    kw = dict(record_from=30.0, strobe_period=period)
    ref = integrators.integrate(m, y0, 40.0, method="rk4", dt=2e-4, estimate=False, **kw)
    r = integrators.integrate(m, y0, 40.0, tolerance=1e-3, **kw)
    scale = ref.quantities["tip_x_range"]
    true = {"tip_x_range": abs(r.quantities["tip_x_range"] / scale - 1.0),
            "strobe": np.abs(r.strobe_tip - ref.strobe_tip).max() / scale}
    assert r.strobe_tip.shape == ref.strobe_tip.shape == (28, 2)
    for key, value in true.items():
        assert value <= 1e-3, key
        assert value / 3 <= r.error[key] <= 3 * value + 1e-6, key


@pytest.mark.parametrize("t_end, kept", [(15.0, True), (1.0, False)])
def test_two_runs_on_two_threads_equal_the_sequential_ones(limit_cycle, monkeypatch, t_end,
                                                           kept):
    """A tolerance's runs A and B on two threads give the sequential result bit for bit: when
    A's tip range is 1/8 or more (t_end = 15: on the cycle) B is the second thread's run;
    below (t_end = 1: the range is still about 1e-3) that run is cancelled and B is run
    again, tighter, after A, as sequentially. The work counts leave the cancelled run out."""
    m, y0 = limit_cycle
    kw = dict(tolerance=1e-3, record_from=0.0)
    monkeypatch.setattr(integrators, "_parallel", lambda: True)
    both = integrators.integrate(m, y0, t_end, **kw)
    monkeypatch.setattr(integrators, "_parallel", lambda: False)
    alone = integrators.integrate(m, y0, t_end, **kw)
    assert (both.quantities["tip_x_range"] >= 1 / 8) == kept
    np.testing.assert_array_equal(both.tip, alone.tip)
    np.testing.assert_array_equal(both.y, alone.y)
    assert both.error == alone.error and both.local_tolerance == alone.local_tolerance
    assert both.work == alone.work and alone.work["runs"] == 2


def test_a_stopped_run_ends_within_a_step(limit_cycle):
    """FirstOrder.stop (set by another thread) ends genalpha at once with status 5."""
    m, y0 = limit_cycle
    fo = m.first_order()
    fo.stop = True
    am, af, g, b = integrators.coefficients("genalpha", 0.9)
    watch = np.array(record.tip_slots(m)[0], np.intp)
    r = _core.genalpha(fo, y0, 0.0, 1.0, 1e-3, am, af, g, b, watch, 0.0, 0.01, atol=1e-4)
    assert r["status"] == 5 and r["steps"] == 0


def test_fixed_steps_start_from_a_n_and_96_elements_step():
    """With a fixed step the predictor is a_n (extrapolate acts only under step control): at
    96 elements the extrapolated predictor made Newton diverge at the second step, from the
    stiff modes' alternating accelerations after the tip perturbation."""
    m = Model(paper_l_pipe(32), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    m.set(u=8.0)
    y0 = _start(m, 8.0)
    fo = m.first_order()
    step = timestep.choose_step(m, y0[:m.n_free], integrator="genalpha")
    coef = integrators.coefficients("genalpha", 0.9)
    watch = np.array(record.tip_slots(m)[0], np.intp)
    runs = [_core.genalpha(fo, y0, 0.0, 200 * step.dt, step.dt, *coef, watch, 0.0, step.dt,
                           extrapolate=flag) for flag in (True, False)]
    assert [r["status"] for r in runs] == [0, 0] and runs[0]["steps"] == 200
    np.testing.assert_array_equal(runs[0]["y"], runs[1]["y"])


def test_newton_retries_from_constant_displacement_after_a_release():
    """Released from the tip perturbation (a point load's static shape), a_0 is dominated by
    the stiff modes (|a_0| ~ 1e5 at 144 elements): Newton from a_1 = a_0 moved q into the
    nonlinear range and diverged at the first step. Both HHT loops now retry that step from
    q_1 = q_0 and run; they agree with each other."""
    m = Model(paper_l_pipe(48), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    m.set(u=8.0)
    y0 = _start(m, 8.0)
    assert np.abs(m.first_order()(0.0, y0)[m.n_free:]).max() > 1e4
    step = timestep.choose_step(m, y0[:m.n_free], integrator="hht")
    watch = np.array(record.tip_slots(m)[0], np.intp)
    n = 20
    _t, W, _S, y, done, ok, _its = m.first_order().hht(y0, 0.0, step.dt, n, watch, 1, 0, 0,
                                                        1e6, -0.05)
    assert ok and done == n
    r = _core.genalpha(m.first_order(), y0, 0.0, n * step.dt, step.dt,
                       *integrators.hht_parameters(-0.05), watch, 0.0, step.dt, modified=False)
    assert r["status"] == 0 and r["steps"] == n
    np.testing.assert_allclose(r["y"], y, rtol=0, atol=1e-8)
