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

The second part continues the forced response of the pipe in omega (forced_branch): the
fixed points of its period map, by map_continuation.continue_map, whose test functions and
``locate`` also serve the limit-cycle branch here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import checks
from . import defaults as D
from . import progress as bars
from .dynamics import simulate
from .errors import ComputationError, InputError, param
from .map_continuation import (
    MapBranch,
    PeriodMap,
    continue_map,
    crossing_value,
    locate,
    stability_changes,
)
from .model import Model
from .shooting import floquet, period_map
from .statics import continuation as static_path
from .stepping import Options
from .timestep import choose_step, steps_covering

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
    stop_reason: str = ""  # why the branch ends: u_stop reached, or max_points

    def to_dict(self) -> dict:
        """JSON-ready: the Hopf point, the points, the bifurcations and the stop reason."""
        return {"u_cr": self.u_cr, "omega_cr": self.omega_cr, "stop_reason": self.stop_reason,
                "period_cr": 2 * math.pi / self.omega_cr,
                "points": [{"u": p.u, "period": p.period, "amplitude": p.amplitude,
                            "stable": p.floquet["stable"],
                            "max_modulus": p.floquet["max_modulus"]} for p in self.points],
                "bifurcations": self.bifurcations}


def _map(model: Model, y: np.ndarray, T: float, u: float, steps: int):
    at_u = model.at(u=u)
    rhs = at_u.first_order()
    yT, Phi = period_map(at_u, y, 0.0, T, steps, rhs)
    return yT, Phi, rhs


def _du(model: Model, y: np.ndarray, T: float, u: float, steps: int) -> np.ndarray:
    out = []
    for s in (1.0, -1.0):
        out.append(simulate(model, y, T, Options(dt=T / steps, every=0.0), u=u + s * DU).y)
    return (out[0] - out[1]) / (2 * DU)


def _amplitude(model: Model, y0: np.ndarray, T: float, steps: int) -> float:
    x = simulate(model, y0, (steps + 1) * (T / steps), Options(dt=T / steps)).tip[:, 0]
    return float(0.5 * (x.max() - x.min()))


def _newton(model, X, steps, extra, tol, max_iter):
    """Newton on (y0, T, u) with the phase condition through X's own y0 and one extra
    equation extra(X) -> (value, gradient)."""
    m = X.size - 2
    y_r = X[:m].copy()
    f_r = model.at(u=float(X[-1])).first_order()(0.0, y_r)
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
                       eps: tuple[float, ...] = D.CYCLE_EPS, u_stop: float = D.CYCLE_U_STOP,
                       ds: float = D.CYCLE_DS, max_points: int = D.CYCLE_MAX_POINTS,
                       tol: float = D.CYCLE_TOL, max_iter: int = 10,
                       progress: Callable[[str], None] | None = None) -> CycleBranch:
    """Follow the limit cycle born at the Hopf point (u_cr, omega_cr of eigen.stability).

    Progress: ``progress`` gets a line per point; a bar (progress.Bar, drawn inside
    ``progress.showing()``) follows the points, its ETA by the way from u_cr to u_stop.

    The first points at amplitudes ``eps`` (along the critical eigenvector), then
    pseudo-arclength steps ``ds`` (in the scaled unknowns: y0 / sqrt(2 nf), i.e. its RMS,
    T / T_cr and u) until u passes
    ``u_stop`` or ``max_points``; a step whose Newton fails is halved (down to ds / 16),
    and grows again by 1.5 up to ds after a success; the step that passes u_stop is
    followed by a point at u = u_stop exactly (inserted before it). Steps per period: the
    RK4 step at the Hopf equilibrium, fixed along the branch. The branch is followed upwards
    in u: a ``u_stop`` not above u_cr is refused (InputError naming ``u_stop``).
    """
    with bars.bar("limit cycle", max_points) as bar:
        bar.start()
        return _cycle_branch(model, u_cr, omega_cr, eps, u_stop, ds, max_points, tol,
                             max_iter, progress, bar)


