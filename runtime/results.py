# SPDX-License-Identifier: MIT
"""Typed results of a scene's analyses, ``run`` (the library's form of ``ancfpipe run``) and
``Case``, the scene that ``ancfpipe.load`` returns: a Scene with ``run``.

Each analysis gives a dataclass holding its summary (the dict that summary.json stores), its
arrays as named fields and the files written. Coordinates are full (node i holds
[x, y, x', y'] at 4i..4i+3, dimensionless); every result carries the DofMap, so the free
coordinates are ``result.free(q)`` and full ones ``result.full(q_free)`` alike.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .analyses import ANALYSES, preflight, selected
from .folder import run_scene
from .scene import load_scene
from .scene_types import Scene
from .supports import DofMap


def _array(key: str) -> property:
    """A read-only attribute giving ``arrays[key]``."""
    return property(lambda self: self.arrays[key])


def _summary(key: str) -> property:
    """A read-only attribute giving ``summary[key]``."""
    return property(lambda self: self.summary[key])


@dataclass(frozen=True, eq=False)
class AnalysisResult:
    """What every analysis returns: ``summary`` (JSON-ready), ``arrays`` (all of them, as in
    the .npz), ``files`` written (empty without an output folder) and the ``dofmap``;
    ``error`` is the summary's error entry (docs/scenes.md, "Errors in summary.json"; None
    for an analysis without one).

    A typed result names its read-only attributes in its class statement: ``arrays=`` the
    keys of ``arrays`` it gives as attributes, ``summary=`` those of ``summary`` (a name, or
    (attribute, key) where they differ).
    """

    name: str
    summary: Mapping
    arrays: Mapping[str, np.ndarray]
    dofmap: DofMap
    files: tuple[Path, ...] = ()

    def __init_subclass__(cls, arrays: Sequence[str] = (),
                          summary: Sequence[str | tuple[str, str]] = (), **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        for key in arrays:
            setattr(cls, key, _array(key))
        for entry in summary:
            attribute, key = (entry, entry) if isinstance(entry, str) else entry
            setattr(cls, attribute, _summary(key))

    @property
    def error(self) -> Mapping | None:
        """The summary's ``error`` entry (None for an analysis without one)."""
        return self.summary.get("error")

    def free(self, q: np.ndarray) -> np.ndarray:
        """Free coordinates of full ones (last axis)."""
        return self.dofmap.restrict(q)

    def full(self, q_free: np.ndarray) -> np.ndarray:
        """Full coordinates of free ones (last axis; fixed ones at their support values)."""
        return self.dofmap.expand(q_free)


@dataclass(frozen=True, eq=False)
class StaticResult(AnalysisResult, arrays=("u", "q", "tip_displacement")):
    """Equilibria: ``u`` as given, ``q`` (n_u, n_coords), ``tip_displacement`` (n_u, 2)."""


@dataclass(frozen=True, eq=False)
class ModesResult(AnalysisResult, arrays=("w", "modes", "q")):
    """Complex frequencies ``w`` (Re w the frequency), ``modes`` (n_coords, k) about the
    equilibrium ``q`` at ``u``."""

    u = property(lambda self: float(self.arrays["u"]))


@dataclass(frozen=True, eq=False)
class StabilityResult(AnalysisResult, arrays=("u", "w", "q"),
                      summary=("u_cr", "mode", ("kind", "type"), "omega_cr")):
    """``u_cr`` (None if stable), ``mode``, ``kind``, ``omega_cr``; the scan ``u``, tracked
    branches ``w`` (n_u, count) and equilibria ``q`` (n_u, n_coords)."""


@dataclass(frozen=True, eq=False)
class ResponseResult(AnalysisResult, arrays=("t", "tip_displacement", "poincare", "q_static",
                                             "y_final"), summary=("classification",)):
    """Time history: ``t``, ``tip_displacement`` (n, 2) from the reference tip, ``poincare``
    (k, 2: X and its rate once per forcing period), ``q_static`` (full) and the final state
    ``y_final`` = [q, qd] on the free coordinates (``q_final``: its q in full coordinates);
    the summary's ``classification`` (classify.classify_response); ``error`` as for every
    analysis."""

    @property
    def q_final(self) -> np.ndarray:
        """The final state's q in full coordinates."""
        return self.full(self.y_final[:self.dofmap.n_free])


@dataclass(frozen=True, eq=False)
class BifurcationResult(AnalysisResult, arrays=("values",), summary=("parameter",)):
    """Sweep: ``parameter``, ``values`` and ``samples`` (one array per value)."""

    @property
    def samples(self) -> list[np.ndarray]:
        """One array of samples per value (the .npz stores them flat with offsets)."""
        flat, off = self.arrays["samples_flat"], self.arrays["samples_offsets"]
        return [flat[a:b] for a, b in itertools.pairwise(off)]


