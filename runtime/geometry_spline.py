# SPDX-License-Identifier: MIT
"""A reference centre line through sampled points: a cubic spline, measured by arc length.

The spline interpolates the points in the chord-length parameter t (t_0 = 0, t_{i+1} = t_i +
|p_{i+1} - p_i|), each coordinate a C2 piecewise cubic with clamped end slopes: the chain's
unit tangent at the start, and at the end the unit tangent of ``end_heading`` or, without it,
the not-a-knot condition (the last two pieces one cubic). It is meshed at equal arc length
(docs/model.md, "Reference from sampled points"): node k at s_k = k S / n, with the spline's
position and unit tangent there and element parameter length S / n, as the arc's nodes are.

Arc length: 16-point Gauss-Legendre of |c'(t)| on each spline piece, its error estimated
against the two halves' 16-point sums and refused above ARC_TOL (1e-12 of the piece's
length); s(t) is inverted by a safeguarded Newton iteration to 1e-13 of the segment's length.

Lengths in the scene's unit, angles in degrees where a key gives them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import checks
from .errors import InputError

#: Fewest points of a spline segment (the first is the chain's end).
MIN_POINTS = 3
#: Two consecutive points closer than this fraction of the points' polyline length repeat.
REPEAT_FRACTION = 1e-6
#: Largest turn between consecutive chords, degrees (half of it between an end tangent and
#: the chord at that end): a larger one is a corner the spline would round off with an
#: overshoot. At 30 degrees per chord the clamped spline of a circle is within 5/384 theta^4 R
#: = 9.8e-4 R of it and its curvature within 3/8 theta^2 + theta^3 / 6 = 13 % (theta = pi / 6).
MAX_CHORD_TURN = 30.0
#: Largest |kappa| h of an element (radians, h the element length): the element's cubic
#: Hermite centre line through two nodes of a circle of radius R deviates from it by
#: (kappa h)^4 R / 384 and in curvature by (kappa h)^2 / 12 of kappa (measured: 0.5 gives
#: 1.6e-4 R and 2.0 %; the paper's L-pipe arc has 0.39).
MAX_ELEMENT_TURN = 0.5
#: The first point must lie within this fraction of the polyline length of the chain's end.
JOIN_TOL = 1e-9
#: Smallest speed |c'(t)| in the chord-length parameter (1 on a straight run): below it the
#: spline nearly stops and turns (a cusp).
MIN_SPEED = 0.5
#: Largest estimated relative quadrature error of a piece's arc length.
ARC_TOL = 1e-12
#: Points per spline piece at which curvature and speed are sampled (both ends included).
SAMPLES = 17
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(16)
_GAUSS_X, _GAUSS_W = 0.5 * (_GAUSS_X + 1.0), 0.5 * _GAUSS_W  # on [0, 1]


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Signed angle (degrees) from the vectors a to b (arrays (..., 2))."""
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return np.degrees(np.arctan2(cross, np.einsum("...i,...i->...", a, b)))


def _check_points(points: object) -> np.ndarray:
    """The points as an (n, 2) float array of finite numbers, n >= MIN_POINTS."""
    if not isinstance(points, (Sequence, np.ndarray)) or isinstance(points, str):
        raise InputError("points", f"must be an array of points [x, y], got {points!r}",
                         "give e.g. points = [[0.0, 0.0], [0.1, -0.3], [0.3, -0.5]]")
    out = []
    for i, p in enumerate(points):
        if (not isinstance(p, (Sequence, np.ndarray)) or isinstance(p, str) or len(p) != 2):
            raise InputError(f"points[{i}]", f"must be a pair [x, y], got {p!r}",
                             "give two numbers")
        out.append([checks.number(f"points[{i}][{j}]", v) for j, v in enumerate(p)])
    if len(out) < MIN_POINTS:
        raise InputError("points", f"needs at least {MIN_POINTS} points, got {len(out)}",
                         "give the chain's end and at least two more points along the curve")
    return np.array(out, dtype=float)


