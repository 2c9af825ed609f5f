# SPDX-License-Identifier: MIT
"""The analyses of a scene, one module each: static, modes, stability, response,
bifurcation, continuation and atlas.

Each analysis is a module with ``run(scene, model, analysis, outdir, progress, *, plot=True)``
returning ``(summary, arrays, plots)``: a JSON-ready dict with its ``error`` entry (built
beside the estimators it reads), the arrays to store (one .npz per analysis) and the PNG
files written into ``outdir`` (none with ``plot=False``; matplotlib is then never
imported). ``preflight`` refuses, before any computation, what the scene alone cannot show
to be wrong. All quantities are dimensionless (lengths / L, time tau of eq. 4).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from importlib import import_module
from types import ModuleType

from ..errors import InputError
from ..scene_types import Scene
from .common import Result
from .preflight import preflight

#: The analyses, as in the scene's [analysis.*] tables: each a module of this package.
NAMES = ("static", "modes", "stability", "response", "bifurcation", "continuation", "atlas")


class _Analyses(Mapping):
    """Analysis name -> its ``run``; each module is imported at its first use, so that a
    run loads only the analyses it makes (a response loads no shooting or sweep code)."""

    def __getitem__(self, name: str) -> Callable[..., Result]:
        if name not in NAMES:
            raise KeyError(name)
        return import_module(f"{__name__}.{name}").run

    def __iter__(self) -> Iterator[str]:
        return iter(NAMES)

    def __len__(self) -> int:
        return len(NAMES)


#: Analysis name -> function ``run(scene, model, analysis, outdir, progress, *, plot=True)``.
ANALYSES: Mapping[str, Callable[..., Result]] = _Analyses()


def __getattr__(name: str) -> ModuleType:
    """``analyses.response`` and the like: a submodule, imported at its first use."""
    if name in NAMES or name in ("response_error", "sweep_point"):
        return import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


__all__ = ["ANALYSES", "NAMES", "Result", "preflight", "selected"]
