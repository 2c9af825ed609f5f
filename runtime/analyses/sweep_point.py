# SPDX-License-Identifier: MIT
"""The sweep-point protocol: one parameter value of a bifurcation sweep, computed in a worker.

``sweep_point(spec, value, warm)`` is the task given to sweeps.run_sweep; ``PointSpec`` is the
small picklable description it receives (the Model is rebuilt in the worker, never pickled).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from .. import steady
from ..defaults import Numerics
from ..dynamics import simulate_with, start_state
from ..model import Model, Parameters
from ..scene_types import BifurcationAnalysis
from ..statics import continuation
from ..timestep import step_for, step_onto, steps_covering, steps_in


@dataclass(frozen=True, eq=False)
class PointSpec:
    """Everything a sweep worker needs to compute one parameter value (small, picklable).

    The Model is rebuilt in the worker from these ingredients (once per process, cached by
    ``token``), never pickled.
    """

    token: str
    pipe: object
    supports: tuple
    params: Parameters
    flow: bool
    base: bool
    gauss_points: int
    analysis: BifurcationAnalysis
    numerics: Numerics
    perturb: tuple[float, float]
    q_eq: np.ndarray | None  # forced sweeps: equilibrium (free coordinates) at the scene's u
    points: tuple = ()  # the model's point terms (springs, lumped masses)


#: The integrator's relative error estimates kept with each point of a tolerance sweep.
ERROR_KEYS = ("max", "strobe", "tip_x_range", "frequency")

_WORKER = threading.local()  # one Model per worker thread (and process), by sweep token


def worker_model(spec: PointSpec) -> Model:
    """The worker's Model for this sweep, built on first use (never shared between threads)."""
    if getattr(_WORKER, "token", None) != spec.token:
        _WORKER.model = Model(spec.pipe, spec.supports, spec.params, flow=spec.flow,
                              base=spec.base, gauss_points=spec.gauss_points,
                              points=spec.points)
        _WORKER.token = spec.token
    return _WORKER.model


def sweep_point(spec: PointSpec, value: float, warm: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray]:
    """One value of a bifurcation sweep (the task given to sweeps.run_sweep).

    Equilibrium: an omega sweep uses ``spec.q_eq`` (the scene's u); a u sweep continues the
    statics to u (to |u| where the static residual is even in u, ``Model.static_even_in_u``)
    from the previous value's equilibrium (``warm``, when u lies beyond it) or from u = 0. Start: a
    forced system continues from the previous value's final state when there is one, else
    (and always without excitation) the tip is displaced by ``perturb`` from the equilibrium,
    with zero rates. Sampling: ``steady.stroboscopic`` or ``steady.peaks``.

    Returns:
        (samples: tip coordinate minus the reference tip's, state [u_eq, q_eq, y_final]) with
        u_eq the u the equilibrium was solved at (|u| where the statics is even in u), q_eq
        its and y_final = [q, qd] the final free coordinates.
    """
    samples, state, _, _ = _sampled(spec, value, warm)
    return samples, state


def classified_point(spec: PointSpec, value: float, warm: np.ndarray | None
                     ) -> tuple[np.ndarray, np.ndarray, dict]:
    """sweep_point with the class of the sampled motion and its evidence (``point_class``;
    the largest Lyapunov exponent from the final state when the analysis asks for it):
    (samples, state, info JSON-ready), the task analyses.bifurcation gives run_sweep."""
    samples, state, r, model = _sampled(spec, value, warm)
    return samples, state, point_class(spec, model, samples, r,
                                       0 if spec.analysis.record == "x" else 1)


