# SPDX-License-Identifier: MIT
"""Pseudo-arclength continuation through folds (ancfpipe.static_arclength) on algebraic paths
whose folds and branch points are known exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ancfpipe import static_arclength as arclength
from ancfpipe.errors import ComputationError

TOL = 1e-12


class Algebraic:
    """R(q, u) with analytic derivatives; the force scale is max_i sum_j |K_ij| |q_j| + |u|."""

    def __init__(self, n, residual, jacobian, du):
        self.n, self._r, self._k, self._du = n, residual, jacobian, du

    def residual(self, q, u):
        """R(q, u)."""
        return np.asarray(self._r(q, u), dtype=float)

    def jacobians(self, q, u):
        """dR/dq, dR/du and the force scale."""
        K = np.asarray(self._k(q, u), dtype=float)
        return K, np.asarray(self._du(q, u), dtype=float), max(
            1.0, float((np.abs(K) @ np.abs(q)).max()) + abs(u))

    def size(self, q):
        """The size of q for the correction test."""
        return max(1.0, float(np.abs(q).max()))


def follow(problem, q, u, direction, target, **kw):
    return arclength.follow(problem, np.asarray(q, dtype=float), u, np.asarray(direction, float),
                            target, arclength.newton_at(problem, TOL), tol=TOL, ds=0.1,
                            ds_max=0.25, **kw)


# u = q1^3 - 3 q1 (q2 = q1^2 rides along): an S with a maximum u = 2 at q1 = -1 and a
# minimum u = -2 at q1 = 1. From u = 0 on the lower sheet (q1 = -sqrt 3) the path turns back
# at u = 2, down to u = -2, and up through u = 3 at the real root of q1^3 - 3 q1 = 3.
S_CURVE = Algebraic(2, lambda q, u: [q[0] ** 3 - 3 * q[0] - u, q[1] - q[0] ** 2],
                    lambda q, u: [[3 * q[0] ** 2 - 3, 0.0], [-2 * q[0], 1.0]],
                    lambda q, u: [-1.0, 0.0])


def test_an_s_curve_is_followed_through_both_folds_located_to_1e_10():
    arc = follow(S_CURVE, [-math.sqrt(3.0), 3.0], 0.0, [0.0, 0.0, 1.0], 3.0)
    assert [(f.turns_to, f.index) for f in arc.folds] == [(-1, 0), (1, 1)]
    for fold, u, q1 in zip(arc.folds, (2.0, -2.0), (-1.0, 1.0)):
        assert fold.u_error <= 1e-10
        assert abs(fold.u - u) <= fold.u_error + 1e-12  # the stated accuracy holds
        assert fold.q == pytest.approx([q1, 1.0], abs=1e-5)  # u - u* ~ (q - q*)^2
    root = max(np.roots([1.0, 0.0, -3.0, -3.0]).real)  # 2.1038034...
    assert arc.u == 3.0 and arc.q == pytest.approx([root, root ** 2], abs=1e-10)
    assert arc.branch_points == []


def test_a_path_that_returns_to_its_mirror_point_has_turned_back_for_good():
    """q^2 + u^2 = 1 is even in u: from (q, u) = (sqrt 0.75, 0.5) the path folds at u = 1 and
    comes back to u = 0 (at q = -1): u = 2 is never reached, and the error says where it
    turned, with the fold located."""
    circle = Algebraic(1, lambda q, u: [q[0] ** 2 + u ** 2 - 1.0], lambda q, u: [[2 * q[0]]],
                       lambda q, u: [2 * u])
    with pytest.raises(arclength.TurnedBack) as err:
        follow(circle, [math.sqrt(0.75)], 0.5, [-0.5, 1.0], 2.0, mirror_at=0.0)
    assert isinstance(err.value, ComputationError)  # exit 1, as every failed computation
    (fold,) = err.value.folds
    assert fold.turns_to == -1 and abs(fold.u - 1.0) <= 1e-12 and abs(fold.q[0]) <= 1e-5
    text = str(err.value)
    assert "turns back at the fold u = 1 (turning to lower u)" in text
    assert "comes back to u = 0" in text and "at u = 2 do not exist on this branch" in text


def test_a_pitchfork_is_a_branch_point_not_a_fold():
    """R = q (u - q^2): the trivial path q = 0 has det K = u, which changes sign at the
    pitchfork u = 0 while du/ds does not: a branch point, bracketed, and the path goes on
    along the trivial branch."""
    pitchfork = Algebraic(1, lambda q, u: [q[0] * (u - q[0] ** 2)],
                          lambda q, u: [[u - 3 * q[0] ** 2]], lambda q, u: [q[0]])
    arc = follow(pitchfork, [0.0], -1.0, [0.0, 1.0], 1.0)
    assert arc.folds == []
    (bp,) = arc.branch_points
    assert bp.u_low < 0.0 < bp.u_high and bp.u_high - bp.u_low <= 0.25
    assert arc.u == 1.0 and abs(arc.q[0]) <= 1e-12


def test_an_imperfect_pitchfork_has_a_fold_and_no_branch_point():
    """R = q (u - q^2) + e, e = 0.01: on q < 0, u = q^2 - e/q has a minimum (dR/dq = 0) at
    q* = -(e/2)^(1/3), u* = 3 (e/2)^(2/3). From q = -0.995 at u = 1, heading down in u, the
    path folds there and goes up to u = 2 along q -> 0-; no branch point."""
    e = 0.01
    imperfect = Algebraic(1, lambda q, u: [q[0] * (u - q[0] ** 2) + e],
                          lambda q, u: [[u - 3 * q[0] ** 2]], lambda q, u: [q[0]])
    q0 = min(r.real for r in np.roots([-1.0, 0.0, 1.0, e]) if abs(r.imag) < 1e-12 and r.real < 0)
    arc = follow(imperfect, [q0], 1.0, [0.0, -1.0], 2.0)
    (fold,) = arc.folds
    q_star = -((e / 2) ** (1 / 3))
    assert fold.turns_to == 1 and abs(fold.u - 3 * (e / 2) ** (2 / 3)) <= 1e-12
    assert fold.q[0] == pytest.approx(q_star, abs=1e-5)
    assert arc.branch_points == []
    assert arc.u == 2.0 and arc.q[0] * (2.0 - arc.q[0] ** 2) + e == pytest.approx(0, abs=1e-12)
