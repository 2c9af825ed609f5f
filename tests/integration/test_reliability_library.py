# SPDX-License-Identifier: MIT
"""The library as strict as the command line, and --json in every case (issue 16): an
unknown analysis is the same InputError through both (G21); a run without an output folder
names no deleted folder (G24); a failed run under --json prints one JSON error object (G22)."""

from __future__ import annotations

import json
import os

import pytest
import tomllib
from ancfpipe import cli
from ancfpipe.errors import InputError
from ancfpipe.results import run
from ancfpipe.scene import parse_scene
from cases import forced_l_pipe, l_geometry

SCENE = forced_l_pipe(1, 0.05, 20.0) + """[analysis.modes]
count = 2
[analysis.bifurcation]
parameter = "omega"
start = 20.0
stop = 22.0
step = 2.0
t_transient = 2.0
samples = 2
"""


def scene():
    return parse_scene(tomllib.loads(SCENE), "case.toml")


@pytest.mark.parametrize("names, problem", [
    (["modez"], "unknown analysis 'modez'; choose from static, modes"),
    (["static"], "the scene has no [analysis.static] table; it has: modes, bifurcation"),
    ("modes", "is the string 'modes'; give a list of analysis names"),
])
def test_an_unknown_analysis_is_an_input_error_naming_the_argument(names, problem):
    """G21: scene.run(analyses=["modez"]) raised a bare KeyError."""
    with pytest.raises(InputError) as info:
        run(scene(), analyses=names)
    assert info.value.field == "analyses" and problem in str(info.value)


