# SPDX-License-Identifier: MIT
"""Parallel, resumable, atomically checkpointed parameter sweeps with warm starts.

About 590 lines, kept whole: the checkpoint files, the manifest, the chunk plan, the lock
and the parallel run are one protocol whose parts read and write the same folder.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import itertools
import json
import os
import re
import secrets
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import atomic
from . import defaults as D
from . import pool as pools
from . import progress as progressbar
from .jsonable import hook

__all__ = ["SweepResult", "run_sweep", "sweep_key"]

PathLike = str | os.PathLike
State = np.ndarray | None
Task = Callable[[float, State], tuple]  # (samples, state) or (samples, state, info)
Progress = Callable[[int, int], None]
Info = dict | None  # a JSON-ready dict a task may return per point (e.g. its class)
PointResult = tuple[int, np.ndarray, State, Info]

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "ancfpipe-sweep/1"
LOCK = "lock"  # held (atomic.lock) by the process running the sweep; removed after
_POINT_RE = re.compile(r"^point_(\d{6})\.npz$")
_POLL_SECONDS = 0.5
_STOP_PREFIX = ".stop-"


# --------------------------------------------------------------------------- atomic files


_atomic_write = atomic.write
_save_npz = atomic.save_npz


def _point_path(checkpoint_dir: Path, index: int) -> Path:
    return checkpoint_dir / f"point_{index:06d}.npz"


# --------------------------------------------------------------------------- result


@dataclass
class SweepResult:
    """Outcome of a sweep, in the order of ``values``.

    Attributes:
        values: Parameter values (n,).
        samples: One 1-D sample array per value (ragged).
        states: The state returned by the task per value (array or None).
        info: The JSON-ready dict returned by the task per value (None: the task returned
            none, or the point was loaded from a checkpoint written without one).
    """

    values: np.ndarray
    samples: list[np.ndarray]
    states: list[State] = field(default_factory=list)
    info: list[Info] = field(default_factory=list)

    def save(self, path: PathLike) -> Path:
        """Write the result atomically to an .npz (samples as a flat array plus offsets).

        Args:
            path: Output file; written exactly as named (no suffix is added).

        Returns:
            The written path.
        """
        lengths = [np.asarray(s).size for s in self.samples]
        arrays: dict[str, np.ndarray] = {
            "values": np.asarray(self.values, dtype=float),
            "samples_flat": _concatenate(self.samples),
            "samples_offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        }
        for i, state in enumerate(self.states):
            if state is not None:
                arrays[f"state_{i:06d}"] = np.asarray(state)
        for i, info in enumerate(self.info):
            if info is not None:
                arrays[f"info_{i:06d}"] = _info_array(info)
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        _save_npz(target, arrays)
        return target

    @classmethod
    def load(cls, path: PathLike) -> SweepResult:
        """Read a result written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as data:
            values = data["values"]
            flat, offsets = data["samples_flat"], data["samples_offsets"]
            samples = [flat[a:b].copy() for a, b in itertools.pairwise(offsets)]
            names = set(data.files)
            states = [
                data[f"state_{i:06d}"] if f"state_{i:06d}" in names else None
                for i in range(values.size)
            ]
            info = [_info_dict(data[f"info_{i:06d}"]) if f"info_{i:06d}" in names else None
                    for i in range(values.size)]
        return cls(values=values, samples=samples, states=states, info=info)


def _info_array(info: dict) -> np.ndarray:
    """A point's info as a 0-d unicode array (npz without pickles)."""
    return np.array(json.dumps(info, default=hook, allow_nan=True))


def _info_dict(array: np.ndarray) -> dict:
    return json.loads(str(array))


def _concatenate(samples: Sequence[np.ndarray]) -> np.ndarray:
    parts = [np.asarray(s).ravel() for s in samples]
    return np.concatenate(parts) if parts else np.empty(0)


# --------------------------------------------------------------------------- keys, manifest


