# SPDX-License-Identifier: MIT
"""Reference geometry of a planar pipe: straight and arc segments meshed into ANCF elements."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError

# Sub-chords per curved element used by the self-intersection check.
_ARC_SUBCHORDS = 4


def unit_vector(angle: float) -> tuple[float, float]:
    """Return (cos, sin) of an angle in degrees, exact at multiples of 90 degrees.

    Args:
        angle: Angle in degrees, measured counter-clockwise from +X.

    Returns:
        The unit vector (cos angle, sin angle).
    """
    a = math.fmod(float(angle), 360.0)
    quarter = round(a / 90.0)
    rest = a - 90.0 * quarter
    if rest == 0.0:
        c, s = 1.0, 0.0
    else:
        c, s = math.cos(math.radians(rest)), math.sin(math.radians(rest))
    return [(c, s), (-s, c), (-c, -s), (s, -c)][quarter % 4]


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _check_positive(value: object, field: str, what: str) -> float:
    if not _is_real(value) or not math.isfinite(value) or value <= 0:
        raise InputError(field, f"must be a finite number > 0, got {value!r}",
                         f"give a positive {what}")
    return float(value)


def _check_elements(value: object) -> int:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
        raise InputError("elements", f"must be an integer >= 1, got {value!r}",
                         "give e.g. elements = 4")
    return int(value)


@dataclass(frozen=True)
class Straight:
    """Straight segment.

    Attributes:
        length: Segment length (length unit of the scene).
        elements: Number of elements the segment is divided into (>= 1).
    """

    length: float
    elements: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", _check_positive(self.length, "length", "segment length"))
        object.__setattr__(self, "elements", _check_elements(self.elements))

    @property
    def arc_length(self) -> float:
        """Length of the segment along its centreline."""
        return self.length

    def scaled(self, factor: float) -> Straight:
        """Return the segment with its length multiplied by ``factor``."""
        return Straight(self.length * factor, self.elements)


@dataclass(frozen=True)
class Arc:
    """Circular arc segment.

    Attributes:
        radius: Bend radius (length unit of the scene).
        angle: Turning angle in degrees; positive turns counter-clockwise, 0 < |angle| < 360.
        elements: Number of elements the segment is divided into (>= 1).
    """

    radius: float
    angle: float
    elements: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _check_positive(self.radius, "radius", "bend radius"))
        angle = self.angle
        if not _is_real(angle) or not math.isfinite(angle) or angle == 0 or abs(angle) >= 360:
            raise InputError(
                "angle", f"must be a number with 0 < |angle| < 360 degrees, got {angle!r}",
                "give the signed turning angle in degrees (positive turns counter-clockwise)",
            )
        object.__setattr__(self, "angle", float(angle))
        object.__setattr__(self, "elements", _check_elements(self.elements))

    @property
    def arc_length(self) -> float:
        """Length of the segment along its centreline."""
        return self.radius * abs(math.radians(self.angle))

    def scaled(self, factor: float) -> Arc:
        """Return the segment with its radius multiplied by ``factor``."""
        return Arc(self.radius * factor, self.angle, self.elements)


Segment = Straight | Arc


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Pipe:
    """Meshed reference configuration; element e joins node e and node e + 1.

    Attributes:
        nodes: (n_nodes, 4) reference nodal coordinates [x, y, tx, ty] with unit tangents.
        element_length: (n_el,) exact arc length of each element.
        curved: (n_el,) True where the element belongs to an arc.
        segment: (n_el,) index of the segment each element belongs to.
        segments: The segments the pipe was built from, in order.
    """

    nodes: np.ndarray
    element_length: np.ndarray
    curved: np.ndarray
    segment: np.ndarray
    segments: tuple[Segment, ...]

    def __post_init__(self) -> None:
        nodes = np.asarray(self.nodes, dtype=float)
        n_el = nodes.shape[0] - 1
        if nodes.ndim != 2 or nodes.shape[1] != 4 or n_el < 1:
            raise ValueError(f"Pipe.nodes must have shape (n_nodes >= 2, 4), got {nodes.shape}")
        object.__setattr__(self, "nodes", _readonly(nodes))
        for name, dtype in (("element_length", float), ("curved", bool), ("segment", int)):
            value = np.asarray(getattr(self, name), dtype=dtype)
            if value.shape != (n_el,):
                raise ValueError(f"Pipe.{name} must have shape ({n_el},), got {value.shape}")
            object.__setattr__(self, name, _readonly(value))
        object.__setattr__(self, "segments", tuple(self.segments))

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        """Number of elements."""
        return self.nodes.shape[0] - 1

    @property
    def n_coords(self) -> int:
        """Number of global nodal coordinates (4 per node)."""
        return 4 * self.n_nodes

    @property
    def total_length(self) -> float:
        """Total centreline length."""
        return math.fsum(self.element_length)

    @property
    def tip_node(self) -> int:
        """Index of the last node."""
        return self.n_nodes - 1

    def reference_coordinates(self) -> np.ndarray:
        """Return the global reference coordinates q0, shape (4 n_nodes,); node i at 4i..4i+3."""
        return self.nodes.reshape(-1).copy()

    def element_dofs(self) -> np.ndarray:
        """Return (n_el, 8) global coordinate indices of each element, [4e, ..., 4e + 7]."""
        return 4 * np.arange(self.n_elements, dtype=np.intp)[:, None] + np.arange(8, dtype=np.intp)

    def element_reference(self) -> np.ndarray:
        """Return (n_el, 9): each element's q0 (node a then node b, [x, y, tx, ty]) and length."""
        return np.hstack([self.nodes[:-1], self.nodes[1:], self.element_length[:, None]])

    def segment_end_nodes(self) -> list[int]:
        """Return the index of the last node of every segment (the final entry is the tip)."""
        return [int(np.flatnonzero(self.segment == s)[-1]) + 1 for s in range(len(self.segments))]

    def scaled(self, factor: float) -> Pipe:
        """Return the pipe with all lengths multiplied by ``factor`` (> 0); tangents unchanged."""
        factor = _check_positive(factor, "factor", "scale factor")
        nodes = self.nodes.copy()
        nodes[:, :2] *= factor
        return Pipe(
            nodes=nodes,
            element_length=self.element_length * factor,
            curved=self.curved,
            segment=self.segment,
            segments=tuple(s.scaled(factor) for s in self.segments),
        )


