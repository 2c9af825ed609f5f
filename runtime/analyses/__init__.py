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

from collections.abc import Callable, Sequence

from ..errors import InputError
from ..scene_types import Scene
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



def selected(scene: Scene, names: Sequence[str] | None, key: str = "analyses") -> list[str]:
    """The analyses to run, in the scene's file order: all, or ``names`` (each an analysis
    the scene has). The one check of ``results.run(analyses=...)`` and ``--analyses``.

    Raises:
        InputError: naming ``key``: an unknown analysis, or one the scene has no table for.
    """
    present = list(scene.analyses)
    if names is None:
        return present
    if isinstance(names, str):
        raise InputError(key, f"is the string {names!r}", "give a list of analysis names")
    for name in names:
        if name not in ANALYSES:
            raise InputError(key, f"unknown analysis {name!r}",
                             f"choose from {', '.join(ANALYSES)}", scene.source)
        if name not in present:
            raise InputError(key, f"the scene has no [analysis.{name}] table",
                             f"it has: {', '.join(present) or 'none'}", scene.source)
    return [n for n in present if n in names]


__all__ = ["ANALYSES", "Result", "preflight", "selected"]
