# SPDX-License-Identifier: MIT
"""The response analysis with numerics.integrator / rho_inf / tolerance (integrators.run
reached from a scene), through the command line and parse_scene."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene

SCRIPT = Path(sys.executable).with_name("ancfpipe")
L_PIPE = Path(__file__).resolve().parents[2] / "runtime" / "scenes" / "l_pipe.toml"


def _limit_cycle_scene(numerics: dict) -> dict:
    """The shipped l_pipe scene with only its response, t_end 50, recorded 30..50."""
    data = tomllib.loads(L_PIPE.read_text())
    data["analysis"] = {"response": {**data["analysis"]["response"], "t_end": 50.0,
                                     "record_from": 30.0}}
    if numerics:
        data["numerics"] = numerics
    return data


def _toml(data: dict) -> str:
    """A small TOML writer for the scene dicts used here (tables, numbers, strings, lists)."""
    def value(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = []

    def table(prefix, t):
        plain = {k: v for k, v in t.items() if not isinstance(v, dict) or prefix == "geometry"}
        if prefix:
            lines.append(f"[{prefix}]")
        lines.extend(f"{k} = {value(v)}" for k, v in plain.items())
        for k, v in t.items():
            if isinstance(v, dict) and prefix != "geometry":
                table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    return "\n".join(lines) + "\n"


def _run(tmp_path: Path, name: str, data: dict) -> tuple[int, dict | None, str]:
    scene = tmp_path / f"{name}.toml"
    scene.write_text(_toml(data))
    p = subprocess.run([str(SCRIPT), "run", str(scene), "--json", "-o", str(tmp_path / name)],
                       capture_output=True, text=True, timeout=600)
    out = json.loads(p.stdout)["analyses"]["response"] if p.returncode == 0 else None
    return p.returncode, out, p.stderr


def test_genalpha_tolerance_on_the_u8_limit_cycle(tmp_path):
    """integrator "genalpha", tolerance 1e-3: the reported error (Richardson, integrators)
    is <= 1e-3, and the tip-X range agrees with the paper's RK4 (the fixed-step run of the
    same scene, whose error is far below: 0.8 of its stability limit) to 1e-3 relative. RK4
    itself gives the issue's range -1.3176..-1.0188 (4 digits: within 1e-4)."""
    code, ga, err = _run(tmp_path, "ga", _limit_cycle_scene(
        {"integrator": "genalpha", "tolerance": 1e-3}))
    assert code == 0, err
    code, rk, err = _run(tmp_path, "rk", _limit_cycle_scene({}))
    assert code == 0, err
    assert ga["integrator"] == "genalpha" and rk["integrator"] == "rk4"
    assert 0.0 < ga["error"]["max"] <= 1e-3 and "Richardson" in ga["error"]["how"]
    assert ga["error"]["tip_x_range"] <= 1e-3 and ga["error"]["frequency"] <= 1e-3
    rng = {k: r["tip_max"][0] - r["tip_min"][0] for k, r in (("ga", ga), ("rk", rk))}
    assert abs(rng["ga"] / rng["rk"] - 1.0) <= 1e-3
    assert rk["tip_min"][0] == pytest.approx(-1.3176, abs=1e-4)
    assert rk["tip_max"][0] == pytest.approx(-1.0188, abs=1e-4)
    assert ga["dominant_omega"] == pytest.approx(rk["dominant_omega"], rel=1e-3)
    # the work: adaptive steps far fewer than RK4's, Newton iterations counted
    assert ga["work"]["steps"] < rk["work"]["steps"] / 10
    assert ga["work"]["newton"] >= ga["work"]["steps"] and rk["work"]["newton"] == 0
    assert ga["work"]["total"]["runs"] >= 2
    # RK4 at 0.8 of its limit: no run at 2 dt, the linearised estimate (far below 1e-3)
    assert "linearised" in rk["error"]["how"] and 0.0 < rk["error"]["frequency"] < 1e-6
    assert "shapes" in ga
    assert "shapes" not in rk
    # classified without an exponent: period-1 in oscillations, its maxima one cluster, the
    # lines at the flutter frequency and its harmonics (commensurate with the lowest)
    for r in (ga, rk):
        c = r["classification"]
        assert c["class"] == "period-1" and c["poincare"]["clusters"] == 1, c["reason"]
        assert c["poincare"]["spread"] < 1e-3 * c["peak_to_peak"]
        assert c["spectrum"]["commensurate"] and "lyapunov" not in c
        assert c["spectrum"]["base"] == pytest.approx(r["dominant_omega"], abs=0.02)


@pytest.mark.parametrize(("numerics", "key"), [
    ({"tolerance": 1e-3}, "numerics.tolerance"),                                # RK4
    ({"integrator": "newmark", "tolerance": 1e-3}, "numerics.tolerance"),
    ({"integrator": "genalpha", "rho_inf": 0.95, "tolerance": 1e-3}, "numerics.rho_inf"),
    ({"integrator": "hht", "hht_alpha": 0.0, "tolerance": 1e-3}, "numerics.hht_alpha"),
    ({"integrator": "genalpha", "tolerance": 0.0}, "numerics.tolerance"),
    ({"integrator": "genalpha", "rho_inf": 1.5}, "numerics.rho_inf"),
    ({"integrator": "euler"}, "numerics.integrator"),
])
def test_refused_where_integrate_refuses(numerics, key):
    """A tolerance is refused when the scene is read, where integrators.run refuses
    it, naming the scene key; rho_inf outside [0, 1] and unknown integrators likewise."""
    with pytest.raises(InputError) as info:
        parse_scene(_limit_cycle_scene(numerics), "s.toml")
    assert info.value.field == key and info.value.source == "s.toml"


