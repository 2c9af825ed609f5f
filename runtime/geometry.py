# SPDX-License-Identifier: MIT
"""Reference geometry of a planar pipe: straight, arc and spline segments meshed into ANCF
elements.

The spline through sampled points is in geometry_spline, the self-contact check of a chain in
geometry_contact.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .geometry_contact import _check_self_contact
from .geometry_spline import Spline, SplineCurve

#: Smallest gap between non-adjacent parts of a pipe, as a fraction of its total length; parts
#: closer than this (or than the outer diameter, if given and larger) count as touching.
GAP_FRACTION = 1e-3
#: Largest |heading| accepted, in degrees (one turn either way).
MAX_HEADING = 360.0
# Largest turn of one chord of the self-contact check on an arc (degrees).
_ARC_PIECE_DEG = 11.25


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


Segment = Straight | Arc | Spline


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
        curved: (n_el,) True where the element belongs to an arc or a spline.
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


def _segment_points(p0, heading, seg, fractions, curve: SplineCurve | None = None):
    if isinstance(seg, Straight):
        return _straight_points(p0, heading, seg, fractions)
    if isinstance(seg, Spline):
        return curve.at(fractions)
    return _arc_points(p0, heading, seg, fractions)


def _place(p0: tuple[float, float], heading: float, segments: Sequence[Segment]) -> list:
    """Each segment's (start, heading, spline curve or None, arc length), in chain order.

    A spline starts with the chain's tangent there and hands on the heading of its end
    tangent (``end_heading`` where given). Its errors are named under ``segments[i]``.
    """
    placed, here, head = [], p0, float(heading)
    for i, seg in enumerate(segments):
        curve = None
        if isinstance(seg, Spline):
            end_tangent = None if seg.end_heading is None else unit_vector(seg.end_heading)
            try:
                curve = seg.placed(here, unit_vector(head), end_tangent)
            except InputError as err:
                raise err.within(f"segments[{i}]") from None
            length = curve.length
        else:
            length = seg.arc_length
        placed.append((here, head, curve, length))
        xy, tangents = _segment_points(here, head, seg, [0.0, 1.0], curve)
        here = (float(xy[-1, 0]), float(xy[-1, 1]))
        if isinstance(seg, Arc):
            head += seg.angle
        elif isinstance(seg, Spline):
            head = (seg.end_heading if seg.end_heading is not None
                    else math.degrees(math.atan2(tangents[-1, 1], tangents[-1, 0])))
    return placed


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


def _pieces(p0, heading: float, seg: Segment, h: float, curve: SplineCurve | None = None,
            ) -> tuple[np.ndarray, np.ndarray]:
    """End points (n + 1, 2) and fractions (n + 1,) of chords sampling a segment exactly.

    Independent of the mesh: a straight run is cut into pieces no longer than ``h``; an arc
    also gets at least one chord per ``_ARC_PIECE_DEG`` degrees of turn, so a chord's distance
    from the arc (its sagitta) is below min(h^2 / (8 R), 0.005 R); a spline (``curve``) as
    many that none turns by more than that at the spline's largest curvature.
    """
    if curve is not None:
        return curve.pieces(h, _ARC_PIECE_DEG)
    n = max(1, math.ceil(seg.arc_length / h))
    if isinstance(seg, Straight):
        fractions = np.arange(n + 1) / n
        return _straight_points(p0, heading, seg, fractions)[0], fractions
    n = max(n, math.ceil(abs(seg.angle) / _ARC_PIECE_DEG))
    fractions = np.arange(n + 1) / n
    # Vectorised (the nodes use the exact-at-quarter-turns unit_vector point by point).
    sign = 1.0 if seg.angle > 0 else -1.0
    t0x, t0y = unit_vector(heading)
    centre = np.array([p0[0] - sign * seg.radius * t0y, p0[1] + sign * seg.radius * t0x])
    turn = np.radians(heading + seg.angle * fractions)
    xy = centre + sign * seg.radius * np.column_stack([np.sin(turn), -np.cos(turn)])
    xy[0] = p0
    return xy, fractions


def build_pipe(
    start: Sequence[float] = (0.0, 0.0),
    heading: float = 0.0,
    segments: Sequence[Segment] = (),
    *,
    end: Sequence[float] | None = None,
    diameter: float | None = None,
) -> Pipe:
    """Chain segments tangent-continuously and mesh them.

    Args:
        start: Position (x, y) of the first node (length unit of the scene).
        heading: Direction of the tangent at the start, degrees counter-clockwise from +X,
            in [-MAX_HEADING, MAX_HEADING].
        segments: Straight, Arc and Spline segments, in order from the start (a Spline's
            first point is where the chain before it ends).
        end: Optional expected end position; checked to 1e-9 of the total length.
        diameter: Outer diameter of the pipe (length unit of the scene), if known.

    Returns:
        The meshed Pipe.

    Raises:
        InputError: Empty chain, bad start/heading/end, a chain ending elsewhere than ``end``,
            a spline refused by its rules (geometry_spline: its first point elsewhere than
            the chain's end, a corner, a cusp, elements too coarse for its curvature),
            or a pipe that crosses or touches itself: two parts more than pi gap / 2 apart
            along the pipe closer than gap = max(GAP_FRACTION * total length, diameter).
            The check samples the segments, not the elements: its cost does not grow with
            the mesh.
    """
    p0 = _check_pair(start, "start")
    if (not _is_real(heading) or not math.isfinite(heading)
            or abs(heading) > MAX_HEADING):
        raise InputError(
            "heading", f"must be an angle in [-{MAX_HEADING:g}, {MAX_HEADING:g}] degrees, "
            f"got {heading!r}", "give the direction of the start tangent, e.g. heading = -90.0 "
            "(along -Y) or 0.0 (along +X)")
    if diameter is not None:
        diameter = _check_positive(diameter, "diameter", "outer diameter")
    segments = tuple(segments)
    if not segments:
        raise InputError("segments", "the chain is empty",
                         "give at least one straight, arc or spline segment")
    for i, seg in enumerate(segments):
        if not isinstance(seg, (Straight, Arc, Spline)):
            raise InputError(f"segments[{i}]",
                             f"must be a Straight or an Arc or a Spline, got {seg!r}",
                             "build segments with Straight(...), Arc(...) or Spline(...)")
    placed = _place(p0, heading, segments)
    total = math.fsum(length for *_, length in placed)
    gap = GAP_FRACTION * total
    gap_reason = f"{GAP_FRACTION:g} x the total length {total:.6g}"
    if diameter is not None and diameter > gap:
        gap, gap_reason = diameter, "the pipe's outer diameter"
    piece = 0.25 * gap  # longest chord of the contact check
    nodes, lengths, curved, owner = [], [], [], []
    pieces_xy, pieces_s, pieces_owner = [], [], []
    s_here = 0.0
    for s, (seg, (here, head, curve, length)) in enumerate(zip(segments, placed)):
        n = seg.elements
        xy, tangents = _segment_points(here, head, seg, np.arange(n + 1) / n, curve)
        block = np.hstack([xy, tangents])
        nodes.append(block if s == 0 else block[1:])
        lengths += [length / n] * n
        curved += [not isinstance(seg, Straight)] * n
        owner += [s] * n
        pxy, fractions = _pieces(here, head, seg, piece, curve)
        pxy[-1] = xy[-1]  # pieces and nodes share the segment's end point exactly
        pieces_xy.append(pxy)
        pieces_s.append(s_here + length * fractions)
        pieces_owner.append(np.full(len(fractions) - 1, s))
        s_here += length
    pipe = Pipe(np.vstack(nodes), np.array(lengths), np.array(curved), np.array(owner), segments)
    if end is not None:
        _check_end(pipe, _check_pair(end, "end"))
    pieces = (np.vstack([p[:-1] for p in pieces_xy]), np.vstack([p[1:] for p in pieces_xy]),
              np.concatenate([p[:-1] for p in pieces_s]), np.concatenate([p[1:] for p in pieces_s]),
              np.concatenate(pieces_owner))
    _check_self_contact(segments, pieces, total, gap, gap_reason)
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
    return _one_bend(L1, R, L2, 90.0, elements, heading, turn, start)


def u_pipe(
    L1: float, R: float, L2: float, elements: Sequence[int] = (4, 4, 4),
    heading: float = -90.0, turn: int = +1, start: Sequence[float] = (0.0, 0.0),
) -> Pipe:
    """Straight L1, 180 degree bend of radius R, straight L2 running back parallel to the first."""
    return _one_bend(L1, R, L2, 180.0, elements, heading, turn, start)


def _one_bend(L1: float, R: float, L2: float, angle: float, elements: Sequence[int],
              heading: float, turn: int, start: Sequence[float]) -> Pipe:
    """Straight L1, a bend of ``angle`` degrees in the sense ``turn``, straight L2."""
    n = _check_counts(elements, 3)
    sign = _check_turn(turn)
    segments = [Straight(L1, n[0]), Arc(R, angle * sign, n[1]), Straight(L2, n[2])]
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
