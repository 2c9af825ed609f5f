# SPDX-License-Identifier: MIT
"""Time integration of eq. (5): ``simulate``, the one entry point of every integrator.

RK4 (the paper's), HHT, Newmark and generalized-alpha, at a fixed step or under error
control, all run by ``simulate(model, y0, t_end, stepping.Options(...))``: integrators.run
checks the options, takes the step (timestep.choose_step) and makes the runs (a second one
for a tolerance or an error estimate), each in the compiled loops (stepping.run) and checked
in one place (stepping.check). ``simulate_with`` is the analyses' form (the scene's numerics,
records counted in steps). Time is dimensionless (tau of eq. 4).
"""

from __future__ import annotations

import math

import numpy as np

from . import integrators
from .defaults import Numerics
from .errors import ComputationError, InputError
from .model import Model
from .record import tip_slots
from .statics import SingularTangent, solve_tangent
from .stepping import Options, Run
from .timestep import StepChoice

#: Methods whose runs in an analysis estimate their own error (a second run), as a tolerance does.
ESTIMATED = ("genalpha", "newmark")


def simulate(model: Model, y0: np.ndarray, t_end: float, options: Options | None = None, *,
             t0: float = 0.0, u: float | None = None) -> Run:
    """Integrate eq. (5) from y0 = [q_free, qd_free] at t0 to t_end with ``options``
    (stepping.Options; default: RK4 at timestep.choose_step's step, the tip every step).

    ``u``: the flow velocity (default the model's; the model is not changed).
    Returns the stepping.Run (records, final state, work, ``error`` if estimated); raises
    ComputationError if a run fails (stepping.Status: blow-up beyond 1e6 or non-finite, Newton,
    the step control), naming the fix.
    """
    return integrators.run(model.at(u=u), y0, t0, t_end,
                           Options() if options is None else options)


def simulate_with(numerics: Numerics, model: Model, y0: np.ndarray, t_end: float,
                  step: StepChoice, *, t0: float = 0.0, record_from: float | None = None,
                  every: int = 1, snap_every: int = 0, period: float | None = None) -> Run:
    """simulate with the integrator settings of ``numerics`` at a chosen step, as the
    analyses run it: the tip every ``every`` steps (their time under step control) and
    snapshots every ``snap_every`` steps from ``record_from``. A genalpha or newmark run, or
    one with a tolerance, estimates its own error (integrators.run), its strobe samples on
    ``period`` (default the forcing period when forced) included, and keeps the tip only."""
    estimated = numerics.integrator in ESTIMATED or numerics.tolerance is not None
    if estimated and period is None and model.base and model.params.d0 != 0.0:
        period = 2.0 * math.pi / model.params.omega
    options = Options(method=numerics.integrator, step=step, tolerance=numerics.tolerance,
                      rho_inf=numerics.rho_inf, hht_alpha=numerics.hht_alpha,
                      steps_per_period=numerics.steps_per_period, period=period,
                      record_from=record_from, every=every * step.dt,
                      snap_every=0.0 if estimated else snap_every * step.dt,
                      estimate=estimated)
    return simulate(model, y0, t_end, options, t0=t0)


def tip_perturbation(model: Model, q_free: np.ndarray, dtip: tuple[float, float]) -> np.ndarray:
    """q_free plus the static shape of a tip load along ``dtip`` that moves the tip by |dtip|
    in that direction (eq. 9 tangent; the tip may also move a little across it).

    A single load along dtip is used, not an exact 2x2 fit of both tip components: with the
    flow's follower stiffness the tip compliance can be nearly singular (the L-pipe near
    u = 10), and an exact fit then needs huge loads and a far-from-static start.
    """
    slots, _ = tip_slots(model)
    if np.any(slots < 0):
        raise InputError("perturb_tip", "the tip position is held by a support",
                         "perturb a free end, or leave perturb_tip out")
    d = np.asarray(dtip, float)
    size = float(np.hypot(*d))
    if size == 0.0:
        return np.array(q_free, dtype=float)
    e = d / size
    F = np.zeros(model.n_free)
    F[slots] = e
    try:
        D = solve_tangent(model.static_tangent(q_free), F)
    except SingularTangent as err:
        raise ComputationError(f"the tip perturbation cannot be computed: {err}; perturb the "
                               "equilibrium at another u") from None
    along = float(e @ D[slots])
    if abs(along) < 1e-12 * np.abs(D).max():
        raise ComputationError("a tip load along perturb_tip does not move the tip along it; "
                               "perturb in another direction")
    return q_free + (size / along) * D


def start_state(model: Model, q_free: np.ndarray,
                perturb_tip: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """y0 = [q, qd] at rest: q_free with the tip displaced by ``perturb_tip``
    (``tip_perturbation``; zero: unchanged) and zero rates, for ``simulate``."""
    moved = tip_perturbation(model, q_free, perturb_tip) if any(perturb_tip) else q_free
    return np.concatenate([moved, np.zeros(model.n_free)])
