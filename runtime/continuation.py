# SPDX-License-Identifier: MIT
"""Continuation of the flutter limit cycle in u from its Hopf point (pseudo-arclength).

Unknowns X = (y0, T, u): a point y0 of the orbit, its period and the flow velocity. The
equations are those of autonomous shooting (runtime/shooting.py),

    P(y0; T, u) - y0 = 0,   f(y_r) . (y0 - y_r) = 0   (phase: the previous point y_r),

closed by one more:

- at the start, the amplitude e . (y0 - y_eq) = eps along the critical eigenvector's real
  part e (unit), y_eq the equilibrium at the Hopf point: the small cycles born there, for a
  few eps (the Hopf normal form gives u - u_cr ~ eps^2, T - T_cr ~ eps^2);
- then pseudo-arclength, t . (X - X_prev) = ds, t the unit secant of the last two points.

dP/dy0 is the monodromy of the variational run (exact for the RK4 map), dP/dT = f(P) (the
step is T / N with N fixed), dP/du by central differences (h = 1e-6 in u). Stability of each
point from its Floquet multipliers (the trivial one set aside); a sign change of a test
function between neighbours (fold, period doubling, Neimark-Sacker: see the forced-response
part below) is located by regula falsi along the arclength and labelled.

The second part continues the fixed points of a period map in a parameter: the forced
response of the pipe in omega (forced_branch), or any map given with its derivatives
(continue_map; the tests pass an independent Duffing oscillator).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .dynamics import BLOW_UP, choose_step
from .errors import ComputationError, InputError
from .model import Model
from .shooting import UNIT_TOL, floquet, period_map
from .statics import continuation as static_path

DU = 1e-6  # central-difference step in u for dP/du


@dataclass
class CyclePoint:
    """A limit cycle on the branch: u, period T, y0 on it, its tip-X half peak-to-peak
    ``amplitude`` (dimensionless length), Floquet verdict and multipliers, and the Newton
    ``iterations`` of its corrector."""

    u: float
    period: float
    y0: np.ndarray
    amplitude: float
    floquet: dict
    multipliers: np.ndarray
    iterations: int = 0


@dataclass
class CycleBranch:
    """The branch from the Hopf point: its points in order, the Hopf data and labels;
    ``failed``: the arclength steps whose Newton failed (each was retried at half the step)."""

    u_cr: float
    omega_cr: float
    points: list[CyclePoint] = field(default_factory=list)
    bifurcations: list[dict] = field(default_factory=list)
    steps: int = 0  # RK4 steps per period of every point's period map
    tol: float = 0.0  # Newton tolerance of every point (relative residual)
    failed: int = 0  # arclength corrector solves that failed (the step then halved)

    def to_dict(self) -> dict:
        return {"u_cr": self.u_cr, "omega_cr": self.omega_cr,
                "period_cr": 2 * math.pi / self.omega_cr,
                "points": [{"u": p.u, "period": p.period, "amplitude": p.amplitude,
                            "stable": p.floquet["stable"],
                            "max_modulus": p.floquet["max_modulus"]} for p in self.points],
                "bifurcations": self.bifurcations}


def _map(model: Model, y: np.ndarray, T: float, u: float, steps: int):
    model.set(u=u)
    rhs = model.first_order()
    yT, Phi = period_map(model, y, 0.0, T, steps, rhs)
    return yT, Phi, rhs


def _du(model: Model, y: np.ndarray, T: float, u: float, steps: int) -> np.ndarray:
    w = np.zeros(1, np.intp)
    out = []
    for s in (1.0, -1.0):
        model.set(u=u + s * DU)
        r = model.first_order().rk4(y, 0.0, T / steps, steps, w, 0, 0, 0, BLOW_UP)
        out.append(r[3])
    model.set(u=u)
    return (out[0] - out[1]) / (2 * DU)


def _amplitude(model: Model, y0: np.ndarray, T: float, steps: int) -> float:
    i = model.pipe.tip_node * 4
    pos = -np.ones(model.pipe.n_coords, dtype=int)
    pos[model.free] = np.arange(model.n_free)
    w = np.array([pos[i]], np.intp)
    _, W, _, _, _, _ = model.first_order().rk4(y0, 0.0, T / steps, steps + 1, w, 1, 0, 0,
                                                BLOW_UP)
    return float(0.5 * (W[:, 0].max() - W[:, 0].min()))


def _newton(model, X, steps, extra, tol, max_iter):
    """Newton on (y0, T, u) with the phase condition through X's own y0 and one extra
    equation extra(X) -> (value, gradient)."""
    m = X.size - 2
    y_r = X[:m].copy()
    model.set(u=float(X[-1]))
    f_r = model.first_order()(0.0, y_r)
    for it in range(1, max_iter + 1):
        y, T, u = X[:m], float(X[m]), float(X[m + 1])
        yT, Phi, rhs = _map(model, y, T, u, steps)
        R = yT - y
        g, grad = extra(X)
        A = np.zeros((m + 2, m + 2))
        A[:m, :m] = Phi - np.eye(m)
        A[:m, m] = rhs(T, yT)
        A[:m, m + 1] = _du(model, y, T, u, steps)
        A[m, :m] = f_r
        A[m + 1] = grad
        rhs_vec = -np.r_[R, f_r @ (y - y_r), g]
        d = np.linalg.solve(A, rhs_vec)
        X = X + d
        res = float(np.abs(R).max()) / max(1.0, float(np.abs(y).max()))
        if res <= tol and abs(d[m]) <= tol * T and abs(d[m + 1]) <= tol * max(1.0, abs(u)):
            return X, Phi, it  # Phi of the last iterate: X moved by <= tol since
    raise ComputationError(f"the limit-cycle branch: Newton did not converge in {max_iter} "
                           f"iterations at u = {X[-1]:.6g} (residual {res:.2g}); take a "
                           "smaller arclength step")


def limit_cycle_branch(model: Model, u_cr: float, omega_cr: float,
                       eps: tuple[float, ...] = (0.2, 0.4, 0.6), u_stop: float = 8.0,
                       ds: float = 1.0, max_points: int = 30, tol: float = 1e-8,
                       max_iter: int = 10,
                       progress: Callable[[str], None] | None = None) -> CycleBranch:
    """Follow the limit cycle born at the Hopf point (u_cr, omega_cr of eigen.stability).

    The first points at amplitudes ``eps`` (along the critical eigenvector), then
    pseudo-arclength steps ``ds`` (in the scaled unknowns: y0 / sqrt(2 nf), i.e. its RMS,
    T / T_cr and u) until u passes
    ``u_stop`` or ``max_points``; a step whose Newton fails is halved (down to ds / 16),
    and grows again by 1.5 up to ds after a success; the step that passes u_stop is
    followed by a point at u = u_stop exactly (inserted before it). Steps per period: the RK4 step at the Hopf equilibrium,
    fixed along the branch.
    """
    n = model.n_free
    q_eq = static_path(model, [u_cr]).q[0][model.free]
    y_eq = np.r_[q_eq, np.zeros(n)]
    M, C, K = model.linearised(q_eq)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, V = np.linalg.eig(A)
    near = np.flatnonzero(lam.imag > 0)
    k = near[np.argmin(np.abs(lam[near] - 1j * omega_cr))]
    v = V[:, k] / np.abs(V[:, k]).max()
    e = v.real / np.linalg.norm(v.real)
    T_cr = 2 * math.pi / omega_cr
    steps = int(math.ceil(T_cr / choose_step(model, q_eq).dt))
    branch = CycleBranch(u_cr, omega_cr, steps=steps, tol=tol)
    X_list = []
    for a in eps:
        guess = (np.r_[y_eq + a * v.real / (e @ v.real), T_cr, u_cr] if not X_list
                 else X_list[-1] * 1.0)
        if X_list:  # scale the previous cycle about the equilibrium
            prev_a = eps[len(X_list) - 1]
            guess[:2 * n] = y_eq + (X_list[-1][:2 * n] - y_eq) * (a / prev_a)

        def amp(X, a=a):
            return e @ (X[:2 * n] - y_eq) - a, np.r_[e, 0.0, 0.0]

        X, Phi, its = _newton(model, guess, steps, amp, tol, max_iter)
        X_list.append(X)
        branch.points.append(_point(model, X, Phi, steps, its))
        _say(progress, branch.points[-1])
    scale = np.r_[np.full(2 * n, 1.0 / math.sqrt(2 * n)), 1.0 / T_cr, 1.0]
    h = ds
    while X_list[-1][-1] < u_stop and len(branch.points) < max_points:
        sec = (X_list[-1] - X_list[-2]) * scale
        t = sec / np.linalg.norm(sec)

        def arclength(X, X0=X_list[-1], t=t):
            return t @ ((X - X0) * scale) - h, t * scale

        try:
            X, Phi, its = _newton(model, X_list[-1] + h * t / scale, steps, arclength, tol,
                                  max_iter)
        except ComputationError:
            if h < ds / 16:
                raise
            branch.failed += 1
            h /= 2  # a shorter step: the predictor is closer
            continue
        used, X0 = h, X_list[-1]
        h = min(ds, 1.5 * h)
        X_list.append(X)
        branch.points.append(_point(model, X, Phi, steps, its))
        _say(progress, branch.points[-1])
        a, b = branch.points[-2], branch.points[-1]
        for kind in _changes(_nontrivial(a.multipliers), _nontrivial(b.multipliers)):
            branch.bifurcations.append(_locate_on_cycles(model, kind, a, b, X0, t, scale,
                                                         used, steps, tol, max_iter))
    if len(X_list) > len(eps) and X_list[-1][-1] > u_stop > X_list[-2][-1]:
        # land on u_stop: natural parameter, from the secant interpolation
        a, b = X_list[-2], X_list[-1]
        guess = a + (u_stop - a[-1]) / (b[-1] - a[-1]) * (b - a)
        grad = np.zeros(2 * n + 2)
        grad[-1] = 1.0
        X, Phi, its = _newton(model, guess, steps, lambda X: (X[-1] - u_stop, grad), tol,
                              max_iter)
        branch.points.insert(len(branch.points) - 1, _point(model, X, Phi, steps, its))
        _say(progress, branch.points[-2])
    model.set(u=float(X_list[-1][-1]))
    return branch


def _nontrivial(mu: np.ndarray) -> np.ndarray:
    """The multipliers of an autonomous orbit without its trivial one (nearest +1)."""
    return np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))


def _locate_on_cycles(model, kind, a: CyclePoint, b: CyclePoint, X0, t, scale, h, steps,
                      tol, max_iter) -> dict:
    """locate() a bifurcation of ``kind`` on the limit-cycle branch between a and b (the
    step of arclength h from X0 along t that gave b), every trial point by _newton."""
    solved = {}

    def solve(s):
        def arclength(X):
            return t @ ((X - X0) * scale) - s, t * scale

        X, Phi, _ = _newton(model, X0 + s * t / scale, steps, arclength, tol, max_iter)
        solved[s] = (X, Phi)
        return X, _nontrivial(np.linalg.eigvals(Phi))

    out = {"kind": kind, "between": [a.u, b.u]}
    try:
        s, X, mu, g, ok = locate(solve, h, kind, _nontrivial(a.multipliers),
                                 _nontrivial(b.multipliers))
    except (ComputationError, np.linalg.LinAlgError) as err:
        return {**out, "u": 0.5 * (a.u + b.u), "located": False, "note": f"not located: {err}"}
    p = _point(model, *solved[s], steps)
    _, z = _test_value(_nontrivial(p.multipliers), kind)
    return {**out, "u": p.u, "period": p.period, "amplitude": p.amplitude, "test": float(g),
            "multiplier": [float(z.real), float(z.imag)], "located": ok}


def _say(progress: Callable[[str], None] | None, p: CyclePoint) -> None:
    if progress is not None:
        progress(f"limit cycle: u = {p.u:.6f}, T = {p.period:.7f}, amplitude "
                 f"{p.amplitude:.5f}, {'stable' if p.floquet['stable'] else 'unstable'}")


def _point(model: Model, X: np.ndarray, Phi: np.ndarray, steps: int,
           iterations: int = 0) -> CyclePoint:
    m = X.size - 2
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    model.set(u=float(X[-1]))
    return CyclePoint(float(X[-1]), float(X[m]), X[:m].copy(),
                      _amplitude(model, X[:m], float(X[m]), steps), floquet(mu, True), mu,
                      iterations)


def hopf_fit(branch: CycleBranch, count: int = 3) -> dict:
    """From the first ``count`` points: u = u0 + a A^2 and T = T0 + b A^2 (A the tip-X
    amplitude), extrapolated to A = 0, and A^2 / (u - u_cr) per point (constant for
    sqrt growth). Supercritical: the small cycles exist for u > u_cr and are stable."""
    pts = branch.points[:count]
    A2 = np.array([p.amplitude ** 2 for p in pts])
    u = np.array([p.u for p in pts])
    T = np.array([p.period for p in pts])
    cu = np.polyfit(A2, u, 1)
    cT = np.polyfit(A2, T, 1)
    ratio = A2 / (u - branch.u_cr)
    side = bool(np.all(u > branch.u_cr))
    stable = all(p.floquet["stable"] for p in pts)
    return {"u0": float(cu[1]), "T0": float(cT[1]), "du_dA2": float(cu[0]),
            "dT_dA2": float(cT[0]), "A2_over_du": [float(r) for r in ratio],
            "criticality": ("supercritical" if side and stable else
                            "subcritical" if not side and not stable else "unclear"),
            "evidence": f"the first cycles lie at u {'>' if side else '<'} u_cr and are "
                        f"{'stable' if stable else 'unstable'} (Floquet)"}


# --------------------------------------------------------------------------- forced response
#
# Fixed points of a period map y -> P(y; p) followed in the parameter p (omega for the forced
# pipe): unknowns X = (y0, p), equations F = P(y0; p) - y0 = 0 closed by the pseudo-arclength
# condition t . (X - X_a) = s, t the unit null vector of dF/dX = [Phi - I, dP/dp] at the
# last point X_a (oriented like the previous tangent). Stability from the multipliers of
# Phi; bifurcations from the sign changes of the test functions between neighbours
# (det(Phi - I): fold, det(Phi + I): period doubling, the number of complex multipliers
# outside the unit circle: Neimark-Sacker), then located by regula falsi (Illinois) on the
# arclength s between them, each trial point by the same corrector, on the continuous
# function of the crossing multiplier (mu - 1, mu + 1 of the real one nearest +1 / -1,
# |mu| - 1 of the complex pair nearest the circle) until it is below ``locate_tol``.

#: A period map with its derivatives: (y, p) -> (P(y; p), Phi = dP/dy, dP/dp).
PeriodMap = Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray, np.ndarray]]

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


def _test_value(mu: np.ndarray, kind: str) -> tuple[float, complex]:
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


def _changes(mu_a: np.ndarray, mu_b: np.ndarray) -> list[str]:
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
    ga, gb = _test_value(mu_a, kind)[0], _test_value(mu_b, kind)[0]
    if not (math.isfinite(ga) and math.isfinite(gb)) or ga * gb > 0:
        s = 0.5 * s_b
        X, mu = solve(s)
        return s, X, mu, _test_value(mu, kind)[0], False
    a, b, fa, fb = 0.0, s_b, ga, gb
    side = 0
    best = None
    for _ in range(max_evals):
        s = (a * fb - b * fa) / (fb - fa)
        X, mu = solve(s)
        g = _test_value(mu, kind)[0]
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
                 max_points: int = 200, tol: float = 1e-9, max_iter: int = 8,
                 min_step: float | None = None, amplitude: Callable | None = None,
                 parameter: str = "omega", p_bounds: tuple[float, float] | None = None,
                 progress: Callable[[str], None] | None = None,
                 restart: Callable[[], tuple[np.ndarray, str]] | None = None) -> MapBranch:
    """Follow the fixed points of ``pmap`` from (y0 near a fixed point, p0) towards p_stop.

    Pseudo-arclength in (y / sqrt(dim y), p) (the RMS of the state, so that ``step`` means
    the same for any mesh), steps of at most ``step`` (halved on a
    Newton failure down to ``min_step``, default step / 64; grown by 1.5 after an easy
    point); folds are passed (the tangent turns back in p). Ends when p passes p_stop
    (the last point then lands on p_stop exactly), leaves ``p_bounds`` (default the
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
        for kind in _changes(pa.multipliers, pb.multipliers):
            branch.bifurcations.append(_located(kind, solve_at, h, pa, pb, point))
        crossed = (Xb[m] - p_stop) * direction > 0
        if crossed and (Xa[m] - p_stop) * direction <= 0:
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
    _, z = _test_value(p.multipliers, kind)
    return {"kind": kind, "value": p.p, "between": [pa.p, pb.p], "amplitude": p.amplitude,
            "test": float(g), "multiplier": [float(z.real), float(z.imag)],
            "located": ok, "stable_after": pb.floquet["stable"]}


DOMEGA = 1e-6  # relative central-difference step in omega for dP/domega
RESTART_TRANSIENT = 50.0  # time run before a second try at the first forced orbit


def pipe_period_map(model: Model, steps: int) -> PeriodMap:
    """The forced pipe's period map in omega: T = 2 pi / omega in ``steps`` RK4 steps from
    t = 0 (the forcing phase sin(omega t) = 0), Phi from the variational equations (the
    exact derivative of the RK4 map), dP/domega by central differences (relative step
    DOMEGA; the step T / steps and the forcing both move)."""
    w = np.zeros(1, np.intp)

    def plain(y, omega):
        model.set(omega=omega)
        T = 2 * math.pi / omega
        r = model.first_order().rk4(y, 0.0, T / steps, steps, w, 0, 0, 0, BLOW_UP)
        if not r[5]:
            raise ComputationError(f"the motion blew up within one forcing period at omega "
                                   f"= {omega:.6g}; take a smaller continuation step")
        return r[3]

    def pmap(y, omega):
        d = DOMEGA * omega
        dp = (plain(y, omega + d) - plain(y, omega - d)) / (2 * d)
        model.set(omega=omega)
        P, Phi = period_map(model, y, 0.0, 2 * math.pi / omega, steps)
        return P, Phi, dp

    return pmap


def _forced_amplitude(model: Model, steps: int, coordinate: int = 0) -> Callable:
    """Half peak-to-peak of the tip coordinate over one forcing period from y (dimensionless
    length), every RK4 step."""
    i = model.pipe.tip_node * 4 + coordinate
    pos = -np.ones(model.pipe.n_coords, dtype=int)
    pos[model.free] = np.arange(model.n_free)
    watch = np.array([pos[i]], np.intp)

    def amplitude(y, omega):
        model.set(omega=omega)
        T = 2 * math.pi / omega
        _, W, _, _, _, _ = model.first_order().rk4(y, 0.0, T / steps, steps + 1, watch, 1, 0,
                                                    0, BLOW_UP)
        return float(0.5 * (W[:, 0].max() - W[:, 0].min()))

    return amplitude


def forced_branch(model: Model, q_eq: np.ndarray, omega_start: float, omega_stop: float,
                  step: float, max_points: int = 200, steps: int | None = None,
                  tol: float = 1e-9, transient: float = 0.0,
                  progress: Callable[[str], None] | None = None) -> MapBranch:
    """The period-1 forced response of the pipe (base excitation d0 of the model) followed in
    omega from omega_start to omega_stop, stable and unstable parts, through folds.

    The first orbit: shooting from the equilibrium ``q_eq`` (free coordinates) at rest, or
    from the state after ``transient`` (dimensionless time) when given; if Newton fails
    from there, once more after a transient of max(2 transient, RESTART_TRANSIENT). RK4 ``steps`` per
    period, fixed along the branch (default: the step of dynamics.choose_step at the
    longest period 2 pi / (omega_min / 1.25), so that the step stays below the stability
    limit down to omega_min / 1.25). ``step``: the largest arclength step in (RMS of y,
    omega). Amplitude: tip-X half peak-to-peak over a period.
    """
    if not (model.base and model.params.d0 != 0.0):
        raise InputError("excitation.d0", "the forced-response branch needs a base excitation",
                         "add [excitation] with d0 != 0")
    n = model.n_free
    lowest = min(omega_start, omega_stop) / 1.25
    if steps is None:
        T_max = 2 * math.pi / lowest
        steps = int(math.ceil(T_max / choose_step(model, q_eq).dt))
    y_eq = np.r_[q_eq, np.zeros(n)]

    def after(time: float) -> np.ndarray:
        from .dynamics import simulate  # lazy: only with a transient

        model.set(omega=omega_start)
        T = 2 * math.pi / omega_start
        t_end = math.ceil(time / T - 1e-9) * T
        return simulate(model, y_eq, t_end, record_from=t_end, period=T).y

    y = after(transient) if transient > 0.0 else y_eq
    longer = max(2 * transient, RESTART_TRANSIENT)
    branch = continue_map(pipe_period_map(model, steps), y, omega_start, omega_stop, step,
                          max_points=max_points, tol=tol,
                          amplitude=_forced_amplitude(model, steps), parameter="omega",
                          p_bounds=(lowest, math.inf), progress=progress,
                          restart=lambda: (after(longer), f"the state after a transient of "
                                                          f"{longer:g}"))
    branch.steps = steps
    model.set(omega=branch.points[-1].p)
    return branch
