# SPDX-License-Identifier: MIT
"""Scene keys for the numerics' neutral names: the one place where an error of statics, eigen,
dynamics or steady (naming ``dt``, ``newton_tol``, ...) comes to name the scene key that set it."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from ..errors import ComputationError, InputError
from ..model import Model
from ..scene_types import Scene
from ..timestep import StepChoice, step_for

T = TypeVar("T")


def _dt_field(scene: Scene, dt: float | None, own: str) -> str:
    """Key that set ``dt``: the analysis's own key, or numerics.dt it defaults to."""
    return "numerics.dt" if dt == scene.numerics.dt else own


def _step(scene: Scene, model: Model, q_free: np.ndarray, dt: float | None, field: str,
          period: float | None = None) -> StepChoice:
    """The step for the scene, with a refused ``dt`` reported under the scene key ``field``."""
    try:
        return step_for(scene.numerics, model, q_free, dt, period)
    except InputError as err:
        raise scene_error(err, scene, {"dt": field}) from None


#: Scene keys of the neutral names that the numerics' errors carry (InputError.field, and
#: errors.param in ComputationError messages).
SCENE_KEYS = {name: f"numerics.{name}" for name in
              ("dt", "integrator", "newton_tol", "u_step", "gauss_points", "hht_alpha",
               "steps_per_period", "tolerance")} | {
                   "perturb_tip": "analysis.response.perturb_tip",
                   "u_stop": "analysis.continuation.u_stop",
                   "eps": "analysis.continuation.eps",
                   "ds": "analysis.continuation.ds"}


def scene_error(err: InputError, scene: Scene, keys: dict[str, str] | None = None
                ) -> InputError:
    """The one translation of a numerics InputError's neutral name (``dt``, ``integrator``,
    ``perturb_tip``) to the scene key that set it (``keys`` first, then SCENE_KEYS)."""
    table = SCENE_KEYS | (keys or {})
    return InputError(table.get(err.field, err.field), err.problem, err.fix, scene.source)


def scene_keys(function: Callable[..., T]) -> Callable[..., T]:
    """Decorator of every analysis (and preflight): errors of the numerics come out naming
    scene keys (``scene_error``, ``ComputationError.naming`` with SCENE_KEYS)."""

    @functools.wraps(function)
    def run(scene: Scene, *args, **kwargs) -> T:
        try:
            return function(scene, *args, **kwargs)
        except InputError as err:
            raise scene_error(err, scene).with_source(err.source or scene.source) from None
        except ComputationError as err:
            raise err.naming(SCENE_KEYS) from None

    return run
