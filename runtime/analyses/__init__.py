# SPDX-License-Identifier: MIT
"""The analyses of a scene, one module each: static, modes, stability, response,
bifurcation and continuation.

Each analysis is a module with ``run(scene, model, analysis, outdir, progress, *, plot=True)``
returning ``(summary, arrays, plots)``: a JSON-ready dict with its ``error`` entry (built
beside the estimators it reads), the arrays to store (one .npz per analysis) and the PNG
files written into ``outdir`` (none with ``plot=False``; matplotlib is then never
imported). ``preflight`` refuses, before any computation, what the scene alone cannot show
to be wrong. All quantities are dimensionless (lengths / L, time tau of eq. 4).
"""

from __future__ import annotations

from collections.abc import Callable

from . import bifurcation, continuation, modes, response, stability, static
from .common import Result
from .preflight import preflight

#: Analysis name -> function, as in the scene's [analysis.*] tables.
ANALYSES: dict[str, Callable[..., Result]] = {
    "static": static.run,
    "modes": modes.run,
    "stability": stability.run,
    "response": response.run,
    "bifurcation": bifurcation.run,
    "continuation": continuation.run,
}

__all__ = ["ANALYSES", "Result", "preflight"]