def sweep_key(parameter: str, settings: Mapping[str, Any] | None = None) -> str:
    """Key naming a sweep: the parameter name plus a hash of the scene/settings.

    Args:
        parameter: Swept parameter name, e.g. "u" or "beta".
        settings: JSON-serialisable description of everything else that fixes the results
            (numpy arrays and scalars allowed).

    Returns:
        "parameter:<16 hex digits>".
    """
    text = json.dumps(settings or {}, sort_keys=True, default=hook, allow_nan=True)
    return f"{parameter}:{hashlib.sha256(text.encode('utf-8')).hexdigest()[:16]}"


def _manifest(values: np.ndarray, key: str) -> dict[str, Any]:
    return {"format": MANIFEST_FORMAT, "key": key, "values": values.tolist()}


def _mismatch(checkpoint_dir: Path, reason: str) -> ValueError:
    return ValueError(
        f"checkpoint_dir {checkpoint_dir} holds a different sweep ({reason}); never mixing "
        "results: delete that folder or pass another checkpoint_dir"
    )


def _check_or_write_manifest(checkpoint_dir: Path, values: np.ndarray, key: str) -> None:
    """Accept a matching manifest, write a new one in an empty folder, else raise."""
    path = checkpoint_dir / MANIFEST
    if not path.exists():
        if _finished_files(checkpoint_dir):
            raise _mismatch(checkpoint_dir, "point files without a manifest")
        text = json.dumps(_manifest(values, key), indent=1).encode("utf-8")
        _atomic_write(path, lambda handle: handle.write(text))
        return
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise _mismatch(checkpoint_dir, f"unreadable manifest: {err}") from err
    if not isinstance(stored, dict) or stored.get("format") != MANIFEST_FORMAT:
        raise _mismatch(checkpoint_dir, "unknown manifest format")
    if stored.get("key") != key:
        raise _mismatch(checkpoint_dir, f"key {stored.get('key')!r} != {key!r}")
    old = np.asarray(stored.get("values", []), dtype=float)
    if old.shape != values.shape or not np.array_equal(old, values):
        raise _mismatch(checkpoint_dir, "the values differ")


# --------------------------------------------------------------------------- checkpoints


def _finished_files(checkpoint_dir: Path) -> dict[int, Path]:
    """Point files present in the folder, by index (temporary files never match)."""
    found = {}
    for entry in os.scandir(checkpoint_dir):
        match = _POINT_RE.match(entry.name)
        if match:
            found[int(match.group(1))] = Path(entry.path)
    return found


def _load_point(path: Path, value: float) -> tuple[np.ndarray, State, Info] | None:
    """(samples, state, info) of a checkpoint whose stored value equals ``value``, else
    None; info None for a checkpoint written without one."""
    try:
        with np.load(path, allow_pickle=False) as data:
            if float(data["value"]) != value:
                return None
            state = data["state"] if "state" in data.files else None
            info = _info_dict(data["info"]) if "info" in data.files else None
            return data["samples"], state, info
    except Exception as err:  # noqa: BLE001 - any unreadable file is simply recomputed
        warnings.warn(f"ignoring unreadable checkpoint {path}: {err}", stacklevel=3)
        return None


def _load_finished(checkpoint_dir: Path, values: np.ndarray, with_info: bool = False
                   ) -> dict[int, tuple[np.ndarray, State, Info]]:
    """The finished points by index (``with_info``: only those whose checkpoint has info)."""
    done = {}
    for index, path in _finished_files(checkpoint_dir).items():
        if index < values.size:
            point = _load_point(path, float(values[index]))
            if point is not None and (point[2] is not None or not with_info):
                done[index] = point
    return done


def _write_point(checkpoint_dir: Path, index: int, value: float, samples, state,
                 info: Info = None) -> None:
    arrays = {"value": np.float64(value), "samples": samples}
    if state is not None:
        arrays["state"] = state
    if info is not None:
        arrays["info"] = _info_array(info)
    _save_npz(_point_path(checkpoint_dir, index), arrays)


