# SPDX-License-Identifier: MIT
"""Generalized-alpha's step control must reject steps (issue 19, planted bug 1).

On the smooth u = 8 limit cycle from the small tip perturbation the step control hardly ever
needs to reject a step, so a loop that never rejects one (it only adapts the next step) passes
the tolerance tests. Released from a large tip displacement (0, 0.05) with a coarse first step,
the first steps' local error is far above the tolerance: they must be rejected and redone,
or the history is wrong from the start and the Richardson estimate (two runs that both took
the same bad first steps) does not see it.

Reference: the paper's RK4 at dt = 1e-4 on the same release (its own error, from a run at
2e-4, is checked below to be negligible; 4e-4 is beyond RK4's stability limit).
"""

from __future__ import annotations

from pathlib import Path

import ancfpipe
import numpy as np
import pytest
from ancfpipe import defaults as D
from ancfpipe import dynamics, statics, stepping

L_PIPE = Path(__file__).resolve().parents[2] / "runtime" / "scenes" / "l_pipe.toml"
U = 8.0
RELEASE = (0.0, 0.05)  # tip displacement at release (50 times the scenes' default)
T_END = 2.0  # the release's first swings (range 0.27); the phase error grows later on
TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def release():
    """The paper's L-pipe at u = 8 released from the tip displaced by (0, 0.05), and the RK4
    reference (dt = 1e-4) on the record grid of the adaptive run (every 0.01 on [0, t_end))."""
    model = ancfpipe.load(L_PIPE).model()
    q = statics.equilibrium(model, u=U)
    y0 = dynamics.start_state(model, q[model.free], RELEASE)
    model = model.at(u=U)
    refs = []
    for dt in (1e-4, 2e-4):
        r = dynamics.simulate(model, y0, T_END + 0.01,
                              stepping.Options(method="rk4", dt=dt, every=D.RECORD_SPACING))
        keep = r.t < T_END - 1e-9  # the records of [0, t_end), as the adaptive run's
        refs.append((r.t[keep], r.tip[keep]))
    (t, tip), (_t2, tip2) = refs
    # the reference's own error (RK4, order 4: |ref(1e-4) - ref(2e-4)| / 15) at every
    # recorded time: measured 2.0e-7 of the range, against true errors of 3e-5 and more below
    ref_error = np.abs(tip - tip2).max() / 15 / np.ptp(tip[:, 0])
    assert ref_error <= 1e-6
    return model, y0, t, tip, stepping.quantities(t, tip, np.zeros((0, 2)))


@pytest.fixture(scope="module", params=[0.05, 0.2], ids=["first_step_0.05", "first_step_0.2"])
def adaptive(release, request):
    model, y0, t, tip, ref = release
    r = dynamics.simulate(model, y0, T_END, stepping.Options(
        method="genalpha", tolerance=TOLERANCE, dt=request.param, estimate=True))
    assert r.t.shape == t.shape and np.allclose(r.t, t, rtol=0, atol=1e-9)
    return request.param, r


def test_coarse_first_step_is_rejected_and_the_tip_follows_rk4(release, adaptive):
    """The release's first steps are rejected (measured 36 rejections of the reported run
    with a first step of 0.05, 44 with 0.2; without rejection: 0), and the tip history stays
    within 1e-2 of the tip-X range of RK4 at every recorded time (measured 3.1e-3 and
    3.2e-3; a loop that never rejects: 0.53 and 2.3, the history wrong from the first
    steps)."""
    _model, _y0, _t, tip, ref = release
    h0, r = adaptive
    rng = ref["tip_x_range"]
    off = float(np.abs(r.tip - tip).max()) / rng
    assert off <= 1e-2, (f"first step {h0}: the tip history is {off:.3g} of the range off RK4 "
                         f"(allowed 1e-2), with {r.rejected} steps rejected")
    assert r.rejected >= 10, (f"first step {h0}: only {r.rejected} steps rejected after a "
                              "release from (0, 0.05) (measured 36 / 44)")
    assert r.work["rejected"] >= r.rejected


def test_release_error_estimate_is_honest(release, adaptive):
    """The tolerance is met on the tip-X range and the frequency (true errors against RK4,
    first step 0.05 / 0.2: range 3.1e-5 / 5.1e-5, frequency 1.1e-4 / 1.2e-4), and the
    reported error is within a factor 3 of the true one (measured ratios 0.57 .. 1.1).
    Without rejection the range is 1.9e-3 / 5.0e-3 off, above the tolerance, while 5.7e-5 /
    7.6e-6 is reported."""
    _model, _y0, _t, _tip, ref = release
    h0, r = adaptive
    for key in ("tip_x_range", "frequency"):
        true = abs(r.quantities[key] / ref[key] - 1.0)
        said = r.error[key]
        assert true <= TOLERANCE, (f"first step {h0}: true {key} error {true:.3g} above the "
                                   f"tolerance {TOLERANCE:g} (reported {said:.3g})")
        assert true / 3 <= said <= 3 * true + 1e-6, (
            f"first step {h0}: reported {key} error {said:.3g} is not within a factor 3 of "
            f"the true {true:.3g}")