def _cycle_branch(model: Model, u_cr: float, omega_cr: float, eps, u_stop: float, ds: float,
                  max_points: int, tol: float, max_iter: int,
                  progress: Callable[[str], None] | None, bar: bars.Bar) -> CycleBranch:
    """limit_cycle_branch's work, telling ``bar`` of every point."""
    eps = checks.cycle_amplitudes(eps)
    if not u_stop > u_cr:
        raise InputError("u_stop", f"{u_stop:g} is not above the Hopf point u_cr = {u_cr:.6g}, "
                         "where the limit cycle's branch starts and from which it is followed "
                         "upwards in u", f"give u_stop > {u_cr:.6g}")
    n = model.n_free
    q_eq = static_path(model, [u_cr]).q[0][model.free]
    y_eq = np.r_[q_eq, np.zeros(n)]
    hopf = model.at(u=u_cr)
    M, C, K = hopf.linearised(q_eq)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, V = np.linalg.eig(A)
    near = np.flatnonzero(lam.imag > 0)
    k = near[np.argmin(np.abs(lam[near] - 1j * omega_cr))]
    v = V[:, k] / np.abs(V[:, k]).max()
    e = v.real / np.linalg.norm(v.real)
    T_cr = 2 * math.pi / omega_cr
    steps = int(math.ceil(T_cr / choose_step(hopf, q_eq).dt))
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

        try:
            X, Phi, its = _newton(model, guess, steps, amp, tol, max_iter)
        except ComputationError as err:
            raise ComputationError(
                f"no limit cycle found at the amplitude {a:g} along the critical eigenvector "
                f"(the first cycles of the branch start from the Hopf point's linear mode: "
                f"{' '.join(str(err).split()[:14])} ...); give smaller, increasing "
                f"{param('eps')} (0.2, 0.4, 0.6 by default)") from None
        X_list.append(X)
        branch.points.append(_point(model, X, Phi, steps, its))
        _say(progress, branch.points[-1], bar, u_cr, u_stop, len(branch.points))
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
        except ComputationError as err:
            if h < ds / 16:
                raise ComputationError(
                    f"the branch could not be continued from u = {X_list[-1][-1]:.6g} down to "
                    f"the step ds / 16 = {h:.3g} ({' '.join(str(err).split()[:14])} ...); "
                    f"give a smaller {param('ds')}") from None
            branch.failed += 1
            h /= 2  # a shorter step: the predictor is closer
            continue
        used, X0 = h, X_list[-1]
        h = min(ds, 1.5 * h)
        X_list.append(X)
        branch.points.append(_point(model, X, Phi, steps, its))
        _say(progress, branch.points[-1], bar, u_cr, u_stop, len(branch.points))
        a, b = branch.points[-2], branch.points[-1]
        for kind in stability_changes(_nontrivial(a.multipliers), _nontrivial(b.multipliers)):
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
        _say(progress, branch.points[-2], bar, u_cr, u_stop, len(branch.points))
    last = float(X_list[-1][-1])
    branch.stop_reason = (f"u_stop = {u_stop:g} reached" if last >= u_stop else
                          f"max_points = {max_points} reached at u = {last:.6g}, below "
                          f"u_stop = {u_stop:g}")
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
    _, z = crossing_value(_nontrivial(p.multipliers), kind)
    return {**out, "u": p.u, "period": p.period, "amplitude": p.amplitude, "test": float(g),
            "multiplier": [float(z.real), float(z.imag)], "located": ok}


def _say(progress: Callable[[str], None] | None, p: CyclePoint, bar: bars.Bar, u_cr: float,
         u_stop: float, points: int) -> None:
    bar.advance((p.u - u_cr) / (u_stop - u_cr), points)
    if progress is not None:
        progress(f"limit cycle: u = {p.u:.6f}, T = {p.period:.7f}, amplitude "
                 f"{p.amplitude:.5f}, {'stable' if p.floquet['stable'] else 'unstable'}")


