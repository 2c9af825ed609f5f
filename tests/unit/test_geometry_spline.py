# SPDX-License-Identifier: MIT
"""The spline segment (geometry_spline): the curve against SciPy's CubicSpline and the exact
circle it samples (Hall and Meyer's error bounds), arc length against adaptive quadrature,
the mesh at equal arc length, and every refusal with the key it names."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomllib
from ancfpipe import geometry_spline as gs
from ancfpipe.errors import InputError
from ancfpipe.geometry import Arc, Spline, Straight, build_pipe
from ancfpipe.scene import parse_scene
from scipy.integrate import quad
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

R = 2.0 / math.pi  # a quarter circle of length 1


def quarter_circle(count: int, radius: float = R, angle: float = 90.0,
                   ) -> list[tuple[float, float]]:
    """``count`` points at equal angles on the circle from (0, 0) heading -90 (down), turning
    counter-clockwise by ``angle`` degrees (a quarter: to +X; centre (radius, 0))."""
    phi = np.radians(np.linspace(0.0, -angle, count))
    return [(radius - radius * math.cos(p), radius * math.sin(p)) for p in phi]


def scipy_spline(points, m0, m1=None) -> CubicSpline:
    """The same spline by SciPy: chord-length knots, clamped start, clamped or not-a-knot end."""
    xy = np.array(points, float)
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    end = "not-a-knot" if m1 is None else (1, list(m1))
    return CubicSpline(t, xy, bc_type=((1, list(m0)), end))


@pytest.mark.parametrize("end", [True, False], ids=["clamped", "not-a-knot"])
@pytest.mark.parametrize("count, angle", [(3, 40.0), (5, 90.0), (9, 90.0)])
def test_spline_is_scipys_cubic_spline(count, angle, end):
    pts = quarter_circle(count, angle=angle)
    end = (math.cos(math.radians(angle - 90)), math.sin(math.radians(angle - 90))) if end else None
    curve = Spline(tuple(pts), 8).placed((0.0, 0.0), (0.0, -1.0), end)
    ref = scipy_spline(pts, (0.0, -1.0), end)
    t = np.linspace(0.0, curve.knots[-1], 101)
    j = np.clip(np.searchsorted(curve.knots, t, "right") - 1, 0, len(curve.h) - 1)
    for order in (0, 1, 2):
        np.testing.assert_allclose(curve._eval(j, t - curve.knots[j], order), ref(t, order),
                                   rtol=0, atol=1e-12)


def test_arc_length_against_adaptive_quadrature_and_mesh_at_equal_arc_length():
    pts = [(0.0, 0.0), (0.02, -0.2), (0.1, -0.38), (0.25, -0.5), (0.45, -0.58), (0.7, -0.6)]
    curve = Spline(tuple(pts), 8).placed((0.0, 0.0), (0.0, -1.0))
    ref = scipy_spline(pts, (0.0, -1.0))
    speed = lambda t: float(np.hypot(*ref(t, 1)))  # noqa: E731
    pieces = [quad(speed, a, b, epsabs=0, epsrel=1e-13, limit=200)[0]
              for a, b in zip(ref.x, ref.x[1:])]
    np.testing.assert_allclose(curve.piece_length, pieces, rtol=1e-13, atol=0)
    pipe = build_pipe((0.0, 0.0), -90.0, [Spline(tuple(pts), 8)])
    total = math.fsum(pieces)
    assert pipe.total_length == pytest.approx(total, rel=1e-13)
    np.testing.assert_allclose(pipe.element_length, total / 8, rtol=1e-13)
    # node k is the spline point at arc length k S / 8 (found here by brentq on quad)
    s_of = lambda t: quad(speed, 0.0, t, epsabs=0, epsrel=1e-13, limit=200)[0]  # noqa: E731
    for k in range(1, 8):
        t = brentq(lambda t: s_of(t) - k * total / 8, 0.0, ref.x[-1], xtol=1e-15)
        d = ref(t, 1)
        np.testing.assert_allclose(pipe.nodes[k], [*ref(t), *(d / np.hypot(*d))], atol=1e-12)
    np.testing.assert_array_equal(pipe.nodes[0], [0.0, 0.0, 0.0, -1.0])
    np.testing.assert_array_equal(pipe.nodes[-1, :2], pts[-1])
    assert pipe.curved.all() and (pipe.segment == 0).all()


def test_quarter_circle_of_nine_points_within_the_spline_error_bounds():
    """Hall and Meyer (1976), the clamped cubic spline of f with knot spacing h:
    |f - s| <= 5/384 h^4 |f''''|, |f' - s'| <= 1/24 h^3 |f''''|, |f'' - s''| <= 3/8 h^2 |f''''|.
    Here f(t) = c(lam t), the circle c(s) of radius R in arc length s, chord-length knots
    h = 2 R sin(theta / 2) (theta = pi / 16 per chord), lam = (theta / 2) / sin(theta / 2),
    |f''''| = lam^4 / R^3; so position <= 5/384 R theta^4 and, from |f'| = lam and
    |f''| = lam^2 / R, the curvature within the bound computed below."""
    theta = math.pi / 16
    lam = 0.5 * theta / math.sin(0.5 * theta)
    h = 2 * R * math.sin(0.5 * theta)
    f4 = lam ** 4 / R ** 3
    e0, e1, e2 = 5 / 384 * h ** 4 * f4, h ** 3 * f4 / 24, 3 / 8 * h ** 2 * f4
    kappa_hi = (lam ** 3 / R + e1 * lam ** 2 / R + lam * e2 + e1 * e2) / (lam - e1) ** 3
    kappa_lo = (lam ** 3 / R - e1 * lam ** 2 / R - lam * e2 - e1 * e2) / (lam + e1) ** 3
    curve = Spline(tuple(quarter_circle(9)), 8, 0.0).placed((0.0, 0.0), (0.0, -1.0),
                                                              (1.0, 0.0))
    j, tau = curve._samples()
    xy, d1, d2 = (curve._eval(j, tau, k) for k in (0, 1, 2))
    radial = np.abs(np.hypot(xy[:, 0] - R, xy[:, 1]) - R)
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    assert radial.max() <= e0 and e0 == pytest.approx(5 / 384 * R * theta ** 4)
    assert kappa_lo <= kappa.min() and kappa.max() <= kappa_hi
    # measured: position 5.6e-6 R of the bound 1.2e-5 R, curvature 0.9968 .. 1.0064 / R
    # within 0.984 .. 1.016 / R, the length 2.4e-6 short of 1 (bound e1 * 8 h = 3.2e-4)
    assert abs(curve.length - 1.0) <= e1 * 8 * h


def test_straight_line_as_points_is_the_straight_segment_to_round_off():
    line = build_pipe((0.0, 0.0), -90.0,
                      [Spline(((0.0, 0.0), (0.0, -0.3), (0.0, -0.45), (0.0, -1.0)), 12)])
    straight = build_pipe((0.0, 0.0), -90.0, [Straight(1.0, 12)])
    np.testing.assert_allclose(line.nodes, straight.nodes, rtol=0, atol=1e-15)
    np.testing.assert_allclose(line.element_length, straight.element_length, rtol=1e-15)


def test_chain_heading_flows_through_a_spline():
    """An arc after a spline starts with the spline's end tangent; the points are scaled with
    the pipe (Pipe.scaled) into the same curve, scaled."""
    pts = tuple(quarter_circle(9, 0.5))
    pipe = build_pipe((0.0, 0.0), -90.0, [Spline(pts, 8), Arc(0.5, 90.0, 4)])
    end = pipe.nodes[8]
    heading = math.degrees(math.atan2(end[3], end[2]))
    ref = build_pipe(tuple(end[:2]), heading, [Arc(0.5, 90.0, 4)])
    np.testing.assert_allclose(pipe.nodes[8:], ref.nodes, atol=1e-15)
    small = pipe.scaled(0.25)
    again = build_pipe((0.0, 0.0), -90.0, [s.scaled(0.25) for s in pipe.segments])
    np.testing.assert_allclose(small.nodes, again.nodes, atol=1e-15)
    np.testing.assert_allclose(small.element_length, again.element_length, rtol=1e-13)


GEOMETRY = """[geometry]
heading = -90.0
segments = [{ kind = "straight", length = 0.5, elements = 2 }, SPLINE]
[parameters]
beta = 0.5
Pi0 = 1e4
"""


def spline_scene(spline: str):
    return parse_scene(tomllib.loads(GEOMETRY.replace("SPLINE", spline)), "s.toml")


def test_scene_reads_a_spline_and_requires_unit_length():
    pts = [[0.0, -0.5 - 0.5 * y] for y in (0.0, 0.4, 0.6, 1.0)]
    scene = spline_scene(f'{{ kind = "spline", points = {pts}, elements = 3 }}')
    assert isinstance(scene.geometry.segments[1], Spline)
    assert scene.pipe().total_length == pytest.approx(1.0, rel=1e-14)
    with pytest.raises(InputError, match="the total length of a dimensionless scene must be 1"):
        spline_scene('{ kind = "spline", points = [[0.0, -0.5], [0.0, -0.7], [0.1, -0.9]], '
                     'elements = 8 }')


def physical_scene(spline: str):
    data = tomllib.loads(GEOMETRY.replace("SPLINE", spline))
    del data["parameters"]
    data["physical"] = {"E": 210e9, "rho_pipe": 7800.0, "rho_fluid": 1000.0,
                        "d_outer": 0.01, "d_inner": 0.009, "U": 1.0}
    return parse_scene(data, "p.toml")


def test_end_heading_applies_and_a_physical_spline_scales_with_the_pipe():
    pts = "[[0.0, -0.5], [0.02, -0.65], [0.08, -0.78], [0.18, -0.86]]"
    free = physical_scene(f'{{ kind = "spline", points = {pts}, elements = 8 }}').pipe_given
    scene = physical_scene(f'{{ kind = "spline", points = {pts}, elements = 8, '
                           'end_heading = -30.0 }')
    given = scene.pipe_given
    np.testing.assert_allclose(given.nodes[-1, 2:], [math.cos(math.radians(-30.0)),
                                                     math.sin(math.radians(-30.0))], atol=1e-15)
    assert abs(free.nodes[-1, 3] - given.nodes[-1, 3]) > 0.05  # not-a-knot ends elsewhere
    unit = scene.pipe()
    np.testing.assert_allclose(unit.nodes[:, :2] * given.total_length, given.nodes[:, :2],
                               atol=1e-14)
    assert unit.total_length == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize("spline, field, words", [
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -1.0]], elements = 2 }',
     "segments[1].points", "needs at least 3 points"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -0.7], [0.0, -0.7], [0.0, -1.0]], '
     'elements = 2 }', "segments[1].points[2]", "repeats points[1]"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -0.75], [0.25, -0.75]], elements = 2 }',
     "segments[1].points[1]", "is a corner: the chords turn by 90 degrees"),
    ('{ kind = "spline", points = [[0.1, -0.5], [0.1, -0.7], [0.1, -1.0]], elements = 2 }',
     "segments[1].points[0]", "but the chain ends at (0, -0.5)"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.1, -0.7], [0.2, -0.9]], elements = 2 }',
     "segments[1].points[1]", "the start tangent (the chain's heading: geometry.heading"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -0.7], [0.0, -1.0]], elements = 2, '
     'end_heading = 0.0 }', "segments[1].end_heading", "a corner at the end"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -0.7], [0.0, -1.0]], elements = 2, '
     'end_heading = 400.0 }', "segments[1].end_heading", "must be in [-360, 360]"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, "a"], [0.0, -1.0]], elements = 2 }',
     "segments[1].points[1][1]", "expected a number"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -0.7, 1.0], [0.0, -1.0]], '
     'elements = 2 }', "segments[1].points[1]", "must be a pair"),
    ('{ kind = "spline", elements = 2 }', "segments[1].points", "is missing"),
    ('{ kind = "spline", points = [[0.0, -0.5], [0.0, -1.0], [0.1, -1.0]], radius = 1.0, '
     'elements = 2 }', "segments[1].radius", "unknown key"),
])
def test_bad_spline_is_refused_naming_the_key(spline, field, words):
    with pytest.raises(InputError) as info:
        spline_scene(spline)
    assert info.value.field == "geometry." + field, str(info.value)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_elements_too_coarse_for_the_curvature():
    """Rule: max |kappa| h <= 0.5. The quarter circle of radius 1/4 (kappa = 4, length
    pi / 8): 3 elements turn by 0.52 rad each (refused, 4 asked), 4 by 0.39 (accepted)."""
    pts = tuple(quarter_circle(9, 0.25))
    with pytest.raises(InputError) as info:
        build_pipe((0.0, 0.0), -90.0, [Straight(0.1, 1), Spline(tuple(
            (x, y - 0.1) for x, y in pts), 3, 0.0)])
    assert info.value.field == "segments[1].elements"
    assert "turns by 0.527 rad there, more than 0.5; give elements >= 4" in str(info.value)
    build_pipe((0.0, 0.0), -90.0, [Spline(pts, 4, 0.0)])
    # the Hermite element through two nodes of a circle turning 0.5: curvature within 2.1 %
    theta = gs.MAX_ELEMENT_TURN
    xi = np.linspace(0.0, 1.0, 201)[:, None]
    ra, ta = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    rb, tb = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta),
                                                                       math.cos(theta)])
    d1 = ((-6 * xi + 6 * xi ** 2) * (ra - rb) + theta * ((1 - 4 * xi + 3 * xi ** 2) * ta
          + (-2 * xi + 3 * xi ** 2) * tb)) / theta
    d2 = ((-6 + 12 * xi) * (ra - rb)
          + theta * ((-4 + 6 * xi) * ta + (-2 + 6 * xi) * tb)) / theta ** 2
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    assert abs(kappa - 1.0).max() == pytest.approx(theta ** 2 / 12, rel=0.03)


def loop(radius: float, start: tuple[float, float], degrees: int) -> list[tuple[float, float]]:
    """Points of a circle leaving ``start`` downwards, turning counter-clockwise."""
    phi = np.radians(np.arange(15, degrees + 1, 15))
    return [(start[0] + radius - radius * math.cos(p), start[1] - radius * math.sin(p))
            for p in phi]


def test_a_spline_that_crosses_the_chain_or_itself_is_refused():
    pts = [(0.0, -0.3), *loop(0.15, (0.0, -0.3), 270), (0.05, -0.15), (-0.05, -0.15)]
    with pytest.raises(InputError) as info:
        build_pipe((0.0, 0.0), -90.0, [Straight(0.3, 2), Spline(tuple(pts), 40)])
    assert info.value.field == "segments"
    assert ("segments[0] (straight) and segments[1] (spline) meet near (0, -0.15"
            in str(info.value))
    pts = [(0.0, 0.0), (0.0, -0.1), (0.0, -0.2)] + pts
    with pytest.raises(InputError) as info:
        build_pipe((0.0, 0.0), -90.0, [Spline(tuple(pts), 40)])
    assert "segments[0] (spline) and segments[0] (spline) meet near (0" in str(info.value)
    build_pipe((0.0, 0.0), -90.0, [Spline(tuple(pts[:-2]), 40)])  # the open loop passes


def test_a_spline_that_stops_and_turns_back_is_refused_as_a_cusp():
    """The guard behind the corner rules (which the points of a scene meet first): a start
    slope against the first chord makes the spline stop and turn back."""
    xy = np.array([[0.0, 0.0], [0.0, -0.5], [0.0, -1.0]])
    with pytest.raises(InputError, match=r"^points\[1\]: the spline nearly stops before this "
                       r"point \(speed 0(\.\d+)? of the chord-length"):
        gs.SplineCurve(xy, np.array([0.0, 1.0]), None)
    assert gs.SplineCurve(xy, np.array([0.0, -1.0]), None).length == pytest.approx(1.0)