def test_the_command_line_refuses_it_with_the_same_validator(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(SCENE)
    code = cli.main(["run", os.fspath(path), "--analyses", "modez", "-q",
                     "-o", os.fspath(tmp_path / "out")])
    assert code == 2
    assert "--analyses: unknown analysis 'modez'; choose from static, modes" in \
        capsys.readouterr().err


def test_a_run_without_a_folder_names_no_deleted_checkpoints():
    """G24: the sweep's checkpoints went with the temporary folder; the summary says so."""
    res = run(scene(), analyses=["bifurcation"]).bifurcation
    assert res.summary["checkpoints"].startswith("not kept: a run without an output folder")


@pytest.mark.parametrize("extra, kind, key, code", [
    ("[analysis.response]\nt_end = 1.0\nperturb_tip = [0.0, 0.001]\ndt = 1.0\n", "input",
     "analysis.response.dt", 2),
    ("[analysis.modez]\n", "input", "analysis.modez", 2),
])
def test_json_reports_a_failure_as_one_object(tmp_path, capsys, extra, kind, key, code):
    """G22: under --json a failed run prints one JSON object on stdout, the error's kind, the
    key it names and the message (stderr keeps the one line), with the exit code as before."""
    path = tmp_path / "case.toml"
    path.write_text(l_geometry(1) + "[parameters]\nbeta = 0.5\nPi0 = 1e4\n" + extra)
    got = cli.main(["run", os.fspath(path), "--json", "-q", "-o", os.fspath(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert got == code
    lines = out.splitlines()
    assert len(lines) == 1
    error = json.loads(lines[0])["error"]
    assert error["kind"] == kind and error["key"] == key and error["exit"] == code
    assert error["message"] in err and err.count("\n") == 1


PHYSICAL = l_geometry(2).replace("[parameters]", "") + """[physical]
E = {E}
rho_pipe = 7850.0
rho_fluid = 1000.0
d_outer = {d_outer}
d_inner = {d_inner}
U = 10.0
[analysis.modes]
count = 2
"""


def test_implausible_physical_values_are_warned_naming_the_keys(tmp_path, capsys):
    """G19 (issue 16): E = 210 (Pa typed for GPa) gives u in the thousands and a Newton failure
    with no hint; diameters of 100 m on a 1 m pipe give Pi0 far below any beam. Each run now
    warns (progress line and summary.json, the failed run's record too) naming the keys; the
    steel pipe in m warns of nothing."""
    def run_cli(**values):
        text = PHYSICAL
        for key, value in values.items():
            text = text.replace("{" + key + "}", repr(value))
        path = tmp_path / "phys.toml"
        path.write_text(text)
        out = tmp_path / "out"
        code = cli.main(["run", os.fspath(path), "--no-plots", "-o", os.fspath(out)])
        err = capsys.readouterr().err
        return code, err, json.loads((out / "summary.json").read_text())["warnings"]

    code, _, warned = run_cli(E=2.1e11, d_outer=0.1, d_inner=0.09)
    assert code == 0 and warned == []
    code, err, warned = run_cli(E=210.0, d_outer=0.1, d_inner=0.09)
    # the statics to u = 1340 for the modes: the path folds near u = 26 and returns to u = 0
    assert code == 1 and "the static path turns back at the folds u = 26." in err
    assert len(warned) == 1 and "physical.E = 210 Pa" in warned[0]
    assert "physical.U = 10 m/s" in warned[0] and f"warning: {warned[0]}" in err
    code, _, warned = run_cli(E=2.1e11, d_outer=100.0, d_inner=90.0)
    assert code == 0
    assert any("physical.d_outer = 100 m" in w and "Pi0 = " in w for w in warned)


# G20: the solvers' arguments are checked as the scene's keys are (ancfpipe.checks, the one
# validator: the parser's table_reader and Parameters use it too).
def _model():
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.supports import Support

    return Model(paper_l_pipe(1), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4))


def _y0(m):
    import numpy as np

    return np.r_[m.q0[m.free], np.zeros(m.n_free)]


def m_free() -> int:
    return _model().n_free


def _library_calls():
    import math

    from ancfpipe import dynamics, eigen, statics
    from ancfpipe.model import Parameters
    from ancfpipe.stepping import Options

    nan = math.nan
    return [
        ("equilibrium u = nan", lambda m: statics.equilibrium(m, u=nan),
         "u: must be finite, got nan"),
        ("continuation to inf", lambda m: statics.continuation(m, [1.0, math.inf]),
         "u: must be finite, got inf"),
        ("u_step = 0", lambda m: statics.equilibrium(m, u=1.0, u_step=0.0),
         "u_step: must be in (0, inf), got 0.0"),
        ("beta = 1.5", lambda m: Parameters(beta=1.5), "beta: must be in [0, 1), got 1.5"),
        ("Pi0 = -1e4", lambda m: Parameters(Pi0=-1e4), "Pi0: must be in (0, inf), got -10000.0"),
        ("model at beta = 1.5", lambda m: m.at(beta=1.5), "beta: must be in [0, 1)"),
        ("spectrum u = nan", lambda m: eigen.spectrum(m, m.q0[m.free], u=nan),
         "u: must be finite, got nan"),
        ("spectrum of a NaN state", lambda m: eigen.spectrum(m, m.q0[m.free] * nan),
         "q_free: holds a NaN or an infinity"),
        ("stability u_max < u_min", lambda m: eigen.stability(m, 1.0, u_min=2.0),
         "u_max: must be in (2, inf), got 1.0; give u_max > u_min = 2"),
        ("simulate dt < 0", lambda m: dynamics.simulate(m, _y0(m), 1.0, Options(dt=-1e-3)),
         "dt: must be in (0, inf), got -0.001"),
        ("simulate dt = 0", lambda m: dynamics.simulate(m, _y0(m), 1.0, Options(dt=0.0)),
         "dt: must be in (0, inf), got 0.0"),
        ("simulate t_end < t0", lambda m: dynamics.simulate(m, _y0(m), 1.0, t0=2.0),
         "t_end: must be in (2, inf), got 1.0; give t_end > t0 = 2"),
        ("simulate t_end = nan", lambda m: dynamics.simulate(m, _y0(m), nan),
         "t_end: must be finite, got nan"),
        ("simulate every < 0", lambda m: dynamics.simulate(m, _y0(m), 1.0, Options(every=-1.0)),
         "every: must be in [0, inf), got -1.0"),
        ("simulate y0 of the wrong size", lambda m: dynamics.simulate(m, _y0(m)[:-1], 1.0),
         f"y0: needs {2 * m_free()} values"),
        ("simulate rho_inf = 1.5",
         lambda m: dynamics.simulate(m, _y0(m), 1.0, Options(method="genalpha", rho_inf=1.5)),
         "rho_inf: must be in [0, 1], got 1.5"),
    ]


@pytest.mark.parametrize("what, call, message", _library_calls(), ids=lambda v: (
    v if isinstance(v, str) and ":" not in v else ""))
def test_library_arguments_are_refused_naming_the_argument(what, call, message):
    """Each of G20's calls (and their kind) raises InputError naming the argument and the
    range, where it returned the u = 0 shape, an empty run or a raw NumPy error."""
    with pytest.raises(InputError) as err:
        call(_model())
    assert message in str(err.value), (what, str(err.value))


def test_the_parser_and_the_library_give_the_same_message():
    """[parameters] beta = 1.5 in a scene: the same words as Parameters(beta=1.5), under the
    scene key."""
    from ancfpipe.model import Parameters

    with pytest.raises(InputError) as lib:
        Parameters(beta=1.5)
    bad = SCENE.replace("beta = 0.5", "beta = 1.5")
    with pytest.raises(InputError) as parsed:
        parse_scene(tomllib.loads(bad), "case.toml")
    assert parsed.value.field == "parameters.beta" and lib.value.field == "beta"
    assert parsed.value.problem == lib.value.problem and parsed.value.fix == lib.value.fix