def _check_chords(xy: np.ndarray) -> None:
    """Refuse repeated points and corners between consecutive chords."""
    chord = np.diff(xy, axis=0)
    size = np.hypot(chord[:, 0], chord[:, 1])
    short = np.flatnonzero(size <= REPEAT_FRACTION * size.sum())
    if short.size:
        i = int(short[0])
        raise InputError(f"points[{i + 1}]", f"repeats points[{i}] (they are {size[i]:.3g} "
                         f"apart, below {REPEAT_FRACTION:g} of the polyline length "
                         f"{size.sum():.6g})", "remove the repeated point")
    turn = _angle(chord[:-1], chord[1:])
    sharp = np.flatnonzero(np.abs(turn) > MAX_CHORD_TURN)
    if sharp.size:
        i = int(sharp[0]) + 1
        raise InputError(
            f"points[{i}]", f"is a corner: the chords turn by {turn[i - 1]:.4g} degrees there, "
            f"more than {MAX_CHORD_TURN:g} (the spline would overshoot it)",
            "sample the bend with more points (or use an arc segment)")


@dataclass(frozen=True)
class Spline:
    """Centre line through sampled points: a cubic spline, clamped at its ends.

    Attributes:
        points: (n >= 3) points [x, y] in the scene's length unit; the first is where the
            chain so far ends (geometry.start for the first segment).
        elements: Number of elements, at equal arc length along the spline (>= 1).
        end_heading: Tangent direction at the last point, degrees from +X, or None for the
            not-a-knot end (the last two spline pieces are one cubic).
    """

    points: tuple[tuple[float, float], ...]
    elements: int
    end_heading: float | None = None

    def __post_init__(self) -> None:
        xy = _check_points(self.points)
        _check_chords(xy)
        object.__setattr__(self, "points", tuple((float(x), float(y)) for x, y in xy))
        object.__setattr__(self, "elements", checks.integer("elements", self.elements, ge=1))
        if self.end_heading is not None:
            object.__setattr__(self, "end_heading", checks.number(
                "end_heading", self.end_heading, ge=-360.0, le=360.0,
                fix="give the direction of the end tangent in degrees, e.g. 0.0 (along +X)"))

    def scaled(self, factor: float) -> Spline:
        """Return the segment with its points multiplied by ``factor`` (the same curve, scaled:
        the chord-length parameter and the unit end slopes scale with it)."""
        return Spline(tuple((x * factor, y * factor) for x, y in self.points), self.elements,
                      self.end_heading)

    def placed(self, start: Sequence[float], tangent: Sequence[float],
               end_tangent: Sequence[float] | None = None) -> SplineCurve:
        """The spline where the chain ends at ``start`` with unit ``tangent``.

        Args:
            start: The chain's end (x, y); the first point must lie within JOIN_TOL of the
                points' polyline length of it, and is replaced by it.
            tangent: Unit tangent of the chain there (the spline's start slope).
            end_tangent: Unit tangent at the last point (of ``end_heading``), or None.

        Raises:
            InputError: the first point elsewhere, a corner at either end, a cusp, an arc
                length that cannot be measured, or elements too coarse for the curvature.
        """
        xy = np.array(self.points)
        gap = math.hypot(xy[0, 0] - start[0], xy[0, 1] - start[1])
        polyline = float(np.hypot(*np.diff(xy, axis=0).T).sum())
        if gap > JOIN_TOL * polyline:
            raise InputError(
                "points[0]", f"is ({xy[0, 0]:.12g}, {xy[0, 1]:.12g}), but the chain ends at "
                f"({start[0]:.12g}, {start[1]:.12g}) (distance {gap:.3g})",
                "start the points where the previous segment ends (geometry.start for the "
                "first segment)")
        xy[0] = start
        ends = [("start", np.asarray(tangent, float), xy[1] - xy[0], "points[1]")]
        if end_tangent is not None:
            ends.append(("end", np.asarray(end_tangent, float), xy[-1] - xy[-2], "end_heading"))
        for where, t, chord, field in ends:
            turn = float(_angle(t, chord))
            if abs(turn) > 0.5 * MAX_CHORD_TURN:
                whose = ("the chain's heading: geometry.heading before a first segment"
                         if where == "start" else "end_heading")
                raise InputError(
                    field, f"the {where} tangent ({whose}) and the chord at the {where} differ "
                    f"by {turn:.4g} degrees, more than {0.5 * MAX_CHORD_TURN:g}: a corner at "
                    f"the {where}", "make the first and last chords follow the tangents there "
                    "(or add points near the end)")
        curve = SplineCurve(xy, np.asarray(tangent, float),
                            None if end_tangent is None else np.asarray(end_tangent, float))
        curve.check_mesh(self.elements)
        return curve