def _point(model: Model, X: np.ndarray, Phi: np.ndarray, steps: int,
           iterations: int = 0) -> CyclePoint:
    m = X.size - 2
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    return CyclePoint(float(X[-1]), float(X[m]), X[:m].copy(),
                      _amplitude(model.at(u=float(X[-1])), X[:m], float(X[m]), steps),
                      floquet(mu, True), mu,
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


DOMEGA = 1e-6  # relative central-difference step in omega for dP/domega
RESTART_TRANSIENT = 50.0  # time run before a second try at the first forced orbit


def pipe_period_map(model: Model, steps: int) -> PeriodMap:
    """The forced pipe's period map in omega: T = 2 pi / omega in ``steps`` RK4 steps from
    t = 0 (the forcing phase sin(omega t) = 0), Phi from the variational equations (the
    exact derivative of the RK4 map), dP/domega by central differences (relative step
    DOMEGA; the step T / steps and the forcing both move)."""

    def plain(y, omega):
        T = 2 * math.pi / omega
        try:
            return simulate(model.at(omega=omega), y, T, Options(dt=T / steps, every=0.0)).y
        except ComputationError as err:
            err.add_note(f"within one forcing period at omega = {omega:.6g}; take a smaller "
                         "continuation step")
            raise

    def pmap(y, omega):
        d = DOMEGA * omega
        dp = (plain(y, omega + d) - plain(y, omega - d)) / (2 * d)
        P, Phi = period_map(model.at(omega=omega), y, 0.0, 2 * math.pi / omega, steps)
        return P, Phi, dp

    return pmap


def _forced_amplitude(model: Model, steps: int, coordinate: int = 0) -> Callable:
    """Half peak-to-peak of the tip coordinate over one forcing period from y (dimensionless
    length), every RK4 step."""

    def amplitude(y, omega):
        T = 2 * math.pi / omega
        x = simulate(model.at(omega=omega), y, (steps + 1) * (T / steps),
                     Options(dt=T / steps)).tip
        return float(0.5 * (x[:, coordinate].max() - x[:, coordinate].min()))

    return amplitude


def forced_branch(model: Model, q_eq: np.ndarray, omega_start: float, omega_stop: float,
                  step: float, max_points: int = D.FORCED_MAX_POINTS, steps: int | None = None,
                  tol: float = D.FORCED_TOL, transient: float = D.FORCED_TRANSIENT,
                  progress: Callable[[str], None] | None = None) -> MapBranch:
    """The period-1 forced response of the pipe (base excitation d0 of the model) followed in
    omega from omega_start to omega_stop, stable and unstable parts, through folds.

    The first orbit: shooting from the equilibrium ``q_eq`` (free coordinates) at rest, or
    from the state after ``transient`` (dimensionless time) when given; if Newton fails
    from there, once more after a transient of max(2 transient, RESTART_TRANSIENT). RK4
    ``steps`` per
    period, fixed along the branch (default: the step of timestep.choose_step at the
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
        T = 2 * math.pi / omega_start
        t_end = steps_covering(time, T) * T
        return simulate(model.at(omega=omega_start), y_eq, t_end,
                        Options(record_from=t_end, period=T)).y

    y = after(transient) if transient > 0.0 else y_eq
    longer = max(2 * transient, RESTART_TRANSIENT)
    branch = continue_map(pipe_period_map(model, steps), y, omega_start, omega_stop, step,
                          max_points=max_points, tol=tol,
                          amplitude=_forced_amplitude(model, steps), parameter="omega",
                          p_bounds=(lowest, math.inf), progress=progress,
                          restart=lambda: (after(longer), f"the state after a transient of "
                                                          f"{longer:g}"))
    branch.steps = steps
    return branch
