# SPDX-License-Identifier: MIT
"""What the analyses share: the result triple, equilibria with progress, error entries.

Every analysis returns ``(summary, arrays, plots)``: a JSON-ready dict, the arrays to store
(one .npz per analysis) and the PNG files it wrote. Quantities are dimensionless (lengths / L,
time tau of eq. 4); displacements are relative to the reference (undeformed) tip.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

import numpy as np

from .. import defaults as D
from ..jsonable import plain
from ..model import Model
from ..scene_types import Scene
from ..statics import StaticPath, path
from .presentation import Progress, throttled

Result = tuple[dict, dict[str, np.ndarray], list[Path]]


def plotting() -> ModuleType:
    """The plot module, imported at the first picture (matplotlib only when plotting)."""
    from .. import plots

    return plots


def static_path(model: Model, us: Sequence[float], u_step: float = D.U_STEP,
                tol: float = D.NEWTON_TOL, progress: Progress | None = None) -> StaticPath:
    """statics.path with progress lines "statics: u = ..." at most once a second."""
    report = throttled(progress)
    return path(model, us, u_step, tol, lambda u: report(f"statics: u = {u:.3f}"))


def equilibria(model: Model, us: Sequence[float], u_step: float = D.U_STEP,
               tol: float = D.NEWTON_TOL, progress: Progress | None = None) -> np.ndarray:
    """Static equilibria (full coordinates, one row per entry of ``us``, in that order); see
    ``statics.path``."""
    return static_path(model, us, u_step, tol, progress).q


def equilibrium(scene: Scene, model: Model, u: float, progress: Progress | None) -> np.ndarray:
    """The equilibrium at u (full coordinates) with the scene's numerics."""
    num = scene.numerics
    return equilibria(model, [u], num.u_step, num.newton_tol, progress)[0]


def scene_u(scene: Scene, model: Model) -> float:
    """The scene's own u (0 for a model without flow kernels)."""
    return scene.params().u if model.flow else 0.0


def tip_is_free(model: Model) -> bool:
    """True if neither tip position coordinate is held by a support."""
    i = 4 * model.pipe.tip_node
    return bool(np.isin([i, i + 1], model.free).all())


def error_entry(how: list[str], t0: float, **fields) -> dict:
    """An analysis's ``error``: the fields, ``how`` (the estimators, "; "-joined) and
    ``wall_time`` (s spent on the estimates since t0), JSON-ready."""
    return plain({"how": "; ".join(how), **fields,
                        "wall_time": time.perf_counter() - t0})


def newton_fields(residual: float, relative: float) -> dict:
    """The error entry's Newton fields: the achieved max |r|, absolute and relative."""
    return {"newton_residual": residual, "newton_residual_relative": relative}
