# SPDX-License-Identifier: MIT
"""Atomic writes: of one file, of a set of files into a folder, and a lock on a folder.

One file (:func:`write`): a temporary name in the same folder, fsync, then os.replace. A
reader (or a resumed run) sees either the old file or the whole new one, never a half-written
result, even if the process is killed mid-write.

A set of files (:func:`staging_folder`, :func:`commit`, :func:`recover`): written into a
hidden staging folder inside the target folder, then moved in with the manifest (the file
that names the set) last; the files a former manifest named and the new set does not hold
are removed. A reader that finds the manifest finds exactly the files it names, all of one
set. A process killed before the commit leaves only its hidden staging folder (removed by the
next :func:`recover`); killed during the commit, a hidden commit folder that :func:`recover`
completes. The commit itself holds SIGINT back until it has finished.

A lock (:func:`lock`): ``fcntl.flock`` on a lock file, released by the kernel when its holder
dies (even by SIGKILL), so a lock never outlives its process.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np

#: Prefixes of the hidden folders of a set of files: being written, being committed.
STAGING_PREFIX, COMMIT_PREFIX = ".ancfpipe-staging-", ".ancfpipe-commit-"
_JOURNAL = ".commit.json"  # in a commit folder: the files, the manifest, the stale names


# --------------------------------------------------------------------------- one file


def write(path: str | os.PathLike, fill: Callable[[BinaryIO], None]) -> Path:
    """Write ``path`` through ``fill(handle)`` atomically; creates the parent folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(4).hex()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as handle:
            fill(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Atomically write bytes."""
    return write(path, lambda handle: handle.write(data))


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Atomically write UTF-8 text."""
    return write_bytes(path, text.encode("utf-8"))


def save_npz(path: str | os.PathLike, arrays: Mapping[str, np.ndarray]) -> Path:
    """Atomically write an uncompressed .npz archive."""
    return write(path, lambda handle: np.savez(handle, **arrays))


# --------------------------------------------------------------------------- lock

_HELD: set[int] = set()  # descriptors of the locks this process holds


def _close_held_locks() -> None:
    """In a forked child (e.g. a process-pool worker): drop its copies of the lock
    descriptors, so that the lock stays tied to the life of the process that took it."""
    for fd in _HELD:
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD.clear()


os.register_at_fork(after_in_child=_close_held_locks)


def _holder(fd: int) -> str:
    """The pid written into a lock file by its holder, or "unknown"."""
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return "unknown"
    return text if text.isdigit() else "unknown"


@contextlib.contextmanager
def lock(path: str | os.PathLike, waiting: Callable[[str], None] | None = None,
         poll: float = 0.5) -> Iterator[None]:
    """Hold an exclusive lock on the file ``path`` for the with-block.

    The file is created, holds the holder's pid and is removed on release. While another
    process holds it, ``waiting(holder_pid)`` is called, then again every ``poll`` seconds
    until the lock is free; Ctrl-C stops the wait. Forked children (process-pool workers)
    do not hold the lock.
    """
    path = Path(path)
    fd = _acquire(path, waiting, poll)
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)  # while still held: a waiter then finds a stale inode and retries
        _HELD.discard(fd)
        os.close(fd)


def _acquire(path: Path, waiting: Callable[[str], None] | None, poll: float) -> int:
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        try:
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if waiting is not None:
                        waiting(_holder(fd))
                    time.sleep(poll)
            try:  # the previous holder may have removed the file after we opened it
                current = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                current = False
            if current:
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
                _HELD.add(fd)
                return fd
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)


# --------------------------------------------------------------------------- set of files


def staging_folder(folder: str | os.PathLike) -> Path:
    """A new hidden, empty folder inside ``folder`` to write a set of files into."""
    path = Path(folder) / f"{STAGING_PREFIX}{os.getpid()}-{os.urandom(4).hex()}"
    path.mkdir()
    return path


