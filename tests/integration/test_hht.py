# SPDX-License-Identifier: MIT
"""The implicit HHT-alpha integrator against the paper's RK4 on the same cases."""

from __future__ import annotations

from dataclasses import replace

import cases
import numpy as np
from ancfpipe import dynamics, statics, timestep
from ancfpipe.stepping import Options


def _start(model, u):
    q = statics.continuation(model, [u]).q[0][model.free]
    return np.r_[dynamics.tip_perturbation(model, q, (0.0, 1e-3)), np.zeros(model.n_free)]


def _amplitude(r, t0):
    late = r.tip[r.t >= t0]
    return late.max(0) - late.min(0)


def test_limit_cycle_amplitude_matches_rk4():
    """u = 8 (flutter): the cycle's peak-to-peak tip motion agrees to 1e-3 relative."""
    m = cases.l_cantilever(0.5, u=8.0)
    y0 = _start(m, 8.0)
    step = timestep.choose_step(m, y0[:m.n_free])
    rk = dynamics.simulate(m, y0, 50.0, Options(step=step, every=20 * step.dt))
    hht = dynamics.simulate(m, y0, 50.0, Options(method="hht"))
    a_rk, a_hht = _amplitude(rk, 35.0), _amplitude(hht, 35.0)
    np.testing.assert_allclose(a_hht, a_rk, rtol=1e-3)
    assert hht.step.dt > 5 * rk.step.dt  # the point of it


def test_forced_response_matches_rk4():
    """u = 5, d0 = 0.01, omega = 30 (3rd-mode resonance): the steady forced motion, sampled 8
    times per period at the same phases, agrees with RK4 to 1 % of its peak-to-peak amplitude
    at the default 40 steps per period (phase error), and the error falls as dt^2."""
    m = cases.l_cantilever(0.5, u=5.0, d0=0.01, omega=30.0)
    y0 = _start(m, 5.0)
    period = 2 * np.pi / 30.0

    def samples(name, steps_per_period=40):
        step = timestep.choose_step(m, y0[:m.n_free], period=period, integrator=name,
                                    steps_per_period=steps_per_period)
        step = replace(step, dt=timestep.step_onto(period / 8, step.dt))
        r = dynamics.simulate(m, y0, 40 * period, Options(
            method=name, step=step, every=period / 8, record_from=30 * period))
        return r.tip[:80, 0], step.dt

    ref, _ = samples("rk4")
    scale = np.ptp(ref)
    coarse, h1 = samples("hht", 40)
    fine, h2 = samples("hht", 80)
    e1, e2 = np.abs(coarse - ref).max(), np.abs(fine - ref).max()
    assert scale > 1e-3 and coarse.size == 80
    assert e1 <= 1e-2 * scale
    assert e2 <= e1 * (h2 / h1) ** 2 * 1.5  # second order
