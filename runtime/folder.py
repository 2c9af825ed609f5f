# SPDX-License-Identifier: MIT
"""The output folder of a run: ``run_scene`` writes a scene's analyses into it, all or nothing.

What a run writes into DIR:

* ``<analysis>.npz``: the analysis's arrays;
* PNG plots (``static.png``, ``modes.png``, ``stability_argand.png``, ...), unless
  ``plots=False`` (then matplotlib is never imported);
* ``summary.json``: ``title``, ``description``, ``scene`` (path), ``reduced``, ``plots``,
  ``error_estimate`` (the expensive error estimates made), ``version``, ``analyses`` (name ->
  summary, in run order), ``wall_time`` (s per analysis and ``total``), ``files`` (every
  file of this run, relative to DIR, summary.json included) and ``warnings``
  (``warnings``: a mesh obviously too coarse for what is asked, implausible physical
  values; also progress lines).

The contract (docs/scenes.md, "Output folder"): DIR is checked before any computation
(created if missing; a regular file or a folder that cannot be written is refused). A run
writes into a hidden staging folder inside DIR and moves its files in as one set at the end,
summary.json last; the files an earlier summary.json named that this run does not rewrite
are removed. So summary.json names exactly the files of one run, and a folder without
summary.json holds no finished run. An interrupted run (Ctrl-C, a kill) leaves DIR as it was
(SIGINT leaves nothing else, a sweep's workers ended at once: sweeps.run_sweep; a kill may
leave hidden leftovers, which the next run removes, or completes if cut short during the
final moves); a failed one (ComputationError, or InputError found during an
analysis) replaces it by its record: summary.json with ``error`` and the files of the
analyses it completed. Sweep checkpoints (DIR/.sweep-bifurcation/) outlive every run, so a
rerun resumes a sweep. One run at a time writes into DIR (a lock, DIR/.ancfpipe.lock while
it runs): a second run waits for the first to finish, then runs, reusing its sweep points.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from . import atomic
from .analyses import ANALYSES, preflight
from .errors import ComputationError, InputError
from .jsonable import plain
from .scene import mesh_warnings
from .scene_types import Scene
from .units import Physical, plausibility
from .version import __version__

#: Names in the output folder: the summary (written last, naming the files of the run), the
#: lock held by the run writing into it, and the sweep checkpoints, which outlive runs (the
#: folder analyses.bifurcation writes under its outdir).
SUMMARY, LOCK_NAME, CHECKPOINTS = "summary.json", ".ancfpipe.lock", ".sweep-bifurcation"
#: The analyses that sweep (sweeps.run_sweep): their checkpoints go to CHECKPOINTS, and the
#: executor to them.
SWEEPING = ("bifurcation", "atlas")


def _write_json(path: Path, data: dict) -> None:
    text = json.dumps(data, indent=1, allow_nan=False).encode("utf-8") + b"\n"
    atomic.write_bytes(path, text)


def check_output_folder(folder: Path, option: str = "-o") -> None:
    """Create ``folder`` if missing and check that files can be created in it.

    Raises:
        InputError: naming ``option`` and the folder: a regular file, a folder that cannot
            be created, or one without write permission (probed with a temporary file).
    """
    where = f"{option} {os.fspath(folder)}"
    if folder.exists() and not folder.is_dir():
        raise InputError(where, "is a file, not a folder",
                         "give -o a folder (a new or an existing one), or move the file away")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".ancfpipe-probe-{os.getpid()}-{os.urandom(4).hex()}"
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        os.unlink(probe)
    except (FileExistsError, NotADirectoryError):
        raise InputError(where, "cannot create this folder: a part of its path is a file",
                         "give -o a folder path whose parents are folders") from None
    except OSError as err:
        raise InputError(where, f"cannot write into this folder ({err.strerror or err})",
                         "give -o a folder you can write (or make this one writable, "
                         f"chmod u+w {os.fspath(folder)})") from None


def run_scene(scene: Scene, outdir: Path, analyses: Sequence[str] | None = None,
              progress: Callable[[str], None] | None = None, reduced: bool = False,
              executor=None, model=None, plots: bool = True) -> dict:
    """Run the scene's analyses into ``outdir``; return the summary written to summary.json.

    ``model`` is the scene's model if already built and preflighted (Scene.model,
    analyses.preflight); ``executor`` goes to the bifurcation sweep; ``plots=False`` writes
    no PNG (summary ``plots``: false). The folder contract
    (staging, summary.json last, stale files removed, one writer at a time) is in the
    module docstring.

    Raises:
        InputError: bad input. Found before any computation where possible (the output
            folder too); if found during an analysis, summary.json holds the analyses
            completed and ``error``.
        ComputationError: a failed computation; summary.json likewise.
        KeyboardInterrupt, OSError: with a note saying what ``outdir`` holds.
    """
    progress = progress or (lambda message: None)
    names = list(scene.analyses) if analyses is None else list(analyses)
    if model is None:
        model = scene.model()
        preflight(scene, model)
    check_output_folder(outdir)
    told: list[str] = []

    def waiting(holder: str) -> None:
        if not told:
            told.append(holder)
            progress(f"waiting: another ancfpipe run (pid {holder}) is writing into {outdir}; "
                     "this run starts when it has finished (Ctrl-C to stop)")

    committed = False
    try:
        with atomic.lock(outdir / LOCK_NAME, waiting=waiting):
            atomic.recover(outdir)  # what runs killed part-way left
            staging = atomic.staging_folder(outdir)
            try:
                return _run_staged(scene, outdir, staging, names, progress, reduced, executor,
                                   model, plots)
            except BaseException:
                committed = not os.path.lexists(staging)  # a commit moves the folder away
                atomic.discard(staging)
                raise
    except (ComputationError, InputError):
        raise  # the failed run's record is committed
    except (KeyboardInterrupt, OSError) as err:
        _add_note(err, _folder_state(outdir, committed))
        raise


def _run_staged(scene: Scene, outdir: Path, staging: Path, names: Sequence[str],
                progress: Callable[[str], None], reduced: bool, executor, model,
                plots: bool = True) -> dict:
    """The analyses into ``staging``, then the commit of their files into ``outdir``."""
    if any(n in SWEEPING for n in names):  # checkpoints live in outdir itself, across runs
        (outdir / CHECKPOINTS).mkdir(exist_ok=True)
        os.symlink(os.path.join(os.pardir, CHECKPOINTS), staging / CHECKPOINTS)
    here, there = os.fspath(staging), os.fspath(outdir)

    def said(message: str) -> None:
        progress(message.replace(here, there))

    previous = _previous_files(outdir)
    summary: dict = {"title": scene.title, "description": scene.description,
                     "scene": scene.source, "reduced": reduced, "plots": plots,
                     "error_estimate": scene.numerics.error_estimate, "version": __version__,
                     "analyses": {}, "wall_time": {}, "files": [],
                     "warnings": warnings(scene)}
    for warning in summary["warnings"]:
        said(f"warning: {warning}")
    files: list[str] = []  # relative to outdir
    start = time.monotonic()

    def finish(error: str | None = None) -> dict:
        summary["wall_time"]["total"] = time.monotonic() - start
        if error is not None:
            summary["error"] = error
        summary["files"] = files + [SUMMARY]
        clean = plain(_relocated(summary, here, there))
        _write_json(staging / SUMMARY, clean)
        atomic.commit(outdir, staging, clean["files"], SUMMARY, stale=previous)
        return clean

    for name in names:
        said(f"{name}: start")
        t0 = time.monotonic()
        try:
            kwargs = {"executor": executor} if name in SWEEPING else {}
            kwargs["plot"] = plots
            result, arrays, pngs = ANALYSES[name](scene, model, scene.analyses[name], staging,
                                                  said, **kwargs)
        except (ComputationError, InputError) as err:
            finish(f"{name}: {message(err)}")
            raise
        atomic.save_npz(staging / f"{name}.npz", {k: np.asarray(v) for k, v in arrays.items()})
        files += [f"{name}.npz", *(os.fspath(Path(p).relative_to(staging)) for p in pngs)]
        summary["analyses"][name] = result
        summary["wall_time"][name] = time.monotonic() - t0
        said(f"{name}: done in {time.monotonic() - t0:.1f} s")
    return finish()


def warnings(scene: Scene) -> list[str]:
    """The run's warnings: a mesh obviously too coarse (scene.mesh_warnings) and, for a
    physical scene, dimensionless groups no pipe gives (units.plausibility)."""
    out = mesh_warnings(scene)
    if isinstance(scene.parameters, Physical):
        out += plausibility(scene.parameters, scene.length_scale)
    return out


def _previous_files(outdir: Path) -> list[str]:
    """The files named by the summary.json of the run in ``outdir``, if any."""
    try:
        files = json.loads((outdir / SUMMARY).read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError, AttributeError):
        return []
    return [f for f in files if isinstance(f, str)] if isinstance(files, list) else []


def _relocated(obj, old: str, new: str):
    """``obj`` with every string that starts with the path ``old`` moved to ``new``."""
    if isinstance(obj, str) and (obj == old or obj.startswith(old + os.sep)):
        return new + obj[len(old):]
    if isinstance(obj, dict):
        return {k: _relocated(v, old, new) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_relocated(v, old, new) for v in obj]
    return obj


def _folder_state(outdir: Path, committed: bool) -> str:
    """What ``outdir`` holds after a run stopped by an interrupt or an OS error."""
    if committed:
        text = f"the run had finished: {outdir / SUMMARY} names its files"
    elif (outdir / SUMMARY).exists():
        text = f"{outdir} keeps the files of its earlier run, unchanged"
    else:
        text = f"nothing was written to {outdir}"
    if (outdir / CHECKPOINTS).is_dir():
        text += f"; finished sweep points stay in {outdir / CHECKPOINTS} for the next run"
    return text


def _add_note(err: BaseException, note: str) -> None:
    if hasattr(err, "add_note"):  # Python >= 3.11
        err.add_note(note)
    else:
        err.__notes__ = [*getattr(err, "__notes__", []), note]


def message(err: BaseException) -> str:
    """One line: the error text plus any notes (e.g. the sweep point that failed)."""
    parts = [str(err)] + list(getattr(err, "__notes__", []))
    return " ".join(" ".join(p.split()) for p in parts if p)