def _slopes(t: np.ndarray, y: np.ndarray, m0: np.ndarray, m1: np.ndarray | None) -> np.ndarray:
    """Knot slopes dy/dt (n, 2) of the C2 cubic spline: m_0 = m0 and m_n-1 = m1, or the
    not-a-knot end without m1 (the equations of scipy.interpolate.CubicSpline, Thomas
    algorithm; tests/unit/test_geometry_spline.py checks it against CubicSpline)."""
    n = len(t)
    h = np.diff(t)
    delta = np.diff(y, axis=0) / h[:, None]
    sub, diag, sup = np.zeros(n), np.ones(n), np.zeros(n)
    rhs = np.zeros((n, 2))
    rhs[0] = m0
    sub[1:-1], diag[1:-1], sup[1:-1] = h[1:], 2.0 * (h[:-1] + h[1:]), h[:-1]
    rhs[1:-1] = 3.0 * (h[1:, None] * delta[:-1] + h[:-1, None] * delta[1:])
    if m1 is not None:
        rhs[-1] = m1
    else:  # third derivative continuous at t_n-2
        d = h[-2] + h[-1]
        sub[-1], diag[-1] = d, h[-2]
        rhs[-1] = (h[-1] ** 2 * delta[-2] + (2.0 * d + h[-1]) * h[-2] * delta[-1]) / d
    c, r = sup.copy(), rhs.copy()
    c[0] /= diag[0]
    r[0] /= diag[0]
    for i in range(1, n):
        den = diag[i] - sub[i] * c[i - 1]
        c[i] = sup[i] / den if i < n - 1 else 0.0
        r[i] = (r[i] - sub[i] * r[i - 1]) / den
    for i in range(n - 2, -1, -1):
        r[i] -= c[i] * r[i + 1]
    return r