# --------------------------------------------------------------------------- chunk job


def _call_task(task: Task, index: int, value: float, warm: State
               ) -> tuple[np.ndarray, State, Info]:
    try:
        out = task(value, warm)
    except Exception as err:
        if hasattr(err, "add_note"):  # Python >= 3.11
            err.add_note(f"in sweep point {index} (value={value!r})")
        raise
    if not isinstance(out, tuple) or len(out) not in (2, 3):
        raise TypeError("task must return (samples, state) or (samples, state, info), got "
                        f"{type(out).__name__}")
    samples = np.atleast_1d(np.asarray(out[0]))
    if samples.ndim != 1:
        raise ValueError(f"task samples must be 1-D, got shape {samples.shape} at point {index}")
    info = out[2] if len(out) == 3 else None
    if info is not None and not isinstance(info, dict):
        raise TypeError(f"task info must be a dict or None, got {type(info).__name__}")
    return samples, None if out[1] is None else np.asarray(out[1]), info


def _run_chunk(
    task: Task,
    checkpoint_dir: str,
    start: int,
    items: Sequence[tuple[int, float]],
    known_states: Mapping[int, State],
    warm_start: bool,
    stop_file: str | None = None,
    on_point: Callable[[int], None] | None = None,
    with_info: bool = False,
) -> list[PointResult]:
    """Compute the unfinished points of one chunk in order, checkpointing each one.

    The warm state of point i is the state of point i - 1 (computed here or passed in
    ``known_states`` from its checkpoint) unless i is the chunk's first point ``start``.
    The chunk stops early, before its next point, once ``stop_file`` exists. A point whose
    checkpoint is already there (written by an earlier attempt of this chunk whose worker
    died: a cluster runs the chunk again) is loaded, not computed again, and its state warms
    the next one as if computed here: the retried chunk gives the same bits.
    """
    folder = Path(checkpoint_dir)
    states = dict(known_states)
    results = []
    for index, value in items:
        if stop_file is not None and os.path.exists(stop_file):
            break
        path = _point_path(folder, index)
        point = _load_point(path, value) if path.exists() else None
        if point is None or (with_info and point[2] is None):
            warm = states.get(index - 1) if warm_start and index > start else None
            samples, state, info = _call_task(task, index, value, warm)
            _write_point(folder, index, value, samples, state, info)
        else:
            samples, state, info = point
        states[index] = state
        results.append((index, samples, state, info))
        if on_point is not None:
            on_point(index)
    return results


@dataclass
class _Chunk:
    start: int
    items: list[tuple[int, float]]
    known_states: dict[int, State]


def _blocks(n: int, n_chunks: int, cost: np.ndarray | None) -> list[np.ndarray]:
    """Contiguous index blocks of about equal total cost (equal length without a cost)."""
    if cost is None:
        return np.array_split(np.arange(n), n_chunks)
    edges = np.cumsum(cost) / np.sum(cost)
    cuts = np.searchsorted(edges, np.arange(1, n_chunks) / n_chunks, side="left") + 1
    return np.split(np.arange(n), np.unique(np.clip(cuts, 1, max(n - 1, 1))))


def _plan_chunks(
    values: np.ndarray, n_chunks: int, done: Mapping[int, tuple[np.ndarray, State, Info]],
    cost: np.ndarray | None = None,
) -> list[_Chunk]:
    """Contiguous chunks that still have work, with the checkpointed warm states they need."""
    chunks = []
    for block in _blocks(values.size, n_chunks, cost):
        if block.size == 0:
            continue
        start = int(block[0])
        items = [(int(i), float(values[i])) for i in block if int(i) not in done]
        if not items:
            continue
        needed = {i - 1 for i, _ in items if i > start and (i - 1) in done}
        chunks.append(_Chunk(start, items, {j: done[j][1] for j in needed}))
    return chunks


