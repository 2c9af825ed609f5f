# SPDX-License-Identifier: MIT
"""A bifurcation sweep killed part-way resumes without recomputing its finished points."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from cases import forced_l_pipe

# A coarse L-pipe (2 + 2 + 2 elements), forced, three values of omega per worker (one chunk
# each), each point about a second: killed after the first point, two per chunk remain.
VALUES = 3 * max(2, os.cpu_count() or 1)
SCENE = """
title = "resume test"

""" + forced_l_pipe(2, 0.01, 20.0) + """
[analysis.bifurcation]
parameter = "omega"
start = 20.0
stop = STOP
step = 1.0
t_transient = 60.0
samples = 8
""".replace("STOP", str(20.0 + VALUES - 1))


def command(scene: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "ancfpipe", "run", os.fspath(scene), "-o", os.fspath(out),
            "-q"]


def points(out: Path) -> dict[str, tuple[int, int]]:
    """Checkpointed points: name -> (inode, mtime in ns)."""
    found = {}
    for p in out.glob(".sweep-bifurcation/*/point_*.npz"):
        st = p.stat()
        found[p.name] = (st.st_ino, st.st_mtime_ns)
    return found


def samples(out: Path) -> tuple[np.ndarray, np.ndarray]:
    with np.load(out / "bifurcation.npz") as data:
        return data["samples_flat"].copy(), data["samples_offsets"].copy()


def test_killed_sweep_resumes_and_matches_an_uninterrupted_run(tmp_path):
    scene = tmp_path / "sweep.toml"
    scene.write_text(SCENE)
    out = tmp_path / "killed"

    # 1. start, and SIGKILL the command as soon as one point is on disk
    proc = subprocess.Popen(command(scene, out), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not points(out) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep finished before it could be killed"
        proc.kill()
        proc.wait(timeout=30)
        time.sleep(0.5)
        before = points(out)
        time.sleep(2.0)  # longer than a point: the workers died with the command
        assert points(out) == before
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # in case a worker survived
        proc.stderr.close()
    print(f"{len(before)} of {VALUES} points finished when killed")
    assert 1 <= len(before) < VALUES, before
    assert not (out / "bifurcation.npz").exists()

    # 2. rerun: the finished points are reused as they are, only the others are computed
    done = subprocess.run(command(scene, out), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    after = points(out)
    assert len(after) == VALUES
    assert {k: after[k] for k in before} == before  # same files, untouched
    assert len(set(after) - set(before)) == VALUES - len(before)

    # 3. an uninterrupted run gives the same result
    fresh = tmp_path / "fresh"
    whole = subprocess.run(command(scene, fresh), capture_output=True, text=True, timeout=300)
    assert whole.returncode == 0, whole.stderr
    flat, offsets = samples(out)
    flat_ref, offsets_ref = samples(fresh)
    assert np.array_equal(offsets, offsets_ref) and offsets[-1] == 8 * VALUES
    assert np.array_equal(flat, flat_ref)
