# SPDX-License-Identifier: MIT
"""The installed command line: JSON output, exit codes, one-line errors, atomic files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cases import COARSE_L_GEOMETRY

SCRIPT = Path(sys.executable).with_name("ancfpipe")

# A coarse L-pipe (2 + 2 + 2 elements) keeps every run to about a second.
SCENE = """
title = "CLI test pipe"
description = "coarse paper L-pipe"

""" + COARSE_L_GEOMETRY + """
[supports]
start = "clamped"
end = "free"

[parameters]
beta = 0.5
Pi0 = 1e4
u = 2.0

[analysis.static]
u = [1.0, 2.0]

[analysis.modes]
count = 3

[analysis.response]
t_end = 0.5
record_from = 0.1
perturb_tip = [0.0, 0.001]
"""

BIFURCATION = """
[analysis.bifurcation]
parameter = "u"
start = 1.0
stop = 3.0
step = 1.0
t_transient = 0.2
t_record = 0.3
"""


def run(*args: str, cwd: Path | None = None, script: bool = False):
    command = [os.fspath(SCRIPT)] if script else [sys.executable, "-m", "ancfpipe"]
    return subprocess.run(command + list(args), capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def write_scene(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def leftovers(folder: Path) -> list[str]:
    """Temporary files of atomic writes left anywhere below ``folder``."""
    return [os.fspath(p) for p in folder.rglob("*") if p.name.endswith(".tmp")]


# --------------------------------------------------------------------------- success


def test_run_json_is_one_object_with_the_documented_keys(tmp_path):
    scene = write_scene(tmp_path, SCENE + BIFURCATION)
    out = tmp_path / "out"
    proc = run("run", os.fspath(scene), "-o", os.fspath(out), "--json")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)  # the whole of stdout is one JSON document
    assert proc.stdout.count("\n") == 1 and proc.stdout.endswith("}\n")
    assert {"title", "description", "scene", "analyses", "files", "wall_time"} <= set(summary)
    assert summary["title"] == "CLI test pipe"
    analyses = summary["analyses"]
    assert list(analyses) == ["static", "modes", "response", "bifurcation"]  # file order
    assert set(analyses["static"]) >= {"u", "tip_displacement"}
    assert len(analyses["static"]["tip_displacement"]) == 2
    assert len(analyses["modes"]["omega"]) == 3 and "hz" not in analyses["modes"]
    assert set(analyses["response"]) >= {"window", "tip_min", "tip_max", "dominant_omega"}
    bif = analyses["bifurcation"]
    assert bif["parameter"] == "u" and bif["values"] == [1.0, 2.0, 3.0]
    assert len(bif["samples"]) == 3
    # the summary file holds the same object; every listed file exists
    assert json.loads((out / "summary.json").read_text()) == summary
    for name in summary["files"]:
        assert (out / name).is_file(), name
    for name in ("static", "modes", "response", "bifurcation"):
        assert f"{name}.npz" in summary["files"]
    assert any(f.endswith(".png") for f in summary["files"])
    assert "summary.json" in proc.stderr  # the files written are listed on stderr
    assert leftovers(out) == []


def test_script_runs_and_replaces_files_atomically(tmp_path):
    scene = write_scene(tmp_path, SCENE)
    out = tmp_path / "out"
    first = run("run", os.fspath(scene), "-o", os.fspath(out), "--analyses", "static",
                script=True)
    assert first.returncode == 0, first.stderr
    assert first.stdout == ""  # without --json nothing goes to stdout
    old = out / "old-summary.json"
    os.link(out / "summary.json", old)  # a second name for the first run's inode
    before = old.read_text()
    second = run("run", os.fspath(scene), "-o", os.fspath(out), "--analyses", "static,modes",
                 script=True)
    assert second.returncode == 0, second.stderr
    # written through a new file and os.replace: the old inode kept its old content
    assert old.read_text() == before
    assert (out / "summary.json").stat().st_ino != old.stat().st_ino
    assert "modes" in json.loads((out / "summary.json").read_text())["analyses"]
    assert leftovers(out) == []


def test_default_output_folder_and_version(tmp_path):
    scene = write_scene(tmp_path, SCENE, "my_case.toml")
    proc = run("run", "my_case.toml", "--analyses", "static", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "my_case" / "summary.json").is_file()
    version = run("--version", script=True)
    assert version.returncode == 0 and version.stdout.startswith("ancfpipe ")
    assert scene.is_file()


def test_scenes_lists_the_shipped_scenes():
    proc = run("scenes")
    assert proc.returncode == 0, proc.stderr
    names = [line.split()[0] for line in proc.stdout.splitlines()]
    assert "l_pipe" in names and "table1_empty_l_pipe" in names


def test_gallery_writes_an_index(tmp_path):
    proc = run("gallery", "-o", os.fspath(tmp_path / "g"), "--reduced",
               "--only", "fig4_statics_u1_u3,table1_empty_l_pipe", "-q")
    assert proc.returncode == 0, proc.stderr
    index = (tmp_path / "g" / "index.md").read_text()
    assert "fig4_statics_u1_u3/static.png" in index
    assert "table1_empty_l_pipe/modes.png" in index
    assert " s wall time" in index
    assert leftovers(tmp_path / "g") == []


# --------------------------------------------------------------------------- bad input


def _replace(old: str, new: str, text: str = SCENE) -> str:
    assert old in text
    return text.replace(old, new, 1)


SEG0 = '{ kind = "straight", length = 0.3333333333333333, elements = 2 },'
ARC = '{ kind = "arc", radius = 0.21220659078919377, angle = 90.0, elements = 2 },'

BAD = {
    "unknown key": (_replace(SEG0, SEG0.replace("length", "lenght")),
                    "geometry.segments[0]", "lenght"),
    "wrong type": (_replace("beta = 0.5", 'beta = "0.5"'), "parameters.beta", "number"),
    "empty segments": (_replace(
        SCENE[SCENE.index("segments = ["):SCENE.index("[supports]")], "segments = []\n\n"),
        "geometry.segments", "empty"),
    "negative length": (_replace(SEG0, SEG0.replace("0.3333333333333333", "-0.3333333333333333")),
                        "geometry.segments[0].length", "-0.333"),
    "zero radius": (_replace(ARC, ARC.replace("0.21220659078919377", "0.0")),
                    "geometry.segments[1].radius", "0.0"),
    "beta = 1": (_replace("beta = 0.5", "beta = 1.0"), "parameters.beta", "[0, 1)"),
    "missing node": (_replace('end = "free"\n',
                              'end = "free"\nintermediate = [{ node = 99, type = "pinned" }]\n'),
                     "supports.intermediate[0].node", "99"),
    "unknown support": (_replace('end = "free"', 'end = "glued"'), "supports.end", "glued"),
    "stop < start": (SCENE + BIFURCATION.replace("stop = 3.0", "stop = 0.5"),
                     "analysis.bifurcation.stop", "start"),
    "TOML syntax": (_replace("Pi0 = 1e4", "Pi0 = = 1e4"), "TOML syntax", "line"),
    "record_from > t_end": (_replace("record_from = 0.1", "record_from = 0.9"),
                            "analysis.response.record_from", "t_end"),
    "dt above the RK4 limit": (_replace("t_end = 0.5", "t_end = 0.5\ndt = 0.01"),
                               "analysis.response.dt", "RK4 stability limit"),
    "negative u_min": (SCENE + "\n[analysis.stability]\nu_min = -1.0\nu_max = 2.0\n",
                       "analysis.stability.u_min", ">= 0"),
    "omega sweep without excitation": (SCENE + BIFURCATION.replace('"u"', '"omega"'),
                                       "analysis.bifurcation.parameter", "excitation"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene_exits_2_with_one_line_naming_the_key(tmp_path, case):
    text, key, detail = BAD[case]
    scene = write_scene(tmp_path, text)
    out = tmp_path / "out"
    proc = run("run", os.fspath(scene), "-o", os.fspath(out), "--json")
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    error = json.loads(proc.stdout)["error"]  # --json: one object saying what failed
    assert error["kind"] == "input" and error["exit"] == 2 and key in error["key"]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert key in lines[0] and detail in lines[0], lines[0]
    assert os.fspath(scene) in lines[0]  # names the file
    assert not (out / "summary.json").exists()  # refused before any computation


def test_bad_options_exit_2(tmp_path):
    scene = write_scene(tmp_path, SCENE)
    absent = run("run", os.fspath(scene), "-o", os.fspath(tmp_path), "--analyses", "stability")
    assert absent.returncode == 2 and "--analyses" in absent.stderr
    assert len(absent.stderr.strip().splitlines()) == 1
    missing = run("run", os.fspath(tmp_path / "nope.toml"))
    assert missing.returncode == 2 and "nope.toml: file: cannot read it" in missing.stderr
    unknown = run("gallery", "--only", "no_such_scene")
    assert unknown.returncode == 2 and "no_such_scene" in unknown.stderr


# --------------------------------------------------------------------------- failure


def test_computation_failure_exits_1_and_keeps_a_summary(tmp_path):
    """A Newton tolerance below roundoff cannot be met: ComputationError, exit 1."""
    text = SCENE + "\n[numerics]\nnewton_tol = 1e-30\n"
    scene = write_scene(tmp_path, text)
    out = tmp_path / "out"
    proc = run("run", os.fspath(scene), "-o", os.fspath(out), "--json")
    assert proc.returncode == 1, proc.stderr
    assert json.loads(proc.stdout)["error"]["kind"] == "computation"
    lines = proc.stderr.strip().splitlines()
    assert "Traceback" not in proc.stderr
    assert lines[-1].startswith("ancfpipe: computation failed:")
    assert "Newton did not converge" in lines[-1]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"].startswith("static: Newton did not converge")
    assert summary["analyses"] == {}
    assert leftovers(out) == []
