# SPDX-License-Identifier: MIT
"""Generalized-alpha with error control (runtime/integrators.py, runtime/stepping.py,
runtime/_integrate.pxi), its HHT case against an independent HHT (hht_reference)."""

from __future__ import annotations

import math

import hht_reference
import numpy as np
import pytest
from ancfpipe import _core, dynamics, integrators, record, statics, stepping, timestep
from ancfpipe.defaults import RECORD_SPACING
from ancfpipe.errors import ComputationError, InputError
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.stepping import NEWTON, Options, Status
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
    m = m.at(u=8.0)
    return m, _start(m, 8.0)


def _loop(fo, y0, options: Options, n: int, h: float, watch, **switches) -> dict:
    """The compiled implicit loop itself: n fixed steps of h, y[watch] every step, with
    stepping's arguments and some of its switches changed (extrapolate, consistent_force)."""
    args = stepping.genalpha_arguments(options, 0.0, n * h, h, np.asarray(watch, np.intp), 0.0,
                                       h, 0.0)
    return _core.genalpha(fo, y0, **(args | switches))


def test_hht_case_equals_a_reference_hht(limit_cycle):
    """alpha_m = 0, alpha_f = -alpha with full Newton is HHT-alpha step for step: the
    compiled loop with the reference's predictor and F_n (hht_reference, dense NumPy, F from
    the residual kernel) to round-off."""
    m, y0 = limit_cycle
    fo = m.first_order()
    watch = np.array(record.tip_slots(m)[0], np.intp)
    h, n = 2e-3, 500
    _t, W, y, _its = hht_reference.hht(m, y0, 0.0, h, n, -0.05, watch=watch)
    hht = Options(method="hht", hht_alpha=-0.05, newton="full")
    r = _loop(fo, y0, hht, n, h, watch, extrapolate=False, consistent_force=False)
    assert Status.of(r["status"]) is Status.OK and r["steps"] == n
    k = m.n_free
    np.testing.assert_allclose(r["y"][:k], y[:k], rtol=0, atol=1e-13)  # round-off of 500 steps
    np.testing.assert_allclose(r["watched"][:n], W, rtol=0, atol=1e-13)
    # the rates: the round-off of the other arithmetic (dense LU, the residual kernel) in the
    # stiff modes' accelerations, 6e-12 after 500 steps, as much with both Newtons to 1e-14
    np.testing.assert_allclose(r["y"][k:], y[k:], rtol=0, atol=1e-11)
    # the defaults (extrapolated predictor, F_{n+1} from the step's equation) change only
    # where Newton stops (newton_tol 1e-10): 500 steps later the state agrees to 1e-9
    d = dynamics.simulate(m, y0, n * h, Options(method="hht", dt=h, newton="full"))
    assert d.status is Status.OK
    np.testing.assert_allclose(d.y, y, rtol=0, atol=1e-9)


def _first_mode(m: Model, amplitude: float):
    """The L-pipe's lowest mode at u = 0 (undamped): omega_1, M, the mode (max 1) and a start
    y0 displaced by amplitude * mode at rest; the motion is linear to ~amplitude^2."""
    from scipy.linalg import eigh

    f = m.free
    M, _C, K = m.linearised(m.q0[f])
    w2, phi = eigh(K, M)
    mode = phi[:, 0] / np.abs(phi[:, 0]).max()
    return math.sqrt(w2[0]), M, mode, np.r_[m.q0[f] + amplitude * mode, np.zeros(m.n_free)]


def _modal(m: Model, r: stepping.Run, M, mode) -> np.ndarray:
    """Modal amplitude of recorded positions (all free q watched)."""
    return (r.watched - m.q0[m.free]) @ (M @ mode) / (mode @ M @ mode)


def _every_q(m: Model, rho_inf: float, h: float) -> Options:
    """Generalized-alpha at the fixed step h, full Newton to 1e-14, every free q recorded."""
    return Options(method="genalpha", rho_inf=rho_inf, dt=h, newton="full", newton_tol=1e-14,
                   watch=tuple(range(m.n_free)))