def _sampled(spec: PointSpec, value: float, warm: np.ndarray | None):
    """(samples, state, the response, the worker's model) of one sweep value."""
    a, num = spec.analysis, spec.numerics
    model = worker_model(spec)
    n = model.n_free
    if a.parameter == "omega":
        model = model.at(u=spec.params.u, omega=float(value))
        u_eq, q_eq = abs(spec.params.u), spec.q_eq
    else:
        u_eq = abs(float(value)) if model.static_even_in_u else float(value)
        if warm is not None and warm[0] * u_eq >= 0.0 and abs(warm[0]) <= abs(u_eq) + 1e-12:
            path = continuation(model, [u_eq], u_step=num.u_step, tol=num.newton_tol,
                                u_start=float(warm[0]), q_start=warm[1:1 + n])
        else:
            path = continuation(model, [u_eq], u_step=num.u_step, tol=num.newton_tol)
        model = model.at(u=float(value))
        q_eq = path.q[0][model.free]
    if model.base and warm is not None:
        y0 = warm[1 + n:]
    else:
        y0 = start_state(model, q_eq, spec.perturb)
    c = 0 if a.record == "x" else 1
    if a.sampling == "stroboscopic":
        samples, r = steady.stroboscopic(num, model, y0, q_eq, a.t_transient, a.samples,
                                         a.periods, c)
    else:
        samples, r = steady.peaks(num, model, y0, q_eq, a.t_transient, a.t_record, a.samples, c)
    return samples, np.concatenate([[u_eq], q_eq, r.y]), r, model


def point_class(spec: PointSpec, model: Model, samples: np.ndarray, r, c: int) -> dict:
    """classify.classify_samples of a stroboscopic point (the motion's peak-to-peak from two
    more forcing periods recorded at every step, which also give the tip rate for the
    Poincare map) or classify.classify_response of a peak-sampled record; the exponent over
    ``lyapunov_time`` from the final state when ``analysis.lyapunov``."""
    from ..classify import classify_response, classify_samples, renorm_interval  # lazy
    from ..lyapunov import lyapunov

    a = spec.analysis
    ref = steady.tip_reference(model)[c]
    lyap_time = a.lyapunov_time if a.lyapunov else None
    if a.sampling == "stroboscopic":
        T = 2 * math.pi / model.params.omega
        tail = simulate_with(spec.numerics, model, r.y, r.t_final + 2 * T, r.step,
                             t0=r.t_final, record_from=r.t_final, period=T)
        x = tail.tip[:, c] - ref
        scale = max(float(x.max() - x.min()), float(np.ptp(samples)))
        exponent = (lyapunov(model, r.y, lyap_time, t0=r.t_final,
                             renorm=renorm_interval(model, lyap_time))[0]
                    if lyap_time else None)
        info = classify_samples(samples, model.params.omega, a.periods, scale, exponent)
        info["section"] = {"x": [float(v) for v in samples],
                           "xdot": [float(v) for v in r.tip_rate[:samples.size, c]]}
    else:
        info = classify_response(model, r.t, r.tip[:, c] - ref, r.y, r.t_final, lyap_time)
    info["source"] = "computed"
    if r.error:  # a tolerance run's own estimate (relative errors, integrators.run)
        info["integrator_error"] = {k: r.error[k] for k in ERROR_KEYS if k in r.error}
    return info


def sweep_cost(a: BifurcationAnalysis, values: np.ndarray) -> np.ndarray:
    """Relative simulated time per value: the transient plus the recording (stroboscopic:
    ``samples * periods`` forcing periods, longer at low omega)."""
    if a.sampling == "stroboscopic" and a.parameter == "omega":
        return a.t_transient + a.samples * a.periods * 2 * np.pi / values + 1e-9
    return np.full(values.shape, a.t_transient + a.t_record + 1e-9)


def step_cost(model: Model, a: BifurcationAnalysis, numerics: Numerics,
              q_eq: np.ndarray | None, values: np.ndarray) -> np.ndarray | None:
    """Time steps per value of a stroboscopic omega sweep: the transient's whole periods, the
    samples and the tail's two periods, at timestep.step_for's step (the implicit methods':
    2 pi / (steps_per_period max(|w_4|, 2 omega)), divided into the period). The progress
    bar's weights (its ETA), closer than sweep_cost's simulated time where the step falls
    with omega; None for other sweeps (sweep_cost then)."""
    if a.parameter != "omega" or a.sampling != "stroboscopic" or q_eq is None:
        return None
    rk4 = None if numerics.integrator != "rk4" else step_for(numerics, model, q_eq,
                                                            numerics.dt).dt
    out = []
    for v in values:
        period = 2 * math.pi / float(v)
        dt = (step_onto(period, rk4) if rk4 is not None else
              step_for(numerics, model.at(omega=float(v)), q_eq, numerics.dt, period).dt)
        out.append((steps_covering(a.t_transient, period) + a.samples * a.periods + 2)
                   * steps_in(period, dt))
    return np.asarray(out, dtype=float)