def _plain(name: str) -> bool:
    """A relative path inside the folder that is neither hidden nor climbs out of it."""
    parts = Path(name).parts
    return bool(parts) and not Path(name).is_absolute() and not any(
        p in ("", ".", "..") or p.startswith(".") for p in parts)


def commit(folder: str | os.PathLike, staging: str | os.PathLike, files: Sequence[str],
           manifest: str, stale: Iterable[str] = ()) -> None:
    """Move ``files`` (names relative to ``staging``, ``manifest`` among them) into
    ``folder`` as one set, and remove ``stale`` (names of an earlier set) that it does not hold.

    Order: the old manifest is removed first, then the stale files, then the new files are
    moved in, the manifest last, and the folder is fsynced. SIGINT is held back meanwhile.
    """
    folder, staging = Path(folder), Path(staging)
    names = list(dict.fromkeys(files))
    if manifest not in names or not all(_plain(n) for n in names):
        raise ValueError(f"bad file set {names!r} (manifest {manifest!r})")
    journal = {"files": [n for n in names if n != manifest], "manifest": manifest,
               "stale": sorted(n for n in set(stale) - set(names) if _plain(n))}
    with _interrupts_held():
        write_text(staging / _JOURNAL, json.dumps(journal))
        target = folder / f"{COMMIT_PREFIX}{os.getpid()}-{os.urandom(4).hex()}"
        os.replace(staging, target)  # from here on the commit completes, if need be by recover()
        _finish(folder, target)


def _journal(pending: Path) -> dict | None:
    """The journal of a commit folder, or None if missing or unusable."""
    try:
        journal = json.loads((pending / _JOURNAL).read_text(encoding="utf-8"))
        names = [journal["manifest"], *journal["files"], *journal["stale"]]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return journal if all(isinstance(n, str) and _plain(n) for n in names) else None


def _finish(folder: Path, pending: Path) -> None:
    """Complete a commit from its folder ``pending`` (idempotent: resumes where it stopped)."""
    journal = _journal(pending)
    manifest = journal["manifest"]
    if os.path.lexists(pending / manifest):  # else the manifest is in: only the cleanup is left
        _unlink(folder / manifest)
        for name in journal["stale"]:
            _unlink(folder / name)
        for name in [*journal["files"], manifest]:
            source = pending / name
            if os.path.lexists(source):
                (folder / name).parent.mkdir(parents=True, exist_ok=True)
                os.replace(source, folder / name)
        _fsync_folder(folder)
    discard(pending)


def recover(folder: str | os.PathLike) -> None:
    """Complete the commits and remove the staging folders left in ``folder`` by processes
    killed part-way. Call it holding the folder's lock (no live writer)."""
    folder = Path(folder)
    for entry in sorted(os.scandir(folder), key=lambda e: e.name):
        if not entry.is_dir(follow_symlinks=False):
            continue
        if entry.name.startswith(COMMIT_PREFIX) and _journal(Path(entry.path)) is not None:
            _finish(folder, Path(entry.path))
        elif entry.name.startswith(COMMIT_PREFIX):  # no usable journal: nothing was moved
            discard(entry.path)
        elif entry.name.startswith(STAGING_PREFIX):
            discard(entry.path)


def discard(staging: str | os.PathLike) -> None:
    """Remove a staging folder and what it holds (symbolic links inside are not followed)."""
    with contextlib.suppress(FileNotFoundError):
        shutil.rmtree(staging)


def _unlink(path: Path) -> None:
    with contextlib.suppress(FileNotFoundError, IsADirectoryError, NotADirectoryError):
        os.unlink(path)


def _fsync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _interrupts_held() -> Iterator[None]:
    """Hold SIGINT back until the block ends, then deliver it (main thread only; elsewhere,
    or under a handler not set from Python, a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.getsignal(signal.SIGINT)
    if previous is None:
        yield
        return
    signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(signal.SIGINT, None)