def _straight_points(p0: tuple[float, float], heading: float, seg: Straight, fractions):
    """Positions and tangents at the given fractions (0..1) of a straight segment."""
    tx, ty = unit_vector(heading)
    s = seg.length * np.asarray(fractions, dtype=float)
    xy = np.column_stack([p0[0] + s * tx, p0[1] + s * ty])
    return xy, np.tile([tx, ty], (len(s), 1))


def _arc_points(p0: tuple[float, float], heading: float, seg: Arc, fractions):
    """Positions and tangents at the given fractions (0..1) of an arc, exact on the circle."""
    sign = 1.0 if seg.angle > 0 else -1.0
    t0x, t0y = unit_vector(heading)
    cx, cy = p0[0] - sign * seg.radius * t0y, p0[1] + sign * seg.radius * t0x
    xy, tangents = [], []
    for f in fractions:
        tx, ty = unit_vector(heading + seg.angle * float(f))
        xy.append((cx + sign * seg.radius * ty, cy - sign * seg.radius * tx))
        tangents.append((tx, ty))
    xy, tangents = np.array(xy), np.array(tangents)
    xy[0] = p0  # the first point is the previous end, exactly
    return xy, tangents


def _segment_points(p0, heading, seg, fractions):
    if isinstance(seg, Straight):
        return _straight_points(p0, heading, seg, fractions)
    return _arc_points(p0, heading, seg, fractions)


def _check_pair(value: object, field: str) -> tuple[float, float]:
    try:
        x, y = value
    except (TypeError, ValueError):
        raise InputError(field, f"must be a pair [x, y], got {value!r}",
                         "give two numbers") from None
    if not all(_is_real(v) and math.isfinite(v) for v in (x, y)):
        raise InputError(field, f"must be two finite numbers, got {value!r}",
                         "give e.g. [0.0, 0.0]")
    return float(x), float(y)