def test_numerics_defaults_and_accepted_values():
    """rho_inf defaults to 0.9 and tolerance to None; genalpha with a tolerance in the
    working range, and newmark without one, are accepted."""
    n = parse_scene(_limit_cycle_scene({})).numerics
    assert n.rho_inf == 0.9 and n.tolerance is None and n.integrator == "rk4"
    n = parse_scene(_limit_cycle_scene({"integrator": "genalpha", "rho_inf": 0.5,
                                        "tolerance": 1e-2})).numerics
    assert (n.integrator, n.rho_inf, n.tolerance) == ("genalpha", 0.5, 1e-2)
    assert parse_scene(_limit_cycle_scene({"integrator": "newmark"})).numerics.integrator \
        == "newmark"


def test_cli_exit_2_on_a_refused_tolerance(tmp_path):
    """The command line maps the refusal to exit 2 with one line naming the key."""
    code, _out, err = _run(tmp_path, "bad", _limit_cycle_scene({"tolerance": 1e-3}))
    assert code == 2 and "numerics.tolerance" in err and "Traceback" not in err


FORCED = {"parameters": {"beta": 0.5, "Pi0": 1e4, "u": 5.0},
          "excitation": {"d0": 0.01, "omega": 17.5, "direction": "x"}}


def _scene(parameters: dict, response: dict, numerics: dict) -> dict:
    data = tomllib.loads(L_PIPE.read_text())
    data.pop("excitation", None)
    data.update(parameters)
    data["analysis"] = {"response": response}
    data["numerics"] = numerics
    return data


def test_classified_static_equilibrium(tmp_path):
    """u = 5 < u_cr, no forcing, tip moved by 1e-3 along Y: HHT (fixed step) has damped the
    motion to below 1e-6 peak-to-peak by tau = 20 (the flow and alpha = -0.05 both damp):
    "static", with the peak-to-peak as evidence."""
    code, r, err = _run(tmp_path, "static", _scene(
        {"parameters": {"beta": 0.5, "Pi0": 1e4, "u": 5.0}},
        {"t_end": 30.0, "record_from": 20.0, "perturb_tip": [0.0, 0.001]},
        {"integrator": "hht"}))
    assert code == 0, err
    c = r["classification"]
    assert c["class"] == "static" and c["peak_to_peak"] <= 1e-6
    assert c["spectrum"]["lines"] == []


def test_classified_period_1_forced_with_exponent(tmp_path):
    """u = 5, d0 = 0.01, omega = 17.5 (genalpha, tolerance 1e-3, tau = 5..10 recorded) with
    lyapunov = true: period-1 in forcing periods (14 strobe samples in one cluster, spread
    below 1e-3 of the motion), the forcing line at 17.5 (within 0.05: the resolution is
    2 pi / 5 = 1.26, the line refined by interpolation) commensurate, and the largest
    exponent negative beyond its 95 % interval, with its wall time."""
    code, r, err = _run(tmp_path, "forced", _scene(
        FORCED, {"t_end": 10.0, "record_from": 5.0, "lyapunov": True},
        {"integrator": "genalpha", "tolerance": 1e-3}))
    assert code == 0, err
    c = r["classification"]
    assert c["class"] == "period-1" and c["period"] == 1, c["reason"]
    assert c["poincare"]["samples"] == 14 and c["poincare"]["clusters"] == 1
    assert c["poincare"]["spread"] < 1e-3 * c["peak_to_peak"]
    assert c["spectrum"]["lines"][0][0] == pytest.approx(17.5, abs=0.05)
    assert c["spectrum"]["commensurate"] and c["spectrum"]["base"] == 17.5
    ly = c["lyapunov"]
    assert ly["exponents"][0] + ly["half_width"][0] < 0 and ly["wall_time"] > 0
    assert r["error"]["strobe"] <= 1e-3


def test_unresolved_without_exponent_names_the_key():
    """A record with no recurrence and no exponent is unresolved, and the reason names
    analysis.response.lyapunov (the key that resolves it)."""
    import numpy as np
    from ancfpipe import analyses
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.scene import ResponseAnalysis
    from ancfpipe.supports import Support

    m = Model(paper_l_pipe(1), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    t = np.arange(20000) * 1e-3
    x = np.sin(3.0 * t) + 0.5 * np.sin(3.0 * np.sqrt(5.0) * t)  # quasi-periodic
    a = ResponseAnalysis(20.0, 0.0, (0.0, 0.0), 0.0, None, 1)

    class R:
        y, t_final = np.zeros(2 * m.n_free), 20.0

    c = analyses.response._classification(m, a, t, x, R)
    assert c["class"] == "unresolved" and "analysis.response.lyapunov = true" in c["reason"]


def test_tolerance_on_a_motion_that_dies_out_finishes(tmp_path):
    """u = 5, unforced: the tip perturbation decays (range -> 0). The tolerance is relative
    to max(tip-X range, integrators.RANGE_FLOOR); without the floor the local tolerance went to
    zero and the run hit its step limit after 580 s. Now it ends at once, classified static,
    with its error estimate met."""
    code, r, err = _run(tmp_path, "dies_out", _scene(
        {"parameters": {"beta": 0.5, "Pi0": 1e4, "u": 5.0}},
        {"t_end": 30.0, "record_from": 20.0, "perturb_tip": [0.0, 0.001]},
        {"integrator": "genalpha", "tolerance": 1e-3}))
    assert code == 0, err
    assert r["error"]["max"] <= 1e-3
    assert r["classification"]["class"] == "static"
