# SPDX-License-Identifier: MIT
"""The output folder of ``ancfpipe run``: checked before computing, results that appear
together or not at all, and one writer at a time (issue 7, items 5, 6 and 9).

Every command runs under a subprocess timeout; every wait on a subprocess has a deadline.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import atomic
from cases import COARSE_L_GEOMETRY

TIMEOUT = 300  # s, for any one command (each takes a few seconds)

# A coarse L-pipe (2 + 2 + 2 elements): statics in a fraction of a second; the stability scan
# with u_step = 0.002 runs for seconds in Python, so SIGINT stops it at once.
PIPE = """
title = "output folder test"

""" + COARSE_L_GEOMETRY + """
[parameters]
beta = 0.5
Pi0 = 1e4
u = 2.0
"""
STATIC = "\n[analysis.static]\nu = [1.0, 2.0]\n"
MODES = "\n[analysis.modes]\ncount = 2\n"
LONG_STABILITY = "\n[analysis.stability]\nu_max = 12.0\nu_step = 0.002\n"
# A forced omega sweep, about a second per value, three values per worker (one chunk each,
# as in test_sweep_resume.py): a SIGINT after the first point leaves some undone.
VALUES = 3 * max(2, os.cpu_count() or 1)
SWEEP = """
[excitation]
d0 = 0.01
omega = 20.0