def _sub_chords(pipe: Pipe, start, heading) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chords approximating every element: (a, b, element index), sub-divided on arcs."""
    starts, ends, owners = [], [], []
    p0, h, first = start, heading, 0
    for seg in pipe.segments:
        n = seg.elements
        m = 1 if isinstance(seg, Straight) else _ARC_SUBCHORDS
        xy, _ = _segment_points(p0, h, seg, np.arange(n * m + 1) / (n * m))
        starts.append(xy[:-1])
        ends.append(xy[1:])
        owners.append(first + np.arange(n * m) // m)
        p0 = tuple(pipe.nodes[first + n, :2])
        h += seg.angle if isinstance(seg, Arc) else 0.0
        first += n
    return np.vstack(starts), np.vstack(ends), np.concatenate(owners)


def _point_segment_distance(p, a, b):
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.clip(np.einsum("...i,...i->...", p - a, ab) / np.where(denom > 0, denom, 1.0), 0, 1)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segment_distance(a, b, c, d):
    """Distance between segment ab and the segments cd (vectorised over c, d)."""
    o1, o2 = _cross(b - a, c - a), _cross(b - a, d - a)
    o3, o4 = _cross(d - c, a - c), _cross(d - c, b - c)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    dist = np.minimum.reduce([
        _point_segment_distance(c, a, b), _point_segment_distance(d, a, b),
        _point_segment_distance(a, c, d), _point_segment_distance(b, c, d),
    ])
    return np.where(proper, 0.0, dist)


def _check_self_intersection(pipe: Pipe, start, heading) -> None:
    """Raise InputError if two non-adjacent elements cross or touch."""
    a, b, owner = _sub_chords(pipe, start, heading)
    tol = 1e-9 * pipe.total_length
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    for i in range(len(a)):
        cand = np.flatnonzero(owner >= owner[i] + 2)
        cand = cand[np.all((lo[cand] <= hi[i] + tol) & (hi[cand] >= lo[i] - tol), axis=1)]
        if cand.size == 0:
            continue
        dist = _segment_distance(a[i], b[i], a[cand], b[cand])
        hits = cand[dist <= tol]
        if hits.size:
            j = hits[0]
            si, sj = pipe.segment[owner[i]], pipe.segment[owner[j]]
            ki, kj = (type(pipe.segments[k]).__name__.lower() for k in (si, sj))
            x, y = 0.5 * (a[j] + b[j])
            raise InputError(
                "segments",
                f"the pipe crosses itself: segments[{si}] ({ki}) and segments[{sj}] ({kj})"
                f" meet near ({x:.6g}, {y:.6g})",
                "change lengths, radii or angles so that the pipe does not overlap itself",
            )


def build_pipe(
    start: Sequence[float] = (0.0, 0.0),
    heading: float = 0.0,
    segments: Sequence[Segment] = (),
    *,
    end: Sequence[float] | None = None,
) -> Pipe:
    """Chain segments tangent-continuously and mesh them.

    Args:
        start: Position (x, y) of the first node (length unit of the scene).
        heading: Direction of the tangent at the start, degrees counter-clockwise from +X.
        segments: Straight and Arc segments, in order from the start.
        end: Optional expected end position; checked to 1e-9 of the total length.

    Returns:
        The meshed Pipe.

    Raises:
        InputError: Empty chain, bad start/heading/end, a chain ending elsewhere than ``end``,
            or a self-intersecting pipe.
    """
    p0 = _check_pair(start, "start")
    if not _is_real(heading) or not math.isfinite(heading):
        raise InputError("heading", f"must be a finite number (degrees), got {heading!r}",
                         "give e.g. heading = -90.0 (along -Y)")
    segments = tuple(segments)
    if not segments:
        raise InputError("segments", "the chain is empty",
                         "give at least one straight or arc segment")
    for i, seg in enumerate(segments):
        if not isinstance(seg, (Straight, Arc)):
            raise InputError(f"segments[{i}]", f"must be a Straight or an Arc, got {seg!r}",
                             "build segments with Straight(...) or Arc(...)")
    nodes, lengths, curved, owner = [], [], [], []
    here, h = p0, float(heading)
    for s, seg in enumerate(segments):
        n = seg.elements
        xy, tangents = _segment_points(here, h, seg, np.arange(n + 1) / n)
        block = np.hstack([xy, tangents])
        nodes.append(block if s == 0 else block[1:])
        lengths += [seg.arc_length / n] * n
        curved += [isinstance(seg, Arc)] * n
        owner += [s] * n
        here = (float(xy[-1, 0]), float(xy[-1, 1]))
        h += seg.angle if isinstance(seg, Arc) else 0.0
    pipe = Pipe(np.vstack(nodes), np.array(lengths), np.array(curved), np.array(owner), segments)
    if end is not None:
        _check_end(pipe, _check_pair(end, "end"))
    _check_self_intersection(pipe, p0, float(heading))
    return pipe


def _check_end(pipe: Pipe, end: tuple[float, float]) -> None:
    x, y = pipe.nodes[-1, :2]
    gap = math.hypot(x - end[0], y - end[1])
    if gap > 1e-9 * pipe.total_length:
        raise InputError(
            "end", f"the chain ends at ({x:.12g}, {y:.12g}), not at ({end[0]:.12g}, {end[1]:.12g})"
            f" (distance {gap:.3g})", "correct the segments or the expected end point",
        )


def _check_counts(elements: Sequence[int], count: int) -> tuple[int, ...]:
    elements = tuple(elements)
    if len(elements) != count:
        raise InputError("elements", f"must give {count} element counts, got {len(elements)}",
                         f"give one count per segment, e.g. {(4,) * count}")
    return elements


def _check_turn(turn: int) -> float:
    if turn not in (1, -1) or isinstance(turn, bool):
        raise InputError("turn", f"must be +1 or -1, got {turn!r}",
                         "use +1 to turn counter-clockwise, -1 clockwise")
    return float(turn)


def straight_pipe(
    length: float = 1.0, elements: int = 12, heading: float = -90.0,
    start: Sequence[float] = (0.0, 0.0),
) -> Pipe:
    """Straight pipe of ``length`` from ``start`` along ``heading`` (degrees)."""
    return build_pipe(start, heading, [Straight(length, elements)])


def l_pipe(
    L1: float, R: float, L2: float, elements: Sequence[int] = (4, 4, 4),
    heading: float = -90.0, turn: int = +1, start: Sequence[float] = (0.0, 0.0),
) -> Pipe:
    """Straight L1, 90 degree bend of radius R (turn +1: counter-clockwise), straight L2."""
    n = _check_counts(elements, 3)
    sign = _check_turn(turn)
    segments = [Straight(L1, n[0]), Arc(R, 90.0 * sign, n[1]), Straight(L2, n[2])]
    return build_pipe(start, heading, segments)


def u_pipe(
    L1: float, R: float, L2: float, elements: Sequence[int] = (4, 4, 4),
    heading: float = -90.0, turn: int = +1, start: Sequence[float] = (0.0, 0.0),
) -> Pipe:
    """Straight L1, 180 degree bend of radius R, straight L2 running back parallel to the first."""
    n = _check_counts(elements, 3)
    sign = _check_turn(turn)
    segments = [Straight(L1, n[0]), Arc(R, 180.0 * sign, n[1]), Straight(L2, n[2])]
    return build_pipe(start, heading, segments)


def z_pipe(
    L1: float, R: float, Lmid: float, R2: float, L2: float,
    elements: Sequence[int] = (4, 4, 4, 4, 4), heading: float = -90.0, turn: int = +1,
    start: Sequence[float] = (0.0, 0.0),
) -> Pipe:
    """Straight L1, bend R of 90 degrees (sense ``turn``), straight Lmid, opposite bend R2, L2."""
    n = _check_counts(elements, 5)
    sign = _check_turn(turn)
    return build_pipe(start, heading, [
        Straight(L1, n[0]), Arc(R, 90.0 * sign, n[1]), Straight(Lmid, n[2]),
        Arc(R2, -90.0 * sign, n[3]), Straight(L2, n[4]),
    ])


def j_pipe(
    L1: float, R: float, angle: float = 180.0, elements: Sequence[int] = (4, 4),
    heading: float = -90.0, start: Sequence[float] = (0.0, 0.0),
) -> Pipe:
    """Straight L1 followed by an arc of radius R turning ``angle`` degrees (signed)."""
    n = _check_counts(elements, 2)
    return build_pipe(start, heading, [Straight(L1, n[0]), Arc(R, angle, n[1])])


def paper_l_pipe(elements_per_segment: int = 4) -> Pipe:
    """The paper's L-pipe: L1 = L2 = pi R / 2 = 1/3 (total 1), from (0, 0) along -Y, bend +90."""
    n = elements_per_segment
    third = 1.0 / 3.0
    return l_pipe(third, 2.0 / (3.0 * math.pi), third, elements=(n, n, n), heading=-90.0, turn=+1)
