# SPDX-License-Identifier: MIT
"""Progress of long jobs on stderr: a bar with points done, rate and ETA.

A job (a sweep's points, a continuation's branch) makes a ``Bar`` with ``bar(label, total,
weights)`` and tells it what has finished. Nothing is drawn unless a block has asked for it
(``with progress.showing():``; the command line does, unless ``-q``): a library call stays
silent, while the bar still keeps its counts (``Bar.eta``, read by bench/bench_eta.py). On a
terminal the bar is tqdm's, redrawn at most every ``MIN_INTERVAL`` seconds; on anything else
(a log file, a pipe, CI) a plain line every ``LINE_INTERVAL`` seconds and one at the end.

The ETA weights the points (``weights``: the cost model's relative cost per point, e.g. a
forced sweep's time steps, more at high omega): remaining time = elapsed time x (weight
still to do) / (weight done in this run), per chunk when the job says how its points are
cut into sequential chunks (``Bar.eta``: a sweep ends with its slowest chunk, and each
chunk's points cost alike per unit of weight, its neighbours' parameters being near).
Points found finished at the start (checkpoints of an earlier run) count as done but took no
time of this one, so they are left out of the rate.
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from typing import IO

import numpy as np

#: Seconds between two redraws of a terminal bar.
MIN_INTERVAL = 0.5
#: Seconds between two plain progress lines when stderr is not a terminal.
LINE_INTERVAL = 5.0

#: The stream and line interval set by ``showing`` (None: nothing is drawn).
_SHOWING: list[tuple[IO[str], float] | None] = [None]
#: Bars drawn on a terminal now (``echo`` writes above them).
_OPEN: list[object] = []


@contextlib.contextmanager
def showing(stream: IO[str] | None = None, interval: float = LINE_INTERVAL
            ) -> Iterator[None]:
    """Draw the bars of the jobs run inside the block on ``stream`` (default sys.stderr).

    Args:
        stream: Where the bars go; a terminal gets a tqdm bar, anything else a plain line
            every ``interval`` seconds.
        interval: Seconds between the plain lines (s, > 0).
    """
    previous, _SHOWING[0] = _SHOWING[0], (stream or sys.stderr, float(interval))
    try:
        yield
    finally:
        _SHOWING[0] = previous


def active() -> bool:
    """True inside a ``showing`` block."""
    return _SHOWING[0] is not None


def echo(text: str, stream: IO[str] | None = None) -> None:
    """Print one line on ``stream`` (default sys.stderr) above any bar being drawn there."""
    out = stream or sys.stderr
    if _OPEN:
        from tqdm import tqdm

        tqdm.write(text, file=out)
    else:
        print(text, file=out, flush=True)


def clock(seconds: float | None) -> str:
    """A duration as h:mm:ss or m:ss ('?' when unknown)."""
    if seconds is None or not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    h, m = divmod(s, 3600)
    m, s = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Bar:
    """A job's points done, rate and weighted ETA; drawn only inside ``showing``.

    Attributes:
        label: What the job is ("bifurcation", "limit cycle").
        total: Number of points.
        weights: Relative cost per point (positive), or None (all equal).
    """

    def __init__(self, label: str, total: int, weights: Sequence[float] | None = None,
                 unit: str = "points"):
        self.label, self.total, self.unit = label, int(total), unit
        w = np.ones(self.total) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (self.total,) or not np.all(w > 0):
            raise ValueError("weights must give one positive number per point")
        self.weights = w
        self.done: set[int] = set()
        self.known: set[int] = set()
        self.finished_at: dict[int, float] = {}
        self.chunks: list[list[int]] | None = None
        self.workers = 1
        self.t0 = time.monotonic()
        self.fraction_fresh = 0.0  # weight done in this run / total weight
        self.by_fraction = False  # advance(): a job of unknown length (a continuation)
        self._tqdm = None
        self._last_line = -math.inf
        self._closed = False
        showing_now = _SHOWING[0]
        self.stream, self.interval = showing_now if showing_now else (None, LINE_INTERVAL)
        if self.stream is not None and _isatty(self.stream):
            from tqdm import tqdm  # a terminal only

            self._tqdm = tqdm(total=self.total, desc=label, file=self.stream, unit="pt",
                              mininterval=MIN_INTERVAL, dynamic_ncols=True, leave=True,
                              bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/"
                                         "{total_fmt} " + unit + " [{elapsed}{postfix}]")
            _OPEN.append(self._tqdm)

    def start(self, known: Iterable[int] = (), chunks: Sequence[Sequence[int]] | None = None,
              workers: int = 1) -> None:
        """The points already finished before any work (checkpoints); starts the clock.

        Args:
            known: Indices finished before this run.
            chunks: The points still to do, as the jobs that compute them in order (a
                sweep's chunks, each on one worker); None: one pool of points.
            workers: How many of the chunks run at once.
        """
        self.known = {int(i) for i in known if 0 <= int(i) < self.total}
        self.done = set(self.known)
        self.chunks = [list(map(int, c)) for c in chunks] if chunks else None
        self.workers = max(1, int(workers))
        self.t0 = time.monotonic()
        self._draw(force=True)

    def update(self, finished: Iterable[int]) -> None:
        """Points finished so far (indices; any already told are ignored), then redraw."""
        new = {int(i) for i in finished if 0 <= int(i) < self.total} - self.done
        if new:
            now = time.monotonic()
            self.finished_at.update(dict.fromkeys(new, now))
            self.done |= new
            fresh = np.fromiter(self.done - self.known, dtype=int)
            self.fraction_fresh = float(self.weights[fresh].sum() / self.weights.sum())
        self._draw(count=len(new))

    def advance(self, fraction: float, points: int) -> None:
        """A job of unknown length (a continuation): ``fraction`` of it done (0..1, by its
        parameter) in ``points`` points so far."""
        self.fraction_fresh = min(max(float(fraction), 0.0), 1.0)
        self.by_fraction = True
        count = max(int(points), 0) - len(self.done)
        self.done |= set(range(len(self.done), len(self.done) + max(count, 0)))
        self._draw(count=max(count, 0))

    def elapsed(self) -> float:
        """Seconds since ``start`` (or since the bar was made)."""
        return time.monotonic() - self.t0

    def rate(self) -> float:
        """Points finished in this run per second."""
        t = self.elapsed()
        return (len(self.done) - len(self.known)) / t if t > 0 else 0.0

    def eta(self) -> float | None:
        """Estimated seconds left (None before the first point of this run).

        With chunks (``start``): each chunk's own time per unit of weight (its points
        run in order on one worker, from the start of the run to its latest point) times
        its weight left, less the time already spent on its current point; the job ends
        with the slowest chunk, or later if more chunks remain than workers:
        max(max_c left_c, sum_c left_c / workers). A chunk without a point yet takes the
        mean rate of the others. Without chunks: elapsed x weight left / weight done in
        this run.
        """
        if self.chunks:
            return self._chunk_eta()
        done_w = self.fraction_fresh
        known_w = float(self.weights[list(self.known)].sum() / self.weights.sum()) \
            if self.known else 0.0
        left = max(1.0 - known_w - done_w, 0.0)
        if done_w <= 0.0:
            return None
        return self.elapsed() * left / done_w

    def _chunk_eta(self) -> float | None:
        now = time.monotonic()
        rates, left = [], []
        for chunk in self.chunks:
            finished = [i for i in chunk if i in self.done]
            w_left = float(self.weights[[i for i in chunk if i not in self.done]].sum())
            if not finished:
                rates.append(None)
                left.append((w_left, self.t0))
                continue
            last = max(self.finished_at.get(i, self.t0) for i in finished)
            rates.append((last - self.t0) / float(self.weights[finished].sum()))
            left.append((w_left, last))
        known = [r for r in rates if r is not None]
        if not known:
            return None
        mean = sum(known) / len(known)
        rest = [max((mean if r is None else r) * w - (now - since), 0.0) if w > 0 else 0.0
                for r, (w, since) in zip(rates, left)]
        return max(max(rest), sum(rest) / self.workers)

    def text(self) -> str:
        """One plain line: label, points done of total, rate, elapsed and ETA."""
        n = len(self.done)
        if self.by_fraction:  # a continuation: its points, the way done by its parameter
            done = f"{n} {self.unit} ({100.0 * self.fraction_fresh:.0f} % of the way)"
        else:
            done = f"{n}/{self.total} {self.unit} ({100.0 * n / max(self.total, 1):.0f} %)"
        return (f"{self.label}: {done}, "
                f"{self.rate():.3g} {self.unit}/s, {clock(self.elapsed())} elapsed, "
                f"ETA {clock(self.eta())}")

    def close(self) -> None:
        """Finish the bar (a last plain line off a terminal)."""
        if self._closed:
            return
        self._closed = True
        if self._tqdm is not None:
            self._tqdm.set_postfix_str(f"{self.rate():.3g} {self.unit}/s", refresh=False)
            self._tqdm.close()
            _OPEN.remove(self._tqdm)
        elif self.stream is not None:
            print(self.text(), file=self.stream, flush=True)

    def __enter__(self) -> Bar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _draw(self, count: int = 0, force: bool = False) -> None:
        if self._tqdm is not None:
            self._tqdm.set_postfix_str(f"{self.rate():.3g} {self.unit}/s, ETA "
                                       f"{clock(self.eta())}", refresh=False)
            now = time.monotonic()
            if count:
                self._tqdm.update(count)  # redraws at most every MIN_INTERVAL
                self._last_line = now
            elif force or now - self._last_line >= MIN_INTERVAL:  # the clock and ETA move
                self._last_line = now
                self._tqdm.refresh()
            return
        if self.stream is None:
            return
        now = time.monotonic()
        if force or now - self._last_line >= self.interval:
            self._last_line = now
            print(self.text(), file=self.stream, flush=True)


def bar(label: str, total: int, weights: Sequence[float] | None = None,
        unit: str = "points") -> Bar:
    """A ``Bar`` for a job of ``total`` points (drawn inside ``showing`` only)."""
    return Bar(label, total, weights, unit)


def _isatty(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