[analysis.bifurcation]
parameter = "omega"
start = 20.0
stop = STOP
step = 1.0
t_transient = 60.0
samples = 8
""".replace("STOP", str(20.0 + VALUES - 1))


def command(scene: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "ancfpipe", "run", os.fspath(scene), "-o", os.fspath(out),
            *extra]


def run(scene: Path, out: Path, *extra: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(command(scene, out, *extra), capture_output=True, text=True,
                          timeout=TIMEOUT, **kwargs)


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def listing(folder: Path) -> dict[str, tuple[int, int, int]]:
    """Every entry of the folder, hidden ones too: name -> (inode, size, mtime in ns)."""
    found = {}
    for entry in os.scandir(folder):
        st = entry.stat(follow_symlinks=False)
        found[entry.name] = (st.st_ino, st.st_size, st.st_mtime_ns)
    return found


def visible(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir() if not p.name.startswith(".")}


def summary_files(folder: Path) -> set[str]:
    return set(json.loads((folder / "summary.json").read_text())["files"])


def points(out: Path) -> dict[str, tuple[int, int]]:
    """Checkpointed sweep points: name -> (inode, mtime in ns)."""
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in out.glob(".sweep-bifurcation/*/point_*.npz")}


def until(condition, proc: subprocess.Popen, seconds: float = 120.0) -> None:
    """Wait until ``condition()`` holds while ``proc`` runs; fail after ``seconds``."""
    deadline = time.monotonic() + seconds
    while not condition():
        assert proc.poll() is None, "the run ended before the point of the test"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def interrupt_when(scene: Path, out: Path, marker: str, *extra: str):
    """Run, send SIGINT once a stderr line contains ``marker``; (code, stdout, stderr)."""
    proc = subprocess.Popen(command(scene, out, *extra), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines = []
    try:
        deadline = time.monotonic() + TIMEOUT
        for line in proc.stderr:  # progress lines arrive one by one
            lines.append(line)
            assert time.monotonic() < deadline, "timed out"
            if marker in line:
                proc.send_signal(signal.SIGINT)
                break
        out_text, rest = proc.communicate(timeout=TIMEOUT)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, out_text, "".join(lines) + rest


def last_line(stderr: str) -> str:
    return stderr.strip().splitlines()[-1]


# --------------------------------------------------------------------------- 1. checked first


def test_output_path_that_is_a_file_is_refused_before_computing(tmp_path):
    scene = write(tmp_path, PIPE + STATIC)
    target = tmp_path / "a_file"
    target.write_text("keep me\n")
    proc = run(scene, target, "--json")
    assert proc.returncode == 2, proc.stderr
    assert json.loads(proc.stdout)["error"]["exit"] == 2  # --json: the error object only
    lines = proc.stderr.strip().splitlines()
    assert lines[-1] == (f"ancfpipe: input error: -o {target}: is a file, not a folder; give -o "
                         "a folder (a new or an existing one), or move the file away")
    assert not any("static: start" in line for line in lines)  # before any computation
    assert target.read_text() == "keep me\n"
    below = run(scene, target / "sub", "-q")  # a parent that is a file
    assert below.returncode == 2
    assert f"-o {target / 'sub'}: cannot create this folder: a part of its path is a file" \
        in below.stderr
    gallery = subprocess.run([sys.executable, "-m", "ancfpipe", "gallery", "-o",
                              os.fspath(target), "--only", "l_pipe"],
                             capture_output=True, text=True, timeout=TIMEOUT)
    assert gallery.returncode == 2 and "is a file, not a folder" in gallery.stderr
    assert "gallery: l_pipe" not in gallery.stderr  # refused before the first scene


def _without_write_permission(folder: Path) -> list[str]:
    """A command prefix under which ``folder`` (mode 0555) cannot be written, or skip.

    As root chmod alone has no effect (CAP_DAC_OVERRIDE); setpriv drops that capability."""
    folder.chmod(0o555)
    if not os.access(folder, os.W_OK):
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root without setpriv: a read-only folder stays writable")
    prefix = [setpriv, "--bounding-set=-dac_override"]
    probe = subprocess.run(prefix + ["touch", os.fspath(folder / "probe")], capture_output=True,
                           timeout=60)
    if probe.returncode == 0:
        pytest.skip("cannot make a folder read-only here")
    return prefix


def test_read_only_output_folder_is_refused_before_computing(tmp_path):
    scene = write(tmp_path, PIPE + STATIC + LONG_STABILITY)
    out = tmp_path / "read_only"
    out.mkdir()
    prefix = _without_write_permission(out)
    try:
        proc = subprocess.run(prefix + command(scene, out, "--json"), capture_output=True,
                              text=True, timeout=TIMEOUT)
    finally:
        out.chmod(0o755)
    assert proc.returncode == 2, proc.stderr
    assert json.loads(proc.stdout)["error"]["exit"] == 2  # --json: the error object only
    lines = proc.stderr.strip().splitlines()
    assert lines[-1] == (f"ancfpipe: input error: -o {out}: cannot write into this folder "
                         "(Permission denied); give -o a folder you can write (or make this one "
                         f"writable, chmod u+w {out})")
    assert ".tmp" not in proc.stderr  # names the folder, not a temporary file
    assert not any("static: start" in line for line in lines)  # before any computation
    assert listing(out) == {}


# --------------------------------------------------------------------------- 2. all or nothing


def test_interrupted_first_run_leaves_nothing(tmp_path):
    scene = write(tmp_path, PIPE + STATIC + LONG_STABILITY)
    out = tmp_path / "out"
    code, stdout, stderr = interrupt_when(scene, out, "stability: start", "--json")
    assert code == 130, stderr
    assert json.loads(stdout)["error"]["kind"] == "interrupted"  # --json: no summary
    assert "Traceback" not in stderr
    assert last_line(stderr) == f"ancfpipe: interrupted; nothing was written to {out}"
    # static.npz and static.png were finished, but only in the staging folder, now gone
    assert listing(out) == {}


def test_interrupted_rerun_of_an_edited_scene_keeps_the_earlier_run(tmp_path):
    first = write(tmp_path, PIPE + STATIC + MODES, "first.toml")
    out = tmp_path / "out"
    done = run(first, out, "-q")
    assert done.returncode == 0, done.stderr
    before = listing(out)
    assert set(before) == summary_files(out) == {
        "static.npz", "static.png", "modes.npz", "modes.png", "summary.json"}
    edited = write(tmp_path, PIPE + STATIC.replace("[1.0, 2.0]", "[0.5]") + LONG_STABILITY,
                   "edited.toml")
    code, _, stderr = interrupt_when(edited, out, "stability: start")
    assert code == 130, stderr
    assert last_line(stderr) == (f"ancfpipe: interrupted; {out} keeps the files of its "
                                 "earlier run, unchanged")
    assert listing(out) == before  # the same files, not rewritten: no new static.npz


def test_rerun_removes_the_files_of_the_earlier_run_it_does_not_write(tmp_path):
    scene = write(tmp_path, PIPE + STATIC + MODES)
    out = tmp_path / "out"
    (out / "notes.txt").parent.mkdir()
    (out / "notes.txt").write_text("mine\n")  # not ancfpipe's: left alone
    assert run(scene, out, "-q").returncode == 0
    assert "modes.npz" in summary_files(out)
    again = run(scene, out, "-q", "--analyses", "static")
    assert again.returncode == 0, again.stderr
    assert summary_files(out) == {"static.npz", "static.png", "summary.json"}
    assert visible(out) == summary_files(out) | {"notes.txt"}  # modes.* of the first run gone
    assert [p for p in out.iterdir() if p.name.startswith(".")] == []  # no staging, no lock


def test_failed_rerun_replaces_the_earlier_run_by_its_record(tmp_path):
    scene = write(tmp_path, PIPE + STATIC + MODES)
    out = tmp_path / "out"
    assert run(scene, out, "-q").returncode == 0
    failing = write(tmp_path, PIPE + MODES + STATIC + "\n[numerics]\nnewton_tol = 1e-30\n",
                    "failing.toml")
    proc = run(failing, out, "--json")
    assert proc.returncode == 1, proc.stderr
    assert json.loads(proc.stdout)["error"]["kind"] == "computation"  # the error object only
    assert "Newton did not converge" in last_line(proc.stderr)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"].startswith("modes: Newton did not converge")
    assert summary["analyses"] == {} and summary["files"] == ["summary.json"]
    assert visible(out) == {"summary.json"}  # none of the earlier run's files beside it
    assert [p for p in out.iterdir() if p.name.startswith(".")] == []


@pytest.mark.slow  # about 10 s: a sweep run twice
def test_interrupted_sweep_keeps_its_checkpoints_and_resumes(tmp_path):
    scene = write(tmp_path, PIPE + SWEEP)
    out = tmp_path / "out"
    proc = subprocess.Popen(command(scene, out, "-q"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        until(lambda: points(out), proc)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=TIMEOUT)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    kept = points(out)
    assert 1 <= len(kept) < VALUES, kept
    assert last_line(stderr) == (
        f"ancfpipe: interrupted; nothing was written to {out}; finished sweep points stay in "
        f"{out / '.sweep-bifurcation'} for the next run")
    assert visible(out) == set()  # no bifurcation.npz, no summary.json
    again = run(scene, out, "-q")
    assert again.returncode == 0, again.stderr
    after = points(out)
    assert len(after) == VALUES and {k: after[k] for k in kept} == kept  # reused as they were
    summary = json.loads((out / "summary.json").read_text())
    assert summary["analyses"]["bifurcation"]["checkpoints"].startswith(
        os.fspath(out / ".sweep-bifurcation") + os.sep)  # the lasting folder, not the staging
    assert len(summary["analyses"]["bifurcation"]["samples"]) == VALUES


@pytest.mark.slow  # about 8 s each: a sweep started and interrupted
@pytest.mark.parametrize("to", ["parent", "group"])
def test_interrupted_sweep_leaves_no_staging_or_stop_files(tmp_path, to):
    """G23 (issue 16): SIGINT to the run alone ("parent", as `kill -INT`) or to its process
    group with the pool's workers ("group", as Ctrl-C in a terminal), once a point is
    checkpointed. The folder then holds what it held (nothing) and the sweep's finished
    points: no .ancfpipe-staging-* (a worker still running used to write its point into a
    staging folder made again through the removed link), no .stop-* marker, no lock, no
    half-written checkpoint; and nothing appears after the run has exited (no worker is
    left)."""
    scene = write(tmp_path, PIPE + SWEEP)
    out = tmp_path / "out"
    proc = subprocess.Popen(command(scene, out, "-q"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        until(lambda: points(out), proc)
        if to == "group":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=TIMEOUT)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    assert "finished sweep points stay in" in last_line(stderr), stderr

    def tree() -> dict[str, tuple[int, int]]:
        return {os.path.relpath(os.path.join(root, n), out): (os.lstat(os.path.join(root, n))
                                                              .st_mtime_ns, 0)
                for root, dirs, files in os.walk(out) for n in dirs + files}

    found = tree()
    top = {name for name in found if os.sep not in name}
    assert top == {".sweep-bifurcation"}, found
    (key,) = [p for p in (out / ".sweep-bifurcation").iterdir()]
    names = {p.name for p in key.iterdir()}
    kept = {n for n in names if n.startswith("point_") and n.endswith(".npz")}
    assert names == {"manifest.json"} | kept and 1 <= len(kept) < VALUES, names
    for name in kept:  # whole checkpoints, each of its value
        with np.load(key / name) as data:
            assert np.isfinite(float(data["value"])) and data["samples"].size == 8
    time.sleep(1.0)
    assert tree() == found  # no worker wrote afterwards


def test_commit_cut_short_is_completed_by_recover(tmp_path):
    """A run killed while moving its files in: the next run (recover) completes the set."""
    folder = tmp_path / "out"
    folder.mkdir()
    for name, text in [("a.npz", "old a"), ("gone.png", "old"), ("summary.json", "old")]:
        (folder / name).write_text(text)
    staging = atomic.staging_folder(folder)
    for name in ("a.npz", "b.png", "summary.json"):
        (staging / name).write_text(f"new {name}")
    real_replace = os.replace
    moves = []

    def killed_after_two_moves(src, dst):
        if Path(dst).parent == folder and len(moves) == 2:
            raise SystemExit("killed")  # stands for SIGKILL: nothing runs after it
        if Path(dst).parent == folder:
            moves.append(dst)
        real_replace(src, dst)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(atomic.os, "replace", killed_after_two_moves)
        with pytest.raises(SystemExit):
            atomic.commit(folder, staging, ["a.npz", "b.png", "summary.json"], "summary.json",
                          stale=["a.npz", "gone.png", "summary.json"])
    # cut short: the old manifest and the stale file are gone, a.npz is new, no summary.json
    assert sorted(visible(folder)) == ["a.npz"]
    left = atomic.staging_folder(folder)  # and a staging folder of a run killed earlier
    atomic.recover(folder)
    assert sorted(visible(folder)) == ["a.npz", "b.png", "summary.json"]
    assert (folder / "summary.json").read_text() == "new summary.json"
    assert (folder / "b.png").read_text() == "new b.png"
    assert not left.exists() and [p for p in folder.iterdir() if p.name.startswith(".")] == []


def test_sigint_during_a_commit_is_delivered_after_it():
    got = []
    with pytest.raises(KeyboardInterrupt):
        with atomic._interrupts_held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs here, and only records the signal
            got.append("block finished")
    assert got == ["block finished"]


# --------------------------------------------------------------------------- 3. one writer


@pytest.mark.slow  # about 10 s: a sweep run twice
def test_second_run_into_a_busy_folder_waits_and_computes_no_point_again(tmp_path):
    scene = write(tmp_path, PIPE + SWEEP)
    out = tmp_path / "out"
    first = subprocess.Popen(command(scene, out, "--json"), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)
    second = None
    try:
        until(lambda: (out / ".sweep-bifurcation").is_dir(), first)  # inside its sweep
        os.killpg(first.pid, signal.SIGSTOP)  # held (workers too) until the second waits
        second = subprocess.Popen(command(scene, out, "--json"), stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, start_new_session=True)
        head = []
        for line in second.stderr:
            head.append(line)
            if "waiting" in line or len(head) > 20:
                break
        os.killpg(first.pid, signal.SIGCONT)
        out1, err1 = first.communicate(timeout=TIMEOUT)
        by_first = points(out)
        out2, rest = second.communicate(timeout=TIMEOUT)
        err2 = "".join(head) + rest
    finally:
        for proc in (first, second):
            with contextlib.suppress(ProcessLookupError, AttributeError):
                os.killpg(proc.pid, signal.SIGCONT)
                os.killpg(proc.pid, signal.SIGKILL)
    assert first.returncode == 0, err1
    assert second.returncode == 0, err2
    assert f"waiting: another ancfpipe run (pid {first.pid}) is writing into {out}" in err2
    assert "waiting" not in err1
    assert len(by_first) == VALUES
    assert points(out) == by_first  # the second computed no point: none rewritten
    one, two = json.loads(out1), json.loads(out2)  # both end with the whole result
    assert one["analyses"]["bifurcation"]["samples"] == two["analyses"]["bifurcation"]["samples"]
    assert json.loads((out / "summary.json").read_text()) == two
    assert visible(out) == set(two["files"])


def test_lock_of_a_killed_run_does_not_block_the_next(tmp_path):
    scene = write(tmp_path, PIPE + STATIC + LONG_STABILITY)
    out = tmp_path / "out"
    proc = subprocess.Popen(command(scene, out, "-q"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        until(lambda: any(p.name.startswith(atomic.STAGING_PREFIX) for p in out.glob(".*")), proc)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert (out / ".ancfpipe.lock").exists()  # left behind, but no longer locked
    assert visible(out) == set()
    nxt = run(write(tmp_path, PIPE + STATIC, "quick.toml"), out)
    assert nxt.returncode == 0, nxt.stderr
    assert "waiting" not in nxt.stderr
    assert visible(out) == summary_files(out) == {"static.npz", "static.png", "summary.json"}
    assert [p for p in out.iterdir() if p.name.startswith(".")] == []  # staging removed


@pytest.mark.parametrize("integrator", ["rk4", "hht"])
def test_ctrl_c_stops_a_long_integration_at_once(tmp_path, integrator):
    """The stepping loops run in C without the GIL; they now check for a pending signal every
    2048 steps, so SIGINT during a long response ends the run within a second or so (it took
    17 s on the 12-element L-pipe before, the loop finishing first). The run is sized so that
    it would take far longer than the allowed delay."""
    response = ("\n[analysis.response]\nt_end = 2000.0\nrecord_from = 1999.0\n"
                f"\n[numerics]\nintegrator = \"{integrator}\"\n")
    scene = write(tmp_path, PIPE + STATIC + response)
    proc = subprocess.Popen(command(scene, tmp_path / "out", "--allow-large"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + TIMEOUT
        for line in proc.stderr:
            assert time.monotonic() < deadline, "timed out"
            if "response: u =" in line:  # the integration starts right after this line
                break
        time.sleep(1.0)
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=TIMEOUT)
        delay = time.monotonic() - sent
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    assert delay < 5.0, delay  # generous for a loaded machine; 2048 steps take milliseconds
