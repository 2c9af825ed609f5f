# SPDX-License-Identifier: MIT
"""How the analyses report: throttled progress lines, JSON-ready numbers, plot labels and the
choice of shapes and magnification drawn (no numerics here)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ..jsonable import json_float
from ..model import Model

Progress = Callable[[str], None]

#: Most shapes drawn in a configurations plot.
MAX_SHAPES = 25
#: What an ``error`` entry says in place of an expensive estimate that was not made.
NOT_ESTIMATED = "not estimated: set numerics.error_estimate = true (or --error-estimate)"


def _quiet(message: str) -> None:
    """Progress sink that drops every message."""


def throttled(progress: Progress | None, interval: float = 1.0) -> Progress:
    """Wrap ``progress`` so that it passes at most one message per ``interval`` seconds."""
    if progress is None:
        return _quiet
    last = [-math.inf]

    def report(message: str) -> None:
        now = time.monotonic()
        if now - last[0] >= interval:
            last[0] = now
            progress(message)

    return report


def newton_summary(residual: float, relative: float, tol: float) -> dict:
    """Summary fields of the achieved Newton residual: ``newton_residual`` (largest max |r|,
    absolute, dimensionless force), ``newton_residual_relative`` (largest max |r| / s, the
    force scale of ancfpipe.statics) and ``newton_tol`` (the relative tolerance)."""
    return {"newton_residual": json_float(residual),
            "newton_residual_relative": json_float(relative), "newton_tol": float(tol)}


def _shapes(model: Model, q: np.ndarray) -> list[np.ndarray]:
    return [model.centreline(row) for row in np.atleast_2d(q)]


def _thin(count: int, limit: int = MAX_SHAPES) -> np.ndarray:
    """Indices of at most ``limit`` evenly spread items of ``count``, always the last one."""
    if count <= limit:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, limit)).astype(int))


def _nice_factor(value: float) -> float:
    """Largest of 1, 2, 5, 10, 20, ... not above ``value`` (at least 1)."""
    if not math.isfinite(value) or value <= 1.0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(value))
    return max(m * decade for m in (1.0, 2.0, 5.0) if m * decade <= value)


def _u_label(model: Model) -> str:
    p = model.params
    text = f"u = {p.u:g}"
    if model.base:
        text += f", d0 = {p.d0:g}, omega = {p.omega:g}"
    return text


def _frequency_text(w: complex) -> str:
    return f"w = {w.real:.4g}" if abs(w.imag) < 1e-9 * max(1.0, abs(w)) else (
        f"w = {w.real:.4g} {'+' if w.imag >= 0 else '-'} {abs(w.imag):.3g}i")


def _u_marks(u: np.ndarray, count: int = 5) -> list[float]:
    return sorted({float(u[i]) for i in np.round(np.linspace(0, u.size - 1, count)).astype(int)})