# --------------------------------------------------------------------------- drivers


class _Reporter:
    """Follows the finished points in the parent: calls ``progress(done, total)`` whenever
    the count grows and draws the bar (progress.Bar: points, rate, weighted ETA)."""

    def __init__(self, progress: Progress | None, total: int, folder: Path,
                 bar: progressbar.Bar):
        self.progress, self.total, self.folder, self.bar = progress, total, folder, bar
        self.seen: set[int] = set()
        self.reported = -1

    @property
    def polls(self) -> bool:
        """Whether anyone follows the points (a callback, or a bar being drawn)."""
        return self.progress is not None or self.bar.stream is not None

    def start(self, known: Sequence[int], chunks: Sequence[_Chunk], workers: int) -> None:
        """The points found finished on disk before any work (not in the rate), and the
        chunks that compute the others (the bar's ETA follows each one)."""
        self.seen |= set(known)
        self.bar.start(known, [[i for i, _ in c.items] for c in chunks], workers)
        self.report()

    def report(self, points: Sequence[int] = (), poll: bool = False) -> None:
        """Points just finished (indices) and, with ``poll``, those on disk."""
        self.seen.update(points)
        if poll and self.polls:
            self.seen.update(i for i in _finished_files(self.folder) if i < self.total)
        self.bar.update(self.seen)
        count = min(len(self.seen), self.total)
        if self.progress is not None and count > self.reported:
            self.reported = count
            self.progress(count, self.total)


def _run_in_process(
    task: Task, folder: Path, chunks: Sequence[_Chunk], warm_start: bool, reporter: _Reporter,
    with_info: bool = False,
) -> list[PointResult]:
    results = []
    for chunk in chunks:
        results += _run_chunk(task, str(folder), chunk.start, chunk.items,
                              chunk.known_states, warm_start, stop_file=None,
                              on_point=lambda index: reporter.report(points=[index]),
                              with_info=with_info)
    return results


def _run_parallel(
    task: Task,
    folder: Path,
    chunks: Sequence[_Chunk],
    warm_start: bool,
    executor: cf.Executor,
    reporter: _Reporter,
    end: Callable[[], None] | None = None,
    with_info: bool = False,
) -> list[PointResult]:
    """Run the chunks on ``executor``. If the wait is interrupted (or a chunk fails), the
    queued chunks are cancelled and the running ones told to stop before their next point
    (the stop marker); with ``end`` (the owned pool's workers ended at once) the marker and
    any half-written checkpoint are removed, so the folder keeps the finished points only."""
    stop_file = folder / f"{_STOP_PREFIX}{os.getpid()}-{secrets.token_hex(6)}"
    futures = [executor.submit(_run_chunk, task, str(folder), c.start, c.items,
                               c.known_states, warm_start, str(stop_file), None, with_info)
               for c in chunks]
    results: list[PointResult] = []
    pending = set(futures)
    timeout = _POLL_SECONDS if reporter.polls else None
    try:
        while pending:
            finished, pending = cf.wait(pending, timeout, return_when=cf.FIRST_COMPLETED)
            for future in finished:
                chunk_results = future.result()
                results += chunk_results
                reporter.report(points=[r[0] for r in chunk_results])
            reporter.report(poll=bool(pending))
    except BaseException:
        for future in futures:
            future.cancel()
        _signal_stop(stop_file)
        if end is not None:  # no worker writes after this: the marker is not needed
            end()
            _remove_stale_stop_files(folder)
        raise
    return results


def _signal_stop(stop_file: Path) -> None:
    """Tell running chunks of an abandoned run to stop before their next point."""
    with contextlib.suppress(OSError):
        _atomic_write(stop_file, lambda handle: handle.write(b"stop\n"))


