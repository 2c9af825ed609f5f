# SPDX-License-Identifier: MIT
"""Error estimators: a result together with an estimate of its error and how it was obtained.

Spatial (statics, modes, u_cr): a second mesh with the elements of every segment doubled and
Richardson extrapolation with the order SPATIAL_ORDER. Temporal (time responses): step
doubling, a second run at half the step, and Richardson with the integrator's order; when the
two runs part by PART_DISTANCE the motion is called unpredictable from that time on (the
predictability horizon) and pointwise errors after it are not given.

Every estimate is of the absolute error of the value computed on the caller's mesh or step,
in the quantity's own unit (all dimensionless: lengths / L, time tau, frequency per tau).
docs/accuracy.md (``make report``) shows each estimator against the true error measured from
a converged reference.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from . import defaults as D
from .dynamics import simulate
from .eigen import spectrum, stability, track
from .errors import ComputationError
from .geometry import build_pipe
from .integrators import RANGE_FLOOR, amplification
from .jsonable import plain
from .model import Model
from .record import tip_extremes
from .spectra import dominant_frequency
from .statics import path as static_path
from .statics import solve_tangent
from .stepping import Options, coefficients
from .supports import Support
from .timestep import choose_step, steps_covering

#: Convergence order of the spatial error in the element size used by the estimators. Measured
#: on the paper's L-pipe (docs/accuracy.md, spatial convergence): about 4 from 3 to 24
#: elements, falling to about 2 from 24 to 96 elements (the arc elements; a straight
#: cantilever stays at 4). 2 gives the larger, safe estimate in either regime.
SPATIAL_ORDER = 2.0
#: Order of the fixed-step integrators (step doubling).
INTEGRATOR_ORDER = {"rk4": 4.0, "hht": 2.0}
#: Two runs whose tip positions differ by more than this (dimensionless length) have parted.
PART_DISTANCE = 1e-2
#: Round-off of the static residual grows with the mesh (12 -> 96 elements at u = 8: about
#: 2e-11 -> 3e-9, docs/accuracy.md); the absolute Newton tolerance of the refined mesh is
#: multiplied by factor**3 so that it stays above it.
ROUNDOFF_GROWTH = 3.0


@dataclass(frozen=True)
class Estimate:
    """A value with the estimate of its absolute error.

    Attributes:
        value: the quantity on the caller's mesh or step (float or array).
        error: estimated |value - exact| (same shape; NaN where no estimate can be given).
        method: how the error was estimated, one sentence.
        wall_time: seconds spent by the estimator (both computations).
        extrapolated: Richardson-extrapolated value (more accurate than value), or None.
        order: the convergence order used, or None.
    """

    value: float | np.ndarray | None
    error: float | np.ndarray | None
    method: str
    wall_time: float
    extrapolated: float | np.ndarray | None = None
    order: float | None = None

    @property
    def max_error(self) -> float | None:
        """Largest finite error estimate (None if there is none)."""
        if self.error is None:
            return None
        e = np.abs(np.asarray(self.error, dtype=float))
        e = e[np.isfinite(e)]
        return float(e.max()) if e.size else None

    def as_dict(self) -> dict:
        """JSON-ready: value, error, method, wall_time (complex values as [re, im], NaN as None)."""
        return {"value": plain(self.value), "error": plain(self.error),
                "method": self.method, "wall_time": self.wall_time,
                "order": self.order}


# --------------------------------------------------------------------------- Richardson


def richardson(coarse, fine, order: float, ratio: float = 2.0):
    """Richardson extrapolation of two results with error C h^order, h_coarse = ratio h_fine.

    Returns (extrapolated, error of coarse, error of fine), the errors as absolute values:
    |coarse - fine| r^p / (r^p - 1) and |coarse - fine| / (r^p - 1).
    """
    c = np.asarray(coarse)
    f = np.asarray(fine)
    k = ratio ** order - 1.0
    diff = f - c
    return f + diff / k, np.abs(diff) * (k + 1.0) / k, np.abs(diff) / k


def observed_order(values: Sequence, ratio: float = 2.0) -> np.ndarray:
    """Orders log(|v0 - v1| / |v1 - v2|) / log(ratio) of consecutive triplets of results on
    meshes (or steps) refined by ``ratio`` each; vectors by their largest component."""
    v = [np.atleast_1d(np.asarray(x)) for x in values]
    d = [float(np.abs(b - a).max()) for a, b in zip(v, v[1:])]
    out = [math.log(d0 / d1) / math.log(ratio) if d0 > 0 and d1 > 0 else math.nan
           for d0, d1 in zip(d, d[1:])]
    return np.array(out)


# --------------------------------------------------------------------------- meshes


def refined(model: Model, factor: int = 2) -> Model:
    """The same model with ``factor`` times the elements in every segment.

    Node i of the model is node factor * i of the refined one, so the supports and the point
    terms keep their places. The parameters are the model's current ones.
    """
    pipe = model.pipe
    segments = [replace(s, elements=s.elements * factor) for s in pipe.segments]
    tx, ty = pipe.nodes[0, 2:]
    fine = build_pipe(tuple(pipe.nodes[0, :2]), math.degrees(math.atan2(ty, tx)), segments)
    supports = tuple(Support(s.node * factor, s.kind) for s in model.supports)
    points = tuple(replace(t, node=t.node * factor) for t in model.points)
    return Model(fine, supports, model.params, flow=model.flow, base=model.base,
                 gauss_points=model.gauss_points, points=points)


def _fine_tol(tol: float, factor: int) -> float:
    return tol * factor ** ROUNDOFF_GROWTH


def _mesh_method(what: str, model: Model, factor: int, order: float) -> str:
    n = model.pipe.n_elements
    return (f"{what}: second mesh ({n} -> {factor * n} elements, every segment x{factor}) "
            f"and Richardson with order {order:g}")


# --------------------------------------------------------------------------- statics


@dataclass(frozen=True)
class StaticEstimate:
    """Equilibria at the flow velocities ``u`` with their errors.

    Attributes:
        u: flow velocities (sorted).
        residual: max |K_u q + f_el(q)| (free coordinates, dimensionless force) at each
            equilibrium of the caller's mesh: the Newton residual.
        tip: tip position (n_u, 2) [X, Y] with its discretisation error.
        q: (n_u, n_coords) equilibria of the caller's mesh.
    """

    u: np.ndarray
    residual: np.ndarray
    tip: Estimate
    q: np.ndarray = field(repr=False)


def static_estimate(model: Model, u: Sequence[float], u_step: float = D.U_STEP,
                    tol: float = D.NEWTON_TOL,
                    order: float = SPATIAL_ORDER, factor: int = 2) -> StaticEstimate:
    """Static equilibria (eq. 7, continued from u = 0) with the Newton residual and the
    discretisation error of the tip position (second mesh + Richardson); both meshes by
    statics.path (mirrored in |u| only where the static residual is even in u).
    """
    t0 = time.perf_counter()
    us = np.sort(np.asarray(u, dtype=float).ravel())
    path = static_path(model, us, u_step=u_step, tol=tol)
    fine = refined(model, factor)
    fine_path = static_path(fine, us, u_step=u_step, tol=_fine_tol(tol, factor))
    tip, tip_fine = model.tip(path.q), fine.tip(fine_path.q)
    ext, err, _ = richardson(tip, tip_fine, order, factor)
    est = Estimate(tip, err, _mesh_method("tip position", model, factor, order),
                   time.perf_counter() - t0, ext, order)
    return StaticEstimate(us, path.residual, est, path.q)


# --------------------------------------------------------------------------- modes, u_cr


def _equilibrium(model: Model, u: float, u_step: float, tol: float) -> np.ndarray:
    return static_path(model, [u], u_step=u_step, tol=tol).q[0][model.free]


def modes_estimate(model: Model, u: float, count: int = D.MODES_COUNT, u_step: float = D.U_STEP,
                   tol: float = D.NEWTON_TOL, order: float = SPATIAL_ORDER,
                   factor: int = 2) -> Estimate:
    """The lowest ``count`` complex frequencies w about the equilibrium at u (eq. 8, as
    eigen.spectrum orders them) with their discretisation errors |w - w_exact|.

    The refined mesh's frequencies are matched to the caller's by nearest value
    (eigen.track).
    """
    t0 = time.perf_counter()
    w = spectrum(model, _equilibrium(model, u, u_step, tol), u=u).w[:count]
    fine = refined(model, factor)
    w_fine = spectrum(fine, _equilibrium(fine, u, u_step, _fine_tol(tol, factor)), u=u).w
    matched = track([w, w_fine], w.size)[1]
    ext, err, _ = richardson(w, matched, order, factor)
    return Estimate(w, err, _mesh_method("complex frequencies", model, factor, order),
                    time.perf_counter() - t0, ext, order)


def critical_velocity_estimate(model: Model, u_max: float, u_min: float = D.STABILITY_U_MIN,
                               u_step: float = D.U_STEP, tol: float = 1e-6,
                               newton_tol: float = D.NEWTON_TOL, order: float = SPATIAL_ORDER,
                               factor: int = 2, window: float = 1.0) -> Estimate:
    """u_cr (eigen.stability, bisected to ``tol``) with its discretisation error.

    The refined mesh is scanned within ``window`` of the caller's u_cr (the whole range if it
    is not found there). No error (None) when either mesh is stable up to u_max; the bisection
    tolerance is added to the estimate.
    """
    return critical_estimates(model, u_max, u_min, u_step, tol, newton_tol, order, factor,
                              window)["u_cr"]


def critical_estimates(model: Model, u_max: float, u_min: float = D.STABILITY_U_MIN,
                       u_step: float = D.U_STEP, tol: float = 1e-6,
                       newton_tol: float = D.NEWTON_TOL,
                       order: float = SPATIAL_ORDER, factor: int = 2, window: float = 1.0,
                       coarse=None) -> dict[str, Estimate]:
    """``u_cr`` and ``omega_cr`` (Re w of the critical mode, per tau) of eigen.stability with
    their discretisation errors, as critical_velocity_estimate; ``coarse``: the caller's
    eigen.stability result on ``model`` if already computed (it is then not repeated).

    The error of omega_cr is Richardson's on the two meshes' omega_cr, each found at its own
    u_cr; the bisection's share (|d omega/du| tol) is below it for tol <= 1e-4.
    """
    t0 = time.perf_counter()
    if coarse is None:
        coarse = stability(model, u_max, u_min, u_step, tol, newton_tol=newton_tol)
    fine_model = refined(model, factor)
    ftol = _fine_tol(newton_tol, factor)
    fine = None
    if coarse.u_cr is not None:
        lo, hi = max(u_min, coarse.u_cr - window), min(u_max, coarse.u_cr + window)
        st = stability(fine_model, hi, lo, u_step, tol, newton_tol=ftol)
        if st.u_cr is not None and st.u_cr > lo + tol:
            fine = st
    if fine is None:
        fine = stability(fine_model, u_max, u_min, u_step, tol, newton_tol=ftol)
    method = _mesh_method("u_cr", model, factor, order)
    wall = time.perf_counter() - t0
    if coarse.u_cr is None or fine.u_cr is None:
        why = f"; no estimate: a mesh is stable up to {u_max:g}"
        return {"u_cr": Estimate(coarse.u_cr, None, method + why, wall, None, order),
                "omega_cr": Estimate(coarse.omega_cr, None, method + why, wall, None, order)}
    ext, err, _ = richardson(coarse.u_cr, fine.u_cr, order, factor)
    out = {"u_cr": Estimate(coarse.u_cr, float(err) + tol,
                            method + f" (+ bisection tolerance {tol:g})", wall, float(ext),
                            order)}
    if coarse.kind == fine.kind == "flutter":
        ext, err, _ = richardson(coarse.omega_cr, fine.omega_cr, order, factor)
        out["omega_cr"] = Estimate(coarse.omega_cr, float(err),
                                   _mesh_method("omega_cr", model, factor, order), wall,
                                   float(ext), order)
    else:
        out["omega_cr"] = Estimate(coarse.omega_cr, None, "no estimate: the meshes do not "
                                   "both lose stability by flutter", wall, None, order)
    return out


def newton_tip_error(model: Model, us: Sequence[float], q: np.ndarray) -> np.ndarray:
    """The tip position's error (n_u, 2) [X, Y] due to the Newton residual of each equilibrium
    q[i] (full coordinates) at us[i]: |dq| at the tip with dq = K^-1 r, K the tangent of eq. (9)
    and r the residual of eq. (7) (one solve per state; zero where the tip is held)."""

    pos = -np.ones(model.pipe.n_coords, dtype=int)
    pos[model.free] = np.arange(model.n_free)
    i = 4 * model.pipe.tip_node
    slots = pos[i:i + 2]
    out = np.zeros((len(us), 2))
    for k, (u, qk) in enumerate(zip(us, np.atleast_2d(q))):
        at_u = model.at(u=float(u))
        qf = qk[model.free]
        dq = solve_tangent(at_u.static_tangent(qf), at_u.static_residual(qf))
        out[k] = [abs(dq[s]) if s >= 0 else 0.0 for s in slots]
    return out


# --------------------------------------------------------------------------- responses


def response_quantities(t: np.ndarray, tip: np.ndarray, rate: np.ndarray,
                        window: tuple[float, float], period: float | None = None,
                        probes: Sequence[float] = ()) -> dict[str, np.ndarray]:
    """What a response summary reports, over the samples with window[0] <= t <= window[1]:
    ``tip_min``, ``tip_max`` ([X, Y], Hermite-refined), ``dominant_omega`` (of tip X, by
    spectra.dominant_frequency), ``strobe`` (tip X at the multiples of ``period``) and
    ``tip_at`` (tip [X, Y] at each probe time). Times are matched to samples to 1e-9 h.

    The spectrum takes the samples with t < window[1], so that its record is window[1] -
    window[0] long for every step dividing the window: with the end sample included its
    length, and the peak estimate, would move by O(h) with the step (3e-6 relative at
    h = 0.0025 on the u = 8 limit cycle, against 2e-7 without)."""

    t = np.asarray(t, dtype=float)
    h = float(t[1] - t[0])
    sel = (t >= window[0] - 1e-9 * h) & (t <= window[1] + 1e-9 * h)
    tt, p, v = t[sel], tip[sel], rate[sel]
    ext = [tip_extremes(tt, p[:, c], v[:, c]) for c in range(2)]
    spec = tt < window[1] - 1e-9 * h
    out = {"tip_min": np.array([e[0] for e in ext]), "tip_max": np.array([e[1] for e in ext]),
           "dominant_omega": np.array(dominant_frequency(tt[spec], p[spec, 0]))}
    if period is not None:
        k = np.round(tt / period)
        on = np.abs(tt - k * period) <= 1e-9 * h + 1e-12 * np.abs(tt)
        out["strobe"] = p[on, 0]
    if len(probes):
        idx = [int(np.argmin(np.abs(t - s))) for s in probes]
        out["tip_at"] = np.array([tip[i] for i in idx])
    return out


#: Quantities whose error is pointwise in time (meaningless after the horizon).
POINTWISE = ("strobe", "tip_at")


@dataclass(frozen=True)
class ResponseEstimate:
    """Temporal error of a response's reported quantities by step doubling.

    Attributes:
        quantities: name -> Estimate (response_quantities of the run at the caller's step).
        horizon: first time at which the tips of the two runs are PART_DISTANCE apart
            (None: not before the end). Pointwise errors at later times are NaN.
        parted: the runs parted before the end of the window.
        note: one sentence for the user.
        dt: the caller's step. wall_time: seconds for both runs.
        runs: the response_quantities of every run compared, the caller's first (their
            spread over a chaotic window: window_stats.window_spread).
    """

    quantities: dict[str, Estimate]
    horizon: float | None
    parted: bool
    note: str
    dt: float
    wall_time: float
    runs: tuple[dict, ...] = ()


def predictability_horizon(t: np.ndarray, a: np.ndarray, b: np.ndarray,
                           distance: float = PART_DISTANCE) -> float | None:
    """First time at which max(|a - b|) over the last axis exceeds ``distance`` (None: never)."""
    d = np.abs(np.asarray(a) - np.asarray(b)).reshape(len(t), -1).max(axis=1)
    over = np.flatnonzero(~(d <= distance))
    return float(t[over[0]]) if over.size else None


def response_estimate(model: Model, y0: np.ndarray, t_end: float,
                      record_from: float = D.RECORD_FROM, dt: float | None = None,
                      integrator: str = D.INTEGRATOR, hht_alpha: float = D.HHT_ALPHA,
                      period: float | None = None,
                      probes: Sequence[float] = ()) -> ResponseEstimate:
    """Integrate eq. (5) from y0 at dt (timestep.choose_step's rule if None) and at dt / 2;
    estimate the error of the dt run's response_quantities over [record_from, t_end] by
    Richardson with INTEGRATOR_ORDER. Both runs are recorded from t = 0 to find the horizon;
    both runs' quantities are taken on the dt run's sample times.

    The window is snapped to the dt grid. With ``period`` the step divides it (stroboscopic
    samples exactly on the forcing phase).
    """
    t0 = time.perf_counter()
    n = model.n_free
    step = choose_step(model, np.asarray(y0)[:n], dt, period=period, integrator=integrator)
    h = step.dt
    p = INTEGRATOR_ORDER[integrator]
    window = (steps_covering(record_from, h) * h, math.floor(t_end / h + 1e-9) * h)
    runs = [simulate(model, y0, window[1] + h, Options(
        method=integrator, step=replace(step, dt=h / k), record_from=0.0, hht_alpha=hht_alpha))
        for k in (1, 2)]
    coarse, fine = runs
    m = coarse.t.size
    horizon = predictability_horizon(coarse.t, coarse.tip, fine.tip[::2][:m])
    qc = response_quantities(coarse.t, coarse.tip, coarse.tip_rate, window, period, probes)
    # the fine run on the coarse run's sample times: the quantities then differ by the
    # integrator's error only, not by that of the sampling (extrema, spectrum), which is
    # the same for both and stated apart (tip_extremes)
    qf = response_quantities(fine.t[::2][:m], fine.tip[::2][:m], fine.tip_rate[::2][:m],
                             window, period, probes)
    parted = horizon is not None and horizon <= window[1]
    wall = time.perf_counter() - t0
    out = {}
    for name, value in qc.items():
        ext, err, _ = richardson(value, qf[name], p)
        method = f"step doubling (dt = {h:.4g} and {h / 2:.4g}), Richardson with order {p:g}"
        if parted and name in POINTWISE:
            times = _pointwise_times(name, window, period, probes, value)
            err = np.where(_after(times, horizon, err.shape), np.nan, err)
            method += f"; NaN after the predictability horizon t = {horizon:.4g}"
        elif parted:
            method += (f"; the runs part at t = {horizon:.4g}: valid for a periodic motion "
                       "(phase drift), only a spread for chaotic motion")
        out[name] = Estimate(value, err, method, wall, ext, p)
    if parted:
        note = (f"the runs at dt and dt/2 part by {PART_DISTANCE:g} at t = {horizon:.4g} (the "
                "predictability horizon): pointwise values after it have no meaningful error "
                "(chaotic motion, or the phase drift of a periodic one)")
    else:
        note = f"step doubling at dt = {h:.4g}: the runs stay within {PART_DISTANCE:g}"
    return ResponseEstimate(out, horizon, parted, note, h, wall, (qc, qf))


def _pointwise_times(name, window, period, probes, value) -> np.ndarray:
    """Times of the pointwise quantity's entries."""
    if name == "tip_at":
        return np.asarray(probes, dtype=float)
    first = math.ceil(window[0] / period - 1e-9)
    return (first + np.arange(np.asarray(value).shape[0])) * period


def _after(times: np.ndarray, horizon: float, shape: tuple) -> np.ndarray:
    late = times >= horizon
    return np.broadcast_to(late.reshape(late.shape + (1,) * (len(shape) - late.ndim)), shape)


# --------------------------------------------------------------------------- cheap temporal


def relative_errors(error: dict[str, np.ndarray], value: dict[str, np.ndarray]) -> dict:
    """Relative errors in the keys of integrators.run's estimate, from absolute errors
    of response_quantities: ``tip_x_range`` and ``strobe`` relative to the tip-X range
    (at least RANGE_FLOOR), ``frequency`` to dominant_omega, ``max`` the largest."""

    rng = float(value["tip_max"][0] - value["tip_min"][0])
    scale = max(abs(rng), RANGE_FLOOR)
    out = {"tip_x_range": float(error["tip_max"][0] + error["tip_min"][0]) / scale}
    w = float(value["dominant_omega"])
    e = float(error["dominant_omega"])
    out["frequency"] = e / abs(w) if math.isfinite(w) and math.isfinite(e) and w else None
    if "strobe" in error and np.size(error["strobe"]):
        s = np.asarray(error["strobe"], dtype=float)
        out["strobe"] = float(s.max()) / scale if np.all(np.isfinite(s)) else None
    finite = [v for v in out.values() if v is not None]
    out["max"] = max(finite) if finite else None
    return out


def common_grid(first: int, every: int, factor: int) -> tuple[int, int]:
    """(start step, spacing in steps) of the samples of a record at step h (from step
    ``first``, every ``every`` steps) that a run at ``factor`` h also takes: both multiples
    of ``factor``, the start the first such record step."""
    spacing = math.lcm(every, factor)
    start = next(first + j * every for j in range(factor) if (first + j * every) % factor == 0)
    return start, spacing


#: RK4 step doubling only where the run at 2 dt is at most this fraction of the stability
#: limit: nearer to it the stiff (axial) modes are far from the asymptotic h^4 regime and
#: the estimate fell 10x short on the u = 8 transient (3 elements, 2 dt = 0.8 limit; honest
#: at 0.4, tests/integration/test_error_entries.py).
RK4_DOUBLING_LIMIT = 0.5
#: Range of the order observed from three HHT runs (h, 2 h, 4 h): 2 in theory; about 1 on
#: transients with unresolved stiff modes, whose numerical damping per step (not per time)
#: sets their content (the u = 8 transient on 3 elements: errors 4.0e-3 and 2.0e-3 at h and
#: h / 2 for the tip-X range).
HHT_ORDER_RANGE = (1.0, 2.0)


#: Largest phase drift (rad) that the coarsest run of coarse_step_estimate (2 dt for RK4,
#: 4 dt for HHT) may accumulate by the record's end at the dominant frequency (linearised:
#: ``coarse_phase``) for its step doubling to hold: beyond it the runs at 2 dt and 4 dt are
#: outside the asymptotic range of a pointwise or transient quantity (their values move as
#: sin(phase), not as the step's power), and the estimate fell 10 times short at the coarsest
#: allowed steps (HHT, 8 steps per period, the 6-element u = 8 transient: 4 dt drifts 2.3
#: rad by t = 10; issue 16, G08). The caller then halves the step instead
#: (response_estimate), which held there (estimate / true 0.55-1.3 from 8 to 40 steps per
#: period).
PHASE_LIMIT = 0.25
#: The coarser runs of coarse_step_estimate, by integrator.
COARSE_FACTORS = {"rk4": (2,), "hht": (2, 4)}


def coarse_phase(integrator: str, omega: float, h: float, t: float,
                 hht_alpha: float = D.HHT_ALPHA) -> float:
    """The phase drift (rad) at time ``t`` of coarse_step_estimate's coarsest run (step
    COARSE_FACTORS[integrator][-1] h) at the angular frequency ``omega``: its linearised
    relative frequency error (linearised_error) times omega t."""
    f = COARSE_FACTORS[integrator][-1]
    return linearised_error(integrator, omega, f * h, hht_alpha)[0] * omega * t


def coarse_step_estimate(model: Model, y0: np.ndarray, t_end: float, step, t: np.ndarray,
                         tip: np.ndarray, rate: np.ndarray, first: int, every: int,
                         integrator: str, hht_alpha: float = D.HHT_ALPHA,
                         period: float | None = None) -> ResponseEstimate:
    """Step doubling on a run already made (cheap: the extra runs cost 1/2, or 1/2 + 1/4).

    RK4: a run at 2 dt, error of the dt run's response_quantities |Q(h) - Q(2h)| / (2^4 - 1).
    HHT: runs at 2 dt and 4 dt, the order p observed from the three (clipped to
    HHT_ORDER_RANGE, 2 where it cannot be measured; 1 if the 4 dt run fails, which happens
    where 2 dt is already far from the asymptotic regime) and |Q(h) - Q(2h)| / (2^p - 1). The
    record (t, tip, rate) of the dt run started at step ``first`` and took every
    ``every``-th step; all runs are compared on the times they share (common_grid), so the
    differences are the integrator's, not the sampling's. Raises ComputationError if a
    coarser run fails (the caller then falls back on linearised_error).
    """
    t0 = time.perf_counter()
    h = step.dt
    factors = COARSE_FACTORS[integrator]
    start, spacing = common_grid(first, every, factors[-1])
    k0 = (start - first) // every
    sel = slice(k0, None, spacing // every)
    runs = [(t[sel], tip[sel], rate[sel])]
    dropped = ""
    for f in factors:
        try:
            r = simulate(model, y0, t_end, Options(
                method=integrator, step=replace(step, dt=f * h), record_from=start * h,
                every=spacing // f * f * h, hht_alpha=hht_alpha))
        except ComputationError:
            if f == factors[0]:
                raise
            dropped = (f"; the run at {f} dt failed, so the 2 dt run is far from the "
                       f"asymptotic regime: order {HHT_ORDER_RANGE[0]:g} assumed (the larger "
                       "estimate)")
            break
        runs.append((r.t, r.tip, r.tip_rate))
    m = min(run[0].size for run in runs)
    if m < 4:
        raise ComputationError(f"only {m} sample times shared by the runs at dt and 2 dt")
    tt = runs[0][0][:m]
    window = (float(tt[0]), float(tt[m - 1]))
    qs = [response_quantities(tt, p[:m], v[:m], window, period) for _t, p, v in runs]
    horizon = predictability_horizon(tt, runs[0][1][:m], runs[1][1][:m])
    wall = time.perf_counter() - t0
    p_theory = INTEGRATOR_ORDER[integrator]
    out = {}
    for name, value in qs[0].items():
        if any(np.shape(q[name]) != np.shape(value) for q in qs):
            continue
        d12 = np.abs(np.asarray(value) - np.asarray(qs[1][name]))
        p = HHT_ORDER_RANGE[0] if dropped else p_theory
        if len(qs) > 2:
            d24 = np.abs(np.asarray(qs[1][name]) - np.asarray(qs[2][name]))
            a, b = float(np.max(d12, initial=0.0)), float(np.max(d24, initial=0.0))
            if a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b):
                p = min(max(math.log2(b / a), HHT_ORDER_RANGE[0]), HHT_ORDER_RANGE[1])
            method = (f"step doubling: runs at 2 dt = {2 * h:.4g} and 4 dt, |Q(dt) - "
                      f"Q(2 dt)| / (2^p - 1) with the observed order p (in "
                      f"{HHT_ORDER_RANGE[0]:g}..{HHT_ORDER_RANGE[1]:g})")
        else:
            method = (f"step doubling: a run at 2 dt = {2 * h:.4g}, |Q(dt) - Q(2 dt)| / "
                      f"(2^p - 1) with p = {p:g}{dropped}")
        out[name] = Estimate(value, d12 / (2.0 ** p - 1.0), method, wall, None, p)
    if horizon is None:
        note = f"the runs at dt and 2 dt stay within {PART_DISTANCE:g} from t = {tt[0]:.4g}"
    elif horizon <= tt[0]:
        note = (f"the runs at dt and 2 dt are {PART_DISTANCE:g} apart at the first time they "
                f"are compared, t = {tt[0]:.4g} (the record's start): the horizon is at or "
                "before it")
    else:
        note = f"the runs at dt and 2 dt part by {PART_DISTANCE:g} at t = {horizon:.4g}"
    return ResponseEstimate(out, horizon, horizon is not None, note, h, wall,
                            tuple(qs))


def linearised_error(integrator: str, omega: float, h: float,
                     hht_alpha: float = D.HHT_ALPHA) -> tuple[float, float]:
    """(relative frequency error, numerical damping ratio) of the fixed-step integrator on
    the undamped oscillator x'' + omega^2 x = 0 at step h: |w_num - omega| / omega and
    -ln|lambda| / (w_num h), lambda the principal eigenvalue of the amplification (RK4:
    R(i omega h), R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24; HHT: the Hilber-Hughes-Taylor
    matrix of stepping.coefficients). Small for omega h << 1: RK4 (omega h)^4 / 120 and
    (omega h)^5 / 144, HHT about (omega h)^2 / 12 and -alpha omega h / 2."""

    wh = float(omega) * h
    if integrator == "rk4":
        z = 1j * wh
        lam = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    else:
        ev = np.linalg.eigvals(amplification(*coefficients("hht", alpha=hht_alpha), wh))
        lam = complex(ev[np.argmax(np.abs(ev.imag))])  # the oscillating pair (the third: real)
    num = abs(math.atan2(lam.imag, lam.real))
    if integrator == "rk4":  # |R(i y)|^2 = 1 - y^6 / 72 + y^8 / 576, without cancellation
        log_r = 0.5 * math.log1p(-wh**6 / 72 + wh**8 / 576)
    else:
        log_r = math.log(abs(lam))
    return abs(num - wh) / wh, -log_r / num + 0.0
