# SPDX-License-Identifier: MIT
"""Reliability of the numerics (issue 7, items 1, 2 and 4): the relative Newton criterion and
its messages, and the refusal of scenes that cannot finish, before any allocation.

Every case is the shipped L-pipe scene changed in one key. Each test runs under a deadline
(SIGALRM, in-process) or a subprocess timeout.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import analyses, budget, cli, dynamics, eigen, scene_types, scenes, statics
from ancfpipe.errors import ComputationError
from ancfpipe.scene import load_scene

L_PIPE = Path(scenes.path("l_pipe")).read_text()
DEADLINE = 300  # s per test: a hang fails the test instead of the suite


@pytest.fixture(autouse=True)
def deadline():
    def expire(signum, frame):
        raise TimeoutError(f"test exceeded its {DEADLINE} s deadline")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(DEADLINE)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def variant(tmp_path: Path, *changes: tuple[str, str], name: str = "case.toml") -> Path:
    """The shipped L-pipe scene with text replacements (each must apply)."""
    text = L_PIPE
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def per_segment(n: int) -> tuple[str, str]:
    return ("elements = 4 }", f"elements = {n} }}")


def mesh(tmp_path: Path, n: int) -> Path:
    """The L-pipe with n elements per segment."""
    return variant(tmp_path, per_segment(n), name=f"l_pipe_{3 * n}.toml")


def tight_bend(tmp_path: Path) -> Path:
    """The L-pipe with a bend of radius 0.02 (straight arms lengthened to keep length 1)."""
    arm = (1.0 - 0.02 * math.pi / 2) / 2
    text = (L_PIPE.replace("length = 0.3333333333333333", f"length = {arm!r}")
            .replace("radius = 0.21220659078919377", "radius = 0.02"))
    text = "\n".join(line for line in text.splitlines() if not line.startswith("end = ["))
    path = tmp_path / "bend.toml"
    path.write_text(text + "\n")
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ancfpipe", *args], capture_output=True,
                          text=True, timeout=120)


# --------------------------------------------------------------------------- item 2: Newton


@pytest.mark.parametrize("case", ["96 elements", "Pi0 = 1e8", "bend radius 0.02"])
def test_undeformed_state_converges_where_an_absolute_tolerance_failed(tmp_path, case):
    """u = 0, the undeformed state, with the default newton_tol: the reference is found to
    round-off (no load: q = q0 to 1e-12) and the relative residual is far below 1e-10. The
    absolute residual is what the old absolute criterion (1e-10) compared: at Pi0 = 1e8 it is
    about 1e-7, so that criterion could never be met there."""
    path = {"96 elements": lambda: mesh(tmp_path, 32),
            "Pi0 = 1e8": lambda: variant(tmp_path, ("Pi0 = 1e4\n", "Pi0 = 1e8\n")),
            "bend radius 0.02": lambda: tight_bend(tmp_path)}[case]()
    scene = load_scene(path)
    model = scene.model()
    path = statics.continuation(model, [0.0], tol=scene.numerics.newton_tol)
    assert scene.numerics.newton_tol == 1e-10
    np.testing.assert_allclose(path.q[0], model.q0, rtol=0, atol=1e-12)
    assert path.relative[0] < 1e-14  # round-off is about 1e-16 of the force scale
    if case == "Pi0 = 1e8":
        assert path.residual[0] > 1e-9


def test_undeformed_stiff_pipe_is_not_accepted_as_converged_at_small_flow(tmp_path):
    """Pi0 = 1e8, u = 0.25: the straight start has a relative residual below 1e-10 but is not
    the equilibrium (the tip moves by about 2e-3); the step test rejects it and Newton finds
    the deflected state, whose residual is then at round-off."""
    scene = load_scene(variant(tmp_path, ("Pi0 = 1e4\n", "Pi0 = 1e8\n")))
    model = scene.model()
    model = model.at(u=0.25)
    K, s = statics.tangent_and_scale(model, model.q0[model.free])
    start = np.abs(model.static_residual(model.q0[model.free])).max() / s
    assert start < 1e-10  # the residual test alone would stop here
    path = statics.continuation(model, [0.25])
    moved = np.abs(model.tip(path.q[0]) - model.tip(model.q0)).max()
    assert 1e-3 < moved < 1e-2
    assert path.relative[0] < 1e-13


def test_12_element_results_unchanged():
    """The paper's mesh with the default settings: u_cr = 7.2919 (README, 1e-4 is the scan's
    tol; scanned from 6.5 as in test_runtime's mesh study) and every equilibrium of the static
    path at round-off in absolute terms too."""
    scene = load_scene(scenes.path("l_pipe"))
    model = scene.model()
    a = scene.analyses["stability"]
    st = eigen.stability(model, 8.0, 6.5, a.u_step, a.tol, newton_tol=scene.numerics.newton_tol)
    assert st.kind == "flutter" and st.mode == 2
    assert st.u_cr == pytest.approx(7.2919, abs=1e-4)
    assert st.newton_residual <= 1e-10 and st.newton_relative <= 1e-15


@pytest.mark.slow  # 3 s on a quiet machine, 24 s at load 3
def test_96_element_ucr_within_2e3_of_48_elements(tmp_path):
    """32 + 32 + 32 elements with the default newton_tol: stable 2e-3 below the 48-element
    u_cr and unstable 2e-3 above it, so |u_cr(96) - u_cr(48)| < 2e-3 (measured: 7.27805 and
    7.27786)."""
    s48 = load_scene(mesh(tmp_path, 16))
    m48 = s48.model()
    u48 = eigen.stability(m48, 7.5, u_min=7.25, u_step=0.25, tol=2e-4,
                          newton_tol=s48.numerics.newton_tol).u_cr
    assert u48 == pytest.approx(7.2781, abs=1e-3)  # within tol = 2e-4 of the bisection
    s96 = load_scene(mesh(tmp_path, 32))
    m96 = s96.model()
    below, above = u48 - 2e-3, u48 + 2e-3
    path = statics.continuation(m96, [below, above], tol=s96.numerics.newton_tol)
    growth = []
    for u, q in zip(path.u, path.q):
        m96 = m96.at(u=float(u))
        growth.append(eigen.spectrum(m96, q[m96.free]).growth)
    assert growth[0] < -1e-4 and growth[1] > 1e-4  # well clear of round-off (1e-7)
    assert np.all(path.relative < 1e-12)


def test_summaries_report_the_achieved_residual(tmp_path):
    """static and stability summaries: newton_residual (absolute), its relative value and the
    tolerance; the relative value meets the tolerance, and the absolute one is the residual
    of the reported equilibria recomputed independently."""
    scene = load_scene(variant(tmp_path, ("u_max = 12.0", "u_max = 8.0\nu_step = 0.5")))
    model = scene.model()
    summary, arrays, _ = analyses.static.run(scene, model, scene.analyses["static"], tmp_path)
    assert summary["newton_tol"] == 1e-10
    assert 0 < summary["newton_residual_relative"] <= 1e-10
    recomputed = []
    for u, q in zip(arrays["u"], arrays["q"]):
        model = model.at(u=float(u))
        recomputed.append(np.abs(model.static_residual(q[model.free])).max())
    assert summary["newton_residual"] == pytest.approx(max(recomputed), rel=1e-12)
    st, _, _ = analyses.stability.run(scene, model, scene.analyses["stability"], tmp_path)
    assert 0 < st["newton_residual_relative"] <= 1e-10 and st["newton_residual"] > 0
    assert st["u_cr"] == pytest.approx(7.2919, abs=1e-4)


def test_tolerance_below_roundoff_names_a_value_that_works(tmp_path):
    """newton_tol = 1e-30 cannot be met: the failure says the tolerance is below round-off
    (not "a smaller u_step") and names a tolerance; that tolerance then works."""
    path = variant(tmp_path, ("[analysis.static]", "[numerics]\nnewton_tol = 1e-30\n\n"
                                                   "[analysis.static]"))
    proc = run_cli("run", os.fspath(path), "-o", os.fspath(tmp_path / "out"),
                   "--analyses", "static")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    line = proc.stderr.strip().splitlines()[-1]
    assert "below what this problem can reach" in line and "u_step" not in line
    reachable = float(re.search(r"numerics\.newton_tol >= ([0-9.e+-]+)$", line).group(1))
    assert 1e-16 <= reachable <= 1e-12
    fixed = variant(tmp_path, ("[analysis.static]", f"[numerics]\nnewton_tol = {reachable!r}\n"
                                                    "\n[analysis.static]"), name="fixed.toml")
    ok = run_cli("run", os.fspath(fixed), "-o", os.fspath(tmp_path / "ok"), "--analyses",
                 "static", "--json")
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["analyses"]["static"]["newton_residual_relative"] <= reachable


@pytest.mark.parametrize("points", [1, 2])
def test_singular_tangent_is_one_computation_error_without_warnings(tmp_path, points):
    """gauss_points = 1 or 2 under-integrate the element: the failure (a singular tangent or
    mass at 1 point, a Newton failure near u = 5.4 at 2) is one ComputationError that names
    numerics.gauss_points as the fix, with no LinAlgWarning at all (there were hundreds)."""
    # Scenes refuse gauss_points < 4 (test_reliability_input.py); the library still lets a
    # study build such a model, and must then fail cleanly.
    scene = load_scene(variant(tmp_path, ("[analysis.static]", "[analysis.static]")))
    scene = dataclasses.replace(
        scene, numerics=dataclasses.replace(scene.numerics, gauss_points=points))
    model = scene.model()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning fails the test
        with pytest.raises(ComputationError) as err:
            a = scene.analyses["stability"]
            eigen.stability(model, a.u_max, u_step=a.u_step)
    text = str(err.value)
    if points == 1:
        assert "singular" in text or "not positive definite" in text
    assert "use gauss_points = 5" in text and "u_step" not in text  # neutral in the library
    assert "use numerics.gauss_points = 5" in str(err.value.naming(analyses.keys.SCENE_KEYS))


def test_step_collapse_names_the_fold_not_u_step():
    """A Newton failure that halving the step cannot cure (here: forced beyond u = 2) is
    reported with the u it could not pass and no advice to shrink u_step."""
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.supports import Support

    model = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
                  flow=True)
    original = statics.solve
    try:
        statics.solve = lambda m, q, tol=1e-10, max_iter=25: (
            statics.NewtonResult(q, [1.0], 1.0, False, "iterations", "forced")
            if m.params.u > 2.0 else original(m, q, tol, max_iter))
        with pytest.raises(ComputationError) as err:
            statics.continuation(model, [3.0])
    finally:
        statics.solve = original
    text = str(err.value)
    assert "halved" in text and "near u = 2" in text and "u_step" not in text


# --------------------------------------------------------------------------- items 1, 4: size


@pytest.mark.parametrize("change, key", [
    (per_segment(1000), "geometry.segments[0].elements"),
    (("t_end = 60.0", "t_end = 1e9"), "analysis.response.t_end"),
    (("u_max = 12.0", "u_max = 12.0\nu_step = 1e-9"), "analysis.stability.u_step"),
])
def test_what_cannot_finish_is_refused_before_any_output(tmp_path, change, key):
    """Exit 2, one line naming the key with the estimate and a fix, no traceback, no output
    folder; these ran past 5 minutes (3000 elements) or ended in numpy's _ArrayMemoryError
    (36 TiB, 89 GiB)."""
    path = variant(tmp_path, change)
    out = tmp_path / "out"
    proc = run_cli("run", os.fspath(path), "-o", os.fspath(out))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert f": {key}: " in lines[0] and "of memory" in lines[0]
    assert "refused, also with --allow-large" in lines[0]
    assert not out.exists()


def test_the_suggested_value_fits(tmp_path):
    """The fix of a refusal is a value that passes: t_end = 1e9 -> the t_end named."""
    scene = load_scene(variant(tmp_path, ("t_end = 60.0", "t_end = 1e9")))
    with pytest.raises(Exception) as err:
        budget.check(scene)
    value = float(re.search(r"t_end from 1e\+09 to ([0-9.e+]+)", str(err.value)).group(1))
    fixed = load_scene(variant(tmp_path, ("t_end = 60.0", f"t_end = {value!r}"),
                               name="fixed.toml"))
    b = budget.check(fixed)
    assert b.seconds <= budget.TIME_LIMIT and b.memory <= budget.memory_limit()
    assert value > 1e3  # not a degenerate suggestion


def test_long_but_possible_needs_allow_large(tmp_path):
    """A sweep of 20 000 omega values (hours): refused without --allow-large, naming
    analysis.bifurcation.step; accepted with it (checked, not run)."""
    text = Path(scenes.path("fig8a_u5_d0001")).read_text()
    step = re.search(r"^step = (.*)$", text, re.M).group(0)
    path = tmp_path / "sweep.toml"
    path.write_text(text.replace(step, "step = 0.005"))
    proc = run_cli("run", os.fspath(path), "-o", os.fspath(tmp_path / "out"))
    assert proc.returncode == 2
    line = proc.stderr.strip()
    assert ": analysis.bifurcation.step: the run would take about" in line
    assert "--allow-large" in line and "\n" not in line
    scene = load_scene(path)
    assert budget.check(scene, allow_large=True).seconds > budget.TIME_LIMIT


def test_run_prints_the_estimate_when_long(tmp_path, monkeypatch, capsys):
    """`ancfpipe run` reports the estimate as a progress line above PROGRESS_AFTER (lowered
    here so that a quick run shows it), before the analyses start."""
    monkeypatch.setattr(budget, "PROGRESS_AFTER", 0.0)
    code = cli.main(["run", os.fspath(scenes.path("l_pipe")), "-o", os.fspath(tmp_path),
                     "--analyses", "static"])
    err = capsys.readouterr().err.splitlines()
    assert code == 0
    first = next(i for i, line in enumerate(err) if "estimated" in line)
    assert "12 elements (52 coordinates): static" in err[first]
    assert first < next(i for i, line in enumerate(err) if "static: start" in line)


def test_gallery_checks_every_scene_and_allow_large_lets_it_run(tmp_path, monkeypatch, capsys):
    """With the time limit lowered below a scene's estimate, the gallery refuses the scene
    before computing (exit 1, no summary written); --allow-large runs it."""
    monkeypatch.setattr(budget, "TIME_LIMIT", 0.5)
    args = ["gallery", "--only", "fig2_modes", "-o", os.fspath(tmp_path), "-q"]
    assert cli.main(args) == 1
    assert not (tmp_path / "fig2_modes" / "summary.json").exists()
    assert cli.main(args + ["--allow-large"]) == 0
    assert (tmp_path / "fig2_modes" / "summary.json").is_file()


def test_memory_error_becomes_a_computation_error(tmp_path, monkeypatch, capsys):
    """A MemoryError while building the model is exit 1 with the cause, not a traceback."""
    def no_memory(*args, **kwargs):
        raise MemoryError("Unable to allocate 1.07 GiB for an array with shape (12004, 12004)")

    monkeypatch.setattr(scene_types, "Model", no_memory)
    path = variant(tmp_path)
    code = cli.main(["run", os.fspath(path), "-o", os.fspath(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert code == 1
    assert "building the model ran out of memory (Unable to allocate 1.07 GiB" in err


def test_record_buffers_are_checked_before_allocation():
    """dynamics.simulate called directly (no budget check) with t_end = 1e9: refused before
    the record buffers (tens of TiB) are allocated."""
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.supports import Support

    model = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4))
    y0 = np.zeros(2 * model.n_free)
    y0[:model.n_free] = model.q0[model.free]
    with pytest.raises(ComputationError, match=r"recording .* needs .* TiB of memory"):
        dynamics.simulate(model, y0, 1e9)
