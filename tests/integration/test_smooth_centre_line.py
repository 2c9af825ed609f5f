# SPDX-License-Identifier: MIT
"""Issue 17, item 5: a centre line given as points (a cubic spline) against the exact
segments it samples: the quarter circle of 9 points against the arc (frequencies and u_cr
within the error propagated from the spline's interpolation bounds), a straight line of
points against the straight segment (round-off), and the paper's L-pipe with its bend rounded
to radius 0.05 against the same pipe built of exact segments and against the paper's L-pipe,
the difference split into its length part (an exact scaling law) and its shape part.

The cantilevers have the paper's parameters, beta = 0.5 and Pi0 = 1e4 (docs/model.md,
"Reference from sampled points", has the figures)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import eigen, statics
from ancfpipe.geometry import Arc, Spline, Straight, build_pipe, paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support

R = 2.0 / math.pi  # the quarter circle of length 1
TOL = 1e-6  # u_cr bisection tolerance


def cantilever(pipe, Pi0: float = 1e4) -> Model:
    return Model(pipe, (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=Pi0), flow=True)


def lowest(model: Model, count: int = 4, u: float = 0.0) -> np.ndarray:
    """The ``count`` lowest |w| at u = 0 (real there: the undamped frequencies)."""
    w = eigen.spectrum(model, model.q0[model.free], u=u).w
    return np.sort(np.abs(w))[:count]


def u_cr(model: Model, u_max: float) -> float:
    return eigen.stability(model, u_max, tol=TOL).u_cr


def arc(angle: float, elements: int = 8):
    """A clamped arc of unit length turning ``angle`` degrees from heading -90."""
    return build_pipe((0.0, 0.0), -90.0, [Arc(180.0 / (math.pi * angle), angle, elements)])


def test_quarter_circle_of_nine_points_is_the_arc_within_the_propagated_spline_error():
    """Spline bounds (Hall and Meyer, as in tests/unit/test_geometry_spline.py), 9 points,
    theta = pi / 16 per chord: |kappa - 1/R| <= delta_kappa (1.6 % of 1/R) and the length
    within e1 T (3.2e-4; T = 8 h the chord-length parameter's span). Propagated to first
    order: a curvature error of delta_kappa everywhere turns the pipe by delta_kappa S more,
    whose effect is read off two exact arcs turning 90 -+ 5 degrees (this bounds any error
    of that size where the sensitivity to local curvature has one sign along the pipe), and
    w ~ S^-2, u_cr ~ S^-1 for the length."""
    theta = math.pi / 16
    lam = 0.5 * theta / math.sin(0.5 * theta)
    h = 2 * R * math.sin(0.5 * theta)
    f4 = lam ** 4 / R ** 3
    e1, e2 = h ** 3 * f4 / 24, 3 / 8 * h ** 2 * f4
    kappa_hi = (lam ** 3 / R + e1 * lam ** 2 / R + lam * e2 + e1 * e2) / (lam - e1) ** 3
    dkappa, dlength = kappa_hi - 1 / R, e1 * 8 * h
    phi = np.radians(np.linspace(0.0, -90.0, 9))
    points = tuple((R - R * math.cos(p), R * math.sin(p)) for p in phi)
    spline = cantilever(build_pipe((0.0, 0.0), -90.0, [Spline(points, 8, end_heading=0.0)]))
    exact = cantilever(arc(90.0))
    lo, hi = cantilever(arc(85.0)), cantilever(arc(95.0))
    turn = dkappa * 1.0  # rad, over S = 1
    dw_dturn = (lowest(hi) - lowest(lo)) / math.radians(10.0)
    w, w_exact = lowest(spline), lowest(exact)
    bound_w = np.abs(dw_dturn) * turn + 2 * w_exact * dlength
    assert np.all(np.abs(w - w_exact) <= bound_w), (w - w_exact, bound_w)
    u, u_exact = u_cr(spline, 10.0), u_cr(exact, 10.0)
    du_dturn = (u_cr(hi, 10.0) - u_cr(lo, 10.0)) / math.radians(10.0)
    bound_u = abs(du_dturn) * turn + u_exact * dlength + 2 * TOL
    assert abs(u - u_exact) <= bound_u, (u - u_exact, bound_u)
    # measured (docs/model.md): w within 1.3e-7 .. 6.4e-6 relative, the bounds 1.9e-3 ..
    # 5.6e-3; u_cr 8.910846 against 8.910869 (difference 2.2e-5, bound 0.016)
    assert np.all(np.abs(w / w_exact - 1) < 1e-4) and abs(u / u_exact - 1) < 1e-4


def test_straight_line_of_points_is_the_straight_segment_to_round_off():
    points = ((0.0, 0.0), (0.0, -0.2), (0.0, -0.55), (0.0, -0.7), (0.0, -1.0))
    line = cantilever(build_pipe((0.0, 0.0), -90.0, [Spline(points, 6)]))
    straight = cantilever(build_pipe((0.0, 0.0), -90.0, [Straight(1.0, 6)]))
    np.testing.assert_allclose(line.q0, straight.q0, rtol=0, atol=1e-15)
    for u in (0.0, 4.0):  # complex w about the equilibrium under flow too
        q = statics.equilibrium(line, u=u)
        q_ref = statics.equilibrium(straight, u=u)
        np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(eigen.spectrum(line, q[line.free], u=u).w,
                                   eigen.spectrum(straight, q_ref[straight.free], u=u).w,
                                   rtol=1e-10)


# The paper's L-pipe keeps its clamp, tip and leg lines (x = 0 and y = -a); its bend of radius
# 2 / (3 pi) becomes one of radius 0.05 (the corner (0, -a) of the two legs rounded).
A_LEG = 1.0 / 3.0 + 2.0 / (3.0 * math.pi)
RADIUS = 0.05


def rounded_l(per_leg: int, per_bend: int):
    return build_pipe((0.0, 0.0), -90.0, [Straight(A_LEG - RADIUS, per_leg),
                                          Arc(RADIUS, 90.0, per_bend),
                                          Straight(A_LEG - RADIUS, per_leg)])


def test_rounded_l_pipe_of_points_and_the_difference_from_the_paper_s():
    """The spline through 25 points of the rounded L (legs every 0.062, the bend every 11.25
    degrees) with 64 elements (the rule asks >= 53: the spline's curvature overshoots to 24.8
    where the bend's 20 starts and ends) against the same L of exact segments (44 elements),
    then both against the paper's L-pipe (12 elements)."""
    points = tuple(map(tuple, rounded_l(8, 8).nodes[:, :2]))
    spline_pipe = build_pipe((0.0, 0.0), -90.0, [Spline(points, 64, end_heading=0.0)])
    exact_pipe = rounded_l(20, 4)
    length = 2 * (A_LEG - RADIUS) + 0.5 * math.pi * RADIUS  # 1.06962
    assert exact_pipe.total_length == pytest.approx(length, rel=1e-14)
    assert spline_pipe.total_length == pytest.approx(length, rel=2e-5)
    spline, exact, paper = (cantilever(p) for p in (spline_pipe, exact_pipe, paper_l_pipe(4)))
    w_spline, w_exact, w_paper = lowest(spline), lowest(exact), lowest(paper)
    u_spline, u_exact, u_paper = (u_cr(m, 8.0) for m in (spline, exact, paper))
    # 1. the points give the geometry they sample (measured: w within 2.5e-5 .. 3.8e-4,
    #    u_cr 6.62066 against 6.62093)
    np.testing.assert_allclose(w_spline, w_exact, rtol=1e-3)
    assert u_spline == pytest.approx(u_exact, rel=1e-3)
    # 2. the length part, exactly: the same pipe scaled to unit length with Pi0 S^2 (the same
    #    physical pipe in units of its own length) has w S^2 and, at u S, the same spectrum
    unit = cantilever(exact_pipe.scaled(1.0 / length), Pi0=1e4 * length ** 2)
    q, q_unit = statics.equilibrium(exact, u=3.0), statics.equilibrium(unit, u=3.0 * length)
    np.testing.assert_allclose(
        eigen.spectrum(unit, q_unit[unit.free], u=3.0 * length).w / length ** 2,
        eigen.spectrum(exact, q[exact.free], u=3.0).w, rtol=1e-9)
    # 3. what remains is the shape: the bend of radius 0.05 at unit length (measured: w +8.5,
    #    -6.0, +10.8, -13.2 %, u_cr -2.9 %), on top of the length's S^-2 = -12.6 % in w and
    #    S^-1 = -6.5 % in u_cr; the rounded L's u_cr is 9.2 % below the paper's 7.292
    shape_w = w_exact * length ** 2 / w_paper - 1
    shape_u = u_exact * length / u_paper - 1
    assert np.all(np.abs(shape_w) < 0.15) and abs(shape_u) < 0.04
    assert u_spline / u_paper - 1 == pytest.approx((1 + shape_u) / length - 1, abs=1e-3)