@dataclass(frozen=True, eq=False)
class ContinuationResult(AnalysisResult,
                         arrays=("u", "period", "amplitude", "stable", "multipliers"),
                         summary=("u_cr", "bifurcations")):
    """Limit-cycle branch from the Hopf point: ``u``, ``period``, ``amplitude`` (tip-X half
    peak-to-peak), ``stable`` per point, ``multipliers`` (points, 2 nf), ``u_cr``,
    ``bifurcations``."""


@dataclass(frozen=True, eq=False)
class AtlasResult(AnalysisResult, arrays=("x_values", "y_values", "classes", "class_code",
                                          "peak_to_peak", "exponent", "evidence"),
                  summary=("x", "y", "class_counts")):
    """Two-parameter atlas: the axes ``x``, ``y`` and their ``x_values`` (nx,), ``y_values``
    (ny,); per point (ny, nx) ``classes``, ``class_code``, ``peak_to_peak``, ``exponent``
    and ``evidence`` (JSON text); ``samples`` one array per point in row order."""

    @property
    def samples(self) -> list[np.ndarray]:
        """One array of samples per point, k = iy nx + ix (stored flat with offsets)."""
        flat, off = self.arrays["samples_flat"], self.arrays["samples_offsets"]
        return [flat[a:b] for a, b in itertools.pairwise(off)]


RESULT_TYPES: dict[str, type[AnalysisResult]] = {
    "static": StaticResult, "modes": ModesResult, "stability": StabilityResult,
    "response": ResponseResult, "bifurcation": BifurcationResult,
    "continuation": ContinuationResult, "atlas": AtlasResult,
}


@dataclass(frozen=True, eq=False)
class Results:
    """The results of a run, by analysis name (``results["static"]`` or ``results.static``),
    with the run's ``summary`` (what summary.json holds; empty without an output folder)."""

    by_name: Mapping[str, AnalysisResult]
    summary: Mapping = field(default_factory=dict)

    def __getitem__(self, name: str) -> AnalysisResult:
        return self.by_name[name]

    def __getattr__(self, name: str) -> AnalysisResult:
        try:
            return self.__dict__["by_name"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __iter__(self):
        return iter(self.by_name)


def run(scene: Scene, outdir: str | Path | None = None, analyses: Sequence[str] | None = None,
        progress: Callable[[str], None] | None = None) -> Results:
    """Run the scene's analyses (all, or ``analyses``) as ``ancfpipe run`` does.

    With ``outdir`` the output-folder contract holds (folder.run_scene: staged,
    summary.json last); without it nothing is written (plots go to a temporary folder that is
    removed). Raises InputError or ComputationError as the command line's exit codes 2 and 1.
    """
    names = selected(scene, analyses)
    model = scene.model()
    preflight(scene, model)
    dofmap = model.dofmap
    if outdir is not None:
        folder = Path(outdir)
        summary = run_scene(scene, folder, names, progress, model=model)
        out = {}
        for name in names:
            with np.load(folder / f"{name}.npz") as data:
                arrays = {k: data[k] for k in data.files}
            files = tuple(folder / f for f in summary["files"]
                          if Path(f).name.startswith(name) and not f.endswith(".npz"))
            out[name] = RESULT_TYPES[name](name, summary["analyses"][name], arrays, dofmap,
                                           files)
        return Results(out, summary)
    out = {}
    with tempfile.TemporaryDirectory(prefix="ancfpipe-") as tmp:
        for name in names:
            # (a sweep's checkpoints go with the temporary folder)
            summary, arrays, _pngs = ANALYSES[name](scene, model, scene.analyses[name],
                                                       Path(tmp), progress)
            if "checkpoints" in summary:  # removed with the temporary folder
                summary["checkpoints"] = ("not kept: a run without an output folder keeps no "
                                          "sweep checkpoints (give outdir to keep and resume)")
            out[name] = RESULT_TYPES[name](name, summary,
                                           {k: np.asarray(v) for k, v in arrays.items()},
                                           dofmap)
    return Results(out)


@dataclass(frozen=True, eq=False)
class Case(Scene):
    """A validated scene that runs itself: what ``ancfpipe.load`` returns.

    The scene's data and ``model()`` are Scene's (the analyses read only those); this adds
    ``load`` and ``run``, which need the analyses above the scene.
    """

    @staticmethod
    def of(scene: Scene) -> Case:
        """The Case of a validated Scene (scene.parse_scene's, say): the same data."""
        return Case(**{f.name: getattr(scene, f.name) for f in dataclasses.fields(scene)})

    @staticmethod
    def load(path: str | os.PathLike[str]) -> Case:
        """Read and validate a TOML scene file (scene.load_scene)."""
        return Case.of(load_scene(path))

    def run(self, outdir: str | os.PathLike[str] | None = None,
            analyses: Sequence[str] | None = None,
            progress: Callable[[str], None] | None = None) -> Results:
        """Run the analyses as ``ancfpipe run`` does (``run``); without ``outdir`` nothing
        is written."""
        return run(self, outdir, analyses, progress)
