# SPDX-License-Identifier: MIT
"""Scene input and geometry through the command line (issue 7): each case is the shipped
paper L-pipe (runtime/scenes/l_pipe.toml) changed in one key, run in a subprocess under a
timeout, and must be refused with exit 2 and one line naming the key, before any output."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from ancfpipe import scenes

L_PIPE = scenes.path("l_pipe").read_text(encoding="utf-8")
SEGMENTS = re.search(r"^segments = \[\n.*?^\]\n", L_PIPE, re.M | re.S).group(0)
END = re.search(r"^end = \[.*\]\n", L_PIPE, re.M).group(0)


def variant(old: str, new: str) -> str:
    """The shipped L-pipe with ``old`` (which must occur in it) replaced by ``new``."""
    assert old in L_PIPE, old
    return L_PIPE.replace(old, new, 1)


def refused(tmp_path: Path, text: str, timeout: float = 120.0) -> str:
    """Run the scene; assert exit 2, one line, no traceback and only the JSON error object on
    stdout; return the line."""
    scene = tmp_path / "case.toml"
    scene.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "ancfpipe", "run", os.fspath(scene), "-o",
                           os.fspath(out), "--json"], capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert json.loads(proc.stdout)["error"]["kind"] == "input" and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"{scene}: " in lines[0], lines[0]
    assert not out.exists() or not any(out.iterdir())  # refused before any computation
    return lines[0]


def test_crossing_with_100000_elements_per_segment_is_refused_at_once(tmp_path):
    # The element-by-element check of the old geometry.py never returned here.
    loop = ('segments = [\n'
            '  { kind = "straight", length = 0.4, elements = 100000 },\n'
            '  { kind = "arc", radius = 0.05, angle = 270.0, elements = 100000 },\n'
            '  { kind = "straight", length = 0.364, elements = 100000 },\n'
            ']\n')
    line = refused(tmp_path, variant(SEGMENTS + END, loop), timeout=60.0)
    assert ("geometry.segments: the pipe crosses itself: segments[0] (straight) and "
            "segments[2] (straight) meet near (0, -0.35)") in line, line


def _one_arc(angle: float) -> str:
    """A segments line: one arc of ``angle`` degrees and unit length (12 elements)."""
    radius = 180.0 / (math.pi * angle)
    arc = f'kind = "arc", radius = {radius!r}, angle = {angle!r}, elements = 12'
    return f"segments = [{{ {arc} }}]\n"


@pytest.mark.parametrize("angle, gap", [(359.999999, "2.78e-09"), (359.9, "0.000278")])
def test_closed_and_nearly_closed_rings_are_refused_as_touching(tmp_path, angle, gap):
    line = refused(tmp_path, variant(SEGMENTS + END, _one_arc(angle)))
    assert (f"geometry.segments: the pipe touches itself: segments[0] (arc) and segments[0] "
            f"(arc) come within {gap} of each other") in line, line
    assert "open that gap to at least 0.001" in line, line


def test_unusable_heading_is_refused_as_a_heading(tmp_path):
    # Was "the pipe crosses itself" (or a wrong end point): 1e308 + 90 degrees is 1e308.
    line = refused(tmp_path, variant("heading = -90.0 ", "heading = 1e308 "))
    assert "geometry.heading: must be in [-360, 360], got 1e+308; give the direction of the " \
           "start tangent in degrees" in line, line


def test_key_given_twice_is_named(tmp_path):
    # Was "Cannot overwrite a value (at line 22, column 11)".
    line = refused(tmp_path, variant("beta = 0.5\n", "beta = 0.5\nbeta = 0.4\n"))
    assert line.endswith("parameters.beta: is given twice (lines 21 and 22); remove one of "
                         "the two"), line


def test_pair_of_three_numbers_says_how_many(tmp_path):
    line = refused(tmp_path, variant("start = [0.0, 0.0]", "start = [0, 0, 0]"))
    assert line.endswith("geometry.start: expected an array of two numbers, got an array of 3 "
                         "values; write e.g. [0.0, 0.0]"), line


def test_omega_sweep_ends_at_stop_even_when_step_overshoots_it(tmp_path):
    # start = 1, stop = 2, step = 5 used to sweep omega = 1 only. Short run (HHT, one sample
    # per value after a transient of 0.5) on the shipped mesh.
    sweep = ('[excitation]\nd0 = 0.001\nomega = 1.0\n\n'
             '[analysis.bifurcation]\nparameter = "omega"\nstart = 1.0\nstop = 2.0\nstep = 5.0\n'
             't_transient = 0.5\nsamples = 1\n\n'
             '[numerics]\nintegrator = "hht"\n\n[analysis.static]')
    scene = tmp_path / "sweep.toml"
    scene.write_text(variant("[analysis.static]", sweep), encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "ancfpipe", "run", os.fspath(scene), "-o",
                           os.fspath(tmp_path / "out"), "--json", "--analyses", "bifurcation"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout)["analyses"]["bifurcation"]
    assert result["values"] == [1.0, 2.0]
    assert [len(s) for s in result["samples"]] == [1, 1]


def test_too_few_gauss_points_are_refused_with_the_reason(tmp_path):
    # Were accepted, then a singular tangent (rcond 1e-23) and a Newton failure.
    line = refused(tmp_path, L_PIPE + "\n[numerics]\ngauss_points = 2\n")
    assert ("numerics.gauss_points: must be in 4..20, got 2: fewer points do not integrate the "
            "element's mass matrix exactly") in line, line


def test_one_element_cantilever_warns_about_the_mesh(tmp_path):
    # One straight element reported the straight cantilever stable to u = 15 (12 elements give
    # u_cr = 9.32) without a word about the mesh: the run goes on, and says so.
    scene = tmp_path / "one.toml"
    scene.write_text(
        '[geometry]\nheading = -90.0\nsegments = [{ kind = "straight", length = 1.0, '
        'elements = 1 }]\n\n[parameters]\nbeta = 0.5\nPi0 = 1e4\n\n'
        '[analysis.stability]\nu_max = 15.0\nu_step = 1.0\n', encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "ancfpipe", "run", os.fspath(scene), "-o",
                           os.fspath(tmp_path / "out"), "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads(proc.stdout)
    assert summary["analyses"]["stability"]["u_cr"] is None  # the wrong answer, and so:
    assert len(summary["warnings"]) == 1
    assert "geometry.segments" in summary["warnings"][0]
    assert "warning: " + summary["warnings"][0] in proc.stderr