@pytest.mark.parametrize("rho_inf", [1.0, 0.8, 0.5, 0.0])
def test_second_order_on_linear_oscillator(rho_inf):
    """The compiled loop on the 1st mode (amplitude 1e-5, exact x = 1e-5 cos(omega t)):
    the largest error over two periods falls by 4 when h halves (order 2; 3.6..4.4 allows the
    next-order term at omega h = 0.2, 0.1)."""
    m = l_pipe()
    omega, M, mode, y0 = _first_mode(m, 1e-5)
    t_end = 2 * 2 * math.pi / omega
    errs = []
    for wh in (0.2, 0.1):
        h = wh / omega
        steps = timestep.steps_in(t_end, h)
        r = dynamics.simulate(m, y0, steps * h, _every_q(m, rho_inf, h))
        assert r.status is Status.OK
        errs.append(np.abs(_modal(m, r, M, mode) - 1e-5 * np.cos(omega * r.t)).max())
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
    steps = 200
    r = dynamics.simulate(m, y0, steps * h, _every_q(m, rho_inf, h))
    assert r.status is Status.OK and r.steps == steps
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
    r = dynamics.simulate(m, y0, 3.0, Options(method="genalpha", tolerance=1e-2, period=period))
    k = np.arange(r.strobe_t.size)
    assert r.strobe_t.size == int(3.0 / period) + 1
    np.testing.assert_allclose(r.strobe_t, k * period, rtol=0, atol=1e-12)
    assert r.steps > 0
    fixed = dynamics.simulate(m, y0, 3.0, Options(method="genalpha", dt=3e-3, period=period))
    np.testing.assert_allclose(fixed.strobe_t, k * period, rtol=0, atol=1e-12)


def test_bad_input_named(limit_cycle):
    """Refusals name the key: rho_inf outside [0, 1]; a tolerance where the step control
    collapses (rho_inf 0.95 or 0, Newmark: 30 to 100 times the steps, tested by hand) or
    with RK4."""
    m, y0 = limit_cycle
    with pytest.raises(InputError, match="numerics.rho_inf"):
        stepping.genalpha_parameters(1.5)
    for kw, key in ((dict(rho_inf=0.95), "numerics.rho_inf"), (dict(rho_inf=0.0), "rho_inf"),
                    (dict(method="newmark"), "numerics.tolerance"),
                    (dict(method="hht", hht_alpha=0.0), "numerics.hht_alpha"),
                    (dict(method="rk4"), "numerics.tolerance")):
        with pytest.raises(InputError, match=key):
            dynamics.simulate(m, y0, 1.0, Options(**(dict(method="genalpha", tolerance=1e-3)
                                                     | kw)))


@pytest.mark.slow
def test_tolerance_met_on_limit_cycle(limit_cycle):
    """u = 8, tip perturbation (0, 1e-3), record 30..50: tolerance 1e-3 gives true relative
    errors <= 1e-3 in tip-X range and frequency against RK4 at dt = 2e-4 (its error is
    below 1e-6), and the estimate is within a factor 3 of the true error."""
    m, y0 = limit_cycle
    ref = dynamics.simulate(m, y0, 50.0, Options(dt=2e-4, record_from=30.0,
                                                 every=RECORD_SPACING))
    r = dynamics.simulate(m, y0, 50.0, Options(method="genalpha", tolerance=1e-3,
                                               record_from=30.0, estimate=True))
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
    m = m.at(u=5.0)
    y0 = _start(m, 5.0)
    period = 2 * math.pi / 17.5
    kw = dict(record_from=30.0, period=period)
    ref = dynamics.simulate(m, y0, 40.0, Options(dt=2e-4, every=RECORD_SPACING, **kw))
    r = dynamics.simulate(m, y0, 40.0, Options(method="genalpha", tolerance=1e-3,
                                               estimate=True, **kw))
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
    options = Options(method="genalpha", tolerance=1e-3, record_from=0.0, estimate=True)
    monkeypatch.setattr(integrators, "_parallel", lambda: True)
    both = dynamics.simulate(m, y0, t_end, options)
    monkeypatch.setattr(integrators, "_parallel", lambda: False)
    alone = dynamics.simulate(m, y0, t_end, options)
    assert (both.quantities["tip_x_range"] >= 1 / 8) == kept
    np.testing.assert_array_equal(both.tip, alone.tip)
    np.testing.assert_array_equal(both.y, alone.y)
    assert both.error == alone.error and both.local_tolerance == alone.local_tolerance
    assert both.work == alone.work and alone.work["runs"] == 2