class SplineCurve:
    """A placed spline: positions, unit tangents and curvature by arc length.

    Attributes:
        knots: (n,) chord-length parameters of the points.
        coef: (n - 1, 4, 2) each piece's c(tau) = sum_k coef[j, k] tau^k, tau = t - knots[j].
        piece_length: (n - 1,) arc length of each piece.
        cumulative: (n,) arc length at each point.
        length: Total arc length S.
    """

    def __init__(self, xy: np.ndarray, m0: np.ndarray, m1: np.ndarray | None) -> None:
        self.xy, self.m0, self.m1 = xy, m0, m1
        chord = np.diff(xy, axis=0)
        h = np.hypot(chord[:, 0], chord[:, 1])
        self.knots = np.concatenate([[0.0], np.cumsum(h)])
        m = _slopes(self.knots, xy, m0, m1)
        delta = chord / h[:, None]
        c2 = (3.0 * delta - 2.0 * m[:-1] - m[1:]) / h[:, None]
        c3 = (m[:-1] + m[1:] - 2.0 * delta) / h[:, None] ** 2
        self.coef = np.stack([xy[:-1], m[:-1], c2, c3], axis=1)
        self.h = h
        self._check_speed()
        whole = self._integral(np.arange(len(h)), h)
        halves = (self._integral(np.arange(len(h)), 0.5 * h)
                  + self._integral(np.arange(len(h)), h, 0.5 * h))
        bad = np.flatnonzero(np.abs(whole - halves) > ARC_TOL * whole)
        if bad.size:
            raise InputError(f"points[{int(bad[0]) + 1}]", "the arc length of the spline "
                             "cannot be measured to 1e-12 there (the curve is too irregular)",
                             "sample the curve more evenly")
        self.piece_length = halves
        self.cumulative = np.concatenate([[0.0], np.cumsum(halves)])
        self.length = float(self.cumulative[-1])

    # -- the polynomial pieces ------------------------------------------------------------
    def _eval(self, j: np.ndarray, tau: np.ndarray, order: int) -> np.ndarray:
        """d^order c / dt^order on piece j at tau (arrays of one shape) -> (..., 2)."""
        a = self.coef[j]
        tau = tau[..., None]
        if order == 0:
            return a[..., 0, :] + tau * (a[..., 1, :] + tau * (a[..., 2, :] + tau * a[..., 3, :]))
        if order == 1:
            return a[..., 1, :] + tau * (2.0 * a[..., 2, :] + 3.0 * tau * a[..., 3, :])
        return 2.0 * a[..., 2, :] + 6.0 * tau * a[..., 3, :]

    def _speed(self, j: np.ndarray, tau: np.ndarray) -> np.ndarray:
        d = self._eval(j, tau, 1)
        return np.hypot(d[..., 0], d[..., 1])

    def _integral(self, j: np.ndarray, b: np.ndarray, a: np.ndarray | float = 0.0) -> np.ndarray:
        """Arc length on piece j from tau = a to b (16-point Gauss-Legendre)."""
        a = np.broadcast_to(np.asarray(a, float), np.shape(b))
        tau = a[:, None] + (b - a)[:, None] * _GAUSS_X
        return (b - a) * (self._speed(np.repeat(j[:, None], 16, 1), tau) @ _GAUSS_W)

    def _samples(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.h)
        j = np.repeat(np.arange(n), SAMPLES)
        return j, np.tile(np.linspace(0.0, 1.0, SAMPLES), n) * self.h[j]

    def _check_speed(self) -> None:
        j, tau = self._samples()
        speed = self._speed(j, tau)
        k = int(np.argmin(speed))
        if speed[k] < MIN_SPEED:
            raise InputError(f"points[{int(j[k]) + 1}]", f"the spline nearly stops before this "
                             f"point (speed {speed[k]:.3g} of the chord-length parameter's, below "
                             f"{MIN_SPEED:g}: a cusp)", "space the points more evenly")

    # -- by arc length --------------------------------------------------------------------
    def parameter(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(piece, tau) at arc lengths s (0 <= s <= length), to 1e-13 of the length."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        j = np.clip(np.searchsorted(self.cumulative, s, "right") - 1, 0, len(self.h) - 1)
        target = s - self.cumulative[j]
        lo, hi = np.zeros_like(s), self.h[j].copy()
        tau = target / self.piece_length[j] * self.h[j]
        tol = 1e-13 * self.length
        for _ in range(60):
            f = self._integral(j, tau) - target
            done = np.abs(f) <= tol
            if done.all():
                break
            lo, hi = np.where(f < 0, tau, lo), np.where(f > 0, tau, hi)
            step = tau - f / self._speed(j, tau)
            inside = (step >= lo) & (step <= hi)
            tau = np.where(done, tau, np.where(inside, step, 0.5 * (lo + hi)))
        else:
            raise RuntimeError("arc-length inversion of the spline did not converge")
        return j, tau

    def at(self, fractions: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Positions (m, 2) and unit tangents (m, 2) at fractions (0..1) of the arc length;
        the ends are the first and last points exactly, with the clamped tangents."""
        fractions = np.asarray(fractions, dtype=float)
        j, tau = self.parameter(fractions * self.length)
        xy, d = self._eval(j, tau, 0), self._eval(j, tau, 1)
        tangents = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        xy[fractions == 0.0] = self.xy[0]
        xy[fractions == 1.0] = self.xy[-1]
        tangents[fractions == 0.0] = self.m0
        if self.m1 is not None:
            tangents[fractions == 1.0] = self.m1
        return xy, tangents

    def curvature(self) -> tuple[float, float]:
        """Largest |kappa| (1 / length) over the spline's samples, and the arc length there."""
        j, tau = self._samples()
        d1, d2 = self._eval(j, tau, 1), self._eval(j, tau, 2)
        speed = np.hypot(d1[:, 0], d1[:, 1])
        kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed ** 3
        k = int(np.argmax(kappa))
        s = self.cumulative[j[k]] + float(self._integral(j[k:k + 1], tau[k:k + 1])[0])
        return float(kappa[k]), s

    def check_mesh(self, elements: int) -> None:
        """Refuse ``elements`` whose length h gives max |kappa| h above MAX_ELEMENT_TURN."""
        kappa, s = self.curvature()
        h = self.length / elements
        if kappa * h > MAX_ELEMENT_TURN:
            need = math.ceil(kappa * self.length / MAX_ELEMENT_TURN)
            x, y = self.at([s / self.length])[0][0]
            raise InputError(
                "elements", f"{elements} elements are too coarse for the curve: its curvature "
                f"reaches {kappa:.4g} near ({x:.6g}, {y:.6g}), so an element of length {h:.4g} "
                f"turns by {kappa * h:.3g} rad there, more than {MAX_ELEMENT_TURN:g}",
                f"give elements >= {need}")

    def pieces(self, h: float, max_turn: float) -> tuple[np.ndarray, np.ndarray]:
        """End points (m + 1, 2) and arc-length fractions (m + 1,) of chords no longer than h
        and turning by at most ``max_turn`` degrees each (from the largest curvature)."""
        kappa, _ = self.curvature()
        n = max(1, math.ceil(self.length / h),
                math.ceil(self.length * kappa / math.radians(max_turn)))
        fractions = np.arange(n + 1) / n
        return self.at(fractions)[0], fractions

