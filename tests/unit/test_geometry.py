# SPDX-License-Identifier: MIT
"""Tests of ancfpipe.geometry: segment chaining, exact arcs, bookkeeping and input checks."""

import math

import numpy as np
import pytest
from ancfpipe.errors import InputError
from ancfpipe.geometry import (
    Arc,
    Straight,
    build_pipe,
    j_pipe,
    l_pipe,
    paper_l_pipe,
    straight_pipe,
    u_pipe,
    unit_vector,
    z_pipe,
)

R_PAPER = 2.0 / (3.0 * math.pi)


def test_unit_vector_exact_at_quarter_turns():
    assert unit_vector(-90.0) == (0.0, -1.0)
    assert unit_vector(180.0) == (-1.0, 0.0)
    assert unit_vector(450.0) == (0.0, 1.0)
    np.testing.assert_allclose(unit_vector(30.0), (math.sqrt(3) / 2, 0.5), rtol=0, atol=1e-15)


def test_paper_l_pipe_nodes_exact():
    pipe = paper_l_pipe(4)
    assert (pipe.n_nodes, pipe.n_elements, pipe.n_coords, pipe.tip_node) == (13, 12, 52, 12)
    np.testing.assert_allclose(pipe.total_length, 1.0, rtol=0, atol=1e-15)
    # node 4: end of the first straight, node 8: end of the bend, node 12: tip.
    np.testing.assert_allclose(pipe.nodes[4], [0.0, -1 / 3, 0.0, -1.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(pipe.nodes[8], [R_PAPER, -1 / 3 - R_PAPER, 1.0, 0.0],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(pipe.nodes[12], [R_PAPER + 1 / 3, -1 / 3 - R_PAPER, 1.0, 0.0],
                               rtol=0, atol=1e-15)
    assert pipe.segment_end_nodes() == [4, 8, 12]


def test_arc_nodes_on_circle_with_exact_tangents():
    pipe = paper_l_pipe(4)
    centre = np.array([R_PAPER, -1 / 3])
    arc = pipe.nodes[4:9]
    np.testing.assert_allclose(np.linalg.norm(arc[:, :2] - centre, axis=1), R_PAPER,
                               rtol=0, atol=1e-15)
    # Node 6 is half-way round the bend: heading -90 + 45 = -45 degrees.
    h = math.sqrt(0.5)
    np.testing.assert_allclose(arc[2], [R_PAPER - R_PAPER * h, -1 / 3 - R_PAPER * h, h, -h],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(pipe.nodes[:, 2:], axis=1), 1.0, rtol=0, atol=1e-15)


def test_element_bookkeeping():
    pipe = paper_l_pipe(4)
    np.testing.assert_allclose(pipe.element_length, np.full(12, 1 / 12), rtol=0, atol=1e-15)
    assert pipe.curved.tolist() == [False] * 4 + [True] * 4 + [False] * 4
    assert pipe.segment.tolist() == [0] * 4 + [1] * 4 + [2] * 4
    dofs = pipe.element_dofs()
    assert dofs.shape == (12, 8)
    assert dofs[0].tolist() == list(range(8)) and dofs[11].tolist() == list(range(44, 52))
    q0 = pipe.reference_coordinates()
    assert q0.shape == (52,)
    np.testing.assert_allclose(q0[48:52], [R_PAPER + 1 / 3, -1 / 3 - R_PAPER, 1.0, 0.0],
                               rtol=0, atol=1e-15)
    ref = pipe.element_reference()
    assert ref.shape == (12, 9)
    np.testing.assert_allclose(ref[5, :8], np.concatenate([pipe.nodes[5], pipe.nodes[6]]),
                               rtol=0, atol=0)
    np.testing.assert_allclose(ref[:, 8], 1 / 12, rtol=0, atol=1e-15)


def test_straight_pipe_and_arc_element_length():
    pipe = straight_pipe(2.0, 8, heading=0.0)
    np.testing.assert_allclose(pipe.nodes[:, 0], np.linspace(0, 2, 9), rtol=0, atol=1e-15)
    np.testing.assert_allclose(pipe.nodes[:, 1:], np.tile([0.0, 1.0, 0.0], (9, 1)), rtol=0, atol=0)
    arc = build_pipe((1.0, 2.0), 0.0, [Arc(0.5, -60.0, 3)])
    np.testing.assert_allclose(arc.element_length, 0.5 * math.pi / 3 / 3, rtol=1e-15, atol=0)
    # Clockwise arc from (1, 2) heading +X: centre (1, 1.5), end at heading -60 degrees.
    np.testing.assert_allclose(arc.nodes[-1], [1 + 0.5 * math.sin(math.pi / 3),
                                               1.5 + 0.5 * math.cos(math.pi / 3), 0.5,
                                               -math.sqrt(3) / 2], rtol=0, atol=1e-15)


def test_helpers_end_points():
    np.testing.assert_allclose(u_pipe(1.0, 0.1, 1.0).nodes[-1], [0.2, 0.0, 0.0, 1.0],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(l_pipe(1.0, 0.2, 0.5, turn=-1).nodes[-1], [-0.7, -1.2, -1.0, 0.0],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(z_pipe(1.0, 0.2, 0.5, 0.3, 1.0).nodes[-1],
                               [1.0, -2.5, 0.0, -1.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(j_pipe(1.0, 0.25).nodes[-1], [0.5, -1.0, 0.0, 1.0],
                               rtol=0, atol=1e-15)


def test_end_check():
    segs = [Straight(1 / 3, 4), Arc(R_PAPER, 90.0, 4), Straight(1 / 3, 4)]
    tip = (R_PAPER + 1 / 3, -1 / 3 - R_PAPER)
    build_pipe((0.0, 0.0), -90.0, segs, end=tip)
    with pytest.raises(InputError, match=r"^end: the chain ends at \(0\.545539924123"):
        build_pipe((0.0, 0.0), -90.0, segs, end=(0.5, -0.5))


def test_scaled():
    pipe = paper_l_pipe(2).scaled(3.0)
    np.testing.assert_allclose(pipe.total_length, 3.0, rtol=1e-15, atol=0)
    np.testing.assert_allclose(pipe.nodes[-1], [3 * R_PAPER + 1, -1 - 3 * R_PAPER, 1.0, 0.0],
                               rtol=0, atol=1e-15)
    assert pipe.segments[1] == Arc(3 * R_PAPER, 90.0, 2)


@pytest.mark.parametrize("make, field", [
    (lambda: Straight(0.0, 4), "length"),
    (lambda: Straight(-1.0, 4), "length"),
    (lambda: Arc(0.0, 90.0, 4), "radius"),
    (lambda: Arc(1.0, 0.0, 4), "angle"),
    (lambda: Arc(1.0, 360.0, 4), "angle"),
    (lambda: Arc(1.0, -360.0, 4), "angle"),
    (lambda: Straight(1.0, 0), "elements"),
    (lambda: Straight(1.0, 2.5), "elements"),
    (lambda: Straight(1.0, True), "elements"),
])
def test_segment_validation(make, field):
    with pytest.raises(InputError) as info:
        make()
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_empty_chain_and_bad_inputs():
    with pytest.raises(InputError, match=r"^segments: the chain is empty"):
        build_pipe((0.0, 0.0), 0.0, [])
    with pytest.raises(InputError, match=r"^segments\[1\]: must be a Straight or an Arc"):
        build_pipe((0.0, 0.0), 0.0, [Straight(1.0, 1), "arc"])
    with pytest.raises(InputError, match=r"^turn:"):
        l_pipe(1.0, 0.1, 1.0, turn=2)
    with pytest.raises(InputError, match=r"^elements: must give 3 element counts"):
        l_pipe(1.0, 0.1, 1.0, elements=(4, 4))


def test_self_intersection_names_segments():
    segs = [Straight(1.0, 4), Arc(0.1, 270.0, 8), Straight(1.0, 4)]
    with pytest.raises(InputError, match=r"segments\[0\] \(straight\) and segments\[2\]"):
        build_pipe((0.0, 0.0), 0.0, segs)


def test_self_intersection_of_arc_with_straight():
    # Along +X to (1, 0), U-turn up to (1, 0.4), back to (0.5, 0.4), then a second
    # counter-clockwise U-turn (centre (0.5, 0.1), radius 0.3) dips below y = 0 near x = 0.217.
    segs = [Straight(1.0, 2), Arc(0.2, 180.0, 4), Straight(0.5, 2), Arc(0.3, 180.0, 8)]
    with pytest.raises(InputError, match=r"segments\[0\] \(straight\) and segments\[3\] \(arc\)"):
        build_pipe((0.0, 0.0), 0.0, segs)


def test_touching_legs_are_refused_but_close_legs_pass():
    u_pipe(1.0, 0.01, 1.0, elements=(2, 8, 2))  # legs 0.02 apart: fine
    # Two U-turns of radius 0.5 bring the chain back to its start, onto the first leg.
    with pytest.raises(InputError, match="crosses itself"):
        build_pipe((0.0, 0.0), 0.0, [Straight(1.0, 2), Arc(0.5, 180.0, 4), Straight(1.0, 2),
                                     Arc(0.5, 180.0, 4), Straight(1.0, 2)])


@pytest.mark.parametrize("elements", [1, 4, 100_000])
def test_self_intersection_check_does_not_depend_on_the_mesh(elements):
    # The check samples the segments, not the elements: a 270-degree loop closing onto its
    # first leg is found at the same point with 1, 4 or 100 000 elements per segment (the
    # old element-by-element check never returned for 100 000), and an open chain of
    # 300 000 elements is accepted.
    segs = [Straight(1.0, elements), Arc(0.1, 270.0, elements), Straight(1.0, elements)]
    with pytest.raises(InputError) as info:
        build_pipe((0.0, 0.0), 0.0, segs)
    assert str(info.value) == (
        "segments: the pipe crosses itself: segments[0] (straight) and segments[2] (straight)"
        " meet near (0.9, 0); change lengths, radii or angles so that the pipe does not"
        " overlap itself")
    pipe = l_pipe(1 / 3, R_PAPER, 1 / 3, elements=(elements,) * 3)
    assert pipe.n_elements == 3 * elements
    np.testing.assert_allclose(pipe.nodes[-1], [R_PAPER + 1 / 3, -1 / 3 - R_PAPER, 1.0, 0.0],
                               rtol=0, atol=1e-14)


def _ring(angle: float, elements: int = 12):
    """One arc of ``angle`` degrees and unit length from (0, 0) along -Y."""
    return build_pipe((0.0, 0.0), -90.0, [Arc(180.0 / (math.pi * angle), angle, elements)])


@pytest.mark.parametrize("angle, gap", [(359.999999, 2.78e-9), (359.9, 2.78e-4)])
def test_closed_and_nearly_closed_rings_touch(angle, gap):
    # Tip 2R sin((360 - angle) / 2) from the clamp; the smallest allowed gap is 1e-3 L = 1e-3.
    with pytest.raises(InputError) as info:
        _ring(angle)
    assert str(info.value).startswith(
        f"segments: the pipe touches itself: segments[0] (arc) and segments[0] (arc) come "
        f"within {gap:.3g} of each other near (")
    assert ("closer than the smallest allowed gap 0.001 (0.001 x the total length 1); open "
            "that gap to at least 0.001") in str(info.value)


def test_gap_of_open_ring_and_u_pipe_legs():
    tip = _ring(359.0).nodes[-1, :2]  # 2R sin(0.5 deg) = 2.785e-3 > 1e-3: fine
    np.testing.assert_allclose(np.hypot(*tip), 360.0 / (math.pi * 359.0)
                               * math.sin(math.radians(0.5)), rtol=1e-12)
    u_pipe(1.0, 0.0011, 1.0)  # legs 2.2e-3 apart, allowed gap 1e-3 x 2.0035
    with pytest.raises(InputError, match=r"segments\[0\] \(straight\) and segments\[2\] "
                       r"\(straight\) come within 0\.0018 of each other"):
        u_pipe(1.0, 0.0009, 1.0)  # legs 1.8e-3 apart < 2.0e-3
    # A bend tighter than the gap is not itself touching: a 90-degree corner of radius 1e-6.
    l_pipe(1.0, 1e-6, 1.0)


def test_gap_is_the_outer_diameter_when_larger():
    segs = [Straight(1.0, 4), Arc(0.04, 180.0, 4), Straight(1.0, 4)]  # legs 0.08 apart
    build_pipe((0.0, 0.0), -90.0, segs, diameter=0.07)
    with pytest.raises(InputError) as info:
        build_pipe((0.0, 0.0), -90.0, segs, diameter=0.1)
    assert "come within 0.08 of each other near (0.04, -0.05), closer than the smallest " \
           "allowed gap 0.1 (the pipe's outer diameter)" in str(info.value)
    with pytest.raises(InputError, match=r"^diameter: must be a finite number > 0"):
        build_pipe((0.0, 0.0), -90.0, segs, diameter=0.0)


def test_crossing_is_named_before_touching():
    # The two U-turns' legs cross; the points just before the crossing also "touch".
    segs = [Straight(1.0, 4), Arc(0.1, 270.0, 8), Straight(1.0, 4)]
    with pytest.raises(InputError, match="crosses itself"):
        build_pipe((0.0, 0.0), 0.0, segs, diameter=0.05)


@pytest.mark.parametrize("heading", [1e308, -1e308, 360.5, math.nan, math.inf, True, "0"])
def test_unusable_heading_is_refused_as_a_heading(heading):
    with pytest.raises(InputError) as info:
        build_pipe((0.0, 0.0), heading, [Straight(1.0, 4)])
    assert str(info.value).startswith(
        f"heading: must be an angle in [-360, 360] degrees, got {heading!r}; give the "
        "direction of the start tangent")


@pytest.mark.parametrize("heading, tip", [(360.0, (1.0, 0.0)), (-360.0, (1.0, 0.0)),
                                          (-270.0, (0.0, 1.0))])
def test_headings_of_one_turn_either_way_are_accepted(heading, tip):
    pipe = build_pipe((0.0, 0.0), heading, [Straight(1.0, 4)])
    np.testing.assert_allclose(pipe.nodes[-1, :2], tip, rtol=0, atol=1e-15)