def _remove_stale_stop_files(folder: Path) -> None:
    """Remove the stop markers left by earlier interrupted runs, and the temporary files of
    checkpoints whose writer was ended part-way (atomic.write's ``.point_*.tmp``)."""
    for entry in os.scandir(folder):
        name = entry.name
        if name.startswith(_STOP_PREFIX) or (name.startswith(".point_")
                                             and name.endswith(".tmp")):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)


def _prepare_values(values: Any) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"values must be 1-D, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("values must be finite")
    return arr


def run_sweep(
    values: Sequence[float] | np.ndarray,
    task: Task,
    *,
    checkpoint_dir: PathLike,
    executor: cf.Executor | None = None,
    n_chunks: int | None = None,
    warm_start: bool = D.WARM_START,
    progress: Progress | None = None,
    key: str = "",
    cost: Sequence[float] | np.ndarray | None = None,
    with_info: bool = False,
    label: str = "sweep",
    eta_cost: Sequence[float] | np.ndarray | None = None,
) -> SweepResult:
    """Evaluate ``task`` over ``values`` in parallel contiguous chunks, resumably.

    Each chunk runs sequentially in one job so that every point can be warm-started from its
    neighbour's state; chunks run in parallel through ``executor.submit``. Each finished point
    is written atomically to ``checkpoint_dir/point_{index:06d}.npz`` by the worker; a rerun
    loads the finished points and computes only the rest (with the same warm states).

    Args:
        values: 1-D array of parameter values (finite floats).
        task: ``task(value, warm) -> (samples, state)`` or ``(samples, state, info)``:
            ``samples`` a 1-D array, ``state`` a numeric array or None, ``info`` a
            JSON-ready dict (stored in the point's checkpoint as ``info``, JSON text; a
            checkpoint without it loads with info None); ``warm`` is the state of the
            previous point of the same chunk, or None at a chunk start or with
            ``warm_start=False``. For process pools
            it must be picklable: a module-level function or a functools.partial of one.
        checkpoint_dir: Folder of this sweep's checkpoints (created if missing). It must
            be on a file system the workers share.
        executor: Any concurrent.futures-compatible executor whose ``submit`` returns
            concurrent.futures.Future objects (ProcessPoolExecutor, ThreadPoolExecutor,
            a Dask ``client.get_executor()``, ancfpipe.cluster's). None: the current one
            (``with ancfpipe.pool.using(executor):``), else a ProcessPoolExecutor with
            os.cpu_count() workers, created and shut down here. An executor's
            ``_max_workers`` sets the default ``n_chunks``; its ``end()``, if it has one,
            is called on an interrupt or a failed chunk, as the owned pool's workers are
            ended.
        n_chunks: Number of contiguous chunks (default: the executor's worker count, else
            os.cpu_count()). Resuming with other chunks changes which points start cold.
        warm_start: Pass the neighbour's state as ``warm``.
        progress: ``progress(done, total)`` called in the parent as points finish.
        key: Identity of the sweep, e.g. :func:`sweep_key`; stored in manifest.json with
            ``values``. A folder holding another sweep raises ValueError.
        cost: Relative cost of each value (positive); chunks are cut at equal total cost so
            that the workers finish together (e.g. omega sweeps: low omega costs more).
        with_info: The task returns ``info`` for every point; a checkpoint without it
            (written by a version whose task did not) is computed again.
        label: The name on the progress bar (progress.Bar: drawn inside
            ``progress.showing()``, as the command line does unless ``-q``; its ETA weights
            the points by ``eta_cost``, else by ``cost``, chunk by chunk).
        eta_cost: Relative cost of each value for the ETA only (positive), where a closer
            model than ``cost`` is known that must not move the chunks' cuts (which set
            where warm starts begin, and so the results).

    Returns:
        The SweepResult in the order of ``values``.

    Raises:
        ValueError: Bad ``values`` or a checkpoint folder belonging to another sweep.
        KeyboardInterrupt: Re-raised after cancelling queued chunks; finished points stay
            on disk. The owned pool's workers are ended at once (the points in progress are
            dropped), and the folder then holds the finished points only. A caller's
            executor's running chunks stop before their next point (a ``.stop-*`` marker
            file in checkpoint_dir, removed by the next run). A task error propagates the
            same way, noting the point index.

    Concurrent runs: one process at a time runs a sweep in ``checkpoint_dir`` (a flock on
    ``checkpoint_dir/lock``, released by the kernel if the process dies). Another process
    started on the same folder waits (its ``progress`` follows the points appearing on disk),
    then loads the finished points and computes only those still missing, so every point is
    computed once and both return the whole result. Waiting, rather than splitting the
    points between the processes, keeps every warm-start chain as one run would make it
    (the same result whoever computes it) and a process already uses all its workers.
    """
    vals = _prepare_values(values)
    folder = Path(checkpoint_dir)
    folder.mkdir(parents=True, exist_ok=True)
    # the workers get the folder's real path: reached through a link (the output folder's
    # staging links its lasting checkpoints), it would break when the link goes, and a
    # worker still running would write its point into a staging folder made again
    folder = folder.resolve()
    if executor is None:  # the block's executor (pool.using: the command line's --dask)
        executor = pools.current()
    workers = pools.slots(executor)
    chunk_count = max(1, min(int(n_chunks or workers), max(vals.size, 1)))
    weights = None
    if cost is not None:
        weights = np.asarray(cost, dtype=float)
        if weights.shape != vals.shape or not np.all(weights > 0):
            raise ValueError("cost must give one positive number per value")
    bar_weights = weights if eta_cost is None else np.asarray(eta_cost, dtype=float)
    with progressbar.bar(label, vals.size, bar_weights) as bar:
        reporter = _Reporter(progress, vals.size, folder, bar)
        # one process at a time; a second one waits (showing the first one's progress) and
        # then finds the finished points on disk: every point is computed once
        with atomic.lock(folder / LOCK, waiting=lambda holder: reporter.report(poll=True)):
            _check_or_write_manifest(folder, vals, key)
            _remove_stale_stop_files(folder)
            done = _load_finished(folder, vals, with_info)
            chunks = _plan_chunks(vals, chunk_count, done, weights)
            reporter.start(sorted(done), chunks, min(workers, max(len(chunks), 1)))
            # without an executor, one chunk or one core runs here; an executor given (a
            # cluster's) is always used, even for one chunk: its workers may be elsewhere
            if executor is None and (len(chunks) <= 1 or workers <= 1):
                fresh = _run_in_process(task, folder, chunks, warm_start, reporter, with_info)
            else:
                fresh = _run_with_executor(task, folder, chunks, warm_start, executor,
                                           reporter, with_info)
    for index, samples, state, info in fresh:
        done[index] = (samples, state, info)
    return SweepResult(
        values=vals,
        samples=[done[i][0] for i in range(vals.size)],
        states=[done[i][1] for i in range(vals.size)],
        info=[done[i][2] for i in range(vals.size)],
    )


def _run_with_executor(
    task: Task,
    folder: Path,
    chunks: Sequence[_Chunk],
    warm_start: bool,
    executor: cf.Executor | None,
    reporter: _Reporter,
    with_info: bool = False,
) -> list[PointResult]:
    """Run the chunks on ``executor`` (ended by its ``end()``, if it has one, on an
    interrupt), or on an owned process pool that is shut down after."""
    if executor is not None:
        return _run_parallel(task, folder, chunks, warm_start, executor, reporter,
                             end=getattr(executor, "end", None), with_info=with_info)
    pool = pools.process_pool(min(pools.workers(), len(chunks)))
    try:
        results = _run_parallel(task, folder, chunks, warm_start, pool, reporter,
                                end=lambda: pools.end(pool), with_info=with_info)
    except BaseException:
        pools.end(pool)
        raise
    pool.shutdown(wait=True)
    return results
