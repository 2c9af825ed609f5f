# SPDX-License-Identifier: MIT
"""The one policy for worker pools in sweeps: processes that die with their parent.

sweeps.run_sweep owns such a pool when no executor is given (os.cpu_count() workers at
most, one per chunk) and shuts it down when the sweep ends; on an error or an interrupt it
ends the workers at once (``end``: their points in progress are dropped, the finished ones
are on disk), so that nothing of the run writes afterwards. A caller may pass any
concurrent.futures executor instead, or make one the current executor for a whole block
(``with pool.using(executor): ...``, e.g. the command line's ``--dask``): every sweep run in
it that is given no executor of its own (``sweeps.run_sweep(executor=None)``) sends its
chunks there. An executor may carry ``_max_workers`` (its parallel slots; the number of
chunks follows it) and ``end()`` (stop its workers at once on an interrupt, as ``end`` does
for the owned pool).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import os
import signal
import sys
from collections.abc import Iterator

#: The executor made current by ``using`` (None: sweeps own a process pool). Process-wide,
#: not per thread or context: a thread started inside the block sees it too.
_CURRENT: list[cf.Executor | None] = [None]


@contextlib.contextmanager
def using(executor: cf.Executor | None) -> Iterator[cf.Executor | None]:
    """Make ``executor`` the current one inside the block (None: the owned process pool).

    The block's sweeps (``sweeps.run_sweep`` without an ``executor``) submit their chunks to
    it; the previous current executor is restored on leaving. The executor is not shut down
    here: whoever made it owns it.
    """
    previous, _CURRENT[0] = _CURRENT[0], executor
    try:
        yield executor
    finally:
        _CURRENT[0] = previous


def current() -> cf.Executor | None:
    """The executor made current by ``using``, or None (a sweep then owns a process pool)."""
    return _CURRENT[0]


def slots(executor: cf.Executor | None) -> int:
    """Parallel slots of ``executor``: its ``_max_workers`` if it tells, else ``workers()``."""
    count = getattr(executor, "_max_workers", None) if executor is not None else None
    return int(count) if count else workers()


def available() -> int:
    """Workers a sweep started now would use: those of the current executor, else
    ``workers()`` (the cost model's divisor: budget.estimate)."""
    return slots(current())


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
