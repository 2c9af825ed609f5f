# SPDX-License-Identifier: MIT
"""The one policy for worker pools in sweeps: processes that die with their parent.

sweeps.run_sweep owns such a pool when no executor is given (os.cpu_count() workers at
most, one per chunk) and shuts it down when the sweep ends; on an error or an interrupt it
ends the workers at once (``end``: their points in progress are dropped, the finished ones
are on disk), so that nothing of the run writes afterwards. A caller may pass any
concurrent.futures executor instead.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import os
import signal
import sys


def die_with_parent(parent: int) -> None:
    """Worker initializer: die with the parent (Linux), so a killed run leaves no workers;
    marks the process a worker (ANCFPIPE_WORKER: its runs use one thread each, the pool
    having one worker per core)."""
    os.environ["ANCFPIPE_WORKER"] = "1"
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            return
        if os.getppid() != parent:  # the parent died before prctl took effect
            os._exit(1)


def workers() -> int:
    """Worker processes a sweep may use: os.cpu_count() (1 if unknown)."""
    return os.cpu_count() or 1


def process_pool(max_workers: int | None = None) -> cf.ProcessPoolExecutor:
    """Process pool of ``max_workers`` (default ``workers()``) that die with this process."""
    return cf.ProcessPoolExecutor(max_workers=max_workers or workers(),
                                  initializer=die_with_parent, initargs=(os.getpid(),))


def end(pool: cf.ProcessPoolExecutor, timeout: float = 10.0) -> None:
    """End the pool's workers now (SIGTERM; the tasks they run are dropped) and shut it
    down, cancelling what is queued: after it returns no worker of the pool runs."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout)
        if p.is_alive():
            p.kill()
            p.join(timeout)
    pool.shutdown(wait=True, cancel_futures=True)
