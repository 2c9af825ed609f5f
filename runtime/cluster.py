# SPDX-License-Identifier: MIT
"""Sweeps on a dask.distributed cluster: the executor behind ``ancfpipe run --dask``.

``executor(spec)`` gives a concurrent.futures executor whose chunks run on Dask workers:
``spec`` is a running scheduler's address (``tcp://host:8786``, or ``host:8786``) or
``local:N``, a ``distributed.LocalCluster`` of N single-threaded worker processes that this
process starts and stops. Use it as a context manager and make it the current executor, so
that every sweep inside sends its chunks there (what the command line does)::

    with cluster.executor("local:4") as ex, pool.using(ex):
        ancfpipe.load("scene.toml").run("out")

The workers need only the installed package (each imports ancfpipe and rebuilds its Model
from the small picklable task, sweeps.run_sweep's contract) and the checkpoint folder on a
file system they share. Dask resubmits the chunk of a worker that died; the chunk then
loads the points that worker had written (each written atomically) and computes the rest,
so the result is the same, bit for bit. An interrupt (Ctrl-C) restarts the workers of a
local cluster at once, ending their points in progress as the process pool's are ended; a
running scheduler's workers (shared, perhaps, with others) are only told to stop before
their next point (sweeps.run_sweep's stop marker). Without dask.distributed installed the
spec is refused with what to install (``pip install "ancfpipe[dask]"``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import os
import re
from collections.abc import Callable
from typing import Any

from .errors import InputError

#: The option named in every error (the command line's flag).
OPTION = "--dask"
#: Seconds to wait for a scheduler to answer, and for its first worker.
CONNECT_TIMEOUT = 20.0
#: What to install for Dask (the optional dependency group ``dask``).
INSTALL = 'pip install "ancfpipe[dask]"'

_LOCAL = re.compile(r"^local:(.*)$")


def parse(spec: str) -> int | str:
    """The worker count N of ``local:N`` (an int >= 1), else the scheduler address (str).

    Raises:
        InputError: naming --dask, for an empty spec or a ``local:`` without a whole N >= 1.
    """
    text = str(spec).strip()
    match = _LOCAL.match(text)
    if match:
        count = match.group(1).strip()
        if not count.isdigit() or int(count) < 1:
            raise InputError(OPTION, f"{text!r}: N of local:N must be a whole number of "
                             "workers, at least 1", "e.g. --dask local:2")
        return int(count)
    if not text:
        raise InputError(OPTION, "empty", "give a scheduler address (tcp://host:8786) or "
                         "local:N")
    return text


def installed() -> None:
    """Refuse (InputError naming --dask, with what to install) without dask.distributed."""
    _distributed()


def _distributed() -> Any:
    """The dask.distributed module, or an InputError saying what to install."""
    try:
        import distributed
    except ImportError:
        raise InputError(OPTION, "needs dask.distributed, which is not installed",
                         INSTALL) from None
    return distributed


def _mark_worker(local: bool) -> None:
    """Set up a worker process as pool.die_with_parent does for the process pool: runs use
    one thread each (ANCFPIPE_WORKER), and a local worker dies with this process."""
    os.environ["ANCFPIPE_WORKER"] = "1"
    if local:
        from .pool import die_with_parent

        die_with_parent(os.getppid())


def _worker_setup(distributed: Any, local: bool) -> Any:
    """A Dask worker plugin running ``_mark_worker`` on every worker, those that join or
    restart later included (a WorkerPlugin subclass: Dask dispatches plugins by type)."""

    class WorkerSetup(distributed.WorkerPlugin):
        """ancfpipe's set-up of a Dask worker process (``_mark_worker``)."""

        def setup(self, worker: Any) -> None:
            """Called by Dask in each worker process."""
            _mark_worker(local)

    return WorkerSetup()


class DaskExecutor(cf.Executor):
    """A concurrent.futures executor on a Dask cluster (``client.get_executor()``).

    Attributes:
        client: The distributed.Client.
        address: The scheduler's address.
        local: True for a LocalCluster started here (closed with the executor).
    """

    def __init__(self, client: Any, cluster: Any | None = None):
        """Wrap ``client`` (``cluster``: a LocalCluster started for it, closed with it); the
        worker set-up (``_mark_worker``) goes to every worker, present and future."""
        self.client, self.cluster = client, cluster
        self.local = cluster is not None
        self.address = client.scheduler.address
        client.register_plugin(_worker_setup(_distributed(), self.local),
                               name="ancfpipe-worker")
        self._inner = client.get_executor(pure=False)

    @property
    def _max_workers(self) -> int:
        """Parallel slots: the threads of all workers now (sweeps cut one chunk each)."""
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> cf.Future:
        """Run ``fn(*args, **kwargs)`` on a worker (not as a pure task: never deduplicated)."""
        return self._inner.submit(fn, *args, **kwargs)

    def describe(self) -> str:
        """One line: where the workers are and how many."""
        where = "a local Dask cluster" if self.local else f"the Dask scheduler {self.address}"
        workers = len(self.client.scheduler_info().get("workers", {}))
        return f"{where}: {workers} workers, {self._max_workers} threads"

    @property
    def end(self) -> Callable[[], None] | None:
        """What sweeps.run_sweep calls on an interrupt or a failed chunk: for a local
        cluster, restart its workers at once (their points in progress are dropped, as the
        process pool's workers are ended); None for a running scheduler, whose workers
        (shared, perhaps) are only told to stop before their next point."""
        return self._restart if self.local else None

    def _restart(self) -> None:
        with contextlib.suppress(Exception):
            self.client.restart(timeout=CONNECT_TIMEOUT, wait_for_workers=False)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Close the client, and the local cluster if it was started here (the sweeps have
        waited for their chunks: whatever is left, after an interrupt, is cancelled)."""
        with contextlib.suppress(Exception):
            self._inner.shutdown(wait=False)
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def executor(spec: str) -> DaskExecutor:
    """A DaskExecutor for ``spec``: ``local:N`` (a LocalCluster of N worker processes of
    one thread each, started now) or a running scheduler's address (at least one worker
    must join it within CONNECT_TIMEOUT seconds). Close it (``with``, or ``shutdown``).

    Raises:
        InputError: naming --dask: distributed not installed (what to install), a bad
            ``local:N``, or no scheduler or no worker answering at the address.
    """
    target = parse(spec)
    distributed = _distributed()
    if isinstance(target, int):
        cluster = distributed.LocalCluster(
            n_workers=target, threads_per_worker=1, processes=True, host="127.0.0.1",
            # its HTTP server on a free loopback port (the default 8787 may be taken)
            dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
        try:
            return DaskExecutor(distributed.Client(cluster), cluster)
        except BaseException:
            cluster.close()
            raise
    try:
        client = distributed.Client(target, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise InputError(OPTION, f"no Dask scheduler answers at {target!r} "
                         f"({' '.join(str(err).split()[:16]) or type(err).__name__})",
                         "start one (`dask scheduler`, then `dask worker ADDRESS`) and give "
                         "its address, or use --dask local:N") from None
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as err:
        client.close()
        raise InputError(OPTION, f"the Dask scheduler at {target!r} has no worker "
                         f"(none joined within {CONNECT_TIMEOUT:g} s: {type(err).__name__})",
                         "start workers (`dask worker ADDRESS`) or use --dask local:N"
                         ) from None
    return DaskExecutor(client)
