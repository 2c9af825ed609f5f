# SPDX-License-Identifier: MIT
"""Pseudo-arclength continuation of a static path R(q, u) = 0 through its folds (eq. 7).

Keller's pseudo-arclength method on the extended unknowns x = (q, u). From an equilibrium
x_k with unit tangent t_k the predictor is x_k + ds t_k and the corrector is Newton on

    R(q, u) = 0,                                  (eq. 7: n equations)
    w (q - q_k) . t_q + (u - u_k) t_u - ds = 0,   (the arclength condition)

whose bordered Jacobian [[K, R_u], [w t_q^T, t_u]] (K = dR/dq, eq. 9; R_u = dR/du) stays
regular at a fold, where K is singular. Scaling: the arclength is measured in the norm
|(dq, du)|^2 = w |dq|^2 + du^2 with w = 1 / n (n the number of unknowns q): q by its RMS over
the coordinates, u by itself, both dimensionless (lengths / L and slopes; flow velocity).
The tangent is the null vector of [K, R_u], found from the bordered system with the previous
tangent as the last row (so t . t_prev > 0 keeps its orientation), normalised in that norm.

A corrector has converged when max |R| <= tol s (s the force scale of ancfpipe.statics),
max |dq| <= sqrt(tol) size(q) and |du| <= sqrt(tol) max(1, |u|), as statics.solve, and is
then polished by one more correction (a point's error must stay below the small steps of a
sharp fold: its tangent is that sensitive). Its steps are damped by the natural monotonicity
test, as statics.solve's (at Pi0 = 1e8 the full step overshoots along the stiff axis). A step
is accepted when the corrector converges in at most CORRECTOR_ITERATIONS iterations, stays
within REACH ds of the predictor (beyond the base point's own error) and the tangent turns
by at most MAX_TURN; otherwise ds is halved (which keeps the path from jumping to a nearby
branch at a sharp fold), and it grows by 1.5 (to ds_max) after an easy step. A feature of
the path narrower than REACH ds can still be stepped over, as by any continuation.

Events between two accepted points k, k+1:

- a **fold** (a turning point in u): du/ds changes sign. It is located by regula falsi
  (Illinois) on f(sigma) = t_u at the path point an arclength sigma beyond x_k, until
  |t_u| <= FOLD_TU; near the fold u = u* - f^2 / (2 f') to second order, which is the
  reported ``u_error`` (f' = d t_u / ds from the last bracket), plus the last u correction
  of the located point after two polishing corrections (its round-off): 1e-13 .. 1e-12 on
  the 12-element L-pipe at Pi0 = 1e8, whose fold u agree to 1e-12 between runs that reach
  them by different steps; 1e-25 on the algebraic S-curve of the tests.
- a **branch point** (a bifurcation: a pitchfork or transcritical point, where [K, R_u] loses
  rank): the sign of det of the bordered Jacobian changes, which at a fold it does not (there
  det J = det K / t_u, both factors change sign). It is bracketed, not located, and the path
  is followed straight through it (the orientation rule picks the same branch).

The module works on any ``Problem`` (numpy arrays in, numpy arrays out); ancfpipe.statics
wraps a Model as one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ._core import BandLU
from .errors import ComputationError

#: Largest angle (rad, in the scaled norm) between the tangents of consecutive points.
MAX_TURN = 0.1
#: Largest distance (scaled norm, relative to ds) of a corrector from its predictor.
REACH = 0.2
#: Corrector iterations allowed per arclength step.
CORRECTOR_ITERATIONS = 8
#: Arclength steps per ``follow`` before it gives up (the 12-element L-pipe at Pi0 = 1e8
#: takes 1400 from its first fold at u = 7.21 to u = 12, through 18 folds).
MAX_STEPS = 5000
#: Smallest arclength step (scaled norm) before the continuation gives up.
MIN_DS = 1e-9
#: |du/ds| (unit tangent) at which a located fold is accepted.
FOLD_TU = 1e-9
#: Regula falsi iterations at most, per fold.
FOLD_ITERATIONS = 40


class Problem(Protocol):
    """A static path R(q, u) = 0 with n unknowns q and its derivatives."""

    n: int

    def residual(self, q: np.ndarray, u: float) -> np.ndarray:
        """R(q, u), n values."""

    def jacobians(self, q: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(K = dR/dq (n, n), R_u = dR/du (n,), force scale s of the residual test)."""

    def size(self, q: np.ndarray) -> float:
        """The reference of the step test: max(1, max |q|) (over all coordinates)."""


