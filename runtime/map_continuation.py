# SPDX-License-Identifier: MIT
"""Pseudo-arclength continuation of the fixed points of a period map, with located bifurcations.

Fixed points of a period map y -> P(y; p) followed in the parameter p (omega for the forced
pipe): unknowns X = (y0, p), equations F = P(y0; p) - y0 = 0 closed by the pseudo-arclength
condition t . (X - X_a) = s, t the unit null vector of dF/dX = [Phi - I, dP/dp] at the
last point X_a (oriented like the previous tangent). Stability from the multipliers of
Phi; bifurcations from the sign changes of the test functions between neighbours
(det(Phi - I): fold, det(Phi + I): period doubling, the number of complex multipliers
outside the unit circle: Neimark-Sacker), then located by regula falsi (Illinois) on the
arclength s between them, each trial point by the same corrector, on the continuous
function of the crossing multiplier (mu - 1, mu + 1 of the real one nearest +1 / -1,
|mu| - 1 of the complex pair nearest the circle) until it is below ``locate_tol``.

Any map given with its derivatives can be continued (continue_map); continuation.py gives
the pipe's (the forced response in omega) and reuses the test functions and ``locate`` on
the limit-cycle branch. The tests pass an independent Duffing oscillator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import defaults as D
from .errors import ComputationError
from .shooting import UNIT_TOL, floquet

#: A period map with its derivatives: (y, p) -> (P(y; p), Phi = dP/dy, dP/dp).
PeriodMap = Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray, np.ndarray]]

#: A point this close to p_stop (relative to the span or the step) lands on it exactly.
STOP_TOL = 1e-6
LOCATE_TOL = 1e-8  # |test function| at a located bifurcation (a multiplier's distance)
LOCATE_EVALS = 30  # corrector solves at most per located bifurcation


@dataclass
class MapPoint:
    """A fixed point of the period map on a branch: parameter ``p``, state ``y0``, the
    multipliers (largest modulus first) and their Floquet verdict, the ``amplitude`` of the
    recorded coordinate (half peak-to-peak over the orbit) and the Newton ``iterations``."""

    p: float
    y0: np.ndarray
    multipliers: np.ndarray
    floquet: dict
    amplitude: float = math.nan
    iterations: int = 0


@dataclass
class MapBranch:
    """A branch of fixed points in order of arclength, and its located bifurcations (dicts:
    ``value`` of p, ``kind``, ``amplitude``, ``test`` = the crossing multiplier's distance
    from the circle there, ``multiplier`` [re, im], ``between`` the neighbours' p)."""

    parameter: str
    points: list[MapPoint] = field(default_factory=list)
    bifurcations: list[dict] = field(default_factory=list)
    stop_reason: str = ""
    steps: int = 0  # RK4 steps per period of the map (fixed along the branch)
    tol: float = 0.0  # Newton tolerance of every point (relative residual)

    def to_dict(self) -> dict:
        """JSON-ready: the parameter, the points, the bifurcations and the stop reason."""
        return {"parameter": self.parameter,
                "points": [{"value": p.p, "amplitude": p.amplitude,
                            "stable": p.floquet["stable"],
                            "max_modulus": p.floquet["max_modulus"],
                            "kind": p.floquet["kind"]} for p in self.points],
                "bifurcations": self.bifurcations, "stop_reason": self.stop_reason,
                "steps_per_period": self.steps}


def _signs(mu: np.ndarray) -> tuple[int, int, int]:
    """(sign det(Phi - I), sign det(Phi + I), complex multipliers on or outside the circle,
    |mu| >= 1 - UNIT_TOL as in shooting.floquet: a conservative system's multipliers all
    sit on the circle to round-off and must not count as crossings)."""
    real = mu[mu.imag == 0.0].real  # LAPACK returns real eigenvalues with exactly zero imag
    cplx = mu[mu.imag != 0.0]
    return (int(np.prod(np.sign(real - 1.0))), int(np.prod(np.sign(real + 1.0))),
            int(np.count_nonzero(np.abs(cplx) >= 1.0 - UNIT_TOL)))


def crossing_value(mu: np.ndarray, kind: str) -> tuple[float, complex]:
    """The continuous test function of ``kind`` and the multiplier it measures."""
    if kind == "neimark-sacker":
        cplx = mu[mu.imag != 0.0]
        if cplx.size == 0:
            return math.nan, complex(math.nan)
        z = cplx[np.argmin(np.abs(np.abs(cplx) - 1.0))]
        return float(abs(z) - 1.0), complex(z)
    target = 1.0 if kind == "fold" else -1.0
    real = mu[mu.imag == 0.0].real
    if real.size == 0:
        return math.nan, complex(math.nan)
    r = float(real[np.argmin(np.abs(real - target))])
    return (r - target) * target, complex(r)  # > 0 outside the circle for both


def stability_changes(mu_a: np.ndarray, mu_b: np.ndarray) -> list[str]:
    """The bifurcations whose test function changes sign between the multipliers mu_a and
    mu_b of two neighbours: "fold", "period-doubling", "neimark-sacker"."""
    sa, sb = _signs(mu_a), _signs(mu_b)
    out = []
    if sa[0] != sb[0]:
        out.append("fold")
    if sa[1] != sb[1]:
        out.append("period-doubling")
    if sa[2] != sb[2]:
        out.append("neimark-sacker")
    return out


def locate(solve: Callable[[float], tuple[np.ndarray, np.ndarray]], s_b: float, kind: str,
           mu_a: np.ndarray, mu_b: np.ndarray, tol: float = LOCATE_TOL,
           max_evals: int = LOCATE_EVALS) -> tuple[float, np.ndarray, np.ndarray, float, bool]:
    """A bifurcation of ``kind`` between two points of a branch, by regula falsi (Illinois).

    ``solve(s)``: the corrected point at arclength s from the first point (s_b at the
    second) -> (X, multipliers). Returns (s, X, multipliers, test value, located): located
    is False when the test function does not change sign or the search ran out of
    ``max_evals`` (X then at the best trial)."""
    ga, gb = crossing_value(mu_a, kind)[0], crossing_value(mu_b, kind)[0]
    if not (math.isfinite(ga) and math.isfinite(gb)) or ga * gb > 0:
        s = 0.5 * s_b
        X, mu = solve(s)
        return s, X, mu, crossing_value(mu, kind)[0], False
    a, b, fa, fb = 0.0, s_b, ga, gb
    side = 0
    best = None
    for _ in range(max_evals):
        s = (a * fb - b * fa) / (fb - fa)
        X, mu = solve(s)
        g = crossing_value(mu, kind)[0]
        if best is None or abs(g) < abs(best[3]):
            best = (s, X, mu, g)
        if not math.isfinite(g) or abs(g) <= tol or abs(b - a) <= 1e-14 * max(1.0, s_b):
            break
        if g * fb > 0:  # replaces b
            b, fb = s, g
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = s, g
            if side == 1:
                fb *= 0.5
            side = 1
    s, X, mu, g = best
    return s, X, mu, g, bool(abs(g) <= tol)


def _corrector(pmap: PeriodMap, X: np.ndarray, extra: Callable, tol: float, max_iter: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Newton on P(y; p) - y = 0 and one more equation extra(X) -> (value, gradient).
    Returns (X, Phi, dP/dp at X, iterations)."""
    m = X.size - 1
    res = math.inf
    for it in range(1, max_iter + 1):
        y, p = X[:m], float(X[m])
        P, Phi, dp = pmap(y, p)
        R = P - y
        g, grad = extra(X)
        A = np.zeros((m + 1, m + 1))
        A[:m, :m] = Phi - np.eye(m)
        A[:m, m] = dp
        A[m] = grad
        d = np.linalg.solve(A, -np.r_[R, g])
        X = X + d
        res = float(np.abs(R).max()) / max(1.0, float(np.abs(y).max()))
        if res <= tol and float(np.abs(d[:m]).max()) <= tol * max(1.0, float(np.abs(y).max())) \
                and abs(d[m]) <= tol * max(1.0, abs(p)):
            return X, Phi, dp, it
        if not np.all(np.isfinite(X)):
            break
    raise ComputationError(f"the forced-response branch: Newton did not converge in "
                           f"{max_iter} iterations at p = {X[-1]:.6g} (residual {res:.2g}); "
                           "take a smaller continuation step")


def _tangent(Phi: np.ndarray, dp: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Unit null vector of [Phi - I, dP/dp], oriented along ``previous``."""
    m = Phi.shape[0]
    A = np.zeros((m + 1, m + 1))
    A[:m, :m] = Phi - np.eye(m)
    A[:m, m] = dp
    A[m] = previous
    t = np.linalg.solve(A, np.r_[np.zeros(m), 1.0])
    t /= np.linalg.norm(t)
    return t if t @ previous >= 0 else -t


def continue_map(pmap: PeriodMap, y0: np.ndarray, p0: float, p_stop: float, step: float,
                 max_points: int = D.FORCED_MAX_POINTS, tol: float = D.FORCED_TOL,
                 max_iter: int = 8,
                 min_step: float | None = None, amplitude: Callable | None = None,
                 parameter: str = "omega", p_bounds: tuple[float, float] | None = None,
                 progress: Callable[[str], None] | None = None,
                 restart: Callable[[], tuple[np.ndarray, str]] | None = None) -> MapBranch:
    """Follow the fixed points of ``pmap`` from (y0 near a fixed point, p0) towards p_stop.

    Pseudo-arclength in (y / sqrt(dim y), p) (the RMS of the state, so that ``step`` means
    the same for any mesh), steps of at most ``step`` (halved on a
    Newton failure down to ``min_step``, default step / 64; grown by 1.5 after an easy
    point); folds are passed (the tangent turns back in p). Ends when p passes p_stop
    (the last point then lands on p_stop exactly, also one that falls within STOP_TOL of it
    instead of a second point beside it), leaves ``p_bounds`` (default the
    interval p0..p_stop widened by its length on both sides), or after ``max_points``.
    ``amplitude(y, p)``: the branch's measure of each point (default nan). ``restart()``:
    another start state and what it is, tried once if Newton fails from y0.
    Every change of a test function between neighbours is located (``locate``) and
    labelled with its kind.
    """
    y0 = np.asarray(y0, float)
    m = y0.size
    wy = 1.0 / math.sqrt(m)  # arclength in (RMS of y, p): the size of the state doesn't matter
    raw_map, raw_amplitude = pmap, amplitude

    def pmap(z, p):
        P, Phi, dp = raw_map(z / wy, p)
        return P * wy, Phi, dp * wy

    amplitude = None if raw_amplitude is None else (lambda z, p: raw_amplitude(z / wy, p))
    y0 = y0 * wy
    direction = 1.0 if p_stop >= p0 else -1.0
    span = abs(p_stop - p0)
    lo, hi = p_bounds if p_bounds is not None else (min(p0, p_stop) - span,
                                                    max(p0, p_stop) + span)
    min_step = step / 64 if min_step is None else min_step
    grad_p = np.zeros(m + 1)
    grad_p[m] = 1.0
    try:
        X, Phi, dp, it = _corrector(pmap, np.r_[y0, p0], lambda X: (X[m] - p0, grad_p), tol,
                                    max_iter)
    except (ComputationError, np.linalg.LinAlgError) as err:
        if restart is None:
            raise
        y1, what = restart()
        try:
            X, Phi, dp, it = _corrector(pmap, np.r_[y1 * wy, p0],
                                        lambda X: (X[m] - p0, grad_p), tol, max_iter)
        except (ComputationError, np.linalg.LinAlgError) as again:
            raise ComputationError(
                f"no periodic orbit found at {parameter} = {p0:g}, neither from the given "
                f"start ({err}) nor from {what} ({again}); start where the response is "
                "simpler (another start value) or after a longer transient") from None
    branch = MapBranch(parameter, tol=tol)
    t = _tangent(Phi, dp, direction * grad_p)

    def point(X, Phi, it):
        mu = np.linalg.eigvals(Phi)
        mu = mu[np.argsort(-np.abs(mu))]
        amp = amplitude(X[:m], float(X[m])) if amplitude is not None else math.nan
        return MapPoint(float(X[m]), X[:m] / wy, mu, floquet(mu, False), amp, it)

    def say(p: MapPoint):
        if progress is not None:
            progress(f"forced branch: {parameter} = {p.p:.6f}, amplitude {p.amplitude:.5g}, "
                     f"{'stable' if p.floquet['stable'] else 'unstable'}")

    branch.points.append(point(X, Phi, it))
    say(branch.points[-1])
    h = step
    while True:
        if len(branch.points) >= max_points:
            branch.stop_reason = f"max_points = {max_points} reached"
            break
        Xa, ta = X, t

        def solve_at(s, Xa=Xa, ta=ta):
            Xs, Phis, dps, its = _corrector(pmap, Xa + s * ta,
                                            lambda Z: (ta @ (Z - Xa) - s, ta), tol, max_iter)
            return Xs, Phis, dps, its

        try:
            Xb, Phib, dpb, it = solve_at(h)
        except (ComputationError, np.linalg.LinAlgError):
            if h / 2 < min_step:
                branch.stop_reason = (f"Newton failed at the smallest step {h:.3g} from "
                                      f"{parameter} = {Xa[m]:.6g}")
                break
            h /= 2
            continue
        pb = point(Xb, Phib, it)
        pa = branch.points[-1]
        for kind in stability_changes(pa.multipliers, pb.multipliers):
            branch.bifurcations.append(_located(kind, solve_at, h, pa, pb, point))
        crossed = (Xb[m] - p_stop) * direction > 0
        near = abs(Xb[m] - p_stop) <= STOP_TOL * max(span, step)  # on p_stop but for round-off
        if (crossed or near) and (Xa[m] - p_stop) * direction <= 0:
            # land on p_stop: natural parameter from the secant guess
            w = (p_stop - Xa[m]) / (Xb[m] - Xa[m])
            Xs, Phis, _, its = _corrector(pmap, Xa + w * (Xb - Xa),
                                          lambda Z: (Z[m] - p_stop, grad_p), tol, max_iter)
            branch.points.append(point(Xs, Phis, its))
            say(branch.points[-1])
            branch.stop_reason = f"{parameter} = {p_stop:g} reached"
            break
        branch.points.append(pb)
        say(pb)
        if not lo <= Xb[m] <= hi:
            branch.stop_reason = f"{parameter} left [{lo:g}, {hi:g}]"
            break
        X, t = Xb, _tangent(Phib, dpb, ta)
        h = min(step, 1.5 * h) if it <= 3 else h
    return branch


def _located(kind, solve_at, h, pa: MapPoint, pb: MapPoint, point) -> dict:
    """locate() a bifurcation of ``kind`` between branch points pa and pb, as a JSON dict."""
    solved: dict[float, tuple] = {}

    def solve(s):
        solved[s] = solve_at(s)
        return solved[s][0], np.linalg.eigvals(solved[s][1])

    try:
        s, _, _, g, ok = locate(solve, h, kind, pa.multipliers, pb.multipliers)
    except (ComputationError, np.linalg.LinAlgError) as err:
        return {"kind": kind, "value": 0.5 * (pa.p + pb.p), "between": [pa.p, pb.p],
                "amplitude": 0.5 * (pa.amplitude + pb.amplitude), "located": False,
                "note": f"not located: {err}"}
    Xs, Phis, _, its = solved[s]
    p = point(Xs, Phis, its)
    _, z = crossing_value(p.multipliers, kind)
    return {"kind": kind, "value": p.p, "between": [pa.p, pb.p], "amplitude": p.amplitude,
            "test": float(g), "multiplier": [float(z.real), float(z.imag)],
            "located": ok, "stable_after": pb.floquet["stable"]}
