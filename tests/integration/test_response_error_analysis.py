# SPDX-License-Identifier: MIT
"""The response analysis reports the integrator's own error estimate as it is (issue 19,
planted bug 2).

With numerics.integrator = "genalpha" and a tolerance, the response's ``error`` entry of
summary.json is the integrator's Richardson estimate (integrators.integrate). The
estimator's honesty is tested on integrators.integrate directly
(tests/unit/test_integrators.py); here the same u = 8 limit cycle runs through the analysis
(``ancfpipe.load(path).run()``) and the reported ``error.tip_x_range`` and
``error.frequency`` are compared with the true errors against RK4 at a small step on the
same start, recorded on the same grid.
"""

from __future__ import annotations

import math
from pathlib import Path

import ancfpipe
import numpy as np
import pytest
from ancfpipe import dynamics, statics, stepping

L_PIPE = Path(__file__).resolve().parents[2] / "runtime" / "scenes" / "l_pipe.toml"
TOLERANCE = 1e-3
RK4_DT = 2e-4  # at most: the reference's step divides the record interval

#: the shipped l_pipe scene's geometry, supports and parameters (u = 8) with only its
#: response, t_end 50 and recorded 30..50 (the cycle has grown to its full amplitude by 30),
#: as tests/integration/test_response_integrators.py runs it
RESPONSE = f"""
[analysis.response]
t_end = 50.0
record_from = 30.0
perturb_tip = [0.0, 0.001]

[numerics]
integrator = "genalpha"
tolerance = {TOLERANCE!r}
"""


def _scene(tmp_path: Path) -> Path:
    text = L_PIPE.read_text(encoding="utf-8")
    path = tmp_path / "l_pipe_genalpha_tolerance.toml"
    path.write_text(text[:text.index("[analysis.")] + RESPONSE, encoding="utf-8")
    return path


@pytest.mark.slow
def test_reported_error_is_within_a_factor_3_of_the_true_error(tmp_path):
    """error.tip_x_range and error.frequency of the analysis within a factor 3 of the true
    relative errors against RK4 (measured: true 5.3e-4 and 4.5e-4, reported 5.7e-4 and
    3.6e-4; an analysis that divides the estimate by 10 reports 5.7e-5 and 3.6e-5), both
    below the tolerance; the entry says it is the integrator's Richardson estimate. The RK4
    reference starts from the same state (the scene's perturbed equilibrium at u = 8) and
    records on the analysis' grid (every step's time from 30.0008 to 49.9993, 10084
    samples), 10 RK4 steps per record (dt = 1.98e-4); its own error, from 20 steps per
    record, is 2e-9 in the range and 4e-11 in the frequency. About 10 s, most of it RK4."""
    scene = ancfpipe.load(_scene(tmp_path))
    res = scene.run().response
    err = res.error
    assert res.summary["integrator"] == "genalpha" and "Richardson" in err["how"]
    t = np.asarray(res.t)
    tip = np.asarray(res.arrays["tip"])
    rec = res.summary["dt"]  # the records are every output_every = 1 step's time
    assert np.allclose(np.diff(t), rec, rtol=1e-6, atol=0)

    model = scene.model()
    q = statics.equilibrium(model, u=8.0)
    y0 = dynamics.start_state(model, q[model.free], (0.0, 0.001))
    model = model.at(u=8.0)
    k = math.ceil(rec / RK4_DT - 1e-9)  # RK4 steps per record interval
    ref = dynamics.simulate(model, y0, float(t[-1]) + rec, stepping.Options(
        method="rk4", dt=rec / k, record_from=float(t[0]), every=rec))
    keep = ref.t <= t[-1] + 1e-9
    assert np.allclose(ref.t[keep], t, rtol=0, atol=1e-9)
    true_q = stepping.quantities(ref.t[keep], ref.tip[keep], np.zeros((0, 2)))
    ours = stepping.quantities(t, tip, np.zeros((0, 2)))
    for key in ("tip_x_range", "frequency"):
        true = abs(ours[key] / true_q[key] - 1.0)
        said = err[key]
        assert true <= TOLERANCE, f"true {key} error {true:.3g} above the tolerance"
        assert true / 3 <= said <= 3 * true, (
            f"summary error.{key} = {said:.3g} is not within a factor 3 of the true "
            f"{true:.3g} (genalpha, tolerance {TOLERANCE:g}, against RK4 at dt {rec / k:.3g})")
