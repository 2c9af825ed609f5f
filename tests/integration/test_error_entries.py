# SPDX-License-Identifier: MIT
"""The ``error`` entry of every static, modes, stability and response summary (issue 8 item 1):
what it holds with and without numerics.error_estimate, and each estimate against the true
error from a converged reference on coarse, fast cases.

Honest means estimate / true in [1/3, 3] (HONEST): the estimators assume an asymptotic
order (Richardson); a factor 3 is what a wrong order costs at refinement ratio 2 (order 2
assumed, 4 observed: 16/15 against 4/3, 1.25; order 2 assumed, 1 observed for HHT with 2 dt:
3) while still telling 1e-4 from 1e-3, which is what a user reads the estimate for. Where
a quantity has components, the largest estimate is compared with the largest true error
(the reported figure), as in tests/unit/test_accuracy.py.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import analyses as an
from ancfpipe import statics, timestep
from ancfpipe.analyses.presentation import NOT_ESTIMATED
from ancfpipe.eigen import stability
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene

HONEST = 3.0
ARC_RADIUS = 0.21220659078919377  # the paper's L-pipe, total length 1


def _l_pipe(per: int, u: float = 0.0, numerics: dict | None = None, analysis: dict | None = None,
            excitation: dict | None = None) -> dict:
    third = 1.0 / 3.0
    data = {
        "title": "coarse L-pipe",
        "geometry": {"heading": -90.0, "segments": [
            {"kind": "straight", "length": third, "elements": per},
            {"kind": "arc", "radius": ARC_RADIUS, "angle": 90.0, "elements": per},
            {"kind": "straight", "length": third, "elements": per}]},
        "parameters": {"beta": 0.5, "Pi0": 1e4, "u": u},
        "analysis": analysis or {},
    }
    if numerics:
        data["numerics"] = numerics
    if excitation:
        data["excitation"] = excitation
    return data


def _run(data: dict, name: str, tmp_path: Path) -> dict:
    scene = parse_scene(data, "test.toml")
    model = scene.model()
    an.preflight(scene, model)
    return an.ANALYSES[name](scene, model, scene.analyses[name], tmp_path, None, plot=False)[0]


def _ratio(estimate, true) -> float:
    return float(np.max(estimate)) / float(np.max(true))


# --------------------------------------------------------------------------- the switch


def test_without_the_switch_every_entry_says_what_was_not_estimated(tmp_path):
    """Default: the cheap estimates only; each expensive one says how to get it."""
    data = _l_pipe(1, 2.0, analysis={"static": {"u": [1.0, 2.0]}, "modes": {"count": 3},
                                     "stability": {"u_max": 9.0}})
    static = _run(data, "static", tmp_path)
    e = static["error"]
    assert e["tip_discretisation"] == NOT_ESTIMATED and "error_estimate" in NOT_ESTIMATED
    assert e["newton_residual"] == static["newton_residual"] <= 1e-9
    assert np.shape(e["tip_newton"]) == (2, 2) and np.max(e["tip_newton"]) < 1e-12
    assert "tip_newton" in e["how"] and e["wall_time"] >= 0.0
    modes = _run(data, "modes", tmp_path)["error"]
    assert modes["omega"] == NOT_ESTIMATED and modes["newton_residual"] <= 1e-9
    st = _run(data, "stability", tmp_path)
    assert st["error"]["u_cr"] == st["error"]["omega_cr"] == NOT_ESTIMATED
    assert st["error"]["u_cr_bisection"] == pytest.approx(0.5e-4)  # half the default tol


def test_an_unknown_value_of_the_switch_names_the_key():
    data = _l_pipe(1, numerics={"error_estimate": "yes"}, analysis={"static": {"u": [1.0]}})
    with pytest.raises(InputError, match="numerics.error_estimate"):
        parse_scene(data, "test.toml")


# --------------------------------------------------------------------------- honesty: space


def test_static_tip_error_is_honest_at_3_and_6_elements(tmp_path):
    """The tip at u = 3 and 8 against 48 elements (16 per segment; its own error is 1e-4 of
    the 6-element one, tests/unit/test_accuracy.py)."""
    ref_scene = parse_scene(_l_pipe(16, analysis={"static": {"u": [3.0, 8.0]}}), "ref.toml")
    ref_model = ref_scene.model()
    ref = ref_model.tip(statics.continuation(ref_model, [3.0, 8.0]).q)
    for per in (1, 2):
        data = _l_pipe(per, numerics={"error_estimate": True},
                       analysis={"static": {"u": [8.0, 3.0]}})  # any order
        s = _run(data, "static", tmp_path)
        model = (parse_scene(data, "test.toml")).model()
        tip = np.array(s["tip_displacement"]) + model.tip(model.q0)
        true = np.abs(tip - ref[::-1])
        est = np.array(s["error"]["tip_discretisation"])
        for i in range(2):  # each u: the largest component
            assert 1 / HONEST <= _ratio(est[i], true[i]) <= HONEST, (per, est, true)
        assert "Richardson" in s["error"]["how"]


def test_critical_velocity_and_frequency_errors_are_honest_at_3_and_6_elements(tmp_path):
    """u_cr and omega_cr of the L-pipe against 48 elements: 3 elements 7.405 / 15.66,
    6 elements 7.539 / 12.07, 48 elements 7.278 / 11.65 (the scan converges non-monotonically
    in u_cr, still within the factor)."""
    ref_model = (parse_scene(_l_pipe(16, analysis={"stability": {"u_max": 8.0}}),
                                           "ref.toml")).model()
    ref = stability(ref_model, 8.0, 6.5, 0.25, tol=1e-6)
    assert ref.u_cr == pytest.approx(7.278, abs=2e-3)
    for per in (1, 2):
        st = _run(_l_pipe(per, numerics={"error_estimate": True},
                          analysis={"stability": {"u_max": 10.0, "tol": 1e-6}}),
                  "stability", tmp_path)
        e = st["error"]
        assert 1 / HONEST <= e["u_cr"] / abs(st["u_cr"] - ref.u_cr) <= HONEST, (per, st, e)
        assert 1 / HONEST <= e["omega_cr"] / abs(st["omega_cr"] - ref.omega_cr) <= HONEST


def test_modes_errors_are_honest_at_6_elements(tmp_path):
    """The three lowest complex frequencies at u = 2 against 48 elements."""
    ref_data = _l_pipe(16, 2.0, analysis={"modes": {"count": 3}})
    ref = np.array(_run(ref_data, "modes", tmp_path)["omega"])
    m = _run(_l_pipe(2, 2.0, numerics={"error_estimate": True},
                     analysis={"modes": {"count": 3}}), "modes", tmp_path)
    true = np.abs((np.array(m["omega"]) - ref) @ [1, 1j])
    est = np.array(m["error"]["omega"])
    ratio = est / true
    assert np.all((ratio >= 1 / HONEST) & (ratio <= HONEST)), (est, true)


# --------------------------------------------------------------------------- honesty: time


def _response(per: int, numerics: dict, dt: float | None = None, forced: bool = True,
              every: int = 1) -> dict:
    resp = {"t_end": 3.0, "record_from": 1.0, "output_every": every}
    if dt is not None:
        resp["dt"] = dt
    if not forced:
        resp["perturb_tip"] = [0.0, 0.01]
    exc = {"d0": 0.01, "omega": 17.5, "direction": "x"} if forced else None
    return _l_pipe(per, 5.0 if forced else 8.0, numerics, {"response": resp}, exc)


def _limit(data: dict, integrator: str = "rk4") -> tuple[float, float]:
    """(the RK4 stability limit, the step the scene's integrator chooses)."""
    scene = parse_scene(data, "t.toml")
    model = scene.model()
    a = scene.analyses["response"]
    q = an.common.equilibrium(scene, model, a.u, None)[model.free]
    model = model.at(u=a.u)
    period = 2 * math.pi / scene.excitation.omega if scene.excitation else None
    st = timestep.choose_step(model, q, None, integrator=integrator, period=period)
    return st.dt_max, st.dt


def _true_errors(s: dict, ref: dict) -> dict:
    """True errors of a response summary against a reference on the same sample times."""
    rng = s["tip_max"][0] - s["tip_min"][0]
    ref_rng = ref["tip_max"][0] - ref["tip_min"][0]
    return {"tip_min": np.abs(np.subtract(s["tip_min"], ref["tip_min"])),
            "tip_max": np.abs(np.subtract(s["tip_max"], ref["tip_max"])),
            "tip_x_range": abs(rng - ref_rng) / max(abs(ref_rng), 1e-3),
            "frequency": abs(s["dominant_omega"] / ref["dominant_omega"] - 1.0)}


def _check_honest(error: dict, true: dict, names, floor: float) -> None:
    for name in names:
        assert np.max(true[name]) > floor, (name, true[name])  # a real error, not round-off
        ratio = _ratio(error[name], true[name])
        assert 1 / HONEST <= ratio <= HONEST, (name, error[name], true[name])


def test_hht_response_errors_are_honest_on_the_forced_coarse_l_pipe(tmp_path):
    """u = 5, d0 = 0.01, omega = 17.5, 3 elements, HHT at its default step (40 per period of
    the 4th mode, dividing the forcing period), t = 1..3: the cheap estimate (runs at 2 dt and
    4 dt, observed order) and dt_half against RK4 at dt / 4 sampled at the same times (its
    error is below 1e-11 here)."""
    rk4_limit, _ = _limit(_response(1, {}))
    _, h = _limit(_response(1, {"integrator": "hht"}), "hht")
    s = _run(_response(1, {"integrator": "hht", "error_estimate": True}, dt=h), "response",
             tmp_path)
    k = math.ceil(h / (0.5 * rk4_limit))
    ref = _run(_response(1, {}, dt=h / k, every=k), "response", tmp_path)
    assert ref["window"] == pytest.approx(s["window"], abs=1e-12)
    true = _true_errors(s, ref)
    names = ("tip_min", "tip_max", "tip_x_range", "frequency")
    _check_honest(s["error"], true, names, 1e-9)
    _check_honest(s["error"]["dt_half"], true, names, 1e-9)
    assert "4 dt" in s["error"]["how"] and s["error"]["dt_half"]["horizon"] is None


def test_rk4_response_errors_are_honest_on_the_u8_transient(tmp_path):
    """u = 8 (above u_cr: the flutter grows from a tip perturbation of 0.01), 3 elements, RK4
    at 0.25 of its stability limit (so that 2 dt is within RK4_DOUBLING_LIMIT), t = 1..3
    (the spectral peak moves by O(h) with the record's length: it must be the same):
    cheap (2 dt) and dt_half against RK4 at dt / 16."""
    rk4_limit, _ = _limit(_response(1, {}, forced=False))
    h = 1.0 / math.ceil(1.0 / (0.25 * rk4_limit))  # t = 1 and 3 on the grid
    s = _run(_response(1, {"error_estimate": True}, dt=h, forced=False), "response", tmp_path)
    ref = _run(_response(1, {}, dt=h / 16, forced=False, every=16), "response", tmp_path)
    assert ref["window"] == pytest.approx(s["window"], abs=1e-12)  # the same record length
    true = _true_errors(s, ref)
    names = ("tip_min", "tip_max", "tip_x_range", "frequency")
    _check_honest(s["error"], true, names, 1e-9)
    _check_honest(s["error"]["dt_half"], true, names, 1e-9)
    assert "p = 4" in s["error"]["how"]


def test_rk4_at_its_default_step_gets_the_linearised_estimate(tmp_path):
    """0.8 of the stability limit: no run at 2 dt (beyond RK4_DOUBLING_LIMIT); the linearised
    frequency error at dominant_omega, RK4's (omega h)^4 / 120, and the phase at t_end."""
    s = _run(_response(1, {}, forced=False), "response", tmp_path)
    e = s["error"]
    assert "linearised" in e["how"] and e["dt_half"] == NOT_ESTIMATED
    wh = s["dominant_omega"] * s["dt"]
    assert e["frequency"] == pytest.approx(wh**4 / 120, rel=1e-2)
    assert e["phase"] == pytest.approx(e["frequency"] * s["dominant_omega"] * 3.0)
    assert all(e[k].startswith("not estimated") for k in ("tip_min", "tip_x_range"))
    assert "strobe" not in e  # unforced: no stroboscopic samples


def test_tip_extremes_are_interpolated_between_samples(tmp_path):
    """Recorded every 20th step (about 0.008 apart at omega 17.5): the reported extremes lie
    beyond the raw samples' and tip_sampling bounds the interpolant's error."""
    scene = parse_scene(_response(1, {}, every=20), "t.toml")
    model = scene.model()
    s, arrays, _ = an.ANALYSES["response"](scene, model, scene.analyses["response"], tmp_path,
                                           None, plot=False)
    raw = arrays["tip_displacement"]
    assert s["tip_max"][0] >= raw[:, 0].max() and s["tip_min"][0] <= raw[:, 0].min()
    assert s["tip_max"][0] - raw[:, 0].max() > 1e-9  # the samples miss the peak
    assert 0.0 < s["error"]["tip_sampling"] < 1e-6


def test_the_command_line_flag_switches_the_expensive_estimates_on(tmp_path):
    """--error-estimate overrides numerics.error_estimate = false; summary error_estimate
    says which; every analysis has its error entry."""
    scene = tmp_path / "s.toml"
    scene.write_text(f"""
title = "flag"
[geometry]
heading = -90.0
segments = [
  {{ kind = "straight", length = {1 / 3!r}, elements = 1 }},
  {{ kind = "arc", radius = {ARC_RADIUS!r}, angle = 90.0, elements = 1 }},
  {{ kind = "straight", length = {1 / 3!r}, elements = 1 }},
]
[parameters]
beta = 0.5
Pi0 = 1e4
u = 2.0
[numerics]
error_estimate = false
[analysis.static]
u = [2.0]
[analysis.response]
t_end = 0.3
""")
    script = Path(sys.executable).with_name("ancfpipe")
    out = {}
    for flag in ([], ["--error-estimate"]):
        p = subprocess.run([str(script), "run", str(scene), "-o", str(tmp_path / "o"), "--json",
                            "-q", "--no-plots", *flag], capture_output=True, text=True,
                           timeout=300)
        assert p.returncode == 0, p.stderr
        out[bool(flag)] = json.loads(p.stdout)
    assert out[False]["error_estimate"] is False and out[True]["error_estimate"] is True
    for summary in out.values():
        assert all("how" in a["error"] for a in summary["analyses"].values())
    assert out[False]["analyses"]["static"]["error"]["tip_discretisation"] == NOT_ESTIMATED
    assert len(out[True]["analyses"]["static"]["error"]["tip_discretisation"][0]) == 2
    assert isinstance(out[True]["analyses"]["response"]["error"]["dt_half"], dict)


def test_runs_that_part_give_a_horizon_instead_of_pointwise_errors(tmp_path):
    """The chaotic case (u = 5, d0 = 0.05, omega = 70.5; 3 elements): HHT at dt and 2 dt part
    by 1e-2 before the record starts (t = 2), RK4 at dt and dt / 2 near t = 2.2
    (tests/unit/test_accuracy.py: near 2): the stroboscopic samples get no error, the
    horizon is given."""
    exc = {"d0": 0.05, "omega": 70.5, "direction": "x"}
    resp = {"response": {"t_end": 12.0, "record_from": 2.0, "perturb_tip": [0.0, 0.001]}}
    hht = _run(_l_pipe(1, 5.0, {"integrator": "hht"}, resp, exc), "response", tmp_path)
    e = hht["error"]
    assert e["horizon"] == pytest.approx(2.0, abs=0.01) and "at or before" in e["horizon_how"]
    assert e["strobe"].startswith("meaningless") and "phase drift" in e["note"]
    assert e["max"] == max(e["tip_x_range"], e["frequency"])
    rk4 = _run(_l_pipe(1, 5.0, {"error_estimate": True}, resp, exc), "response", tmp_path)
    half = rk4["error"]["dt_half"]
    assert 2.0 < half["horizon"] < 3.0 and half["strobe"].startswith("meaningless")
    assert rk4["error"]["horizon"] == half["horizon"]  # no cheap second run at 0.8 limit


def test_chaotic_motion_replaces_pointwise_errors_even_without_parting():
    fields = {"tip_x_range": 1e-3, "frequency": 2e-3, "strobe": 5e-2, "max": 5e-2}
    out = an.response_error._pointwise(fields, True, None)
    assert out["strobe"].startswith("meaningless") and out["max"] == 2e-3
    assert out["horizon"] is None and out["note"].startswith("chaotic")
    assert an.response_error._pointwise(fields, False, None) == {**fields, "horizon": None,
                                                                 "kind": "error"}


def test_hht_on_the_u8_transient_at_its_default_step(tmp_path):
    """u = 8, 3 elements, HHT at its default step, t = 1..3: the 4 dt run's Newton fails, so
    order 1 is assumed (without it, order 2, the tip-X range came out 3.2 times under). The
    tip extremes and range are honest for both estimates; the frequency is not (its
    estimates are 23 and 5.4 times the true 1.1e-6, docs/scenes.md), so it is left out."""
    rk4_limit, _ = _limit(_response(1, {}, forced=False))
    _, h = _limit(_response(1, {"integrator": "hht"}, forced=False), "hht")
    h = 1.0 / math.ceil(1.0 / h)  # t = 1 and 3 on the grid
    s = _run(_response(1, {"integrator": "hht", "error_estimate": True}, dt=h, forced=False),
             "response", tmp_path)
    k = math.ceil(h / (0.5 * rk4_limit))
    ref = _run(_response(1, {}, dt=h / k, forced=False, every=k), "response", tmp_path)
    assert ref["window"] == pytest.approx(s["window"], abs=1e-12)
    true = _true_errors(s, ref)
    assert "order 1 assumed" in s["error"]["how"]
    _check_honest(s["error"], true, ("tip_min", "tip_max", "tip_x_range"), 1e-6)
    _check_honest(s["error"]["dt_half"], true, ("tip_min", "tip_max", "tip_x_range"), 1e-6)


def test_hht_at_the_coarsest_allowed_step_on_the_growing_transient(tmp_path):
    """G08 (issue 16): HHT at steps_per_period = 8 (the smallest allowed), u = 8, 6 elements,
    the growing flutter recorded 5..10. The runs at 2 dt and 4 dt (4 and 2 steps per period)
    are outside the asymptotic range: the 4 dt run drifts 2.5 rad in phase by t = 10, and
    their step doubling gave 2.6e-3 for a true tip-X range error of 1.75e-2 (the extreme is
    the window's last sample, on a rising edge). The always-on estimate is then step
    halving, within a factor 3 of the true errors against RK4 at half its limit on the same
    samples (measured: range 1.753e-2 against 1.745e-2, tip-min Y 4.2e-3 against 3.2e-3,
    tip-max X 3.0e-3 against 3.2e-3)."""
    numerics = {"integrator": "hht", "steps_per_period": 8}
    resp = {"response": {"t_end": 10.0, "record_from": 5.0, "perturb_tip": [0.0, 0.001]}}
    s = _run(_l_pipe(2, 8.0, numerics, resp), "response", tmp_path)
    e = s["error"]
    assert s["classification"]["class"] == "unresolved"
    assert "step halving in place of step doubling" in e["how"], e["how"]
    rk4_limit, _ = _limit(_l_pipe(2, 8.0, {}, resp))
    k = math.ceil(s["dt"] / (0.5 * rk4_limit))
    ref = _run(_l_pipe(2, 8.0, {}, {"response": {
        **resp["response"], "t_end": s["window"][1] + 0.5 * s["dt"], "dt": s["dt"] / k,
        "output_every": k}}), "response", tmp_path)  # the same sample times
    assert ref["window"] == pytest.approx(s["window"], abs=1e-9)
    true = _true_errors(s, ref)
    assert true["tip_x_range"] > 1e-2  # a coarse step indeed
    _check_honest(e, true, ("tip_min", "tip_max", "tip_x_range"), 1e-5)


def test_hht_at_its_default_step_keeps_the_cheap_doubling_on_the_same_transient(tmp_path):
    """The same transient at the default 40 steps per period: the 4 dt run drifts 0.1 rad,
    so the cheap runs at 2 dt and 4 dt are made (no third run at dt / 2)."""
    resp = {"response": {"t_end": 10.0, "record_from": 5.0, "perturb_tip": [0.0, 0.001]}}
    e = _run(_l_pipe(2, 8.0, {"integrator": "hht"}, resp), "response", tmp_path)["error"]
    assert "runs at 2 dt" in e["how"] and "step halving" not in e["how"], e["how"]