@dataclass(frozen=True)
class Fold:
    """A turning point of the path in u.

    Attributes:
        u: the flow velocity at which the path turns. u_error: bound on |u - u_fold|.
        q: the problem's unknowns there (free coordinates for a Model).
        turns_to: -1 if the path goes on to lower u (u has a maximum), +1 to higher u.
        index: folds passed before this one on the path (0 for the first).
    """

    u: float
    q: np.ndarray
    turns_to: int
    u_error: float
    index: int


@dataclass(frozen=True)
class BranchPoint:
    """A bifurcation of the path bracketed in u (det of the bordered Jacobian changes sign):
    between the accepted points at u_low and u_high (in path order); q at the later one."""

    u_low: float
    u_high: float
    q: np.ndarray


class TurnedBack(ComputationError):
    """The path turned back at a fold and did not come past the target again."""

    def __init__(self, message: str, folds: Sequence[Fold] = ()) -> None:
        super().__init__(message)
        self.folds = tuple(folds)


@dataclass
class Arc:
    """The outcome of ``follow``: the landing at the target and what was passed on the way.

    Attributes:
        q, u: the equilibrium landed on at the target (u = target).
        landed: what ``land`` returned for it (a statics.NewtonResult for a Model).
        folds, branch_points: events on the way, in path order.
        steps: arclength steps accepted. ds: the last step (scaled norm).
        behind: (q, u) of the path point before the landing, on the same stretch of path
            (its secant to the landing orients a continuation from there).
    """

    q: np.ndarray
    u: float
    landed: object
    folds: list[Fold] = field(default_factory=list)
    branch_points: list[BranchPoint] = field(default_factory=list)
    steps: int = 0
    ds: float = 0.0
    behind: tuple[np.ndarray, float] | None = None


@dataclass
class _Point:
    q: np.ndarray
    u: float
    t: np.ndarray  # unit tangent (n + 1), scaled norm
    det_sign: float  # sign of det of the bordered Jacobian with t as the last row
    du_last: float = 0.0  # the corrector's last |du|, not applied: the error of u
    error: float = 0.0  # the scaled norm of that last correction: the error of (q, u)


def _norm(v: np.ndarray, w: float) -> float:
    return math.sqrt(w * float(v[:-1] @ v[:-1]) + float(v[-1]) ** 2)


def _bordered(K: np.ndarray, Ru: np.ndarray, t: np.ndarray, w: float) -> np.ndarray:
    """[[K, R_u], [w t_q^T, t_u]], each row divided by its largest entry (the force rows are
    up to 1e10 times the arclength row at Pi0 = 1e8; partial pivoting needs them alike)."""
    n = K.shape[0]
    J = np.empty((n + 1, n + 1))
    J[:n, :n], J[:n, n], J[n, :n], J[n, n] = K, Ru, w * t[:n], t[n]
    big = np.abs(J).max(axis=1)
    big[big == 0.0] = 1.0
    return J / big[:, None], big


def _factors(J: np.ndarray) -> BandLU | None:
    """LU factors of the (row-scaled) bordered Jacobian, or None if singular."""
    if not np.all(np.isfinite(J)):
        return None
    lu = BandLU(np.ascontiguousarray(J))  # dense here: the bordered row and column are full
    return None if lu.zero_pivot else lu


def _solve_lu(lu: BandLU, b: np.ndarray) -> np.ndarray | None:
    x = lu.solve(np.ascontiguousarray(b, dtype=float))
    return x if np.all(np.isfinite(x)) else None