def test_a_stopped_run_ends_within_a_step(limit_cycle):
    """FirstOrder.stop (set by another thread) ends genalpha at once: Status.STOPPED, which
    stepping.check reports like every other status."""
    m, y0 = limit_cycle
    fo = m.first_order()
    fo.stop = True
    options = Options(method="genalpha", rho_inf=0.9, every=0.01)
    step = integrators.step_of(m, y0, Options(dt=1e-3))
    r = stepping.run(fo, m, y0, 0.0, 1.0, options, step, atol=1e-4)
    assert r.status is Status.STOPPED and r.steps == 0
    with pytest.raises(ComputationError, match="stopped"):
        stepping.check(r)


def test_every_status_is_decoded_and_named():
    """The loops' status names are exactly stepping.Status's, each with its message."""
    assert [Status.of(code).code for code in range(len(_core.STATUS_NAMES))] == list(
        _core.STATUS_NAMES)
    assert {s.code for s in Status} == set(_core.STATUS_NAMES)
    assert all(s.message and s.fix for s in Status if s is not Status.OK)


def test_fixed_steps_start_from_a_n_and_96_elements_step():
    """With a fixed step the predictor is a_n (extrapolate acts only under step control): at
    96 elements the extrapolated predictor made Newton diverge at the second step, from the
    stiff modes' alternating accelerations after the tip perturbation."""
    m = Model(paper_l_pipe(32), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    m = m.at(u=8.0)
    y0 = _start(m, 8.0)
    fo = m.first_order()
    step = timestep.choose_step(m, y0[:m.n_free], integrator="genalpha")
    options = Options(method="genalpha", rho_inf=0.9)
    watch = np.array(record.tip_slots(m)[0], np.intp)
    runs = [_loop(fo, y0, options, 200, step.dt, watch, extrapolate=flag)
            for flag in (True, False)]
    assert [Status.of(r["status"]) for r in runs] == [Status.OK] * 2
    assert runs[0]["steps"] == 200
    np.testing.assert_array_equal(runs[0]["y"], runs[1]["y"])


def test_newton_retries_from_constant_displacement_after_a_release():
    """Released from the tip perturbation (a point load's static shape), a_0 is dominated by
    the stiff modes (|a_0| ~ 1e5 at 144 elements): Newton from a_1 = a_0 moved q into the
    nonlinear range and diverged at the first step. The loop now retries that step from
    q_1 = q_0 and runs, with full and with modified Newton; it agrees with the reference HHT,
    which retries so too."""
    m = Model(paper_l_pipe(48), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    m = m.at(u=8.0)
    y0 = _start(m, 8.0)
    assert np.abs(m.first_order()(0.0, y0)[m.n_free:]).max() > 1e4
    step = timestep.choose_step(m, y0[:m.n_free], integrator="hht")
    watch = np.array(record.tip_slots(m)[0], np.intp)
    n = 20
    _t, _W, y, _its = hht_reference.hht(m, y0, 0.0, step.dt, n, -0.05, watch=watch)
    runs = {newton: dynamics.simulate(m, y0, n * step.dt, Options(
        method="hht", hht_alpha=-0.05, step=step, newton=newton)) for newton in NEWTON}
    assert all(r.status is Status.OK and r.steps == n for r in runs.values())
    np.testing.assert_allclose(runs["full"].y, y, rtol=0, atol=1e-8)
