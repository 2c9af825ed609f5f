# SPDX-License-Identifier: MIT
"""Fixed-step HHT runs as _core.genalpha's HHT case with modified Newton (stepping.run): the
same records as a full-Newton HHT (hht_reference, the algorithm of the former
FirstOrder.hht), to the Newton tolerance."""

import math
from pathlib import Path

import hht_reference
import numpy as np
import pytest
from ancfpipe import analyses as an
from ancfpipe import dynamics, integrators, record, steady, stepping, timestep
from ancfpipe.defaults import HHT_ALPHA
from ancfpipe.scene import load_scene
from ancfpipe.stepping import Options, Status

SCENES = Path(__file__).resolve().parents[2] / "runtime" / "scenes"


@pytest.fixture(scope="module")
def forced():
    """The Fig. 8(a) model (u = 5, d0 = 0.001) at omega = 17.5, its equilibrium and start."""
    scene = load_scene(SCENES / "fig8a_u5_d0001.toml")
    model = scene.model()
    q = an.common.equilibrium(scene, model, 5.0, None)[model.free]
    model = model.at(u=5.0, omega=17.5)
    return scene, model, q, dynamics.start_state(model, q, (0.0, 1e-3))


@pytest.mark.parametrize("nsteps, rec, every", [(600, 0, 1), (601, 100, 50), (650, 50, 50),
                                                (300, 400, 7)])
def test_records_are_full_newton_hht_records(forced, nsteps, rec, every):
    _, model, q, y0 = forced
    h = 2 * math.pi / 17.5 / 180  # 180 steps per forcing period
    watch = (0, 1, model.n_free)
    tw, W, y, its = hht_reference.hht(model, y0, 0.0, h, nsteps, HHT_ALPHA, watch=watch,
                                      every=every, start=rec)
    r = dynamics.simulate(model, y0, nsteps * h, Options(
        method="hht", dt=h, record_from=rec * h, every=every * h, watch=watch))
    t2, W2, y2 = r.t, r.watched, r.y
    assert r.status is Status.OK and r.steps == nsteps and r.snaps.shape[0] == 0
    assert t2.shape == tw.shape and W2.shape == W.shape
    np.testing.assert_allclose(t2, tw, rtol=0, atol=1e-12)
    # Newton stops at an (estimated) error of 1e-10 in q per step, both; a rate then differs
    # by up to 1e-10 gamma / (beta h) ~ 1e-7 (h = 2e-3): positions within 1e-8, rates 1e-6
    np.testing.assert_allclose(W2[:, :2], W[:, :2], rtol=0, atol=1e-8)
    np.testing.assert_allclose(W2[:, 2], W[:, 2], rtol=0, atol=1e-6)
    n = model.n_free
    np.testing.assert_allclose(y2[:n], y[:n], rtol=0, atol=1e-8)
    np.testing.assert_allclose(y2[n:], y[n:], rtol=0, atol=1e-6)
    assert its <= r.newton <= 1.5 * its  # modified Newton: up to a third more iterations, each
    # without a factorisation


def test_stroboscopic_samples_unchanged(forced):
    """A short stroboscopic run (2 transient periods, 10 samples) against a full-Newton HHT."""
    scene, model, q, y0 = forced
    new, _ = steady.stroboscopic(scene.numerics, model, y0, q, 2.0, 10, 1, 0)
    step = timestep.step_for(scene.numerics, model, q, None, 2 * math.pi / 17.5)
    per = int(round(2 * math.pi / 17.5 / step.dt))
    skip = math.ceil(2.0 / (2 * math.pi / 17.5) - 1e-9) * per
    slots, _ = record.tip_slots(model)
    tw, W, *_ = hht_reference.hht(model, y0, 0.0, step.dt, skip + 10 * per, HHT_ALPHA,
                                  watch=(slots[0],), every=per, start=skip)
    old = W[:10, 0] - steady.tip_reference(model)[0]
    assert new.shape == old.shape == (10,)
    np.testing.assert_allclose(new, old, rtol=0, atol=1e-9)
    assert np.ptp(old) > 1e-7  # the samples move (1e-6: the transient), 1000 times the tolerance


def test_a_stalled_first_step_is_retried_from_constant_displacement():
    """The straight cantilever (Fig. 7a scene, u = 3.6) at omega = 50.25 from a 1e-3 tip
    perturbation: modified Newton's stopping test fails on the first step (the correction
    stalls at round-off near 1e-10 without contracting). genalpha retries the step with a
    fresh matrix, then from q_1 = q_0, and runs; the records agree with a full-Newton HHT's
    to the Newton tolerance (before the retries this case fell back on full Newton, which
    stepping.run still does should every retry fail)."""
    scene = load_scene(SCENES / "fig7a_straight_u3p6.toml")
    model = scene.model()
    q = an.common.equilibrium(scene, model, 3.6, None)[model.free]
    model = model.at(u=3.6, omega=50.25)
    y0 = dynamics.start_state(model, q, (0.0, 1e-3))
    h = timestep.step_for(scene.numerics, model, q, None, 2 * math.pi / 50.25).dt
    options = Options(method="hht", hht_alpha=HHT_ALPHA, dt=h, watch=(0,))
    step = integrators.step_of(model, y0, options)
    direct = stepping.run(model.first_order(), model, y0, 0.0, 200 * h, options, step)
    assert direct.status is Status.OK and direct.steps == 200 and direct.retries >= 1
    got = dynamics.simulate(model, y0, 200 * h, options)
    ref = hht_reference.hht(model, y0, 0.0, h, 200, HHT_ALPHA, watch=(0,))
    assert got.status is Status.OK and got.steps == 200
    np.testing.assert_array_equal(got.watched, direct.watched)
    np.testing.assert_allclose(got.watched, ref[1], rtol=0, atol=1e-8)
