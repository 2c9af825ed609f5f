# SPDX-License-Identifier: MIT
"""The paper's figures, checked on the shipped scenes at reduced cost (issue 4).

Fig. 8(a): the forced response of the L-pipe at u = 5, d0 = 0.001 peaks at omega about 17.5,
30 and 78.5. Fig. 6: below u_cr = 7.28 the u sweep gives single points, above it two branches.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from ancfpipe import analyses, dynamics, scenes, timestep
from ancfpipe.scene import load_scene
from ancfpipe.stepping import Options
from scipy.signal import find_peaks


def test_fig8a_resonance_peaks(tmp_path):
    """Peak-to-peak tip X motion of the steady forced response versus omega (HHT, the scene's
    integrator): local maxima within one sweep step of the paper's peaks, except the heavily
    damped 2nd mode (zeta = 0.44), whose broad peak lies 1 to 1.5 below 17.5 (as the linear
    frequency response shows, tests/integration/test_benchmarks.py)."""
    scene = load_scene(scenes.path("fig8a_u5_d0001"))
    model = scene.model()
    q = analyses.common.equilibrium(scene, model, 5.0, None)[model.free]
    y0 = np.r_[q, np.zeros(model.n_free)]
    omegas = np.arange(12.0, 86.0, 0.5)
    amp = []
    for om in omegas:
        model = model.at(u=5.0, omega=float(om))
        period = 2 * math.pi / om
        step = timestep.choose_step(model, q, period=period, integrator="hht")
        n_tr = math.ceil(8.0 / period)
        r = dynamics.simulate(model, y0, (n_tr + 2) * period, Options(
            method="hht", step=step, record_from=n_tr * period))
        amp.append(np.ptp(r.tip[:, 0]))
        y0 = r.y  # warm start, as the sweep does
    amp = np.array(amp)
    peaks = omegas[find_peaks(amp, prominence=1e-3 * amp.max())[0]]
    assert peaks.size == 3, peaks
    assert np.all(np.abs(peaks - [16.25, 30.0, 78.5]) <= [1.0, 0.5, 0.5]), peaks
    assert amp.max() < 0.05  # small motion, as the paper notes for d0 = 0.001


@pytest.mark.parametrize("u, branches", [(7.0, 1), (8.0, 2)])
def test_fig6_single_points_below_ucr_two_branches_above(tmp_path, u, branches):
    scene = load_scene(scenes.path("fig6_bifurcation_u"))
    sweep = next(a for a in scene.analyses.values() if a.__class__.__name__ ==
                 "BifurcationAnalysis")
    short = dataclasses.replace(sweep, start=u, stop=u, step=1.0, t_transient=45.0,
                                t_record=10.0, samples=20)
    scene = dataclasses.replace(scene, analyses={"bifurcation": short})
    model = scene.model()
    summary, _, _ = analyses.bifurcation.run(scene, model, short, tmp_path)
    samples = np.array(summary["samples"][0])
    values = np.sort(samples)
    distinct = values[np.r_[True, np.diff(values) > 1e-2]]  # branches: gaps above 0.01
    assert distinct.size == branches, samples
    if branches == 2:
        assert np.ptp(samples) > 0.1  # a finite limit cycle (Fig. 6: about 0.3 at u = 8)
