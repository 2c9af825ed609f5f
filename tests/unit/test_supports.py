# SPDX-License-Identifier: MIT
"""Tests of ancfpipe.supports: fixed coordinates, their values and the rigid-body check."""

import math

import numpy as np
import pytest
from ancfpipe.errors import InputError
from ancfpipe.geometry import paper_l_pipe, straight_pipe
from ancfpipe.supports import DofMap, Support, build_dofmap, rigid_body_modes


def test_clamped_free_cantilever_fixes_position_and_unit_tangent():
    pipe = straight_pipe(1.0, 4, heading=-90.0)
    dm = build_dofmap(pipe, [Support(0, "clamped"), Support(4, "free")])
    assert isinstance(dm, DofMap)
    assert (dm.n, dm.n_free) == (20, 16)
    assert dm.fixed.tolist() == [0, 1, 2, 3]
    assert dm.free.tolist() == list(range(4, 20))
    np.testing.assert_allclose(dm.fixed_values, [0.0, 0.0, 0.0, -1.0], rtol=0, atol=0)


def test_expand_restrict_round_trip():
    pipe = straight_pipe(1.0, 4, heading=0.0)
    dm = build_dofmap(pipe, [Support(0, "clamped")])
    q0 = pipe.reference_coordinates()
    q_free = dm.restrict(q0)
    assert q_free.shape == (16,)
    np.testing.assert_allclose(dm.expand(q_free), q0, rtol=0, atol=0)
    v = dm.expand(np.ones(16), fill=0.0)
    np.testing.assert_allclose(v[:4], 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(v[4:], 1.0, rtol=0, atol=0)
    batch = dm.expand(np.zeros((3, 16)))
    assert batch.shape == (3, 20)
    np.testing.assert_allclose(batch[:, 3], 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(batch[:, 2], 1.0, rtol=0, atol=0)
    with pytest.raises(ValueError, match="expected last axis 16"):
        dm.expand(np.zeros(15))


def test_pinned_pinned():
    pipe = straight_pipe(1.0, 4, heading=0.0)
    dm = build_dofmap(pipe, [Support(0, "pinned"), Support(4, "pinned")])
    assert dm.fixed.tolist() == [0, 1, 16, 17]
    np.testing.assert_allclose(dm.fixed_values, [0.0, 0.0, 1.0, 0.0], rtol=0, atol=1e-15)


def test_l_pipe_pinned_pinned_free_with_intermediate_node():
    pipe = paper_l_pipe(4)
    r = 2.0 / (3.0 * math.pi)
    dm = build_dofmap(pipe, [Support(0, "pinned"), Support(8, "pinned"), Support(12, "free")])
    assert dm.fixed.tolist() == [0, 1, 32, 33]
    np.testing.assert_allclose(dm.fixed_values, [0.0, 0.0, r, -1 / 3 - r], rtol=0, atol=1e-15)
    assert dm.n_free == 48


def test_sliding_supports():
    horizontal = straight_pipe(1.0, 4, heading=0.0)
    dm = build_dofmap(horizontal, [Support(0, "pinned"), Support(4, "sliding-x")])
    assert dm.fixed.tolist() == [0, 1, 17]
    vertical = straight_pipe(1.0, 4, heading=-90.0)
    dm = build_dofmap(vertical, [Support(0, "pinned"), Support(4, "sliding-y")])
    assert dm.fixed.tolist() == [0, 1, 16]


def test_rigid_modes():
    pipe = paper_l_pipe(1)
    modes = rigid_body_modes(pipe).reshape(4, 4, 3)
    r = 2.0 / (3.0 * math.pi)
    np.testing.assert_allclose(modes[2, :, 2], [1 / 3 + r, r, 0.0, 1.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(modes[:, :, 0], np.tile([1.0, 0, 0, 0], (4, 1)), rtol=0, atol=0)


def test_single_pin_leaves_rotation_free():
    pipe = straight_pipe(1.0, 4, heading=0.0)
    with pytest.raises(InputError) as info:
        build_dofmap(pipe, [Support(2, "pinned")])
    msg = str(info.value)
    assert msg.startswith("supports: the pipe is not held: rotation about (0.5, 0)")
    assert "pin a second node" in msg and "\n" not in msg


def test_sliding_along_the_pipe_leaves_rotation_free():
    # Pinned top and sliding-x bottom of a vertical pipe: the bottom may move along X,
    # which is exactly what a rotation about the top does.
    pipe = straight_pipe(1.0, 4, heading=-90.0)
    with pytest.raises(InputError, match=r"rotation about \(0, 0\)"):
        build_dofmap(pipe, [Support(0, "pinned"), Support(4, "sliding-x")])


@pytest.mark.parametrize("supports, free", [
    ([], "all rigid motions"),
    ([Support(0, "free"), Support(4, "free")], "all rigid motions"),
    ([Support(0, "sliding-x"), Support(4, "sliding-x")], "translation along X"),
    ([Support(0, "sliding-y")], "translation along Y and a rotation"),
])
def test_unheld_pipes(supports, free):
    pipe = straight_pipe(1.0, 4, heading=0.0)
    with pytest.raises(InputError, match=f"^supports: the pipe is not held: {free}"):
        build_dofmap(pipe, supports)


def test_support_errors():
    pipe = straight_pipe(1.0, 4)
    with pytest.raises(InputError, match=r"^kind: unknown support kind 'clamp' \(did you mean "
                       r"'clamped'\?\); expected one of: clamped, clamped-free-stretch, pinned, "):
        Support(0, "clamp")
    with pytest.raises(InputError, match=r"^node:"):
        Support(-1, "pinned")
    with pytest.raises(InputError, match=r"^supports\[1\]\.node: node 5 does not exist; "
                       r"expected a node index in 0\.\.4"):
        build_dofmap(pipe, [Support(0, "clamped"), Support(5, "pinned")])
    with pytest.raises(InputError, match=r"^supports\[1\]: node 0 already has a 'clamped'"):
        build_dofmap(pipe, [Support(0, "clamped"), Support(0, "pinned")])
    dm = build_dofmap(pipe, [Support(0, "clamped"), Support(0, "clamped")])
    assert dm.n_fixed == 4


def test_free_stretch_clamp_fixes_the_slope_across_the_tangent_only():
    """Tangent along -Y (heading -90): x, y, tx fixed and ty (the stretch) free; along +X:
    ty fixed; a tangent at 45 degrees is refused naming the support."""
    down = build_dofmap(straight_pipe(1.0, 2), [Support(0, "clamped-free-stretch")])
    assert list(down.fixed) == [0, 1, 2] and list(down.fixed_values) == [0.0, 0.0, 0.0]
    across = build_dofmap(straight_pipe(1.0, 2, heading=0.0), [Support(0, "clamped-free-stretch")])
    assert list(across.fixed) == [0, 1, 3]
    with pytest.raises(InputError) as err:
        build_dofmap(straight_pipe(1.0, 2, heading=45.0), [Support(0, "clamped-free-stretch")])
    assert err.value.field == "supports[0].kind" and "45 degrees" in str(err.value)


def _arc_frequencies(kind: str, elements: int) -> np.ndarray:
    """The four lowest |w| of a quarter-arc cantilever (R = 2 / pi, L = 1) at u = 0, Pi0 = 100."""
    from ancfpipe import eigen
    from ancfpipe.geometry import Arc, build_pipe
    from ancfpipe.model import Model, Parameters

    pipe = build_pipe((0.0, 0.0), -90.0, [Arc(2 / math.pi, 90.0, elements)])
    m = Model(pipe, (Support(0, kind),), Parameters(beta=0.5, Pi0=1e2), flow=True)
    return np.sort(eigen.spectrum(m, m.q0[m.free]).w.real)[:4]


def test_clamp_that_holds_the_stretch_converges_at_first_order_only():
    """An axially soft arc (Pi0 = 100), whose modes 2-4 stretch: holding |r'| = 1 at the clamp
    (the paper's) is a boundary layer one element long, so successive differences of mode 2
    halve per refinement (first order: measured ratios 3.3, 2.2, 2.0, 2.0 for 2..64 elements);
    the free-stretch clamp gives ratios of about 16 (fourth order). Both reach the same limit:
    clamped 32/64 elements extrapolated at order 1 equals free-stretch at 32 to 1e-4
    (measured 14.39443 and 14.39442)."""
    held = [_arc_frequencies("clamped", n)[1] for n in (8, 16, 32, 64)]
    free = [_arc_frequencies("clamped-free-stretch", n)[1] for n in (4, 8, 16, 32)]
    ratio_held = [(b - a) / (c - b) for a, b, c in zip(held, held[1:], held[2:])]
    ratio_free = [(b - a) / (c - b) for a, b, c in zip(free, free[1:], free[2:])]
    assert all(1.7 < r < 2.5 for r in ratio_held), ratio_held
    assert all(r > 12.0 for r in ratio_free), ratio_free
    assert abs((2 * held[3] - held[2]) - free[3]) < 1e-4
