# SPDX-License-Identifier: MIT
"""Pieces of ancfpipe.analyses: model building, equilibria in |u|, peak sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import analyses, spectra
from ancfpipe.scene import parse_scene

GEOMETRY = {
    "heading": -90.0,
    "segments": [
        {"kind": "straight", "length": 1 / 3, "elements": 2},
        {"kind": "arc", "radius": 2 / (3 * math.pi), "angle": 90.0, "elements": 2},
        {"kind": "straight", "length": 1 / 3, "elements": 2},
    ],
}


def scene(analysis: dict, u: float = 0.0, excitation: dict | None = None):
    data = {"geometry": GEOMETRY, "parameters": {"beta": 0.5, "Pi0": 1e4, "u": u},
            "analysis": analysis}
    if excitation:
        data["excitation"] = excitation
    return parse_scene(data)


def test_flow_kernels_only_when_needed():
    assert not (scene({"modes": {"u": 0.0}})).model().flow
    assert (scene({"modes": {"u": 2.0}})).model().flow
    assert (scene({"stability": {"u_max": 1.0}})).model().flow
    forced = scene({"static": {"u": 0.0}}, excitation={"d0": 0.01, "omega": 5.0})
    model = forced.model()
    assert model.base and not model.flow and model.params.d0 == 0.01


def test_equilibria_follow_the_requested_order_and_depend_on_u_squared():
    model = (scene({"stability": {"u_max": 1.0}})).model()
    q = analyses.common.equilibria(model, [3.0, -3.0, 1.0])
    ref = analyses.common.equilibria(model, [1.0, 3.0])
    np.testing.assert_array_equal(q[0], q[1])  # K_u is quadratic in u
    np.testing.assert_allclose(q[[2, 0]], ref, rtol=0, atol=1e-12)
    assert model.params.u == 0.0  # not changed


def test_extrema_keep_the_last_maxima_and_minima():
    t = np.linspace(0.0, 10.0, 10001)
    x = 0.5 + 0.1 * np.sin(2 * np.pi * t)
    peaks = spectra.extrema(x, 6)
    assert peaks.size == 6
    np.testing.assert_allclose(np.sort(peaks)[[0, -1]], [0.4, 0.6], atol=1e-6)
    assert np.all(np.abs(np.diff(np.sign(peaks - 0.5))) == 2)  # alternating max / min
    still = 0.5 + 1e-8 * np.sin(2 * np.pi * t)
    assert spectra.extrema(still, 6).tolist() == [still[-1]]  # static: one sample


def test_sweep_perturbation_defaults_to_the_papers():
    model_scene = scene({"bifurcation": {"parameter": "u", "start": 1.0, "stop": 2.0,
                                         "step": 1.0}})
    model = model_scene.model()
    assert (analyses.bifurcation._sweep_perturbation(model_scene, model)
            == analyses.bifurcation.SWEEP_PERTURBATION)
    given = scene({"response": {"t_end": 1.0, "perturb_tip": [0.002, 0.0]}}, u=1.0)
    assert analyses.bifurcation._sweep_perturbation(given, given.model()) == (0.002, 0.0)


@pytest.mark.parametrize("value, factor", [(0.5, 1.0), (3.0, 2.0), (17.0, 10.0), (99.0, 50.0)])
def test_magnification_is_a_round_number(value, factor):
    assert analyses.presentation._nice_factor(value) == factor


def test_response_uses_the_scenes_integrator_and_samples_once_per_period(tmp_path):
    """numerics.integrator reaches the time integration; the Poincare map of a forced
    response holds one state per forcing period, whatever output_every is."""
    data = {"geometry": GEOMETRY, "parameters": {"beta": 0.5, "Pi0": 1e4, "u": 2.0},
            "excitation": {"d0": 0.01, "omega": 10.0},
            "analysis": {"response": {"t_end": 3.0, "record_from": 1.0, "output_every": 7}}}
    results = {}
    for name in ("rk4", "hht"):
        data["numerics"] = {"integrator": name}
        sc = parse_scene(data)
        model = sc.model()
        summary, arrays, _ = analyses.response.run(sc, model, sc.analyses["response"], tmp_path)
        period = 2 * np.pi / 10.0
        x = arrays["tip_displacement"][:, 0]
        times = arrays["t"][np.isin(x, arrays["poincare"][:, 0])]
        assert arrays["poincare"].shape[0] == 3  # t = 2 T, 3 T, 4 T in [1, 3]
        np.testing.assert_allclose(times / period, [2.0, 3.0, 4.0], atol=1e-9)
        results[name] = summary
    assert results["hht"]["dt"] > 2 * results["rk4"]["dt"]  # implicit: not held to the limit
    np.testing.assert_allclose(results["hht"]["tip_max"], results["rk4"]["tip_max"], atol=1e-3)
