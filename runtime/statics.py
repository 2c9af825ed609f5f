# SPDX-License-Identifier: MIT
"""Static equilibria, eq. (7): Newton-Raphson with the analytic tangent and continuation in u.

Convergence combines a relative residual and a step test. With r = K_u q + f_el(q) on the
free coordinates, K = K_u + K_T the tangent of eq. (9) and dq = -K^-1 r the Newton correction
at the iterate, the iterate is converged when both

    max_i |r_i| <= tol * s,   s = max_i sum_j |K_ij| |q_j|  (free rows i, all coordinates j),
    max |dq| <= sqrt(tol) * max(1, max |q|).

s (dimensionless force, like r) is the size of the terms whose cancellation gives r, so
round-off in r is a fixed fraction of it, about 1e-17 .. 1e-16, whatever the mesh, Pi0 or bend
radius (s grows like Pi0 / l and 1 / l^3 for elements of length l): the first test is a
normwise backward error, met unless tol is below round-off. It alone accepts far-from-converged
states when s is large (at Pi0 = 1e8 the undeformed pipe at u = 0.25 has relative residual 8e-12,
yet the deflection is 1e-2), hence the step test; its round-off floor is 1e-15 .. 1e-12 for 12 to
200 elements, and a correction of sqrt(tol) leaves an error of order tol after quadratic
convergence. tol is numerics.newton_tol (default 1e-10). The converged iterate is then polished
by at most POLISH_STEPS further Newton steps, each kept only if it lowers max |r|, so that
the result sits at round-off. Steps are damped by Deuflhard's natural monotonicity test
(the simplified correction K^-1 r(q + lam dq) must shrink), which, unlike max |r|, is blind to
the huge axial rows: the full step from the straight state raises max |r| a hundredfold along
the axis and is still the right step.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import checks
from . import defaults as D
from . import static_arclength as arclength
from ._core import BandLU
from .errors import ComputationError, param
from .model import Model
from .static_arclength import BranchPoint, Fold, TurnedBack

#: Further Newton steps after convergence, each kept if it lowers the residual.
POLISH_STEPS = 3
#: Corrections below this (relative to max(1, max |q|)) that stop shrinking are round-off.
STALL_STEP = 1e-8
#: Iterations without halving the best correction that count as a stall below STALL_STEP.
STALL_ITERATIONS = 3
#: A step in u whose Newton correction exceeds this times the tangent predictor's increment
#: (max norms) has jumped to another branch (at a fold's tip, or across two folds): it is
#: refused and halved. On the shipped scenes the ratio is at most 0.5 (0.5 exactly where the
#: path starts like u^2).
JUMP_RATIO = 1.0
#: Reciprocal condition number (1-norm) below which the tangent counts as singular.
RCOND_MIN = np.finfo(float).eps


class SingularTangent(ComputationError):
    """The tangent stiffness is singular: an exact zero pivot, or a reciprocal condition
    number below RCOND_MIN (where scipy would warn LinAlgWarning)."""


@dataclass(frozen=True)
class StaticPath:
    """Equilibria along u.

    Attributes:
        u: flow velocities of the requested states.
        q: (n_u, n_coords) full coordinates of each equilibrium.
        residual: max |K_u q + f_el(q)| on the free coordinates at each state (dimensionless
            force, absolute).
        steps: continuation steps taken (accepted, natural and pseudo-arclength), for the
            record.
        relative: residual / s at each state (s: the force scale of the module docstring).
        folds: the folds passed on the way (static_arclength.Fold, q in full coordinates),
            in path order (each continuation's: from 0 up, then from 0 down).
        branch: folds passed before each state (0: on the branch from u = 0).
        branch_points: bifurcations bracketed on the way (static_arclength.BranchPoint).
    """

    u: np.ndarray
    q: np.ndarray
    residual: np.ndarray
    steps: int
    relative: np.ndarray | None = None
    folds: tuple[Fold, ...] = ()
    branch: np.ndarray | None = None
    branch_points: tuple[BranchPoint, ...] = ()


@dataclass(frozen=True)
class NewtonResult:
    """Outcome of one Newton solve.

    Attributes:
        q: free coordinates of the last iterate.
        history: max |r| (absolute, dimensionless force) of every iterate.
        scale: force scale s at the last iterate (module docstring).
        converged: both tests of the module docstring met.
        cause: why it stopped unconverged ("singular", "nonfinite", "stalled" or
            "iterations"; "" if converged; "jumped": a continuation step refused by
            JUMP_RATIO). detail: text for the message (e.g. rcond).
        step: max |dq| / max(1, max |q|) of the last correction computed.
    """

    q: np.ndarray
    history: list[float]
    scale: float
    converged: bool
    cause: str = ""
    detail: str = ""
    step: float = math.nan

    @property
    def residual(self) -> float:
        """max |r| of the last iterate (absolute)."""
        return self.history[-1]

    @property
    def relative(self) -> float:
        """max |r| / s of the last iterate."""
        return self.history[-1] / self.scale


def factorise(K: np.ndarray) -> BandLU:
    """LU factors of a tangent stiffness (banded, partial pivoting: BandLU); raises
    SingularTangent (an exact zero pivot, or a reciprocal condition number, estimated as
    LAPACK dgecon does, below RCOND_MIN).

    Compiled, so that a run imports no scipy.linalg (100 ms) and a factorisation costs
    O(n kb^2) instead of dense LAPACK's O(n^3).
    """
    if not np.all(np.isfinite(K)):
        raise SingularTangent("the tangent stiffness K_u + K_T has non-finite entries")
    lu = BandLU(np.ascontiguousarray(K, dtype=float))
    if lu.zero_pivot:
        raise SingularTangent("the tangent stiffness K_u + K_T is singular (exactly zero "
                              f"pivot in column {lu.zero_pivot})")
    rcond = lu.rcond()
    if not rcond >= RCOND_MIN:
        raise SingularTangent("the tangent stiffness K_u + K_T is singular to machine "
                              f"precision (reciprocal condition number {rcond:.1e})")
    return lu


def lu_solve(lu: BandLU, b: np.ndarray) -> np.ndarray:
    """x with K x = b from ``factorise``'s factors."""
    return lu.solve(b)


def solve_tangent(K: np.ndarray, b: np.ndarray) -> np.ndarray:
    """K x = b for a tangent stiffness; raises SingularTangent instead of warning."""
    return lu_solve(factorise(K), b)


def tangent_and_scale(model: Model, q_free: np.ndarray) -> tuple[np.ndarray, float]:
    """(the static tangent on the free coordinates, force scale s = max_i sum_j |K_ij| |q_j|).

    The tangent is the model's own at q (``Model.static_jacobian``: K_u + K_T(q) in the
    paper's model, eq. 9). Rows i are the free coordinates, columns j all coordinates (the
    clamp's fixed ones take part in the cancellation too). Dimensionless force.
    """
    q = model.full(q_free)
    K = model.static_jacobian(q)
    free = model.free
    rows = K[free]
    scale = float((np.abs(rows) @ np.abs(q)).max()) if free.size else 1.0
    return rows[:, free], scale if math.isfinite(scale) and scale > 0 else 1.0


def _size(model: Model, q_free: np.ndarray) -> float:
    """max(1, max |q|) over all coordinates: the reference of the step test."""
    return max(1.0, float(np.abs(model.full(q_free)).max()))


def solve(model: Model, q_free: np.ndarray, tol: float = D.NEWTON_TOL,
          max_iter: int = 25) -> NewtonResult:
    """Newton for K_u q + f_el(q) = 0 (eq. 7) at the model's current u.

    Converged by the two tests of the module docstring; steps damped by the natural
    monotonicity test (halved up to 6 times). Never raises for non-convergence: the result
    says why it stopped (a singular tangent, a non-finite residual, a stall at round-off:
    corrections below STALL_STEP that stop shrinking, or ``max_iter`` iterations).
    """
    q = checks.finite_array("q_free", q_free, model.n_free)
    tol = checks.option("numerics", "newton_tol", tol)
    max_iter = checks.integer("max_iter", max_iter, ge=1)
    r = model.static_residual(q)
    history, steps = [float(np.abs(r).max())], []
    step_tol = math.sqrt(tol)
    scale = 1.0
    while True:
        if not math.isfinite(history[-1]):
            return NewtonResult(q, history, scale, False, "nonfinite",
                                "the residual became non-finite (Newton diverged)")
        try:
            K, scale = tangent_and_scale(model, q)
            lu = factorise(K)
        except SingularTangent as err:
            return NewtonResult(q, history, scale, False, "singular", str(err))
        dq = -lu_solve(lu, r)
        size = _size(model, q)
        step = float(np.abs(dq).max())
        steps.append(step / size)
        if history[-1] <= tol * scale and step <= step_tol * size:
            return _polish(model, q, r, dq, history, scale, steps[-1])
        if _stalled(steps):
            return NewtonResult(q, history, scale, False, "stalled", "", steps[-1])
        if len(history) > max_iter:
            return NewtonResult(q, history, scale, False, "iterations",
                                f"no convergence in {max_iter} iterations", steps[-1])
        lam = 1.0
        for _halving in range(7):
            trial = q + lam * dq
            r_trial = model.static_residual(trial)
            n_trial = float(np.abs(r_trial).max())
            if math.isfinite(n_trial):
                simplified = float(np.abs(lu_solve(lu, r_trial)).max())
                if simplified <= (1.0 - 0.25 * lam) * step:
                    break
            lam *= 0.5
        q, r = trial, r_trial
        history.append(n_trial)


def _stalled(steps: list[float]) -> bool:
    """Corrections below STALL_STEP whose best has not halved in STALL_ITERATIONS steps."""
    k = STALL_ITERATIONS
    if len(steps) <= k or steps[-1] > STALL_STEP:
        return False
    return min(steps[-k:]) > 0.5 * min(steps[:-k])


def _polish(model: Model, q: np.ndarray, r: np.ndarray, dq: np.ndarray, history: list[float],
            scale: float, step: float) -> NewtonResult:
    """Up to POLISH_STEPS more Newton steps, each kept only if it lowers max |r|."""
    for k in range(POLISH_STEPS):
        if k:
            try:
                K, scale = tangent_and_scale(model, q)
                dq = -solve_tangent(K, r)
            except SingularTangent:
                break
        trial = q + dq
        r_trial = model.static_residual(trial)
        n_trial = float(np.abs(r_trial).max())
        if not n_trial < history[-1]:
            break
        q, r = trial, r_trial
        history.append(n_trial)
    return NewtonResult(q, history, scale, True, step=step)


def reachable_tol(result: NewtonResult) -> float:
    """A newton_tol that the stalled iteration could meet: ten times its recent relative
    residual and a hundred times its recent squared step, rounded up to a power of ten."""
    recent = max(result.history[-STALL_ITERATIONS - 1:]) / result.scale
    need = max(10.0 * recent, 100.0 * result.step ** 2, 1e-300)
    return 10.0 ** math.ceil(math.log10(need))


def _summary(history: list[float]) -> str:
    if len(history) <= 4:
        return ", ".join(f"{h:.2e}" for h in history)
    return (f"{history[0]:.2e}, {history[1]:.2e}, ..., {history[-1]:.2e} "
            f"({len(history) - 1} iterations, best {min(history):.2e})")


def failure(model: Model, result: NewtonResult, tol: float, where: str = "",
            fix: str = "") -> ComputationError:
    """The ComputationError for an unconverged Newton solve, with a fix that can work.

    ``where``: extra context (e.g. the continuation's collapsed step); ``fix``: the advice for
    causes that the caller knows better (a fold of the path); the module gives the advice for
    a tolerance below round-off and a singular tangent itself.
    """
    u = model.params.u
    head = (f"Newton did not converge at u = {u:.6g}{where}: residual history "
            f"{_summary(result.history)} (absolute; force scale {result.scale:.2e}, relative "
            f"residual {result.relative:.1e}, tolerance {param('newton_tol')} = {tol:.1e} "
            "relative)")
    if result.cause == "stalled":
        return ComputationError(
            f"{head}; the iteration stalls at round-off (corrections stopped shrinking at "
            f"{result.step:.1e} of max |q|): the tolerance is below what this problem can "
            f"reach; use {param('newton_tol')} >= {reachable_tol(result):.0e}")
    if result.cause == "singular":
        return ComputationError(f"{head}; {result.detail}; {_singular_fix(model, u)}")
    if model.gauss_points < 3:  # the under-integrated element is the likely cause
        fix = _singular_fix(model, u)
    return ComputationError(f"{head}; {result.detail}; {fix or _start_fix()}")


def _singular_fix(model: Model, u: float) -> str:
    if model.gauss_points < 3:
        return (f"{param('gauss_points')} = {model.gauss_points} under-integrates the element "
                "and leaves it without stiffness in some deformations; use "
                f"{param('gauss_points')} = 5 "
                "(the default)")
    return (f"the equilibrium path has a divergence (buckling) or fold point at u = {u:.6g}: "
            "ask for u below it, or add supports")


def _start_fix() -> str:
    return ("the start is too far from an equilibrium: continue in u from a nearer state "
            "(statics.continuation)")


def newton(model: Model, q_free: np.ndarray, tol: float = D.NEWTON_TOL, max_iter: int = 25,
           raise_on_fail: bool = True) -> tuple[np.ndarray, list[float], bool]:
    """Solve K_u q + f_el(q) = 0 (eq. 7) at the model's current u (see ``solve``).

    Returns (q_free, residual history, converged); with ``raise_on_fail`` an unconverged
    solve raises ComputationError naming the cause and a fix.
    """
    result = solve(model, q_free, tol, max_iter)
    if not result.converged and raise_on_fail:
        raise failure(model, result, tol)
    return result.q, result.history, result.converged


def continuation(model: Model, targets: Sequence[float], u_step: float = D.U_STEP,
                 tol: float = D.NEWTON_TOL, u_start: float = 0.0, q_start: np.ndarray | None = None,
                 min_step: float = 1e-5,
                 progress: Callable[[float], None] | None = None,
                 start_converged: bool = False) -> StaticPath:
    """Follow the equilibrium from (u_start, q_start) through increasing target velocities,
    or through decreasing ones when every target is below u_start.

    The step in u is at most ``u_step``, halved when Newton fails, and the predictor is the
    path tangent dq/du = -K^-1 dR/du (docs/model.md, "Static continuation": a jump of 1 in u
    fails near u = 9). Where the step collapses below ``min_step`` (a fold: no equilibrium
    beyond, or a hard point) the path is followed by pseudo-arclength in (q, u)
    (static_arclength.follow) through its folds until it first passes the next target, lands
    there and goes on in u; the folds are returned with the path and each state's ``branch``
    counts the folds before it. The states are returned in the order reached (targets
    ascending, or descending below u_start). The model is not changed (each u is
    ``model.at(u=...)``). Raises ComputationError if Newton fails at u_start, stalls at
    round-off above ``tol`` (halving cannot help), or the pseudo-arclength fails too (its
    step collapses), naming the u; TurnedBack (a ComputationError) naming the folds' u if the
    path turns back and does not come past the target again.
    ``start_converged``: q_start is already an equilibrium at u_start (converged to tol):
    it is not solved again (targets beyond u_start only).
    """
    targets = np.asarray(sorted(checks.number("u", t) for t in np.ravel(targets)))
    u_step = checks.option("numerics", "u_step", u_step)
    tol = checks.option("numerics", "newton_tol", tol)
    u_start = checks.number("u_start", u_start)
    min_step = checks.number("min_step", min_step, gt=0.0)
    down = bool(targets.size) and targets[-1] < u_start - 1e-14  # all below: continue down
    if down:
        targets = targets[::-1]
    elif targets.size and targets[0] < u_start - 1e-14:
        raise ValueError(f"targets must be >= u_start = {u_start} (or all below it)")
    sign = -1.0 if down else 1.0  # the direction of continuation in u
    q = (model.q0[model.free].copy() if q_start is None
         else checks.finite_array("q_start", q_start, model.n_free))
    u = float(u_start)
    at_u = model.at(u=u)
    if (start_converged and q_start is not None and targets.size
            and sign * (targets[0] - u) > 1e-12):
        last = None  # q_start is an equilibrium at u_start already (a path's point)
    else:
        last = solve(at_u, q, tol)
        if not last.converged:
            raise failure(at_u, last, tol)
        q = last.q
    states, norms, rels, steps = [], [], [], 0
    folds, branch, branch_points = [], [], []
    before = (q, u)  # the accepted state before (q, u): their secant orients the arclength
    h_ok = u_step  # the last step that converged
    for target in targets:
        h = min(u_step, sign * (target - u))
        while sign * (target - u) > 1e-14:
            h = min(h, sign * (target - u))
            u_new = target if sign * (target - u) - h < 1e-12 else u + sign * h
            tangent = at_u.flow and sign * u > 0
            pred = q + (u_new - u) * _path_tangent(at_u, q) if tangent else q
            at_new = model.at(u=u_new)
            trial = solve(at_new, pred, tol)
            if trial.converged and tangent and _jumped(q, pred, trial.q):
                trial = dataclasses.replace(
                    trial, converged=False, cause="jumped",
                    detail="it converged on another branch (the correction exceeded the "
                           "predicted increment)")
            if not trial.converged:
                if trial.cause == "stalled":
                    raise failure(at_new, trial, tol)
                h *= 0.5
                if h < min_step:
                    arc = _through_folds(model, q, u, before, target, sign, tol, h_ok, u_step,
                                         len(folds), progress, (at_new, trial, h))
                    folds += [dataclasses.replace(f, q=model.full(f.q)) for f in arc.folds]
                    branch_points += [dataclasses.replace(b, q=model.full(b.q))
                                      for b in arc.branch_points]
                    before, q, u, last = arc.behind, arc.q, arc.u, arc.landed
                    at_u, steps, h = model.at(u=u), steps + arc.steps, min(u_step, arc.ds)
                continue
            before, q, u, steps, last, at_u = (q, u), trial.q, u_new, steps + 1, trial, at_new
            h_ok, h = h, min(u_step, 2.0 * h)
            if progress is not None:
                progress(u)
        states.append(model.full(q))
        norms.append(last.residual)
        rels.append(last.relative)
        branch.append(len(folds))
    return StaticPath(targets, np.array(states).reshape(len(states), -1), np.array(norms), steps,
                      np.array(rels), tuple(folds), np.array(branch, dtype=int),
                      tuple(branch_points))


def _jumped(q: np.ndarray, pred: np.ndarray, found: np.ndarray) -> bool:
    """The Newton correction exceeds JUMP_RATIO times the predicted increment (max norms)."""
    return float(np.abs(found - pred).max()) > JUMP_RATIO * float(np.abs(pred - q).max())


class _ModelPath:
    """A Model as a static_arclength.Problem: R(q, u) of eq. (7) on the free coordinates,
    K = K_u + K_T of eq. (9), dR/du, and the force scale s of the module docstring."""

    def __init__(self, model: Model) -> None:
        self.model, self.n = model, model.n_free
        self._u, self._at = math.nan, model

    def _model(self, u: float) -> Model:
        if u != self._u:  # u = 0 exactly: still the flow kernels (dR/du), its terms vanish
            self._u, self._at = u, self.model.at(u=u if u != 0.0 else 1e-300)
        return self._at

    def residual(self, q: np.ndarray, u: float) -> np.ndarray:
        return self._model(u).static_residual(q)

    def jacobians(self, q: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray, float]:
        at = self._model(u)
        K, scale = tangent_and_scale(at, q)
        return K, at.static_du(q), scale

    def size(self, q: np.ndarray) -> float:
        return _size(self.model, q)


def _through_folds(model: Model, q: np.ndarray, u: float, before: tuple[np.ndarray, float],
                   target: float, sign: float, tol: float, ds: float, u_step: float,
                   passed: int, progress: Callable[[float], None] | None,
                   collapse: tuple[Model, NewtonResult, float]) -> arclength.Arc:
    """static_arclength.follow from the equilibrium (q, u) where the natural step collapsed
    (``collapse``: the model, result and step of the failed solve) to ``target``."""

    def land(guess: np.ndarray, u_target: float) -> tuple[np.ndarray, NewtonResult] | None:
        result = solve(model.at(u=u_target), guess, tol)
        return (result.q, result) if result.converged else None

    secant = np.append(q - before[0], u - before[1])
    if not sign * secant[-1] > 0:  # collapsed at the first step: along u
        secant = np.append(np.zeros(model.n_free), sign)
    mirror = 0.0 if model.static_even_in_u and sign * u > 0 else None
    try:
        return arclength.follow(_ModelPath(model), q, u, secant, target, land, tol=tol, ds=ds,
                                ds_max=u_step, fold_index=passed, mirror_at=mirror,
                                progress=progress)
    except TurnedBack as err:
        first = err.folds[0].u if err.folds else u
        element = f"{_singular_fix(model, u)}; else " if model.gauss_points < 3 else ""
        raise TurnedBack(
            f"{err}; {element}ask for u {'above' if sign < 0 else 'below'} {first:.6g} (the "
            "first fold), or, if the fold is an artefact of the mesh (numerics.error_estimate = "
            "true finds whether a refined mesh has it), more elements in geometry.segments",
            err.folds) from None
    except ComputationError as err:
        at_new, trial, h = collapse
        natural = failure(at_new, trial, tol, f" (continuing from u = {u:.6g}; the step in u "
                          f"was halved to {h:.1e} without convergence)",
                          f"no equilibrium was found near u = {u:.6g} by steps in u")
        raise ComputationError(f"{natural}; the pseudo-arclength continuation from there "
                               f"failed too: {err}; ask for u {'above' if sign < 0 else 'below'} "
                               f"{u:.6g} (the last equilibrium of the path), or, if the mesh is "
                               "the cause (numerics.error_estimate = true compares a refined "
                               "one), more elements in geometry.segments") from None


def path(model: Model, us: Sequence[float], u_step: float = D.U_STEP,
         tol: float = D.NEWTON_TOL,
         progress: Callable[[float], None] | None = None) -> StaticPath:
    """Static equilibria at ``us``, rows in that order (StaticPath with ``u`` = ``us``;
    through folds as ``continuation``: ``folds`` in path order, ``branch`` per row).

    Where the static residual is even in u (``Model.static_even_in_u``, a property the
    derivation generates: the flow's static terms go with u^2 in the paper's model) the
    equilibria at -u are those at u and the path is continued in |u| from 0 (eq. 7);
    otherwise from 0 up through the targets >= 0 and down through the negative ones. The
    model is not changed.
    """
    us = np.asarray(us, dtype=float).ravel()
    if model.static_even_in_u:
        branches = [(np.arange(us.size), np.abs(us))]  # mirrored: solved at |u|
    else:
        up = us >= 0.0
        branches = [(np.flatnonzero(up), us[up]), (np.flatnonzero(~up), us[~up])]
    q = np.empty((us.size, model.pipe.n_coords))
    residual, relative = np.empty(us.size), np.empty(us.size)
    branch = np.zeros(us.size, dtype=int)
    steps, folds, branch_points = 0, (), ()
    for rows, targets in branches:
        if not rows.size:
            continue
        order = rows[np.argsort(np.abs(targets), kind="stable")]  # the order reached from 0
        found = continuation(model, targets, u_step=u_step, tol=tol, progress=progress)
        q[order], residual[order], relative[order] = found.q, found.residual, found.relative
        branch[order] = found.branch
        steps, folds = steps + found.steps, folds + found.folds
        branch_points += found.branch_points
    return StaticPath(us, q, residual, steps, relative, folds, branch, branch_points)


def equilibrium(model: Model, u: float = 0.0, u_step: float = D.U_STEP,
                tol: float = D.NEWTON_TOL) -> np.ndarray:
    """The static equilibrium at u (full coordinates), continued from u = 0 (``path``: in |u|
    where the static residual is even in u). The model is not changed."""
    return path(model, [float(u)], u_step, tol).q[0]


def _path_tangent(model: Model, q: np.ndarray) -> np.ndarray:
    """dq/du along the equilibrium path at the model's current u."""
    try:
        return -solve_tangent(model.static_tangent(q), model.static_du(q))
    except SingularTangent as err:
        raise ComputationError(
            f"the path tangent dq/du at u = {model.params.u:.6g} cannot be computed: {err}; "
            f"{_singular_fix(model, model.params.u)}") from None
