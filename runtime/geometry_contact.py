# SPDX-License-Identifier: MIT
"""Self-contact of a chain of segments: crossings and touching parts, from chords that sample
the segments (geometry._pieces), with a grid of cells so that only near pairs are compared.
Lengths in the scene's unit."""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError


def _closest(a, b, c, d):
    """Distance between the segments ab and cd (arrays (..., 2)) and a point between them.

    Returns (distance, point, proper): point is the middle of the closest pair of points (the
    intersection where the segments cross), proper is True where they cross at interior points.
    """
    o1, o2 = _cross(b - a, c - a), _cross(b - a, d - a)
    o3, o4 = _cross(d - c, a - c), _cross(d - c, b - c)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    candidates = [(c, a, b), (d, a, b), (a, c, d), (b, c, d)]
    dist, point = None, None
    for p, e, f in candidates:
        q = _project(p, e, f)
        dq = np.linalg.norm(p - q, axis=-1)
        mq = 0.5 * (p + q)
        if dist is None:
            dist, point = dq, mq
        else:
            closer = dq < dist
            dist, point = np.where(closer, dq, dist), np.where(closer[..., None], mq, point)
    t = o1 / np.where(proper, o1 - o2, 1.0)  # crossing at c + t (d - c) where proper
    point = np.where(proper[..., None], c + t[..., None] * (d - c), point)
    return np.where(proper, 0.0, dist), point, proper


def _project(p, a, b):
    """Closest point to p on the segment ab (arrays (..., 2))."""
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.clip(np.einsum("...i,...i->...", p - a, ab) / np.where(denom > 0, denom, 1.0), 0, 1)
    return a + t[..., None] * ab


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _near_pairs(mid: np.ndarray, cell: float, max_pairs: int):
    """Yield blocks of index pairs (i, j), i < j, whose midpoints lie in neighbouring cells.

    A uniform grid of square cells of side ``cell`` (a spatial hash): every pair of points
    closer than ``cell`` is yielded once, in increasing i; the work is proportional to the
    number of points and of pairs yielded, each block holding about ``max_pairs`` pairs.
    """
    ij = np.floor((mid - mid.min(axis=0)) / cell).astype(np.int64)
    width = int(ij[:, 1].max()) + 3
    key = (ij[:, 0] + 1) * width + ij[:, 1] + 1
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    ranges = []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            k = key + dx * width + dy
            ranges.append((np.searchsorted(sorted_key, k, "left"),
                           np.searchsorted(sorted_key, k, "right")))
    cum = np.cumsum(sum(hi - lo for lo, hi in ranges))
    # sorted, so repeats are neighbours (np.unique would import numpy.ma: 22 ms of a run)
    cuts = np.searchsorted(cum, np.arange(max_pairs, cum[-1], max_pairs), "right")
    cuts = cuts[np.r_[True, cuts[1:] != cuts[:-1]]] if cuts.size else cuts
    for block in np.split(np.arange(len(mid)), cuts):
        if block.size == 0:
            continue
        i_all, j_all = [], []
        for lo, hi in ranges:
            n = hi[block] - lo[block]
            i = np.repeat(block, n)
            first = np.repeat(lo[block] - np.cumsum(n) + n, n)
            j = order[first + np.arange(n.sum())]
            i_all.append(i)
            j_all.append(j)
        i, j = np.concatenate(i_all), np.concatenate(j_all)
        keep = j > i
        yield i[keep], j[keep]


def _kind(seg: object) -> str:
    """'straight', 'arc' or 'spline' for a geometry.Straight, Arc or Spline."""
    return type(seg).__name__.lower()


def _where(point: np.ndarray, scale: float) -> str:
    """'near (x, y)' with round-off below 1e-12 of ``scale`` shown as 0."""
    x, y = (0.0 if abs(v) < 1e-12 * scale else float(v) for v in point)
    return f"near ({x:.6g}, {y:.6g})"


def _check_self_contact(segments, pieces, total_length: float, gap: float, gap_reason: str,
                        ) -> None:
    """Raise InputError if the pipe crosses itself or two non-adjacent parts touch.

    Crossing: two pieces that are not neighbours in the chain meet (distance <= 1e-9 of the
    total length, or a proper crossing). Touching: two pieces more than pi gap / 2 apart along
    the pipe come closer than ``gap``. Nearer parts are exempt: on any bend of radius >= gap / 2
    two points pi gap / 2 apart along the pipe are at least gap apart (Schur's comparison with
    a half circle of diameter gap), so only a pipe that turns back onto itself is refused.
    A spline is not exempt from the crossing test: a curve through points can loop within
    pi gap / 2 of its own length.
    """
    a, b, s0, s1, owner = pieces
    exempt = np.array([_kind(seg) != "spline" for seg in segments])
    meet = 1e-9 * total_length
    apart = 0.5 * math.pi * gap
    crossing, touching = None, None
    mid = 0.5 * (a + b)
    longest = float(np.max(np.linalg.norm(b - a, axis=1)))
    for i, j in _near_pairs(mid, gap + longest, 200_000):
        # One segment (a straight run, or an arc of less than a full turn) cannot cross
        # itself, nor touch itself nearer than ``apart`` along it: skip those pairs.
        sep = s0[j] - s1[i]
        other = (owner[i] != owner[j]) | (sep > apart) | ~exempt[owner[i]]
        i, j, sep = i[other], j[other], sep[other]
        dist, _, proper = _closest(a[i], b[i], a[j], b[j])
        hit = (j >= i + 2) & (proper | (dist <= meet))
        if hit.any():
            k = np.flatnonzero(hit)
            k = k[np.lexsort((j[k], i[k]))[0]]
            crossing = (i[k], j[k])
            break
        near = (sep > apart) & (dist < gap)
        if near.any():
            k = np.flatnonzero(near)
            k = k[np.argmin(dist[k])]
            if touching is None or dist[k] < touching[2]:
                touching = (i[k], j[k], float(dist[k]))
    if crossing is None and touching is None:
        return
    i, j = crossing if crossing is not None else touching[:2]
    dist, point, _ = _closest(a[i], b[i], a[j], b[j])
    si, sj = int(owner[i]), int(owner[j])
    names = (f"segments[{si}] ({_kind(segments[si])}) and segments[{sj}] "
             f"({_kind(segments[sj])})")
    where = _where(point, total_length)
    if crossing is not None:
        raise InputError(
            "segments", f"the pipe crosses itself: {names} meet {where}",
            "change lengths, radii or angles so that the pipe does not overlap itself",
        )
    raise InputError(
        "segments",
        f"the pipe touches itself: {names} come within {float(dist):.3g} of each other {where},"
        f" closer than the smallest allowed gap {gap:.3g} ({gap_reason})",
        f"open that gap to at least {gap:.3g} by changing lengths, radii or angles",
    )
