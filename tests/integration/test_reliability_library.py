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
    assert code == 1 and "Newton did not converge" in err  # the modes at u = 1340
    assert len(warned) == 1 and "physical.E = 210 Pa" in warned[0]
    assert "physical.U = 10 m/s" in warned[0] and f"warning: {warned[0]}" in err
    code, _, warned = run_cli(E=2.1e11, d_outer=100.0, d_inner=90.0)
    assert code == 0
    assert any("physical.d_outer = 100 m" in w and "Pi0 = " in w for w in warned)
