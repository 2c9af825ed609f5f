# SPDX-License-Identifier: MIT
"""Steady-state sampling of a response: stroboscopic (once per forcing period) and peaks.

Dimensionless time tau of eq. (4); tip coordinates are displacements from the reference tip.
"""

from __future__ import annotations

import math

import numpy as np

from .defaults import Numerics
from .dynamics import simulate_with
from .model import Model
from .spectra import extrema
from .stepping import Run
from .timestep import step_for, steps_covering, steps_in


def tip_reference(model: Model) -> np.ndarray:
    """(X, Y) of the reference (undeformed) tip."""
    return np.array(model.tip(model.q0), dtype=float)


def stroboscopic(numerics: Numerics, model: Model, y0: np.ndarray, q_eq: np.ndarray,
                 t_transient: float, samples: int, periods: int, coord: int
                 ) -> tuple[np.ndarray, Run]:
    """Tip coordinate ``coord`` (0: X, 1: Y) every ``periods`` forcing periods.

    Whole periods covering ``t_transient`` are dropped; the step divides the period exactly
    (the same forcing phase at every sample). Returns (samples, the response).
    """
    period = 2.0 * math.pi / model.params.omega
    step = step_for(numerics, model, q_eq, numerics.dt, period)
    per = steps_in(period, step.dt)
    skip = steps_covering(t_transient, period) * per
    r = simulate_with(numerics, model, y0, (skip + samples * periods * per) * step.dt, step,
                      record_from=skip * step.dt, every=per * periods)
    return r.tip[:samples, coord] - tip_reference(model)[coord], r


def peaks(numerics: Numerics, model: Model, y0: np.ndarray, q_eq: np.ndarray,
          t_transient: float, t_record: float, samples: int, coord: int
          ) -> tuple[np.ndarray, Run]:
    """The last ``samples`` local extrema of tip coordinate ``coord`` over ``t_record`` after
    ``t_transient`` (``extrema``: the final value if the motion has died out)."""
    step = step_for(numerics, model, q_eq, numerics.dt)
    skip = steps_covering(t_transient, step.dt)
    record = max(3, math.ceil(t_record / step.dt))
    r = simulate_with(numerics, model, y0, (skip + record) * step.dt, step,
                      record_from=skip * step.dt)
    return extrema(r.tip[:, coord] - tip_reference(model)[coord], samples), r
