# SPDX-License-Identifier: MIT
"""Sweeps on Dask (``ancfpipe run --dask``): the process pool's samples bit for bit, a killed
worker included, and the flag's refusals (distributed missing, a bad address, a bad local:N)."""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import cluster
from ancfpipe import pool as pools
from ancfpipe.cli import main
from cases import forced_l_pipe

# A coarse L-pipe (2 + 2 + 2 elements), forced, six values of omega: two chunks of three
# points, about a second each, so that a worker can be killed with its chunk part-done.
SCENE = """
title = "dask test"

""" + forced_l_pipe(2, 0.01, 20.0) + """
[analysis.bifurcation]
parameter = "omega"
start = 20.0
stop = 25.0
step = 1.0
t_transient = 20.0
samples = 6
"""


def _points(out: Path) -> dict[str, tuple[int, int]]:
    """Checkpointed points: name -> (inode, mtime in ns)."""
    found = {}
    for p in out.glob(".sweep-bifurcation/*/point_*.npz"):
        st = p.stat()
        found[p.name] = (st.st_ino, st.st_mtime_ns)
    return found


def _result(out: Path) -> dict[str, np.ndarray]:
    with np.load(out / "bifurcation.npz") as data:
        return {k: data[k].copy() for k in ("values", "samples_flat", "samples_offsets",
                                            "classes")}


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(SCENE)
    return path


def test_dask_with_a_killed_worker_gives_the_pool_samples_bit_for_bit(scene, tmp_path,
                                                                     monkeypatch, capsys):
    distributed = pytest.importorskip("distributed")
    # the reference: the process pool of two workers (two chunks, as the two Dask workers)
    monkeypatch.setattr(pools, "workers", lambda: 2)
    ref_out = tmp_path / "pool"
    assert main(["run", os.fspath(scene), "-o", os.fspath(ref_out), "--no-plots"]) == 0
    err = capsys.readouterr().err  # stderr is no terminal here: plain progress lines
    assert "cost estimate on 2 workers" in err
    assert "bifurcation: 6/6 points (100 %)" in err and "ETA" in err
    reference = _result(ref_out)

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        pids = client.run(os.getpid)
        assert len(pids) == 2
        out = tmp_path / "dask"
        killed: dict = {}

        def kill_one_worker() -> None:
            """SIGKILL a worker once both chunks have written their first point."""
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                names = set(_points(out))
                if {"point_000000.npz", "point_000003.npz"} <= names:
                    killed["before"] = _points(out)
                    address, pid = sorted(pids.items())[0]
                    os.kill(pid, signal.SIGKILL)
                    killed["worker"] = address
                    return
                time.sleep(0.01)

        killer = threading.Thread(target=kill_one_worker, daemon=True)
        killer.start()
        code = main(["run", os.fspath(scene), "-o", os.fspath(out), "--no-plots", "-q",
                     "--dask", lc.scheduler_address])
        killer.join(timeout=5)
        assert code == 0
        assert "worker" in killed, "no worker was killed: the sweep ended before two points"
        assert len(killed["before"]) < 6, "the worker was killed after the sweep had ended"
        # the nanny started a new worker process in place of the killed one
        assert set(client.run(os.getpid).values()) != set(pids.values())
    result = _result(out)
    for key, expected in reference.items():
        assert np.array_equal(result[key], expected), key
    # the points written before the kill were kept, not computed again (the retried chunk
    # loaded them: same inode, same modification time)
    after = _points(out)
    assert len(after) == 6
    assert {k: after[k] for k in killed["before"]} == killed["before"]


def test_dask_flag_without_distributed_says_what_to_install(scene, tmp_path, monkeypatch,
                                                            capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed: ImportError
    code = main(["run", os.fspath(scene), "-o", os.fspath(tmp_path / "out"), "--dask",
                 "local:2"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert "--dask" in err and 'pip install "ancfpipe[dask]"' in err
    assert not (tmp_path / "out").exists()  # refused before any output


@pytest.mark.parametrize("spec", ["local:0", "local:x", "local:", "local:-1", "local:1.5"])
def test_bad_local_worker_count_is_refused(scene, tmp_path, spec, capsys):
    code = main(["run", os.fspath(scene), "-o", os.fspath(tmp_path / "out"), "--dask", spec])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert "--dask" in err and "local:N" in err and spec in err


def test_no_scheduler_at_the_address_names_the_flag(scene, tmp_path, monkeypatch, capsys):
    pytest.importorskip("distributed")
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 2.0)
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    code = main(["run", os.fspath(scene), "-o", os.fspath(tmp_path / "out"), "--dask",
                 address])
    err = capsys.readouterr().err.strip()
    assert code == 2
    line = err.splitlines()[-1]
    assert line.startswith("ancfpipe: input error: --dask: no Dask scheduler answers at")
    assert address in line and "local:N" in line
