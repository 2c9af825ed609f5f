# SPDX-License-Identifier: MIT
"""Checks made before any computation that need the model as well as the scene."""

from __future__ import annotations

from .. import budget
from ..classify import RENORMS
from ..errors import InputError
from ..model import Model
from ..scene_types import (
    AtlasAnalysis,
    BifurcationAnalysis,
    ResponseAnalysis,
    Scene,
    StabilityAnalysis,
)
from .common import scene_u, tip_is_free
from .keys import _dt_field, _step, scene_keys


@scene_keys
def preflight(scene: Scene, model: Model) -> None:
    """Cheap checks that scene validation cannot make without a model; run before computing.

    Refuses a scene whose estimated memory exceeds the safe share of the RAM
    (budget.check; the time limit is the CLI's, --allow-large), a stability scan below u = 0
    (the scan continues the statics upwards from 0), a tip perturbation of a held tip, and a
    time step above the RK4 stability limit (checked about the reference state: the limit
    hardly depends on the state, docs/model.md, "Stiffness and the RK4 step"), and a
    Lyapunov exponent over too short a time (``_exponent_time``).

    Raises:
        InputError: naming the key.
    """
    src = scene.source
    budget.check(scene, allow_large=True)
    for name, a in scene.analyses.items():
        field = f"analysis.{name}"
        if isinstance(a, StabilityAnalysis) and a.u_min < 0:
            raise InputError(f"{field}.u_min", f"must be >= 0, got {a.u_min!r}",
                             "the scan starts from the static path at u = 0; give u_min >= 0", src)
        if isinstance(a, (ResponseAnalysis, BifurcationAnalysis, AtlasAnalysis)) and a.lyapunov:
            _exponent_time(scene, a, field)
        if isinstance(a, ResponseAnalysis):
            if any(a.perturb_tip) and not tip_is_free(model):
                raise InputError(f"{field}.perturb_tip", "the tip position is held by a support",
                                 "perturb a free end, or leave perturb_tip out", src)
            dt = a.dt
            key = _dt_field(scene, dt, f"{field}.dt")
        elif isinstance(a, (BifurcationAnalysis, AtlasAnalysis)):
            dt, key = scene.numerics.dt, "numerics.dt"
        else:
            continue
        if dt is not None:
            u = a.u if isinstance(a, ResponseAnalysis) else scene_u(scene, model)
            _step(scene, model.at(u=u), model.q0[model.free], dt, key)


#: RK4 steps at the least between two re-orthonormalisations of an exponent's tangent.
RENORM_STEPS = 4


def _exponent_time(scene: Scene, a: ResponseAnalysis | BifurcationAnalysis | AtlasAnalysis,
                   field: str) -> None:
    """Refuse an exponent's time (``lyapunov_time``, for a response by default its record)
    that holds fewer than classify.RENORMS re-orthonormalisations of RENORM_STEPS RK4 steps
    (at budget.rk4_step's estimate of the step): the batch means need them."""
    record = isinstance(a, ResponseAnalysis) and a.lyapunov_time is None
    duration = (a.t_end - a.record_from) if record else a.lyapunov_time
    dt = budget.rk4_step(scene)
    least = RENORMS * RENORM_STEPS * dt
    if duration < least:
        key = f"{field}.{'t_end' if record else 'lyapunov_time'}"
        what = "the record (t_end - record_from)" if record else "lyapunov_time"
        raise InputError(key, f"{what} = {duration:.3g} is too short for a Lyapunov exponent: "
                         f"it needs {RENORMS} re-orthonormalisations of {RENORM_STEPS} RK4 "
                         f"steps at least (dt about {dt:.2g})",
                         f"give {what} >= {least:.2g}; an exponent that means something spans "
                         "many oscillation periods (the sweeps' default is 30)", scene.source)