def _solve(J: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    lu = _factors(J)
    return None if lu is None else _solve_lu(lu, b)


def tangent(K: np.ndarray, Ru: np.ndarray, previous: np.ndarray,
            w: float) -> tuple[np.ndarray, float] | None:
    """(unit tangent t of the path, the null vector of [K, R_u] with t . previous > 0; the
    sign of det [[K, R_u], [w t_q^T, t_u]]), or None if the bordered system is singular."""
    J, _ = _bordered(K, Ru, previous, w)
    rhs = np.zeros(K.shape[0] + 1)
    rhs[-1] = 1.0
    t = _solve(J, rhs)
    if t is None:
        return None
    t /= _norm(t, w)
    Jt, _ = _bordered(K, Ru, t, w)
    return t, float(np.linalg.slogdet(Jt)[0])


def _correct(problem: Problem, base: _Point, ds: float, tol: float, w: float,
             polish: int = 0, reach: float = 0.0) -> tuple[_Point, int] | None:
    """The path point an arclength ds beyond ``base`` (its tangent orienting the new one)
    and the corrector's iterations; None if the corrector does not converge (or, with
    ``reach``, moves further than reach * ds from the predictor, plus twice the base's own
    error). Steps are damped by the
    natural monotonicity test, as statics.solve (the scaled norm of the simplified correction
    must shrink): at Pi0 = 1e8 the full step often overshoots along the stiff axis.
    ``polish``: corrections applied after convergence (the last one computed, not applied,
    gives the point's ``du_last``)."""
    n, t = problem.n, base.t
    q, u = base.q + ds * t[:n], base.u + ds * t[n]
    pred = np.append(q, u)
    R = problem.residual(q, u)
    root = math.sqrt(tol)
    for it in range(CORRECTOR_ITERATIONS + polish + 1):
        K, Ru, scale = problem.jacobians(q, u)
        if not (np.all(np.isfinite(K)) and np.all(np.isfinite(Ru))):
            return None
        J, big = _bordered(K, Ru, t, w)
        lu = _factors(J)
        if lu is None:
            return None
        arc = w * float((q - base.q) @ t[:n]) + (u - base.u) * t[n] - ds
        dx = _solve_lu(lu, -np.append(R, arc) / big)
        if dx is None:
            return None
        if (float(np.abs(R).max(initial=0.0)) <= tol * scale
                and float(np.abs(dx[:n]).max(initial=0.0)) <= root * problem.size(q)
                and abs(dx[n]) <= root * max(1.0, abs(u))):
            if polish > 0:
                polish -= 1
                q, u = q + dx[:n], u + float(dx[n])
                R = problem.residual(q, u)
                continue
            found = tangent(K, Ru, t, w)
            if found is None:
                return None
            return _Point(q, u, found[0], found[1], abs(float(dx[n])), _norm(dx, w)), it
        step, lam = _norm(dx, w), 1.0
        for _halving in range(7):
            q_try, u_try = q + lam * dx[:n], u + lam * float(dx[n])
            R_try = problem.residual(q_try, u_try)
            if np.all(np.isfinite(R_try)):
                arc = w * float((q_try - base.q) @ t[:n]) + (u_try - base.u) * t[n] - ds
                simplified = _solve_lu(lu, -np.append(R_try, arc) / big)
                if simplified is not None and _norm(simplified, w) <= (1.0 - 0.25 * lam) * step:
                    break
            lam *= 0.5
        else:
            return None  # no step lowers the simplified correction
        q, u, R = q_try, u_try, R_try
        if reach and _norm(np.append(q, u) - pred, w) > reach * ds + 2.0 * base.error:
            return None  # wandered off: towards another branch
    return None


def _locate(problem: Problem, a: _Point, b: _Point, ds: float, tol: float, w: float,
            index: int) -> Fold:
    """The fold between accepted points a and b (t_u of opposite signs), by regula falsi
    (Illinois) on t_u along the path from a (module docstring)."""
    lo, f_lo, hi, f_hi = 0.0, float(a.t[-1]), ds, float(b.t[-1])
    best, f_best = (0.0, f_lo) if abs(f_lo) <= abs(f_hi) else (ds, f_hi)
    true = [f_lo, f_hi]  # t_u at lo and hi, without Illinois' halving
    side = 0
    for _ in range(FOLD_ITERATIONS):
        if abs(f_best) <= FOLD_TU or hi - lo <= 1e-15 * ds:
            break
        sigma = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        found = _correct(problem, a, sigma, tol, w, polish=1)
        if found is None:  # keep the bracket's better end
            break
        f = float(found[0].t[-1])
        if abs(f) < abs(f_best):
            best, f_best = sigma, f
        if (f > 0) == (f_lo > 0):
            lo, f_lo, true[0] = sigma, f, f
            f_hi = 0.5 * f_hi if side == -1 else f_hi
            side = -1
        else:
            hi, f_hi, true[1] = sigma, f, f
            f_lo = 0.5 * f_lo if side == 1 else f_lo
            side = 1
    slope = abs(true[1] - true[0]) / (hi - lo) if hi > lo else 0.0  # |d t_u / ds|
    found = _correct(problem, a, best, tol, w, polish=2)
    p = found[0] if found is not None else (a if best == 0.0 else b)
    f_p = float(p.t[-1])
    err = min(f_p ** 2 / (2.0 * slope) if slope > 0 else math.inf, abs(b.u - a.u))
    return Fold(float(p.u), p.q.copy(), -1 if a.t[-1] > 0 else 1, err + p.du_last, index)


def follow(problem: Problem, q: np.ndarray, u: float, previous: np.ndarray, target: float,
           land: Callable[[np.ndarray, float], tuple[np.ndarray, object] | None], *,
           tol: float, ds: float, ds_max: float, fold_index: int = 0,
           mirror_at: float | None = None,
           progress: Callable[[float], None] | None = None) -> Arc:
    """Follow the path from the equilibrium (q, u) by pseudo-arclength until it first passes
    ``target``, and land on it there.

    ``previous``: a direction (dq, du) roughly along the path, towards the target (e.g. the
    secant of the last two natural-parameter steps); ``land(q_guess, target)`` solves at
    u = target from a guess and returns (q, what to keep) or None. ``ds``: the first step,
    ``ds_max`` the largest (scaled norm). ``fold_index``: folds passed before (q, u).
    ``mirror_at``: a u behind (q, u), away from the target, at which the residual is even
    (R(q, mirror_at + d) = R(q, mirror_at - d)): a path that comes back to it has turned back
    for good (at a regular point there dR/du = 0, so the path crosses with dq/ds = 0 and
    beyond it retraces the mirror image of what was followed).

    Raises TurnedBack (naming the folds) if the path comes back to ``mirror_at``;
    ComputationError if it takes MAX_STEPS steps without passing ``target``, the step falls
    below MIN_DS or the start's tangent cannot be computed.
    """
    n = problem.n
    w = 1.0 / max(n, 1)
    sign = 1.0 if target >= u else -1.0
    q = np.array(q, dtype=float)
    K, Ru, _ = problem.jacobians(q, u)
    start = tangent(K, Ru, np.asarray(previous, dtype=float) / _norm(previous, w), w)
    if start is None:
        raise ComputationError(f"the static path's tangent at u = {u:.6g} cannot be computed "
                               "(the bordered Jacobian [K, dR/du] is singular)")
    point = _Point(q, float(u), start[0], start[1])
    arc = Arc(q, u, None, steps=0)
    ds = min(ds, ds_max)
    while True:
        if arc.steps >= MAX_STEPS:
            heading = "higher" if point.t[n] > 0 else "lower"
            raise ComputationError(
                f"the static path, followed by pseudo-arclength from u = {u:.6g} through "
                f"{len(arc.folds)} folds ({_fold_list(arc.folds[:4])}"
                f"{', ...' if len(arc.folds) > 4 else ''}), has not passed u = {target:.6g} in "
                f"{MAX_STEPS} steps (it is at u = {point.u:.6g}, heading to {heading} u)"
                f"{_crossings(arc)}: a path folding this often is usually the mesh's; check it "
                "on a refined mesh")
        found = _correct(problem, point, ds, tol, w, polish=1, reach=REACH)
        turn = (math.acos(min(1.0, max(-1.0, w * float(found[0].t[:n] @ point.t[:n])
                                        + float(found[0].t[n] * point.t[n]))))
                if found is not None else math.inf)
        if found is None or turn > MAX_TURN:
            ds *= 0.5
            if ds < MIN_DS:
                raise _collapsed(arc, point)
            continue
        new, iterations = found
        done = False
        folds = ([_locate(problem, point, new, ds, tol, w, fold_index + len(arc.folds))]
                 if (new.t[n] > 0) != (point.t[n] > 0) else [])
        if sign * (new.u - target) >= 0.0 > sign * (point.u - target):
            theta = (target - point.u) / (new.u - point.u)
            landed = land(point.q + theta * (new.q - point.q), target)
            if landed is None:  # come nearer first
                ds *= 0.5
                if ds < MIN_DS:
                    raise _collapsed(arc, point, f"Newton at u = {target:.6g} did not converge "
                                     "from the path's points around it")
                continue
            arc.q, arc.u, arc.landed, done = landed[0], float(target), landed[1], True
            arc.behind = (point.q, point.u)
        arc.folds += folds
        if new.det_sign != point.det_sign:
            arc.branch_points.append(BranchPoint(point.u, new.u, new.q.copy()))
        arc.steps += 1
        arc.ds = ds
        if done:
            return arc
        if mirror_at is not None and sign * (new.u - mirror_at) <= 0.0:
            raise _turned_back(arc, target, f"comes back to u = {mirror_at:.6g}, where the "
                               "residual is even in u: beyond it lies the mirror image of the "
                               "path followed, so the path never reaches the target")
        point = new
        if progress is not None:
            progress(point.u)
        if iterations <= 6 and turn <= 0.5 * MAX_TURN:  # the polish included
            ds = min(1.5 * ds, ds_max)


def _fold_list(folds: Sequence[Fold]) -> str:
    return ", ".join(f"u = {f.u:.6g} (turning to {'lower' if f.turns_to < 0 else 'higher'} u)"
                     for f in folds)


def _turned_back(arc: Arc, target: float, how: str) -> TurnedBack:
    where = (f"turns back at the fold{'s' * (len(arc.folds) > 1)} {_fold_list(arc.folds)} and "
             if arc.folds else "")
    return TurnedBack(f"the static path {where}{how}: the equilibria at u = {target:.6g} do "
                      f"not exist on this branch{_crossings(arc)}", arc.folds)


def _crossings(arc: Arc) -> str:
    if not arc.branch_points:
        return ""
    where = ", ".join(f"[{b.u_low:.6g}, {b.u_high:.6g}]" for b in arc.branch_points)
    return (f" (it passed branch points, bifurcations, at u in {where}: the other branches "
            "through them were not followed)")


def _collapsed(arc: Arc, point: _Point, why: str = "") -> ComputationError:
    passed = f" after the folds {_fold_list(arc.folds)}" if arc.folds else ""
    why = why or (f"no converged corrector within a tangent turn of {MAX_TURN} rad: the path "
                  "has a cusp or a branch point of higher order there")
    return ComputationError(f"the pseudo-arclength step collapsed below {MIN_DS:.0e} at "
                            f"u = {point.u:.6g}{passed}: {why}")


def newton_at(problem: Problem, tol: float,
              max_iter: int = 25) -> Callable[[np.ndarray, float], tuple[np.ndarray, int] | None]:
    """A ``land`` for ``follow``: plain Newton on R(q, target) = 0 from the guess (the
    corrector's convergence tests); returns (q, iterations) or None."""

    def land(q: np.ndarray, u: float) -> tuple[np.ndarray, int] | None:
        q = np.array(q, dtype=float)
        for it in range(max_iter + 1):
            R = problem.residual(q, u)
            K, _, scale = problem.jacobians(q, u)
            dq = _solve(K, -R)
            if dq is None:
                return None
            if (float(np.abs(R).max(initial=0.0)) <= tol * scale
                    and float(np.abs(dq).max(initial=0.0)) <= math.sqrt(tol) * problem.size(q)):
                return q, it
            q = q + dq
        return None

    return land
