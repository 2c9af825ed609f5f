# SPDX-License-Identifier: MIT
"""Command line: ``ancfpipe run SCENE.toml``, ``ancfpipe gallery`` and ``ancfpipe scenes``.

``ancfpipe run SCENE.toml [-o DIR] [--json] [--no-plots] [--error-estimate] [--reduced]
[--allow-large] [--analyses NAMES]`` validates the scene, refuses what cannot finish
(runtime/budget.py; ``--allow-large`` lets through a run estimated at over an hour, never one
that exceeds the memory), runs its analyses in file order and writes into DIR (default
``out/<scene stem>``); ``--error-estimate`` makes the expensive error estimates whatever
``numerics.error_estimate`` says (docs/scenes.md, "Errors in summary.json"):

* ``<analysis>.npz``: the analysis's arrays;
* PNG plots (``static.png``, ``modes.png``, ``stability_argand.png``, ...), unless
  ``--no-plots`` (then matplotlib is never imported);
* ``summary.json``: ``title``, ``description``, ``scene`` (path), ``reduced``, ``plots``
  (false with ``--no-plots``), ``error_estimate`` (the expensive error estimates made:
  ``numerics.error_estimate``, overridden by ``--error-estimate``), ``version``,
  ``analyses`` (name -> summary, in run order), ``wall_time`` (s per analysis and
  ``total``), ``files`` (every file of this run, relative to DIR, summary.json included)
  and ``warnings`` (scene.mesh_warnings: a mesh obviously too coarse for what is asked;
  also printed as progress lines).

The output folder (docs/scenes.md, "Output folder"): DIR is checked before any computation
(created if missing; a regular file or a folder that cannot be written is refused, exit 2).
A run writes into a hidden staging folder inside DIR and moves its files in as one set at
the end, summary.json last; the files an earlier summary.json named that this run does not
rewrite are removed. So summary.json names exactly the files of one run, and a folder
without summary.json holds no finished run. An interrupted run (Ctrl-C, a kill) leaves DIR
as it was (a kill may leave hidden leftovers, which the next run removes, or completes if
cut short during the final moves); a failed one (exit 1, or exit 2 for bad input found
during an analysis) replaces it by its record: summary.json with ``error`` and the files of
the analyses it completed. Sweep checkpoints (DIR/.sweep-bifurcation/) outlive every run,
so a rerun resumes a sweep. One run at a time writes into DIR (a lock, DIR/.ancfpipe.lock
while it runs): a second run waits for the first to finish (saying so on stderr), then
runs, reusing the first one's sweep points.

Progress goes to stderr; ``--json`` prints the summary as one JSON object on stdout and
nothing else (nothing on failure). Exit status: 0 success, 1 computation failure (Newton,
blow-up), 2 bad input (the scene, an option, a time step above the RK4 limit, an output
folder that cannot be written), 130 interrupted, each with a one-line message on stderr.

``ancfpipe gallery [-o gallery] [--reduced] [--only NAMES]`` runs every shipped scene into
``gallery/<name>/`` and writes ``gallery/index.md``; ``ancfpipe scenes`` lists them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from . import __version__, budget, scenes
from .analyses import ANALYSES, build_model, preflight
from .errors import ComputationError, InputError
from .scene import (
    BifurcationAnalysis,
    ResponseAnalysis,
    Scene,
    StabilityAnalysis,
    load_scene,
    mesh_warnings,
)
from . import atomic

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2

#: --reduced: time-integration budgets of the smoke-test variant of a scene.
REDUCED_T_END = 2.0
REDUCED_TRANSIENT = 1.0  # peaks; stroboscopic sweeps drop no transient (whole periods are long)
REDUCED_RECORD = 2.0
REDUCED_SAMPLES = 2
REDUCED_PEAKS = 10
#: --reduced stability grid. 1.0 would do for the scan, but eigen.stability refines u_cr by
#: plain Newton jumps from the lower bracket, which fail for a jump of 0.5 near the L-pipe's
#: u_cr (u = 7 -> 7.5); 0.5 keeps the first bisection jump at 0.25.
REDUCED_U_STEP = 0.5

#: Names in the output folder: the summary (written last, naming the files of the run), the
#: lock held by the run writing into it, and the sweep checkpoints, which outlive runs (the
#: folder analyses.bifurcation writes under its outdir).
SUMMARY, LOCK_NAME, CHECKPOINTS = "summary.json", ".ancfpipe.lock", ".sweep-bifurcation"


# --------------------------------------------------------------------------- reduced scenes


def reduce(scene: Scene) -> Scene:
    """A reduced-resolution variant of any scene for smoke tests; geometry and mesh are kept.

    Bifurcation: 3 values spanning the range, short transient and record. Response: t_end
    cut to REDUCED_T_END, record_from scaled alike. Stability: u_step REDUCED_U_STEP and
    tol 1e-2. Static and modes are cheap and unchanged.
    """
    reduced = {}
    for name, a in scene.analyses.items():
        if isinstance(a, BifurcationAnalysis):
            span = a.stop - a.start
            strobe = a.sampling == "stroboscopic"
            a = replace(
                a, step=span / 2.0 if span > 0 else a.step, periods=1,
                t_transient=0.0 if strobe else min(a.t_transient, REDUCED_TRANSIENT),
                t_record=min(a.t_record, REDUCED_RECORD),
                samples=min(a.samples, REDUCED_SAMPLES if strobe else REDUCED_PEAKS))
        elif isinstance(a, ResponseAnalysis):
            t_end = min(a.t_end, REDUCED_T_END)
            a = replace(a, t_end=t_end, record_from=a.record_from * t_end / a.t_end)
        elif isinstance(a, StabilityAnalysis):
            a = replace(a, u_step=max(a.u_step, REDUCED_U_STEP), tol=max(a.tol, 1e-2))
        reduced[name] = a
    return replace(scene, analyses=MappingProxyType(reduced))


# --------------------------------------------------------------------------- output


def _jsonable(obj):
    """Plain JSON data: numpy scalars and arrays converted, NaN and infinities -> None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return os.fspath(obj)
    return obj


def _write_json(path: Path, data: dict) -> None:
    text = json.dumps(data, indent=1, allow_nan=False).encode("utf-8") + b"\n"
    atomic.write_bytes(path, text)


class _Progress:
    """Timestamped progress lines on stderr."""

    def __init__(self, quiet: bool = False):
        self.t0 = time.monotonic()
        self.quiet = quiet

    def __call__(self, message: str) -> None:
        if not self.quiet:
            print(f"ancfpipe [{time.monotonic() - self.t0:7.1f} s] {message}", file=sys.stderr,
                  flush=True)


def _selected(scene: Scene, names: str | None) -> list[str]:
    """Analyses to run, in file order; ``names`` is a comma-separated subset or None."""
    present = list(scene.analyses)
    if names is None:
        return present
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    for name in wanted:
        if name not in ANALYSES:
            raise InputError("--analyses", f"unknown analysis {name!r}",
                             f"choose from {', '.join(ANALYSES)}")
        if name not in present:
            raise InputError("--analyses", f"the scene has no [analysis.{name}] table",
                             f"it has: {', '.join(present) or 'none'}", scene.source)
    return [n for n in present if n in wanted]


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

    ``model`` is the scene's model if already built and preflighted (analyses.build_model,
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
        model = build_model(scene)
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
    if "bifurcation" in names:  # its checkpoints live in outdir itself, across runs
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
                     "warnings": mesh_warnings(scene)}
    for warning in summary["warnings"]:
        said(f"warning: {warning}")
    files: list[str] = []  # relative to outdir
    start = time.monotonic()

    def finish(error: str | None = None) -> dict:
        summary["wall_time"]["total"] = time.monotonic() - start
        if error is not None:
            summary["error"] = error
        summary["files"] = files + [SUMMARY]
        clean = _jsonable(_relocated(summary, here, there))
        _write_json(staging / SUMMARY, clean)
        atomic.commit(outdir, staging, clean["files"], SUMMARY, stale=previous)
        return clean

    for name in names:
        said(f"{name}: start")
        t0 = time.monotonic()
        try:
            kwargs = {"executor": executor} if name == "bifurcation" else {}
            kwargs["plot"] = plots
            result, arrays, pngs = ANALYSES[name](scene, model, scene.analyses[name], staging,
                                                  said, **kwargs)
        except (ComputationError, InputError) as err:
            finish(f"{name}: {_message(err)}")
            raise
        atomic.save_npz(staging / f"{name}.npz", {k: np.asarray(v) for k, v in arrays.items()})
        files += [f"{name}.npz", *(os.fspath(Path(p).relative_to(staging)) for p in pngs)]
        summary["analyses"][name] = result
        summary["wall_time"][name] = time.monotonic() - t0
        said(f"{name}: done in {time.monotonic() - t0:.1f} s")
    return finish()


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


def _message(err: BaseException) -> str:
    """One line: the error text plus any notes (e.g. the sweep point that failed)."""
    parts = [str(err)] + list(getattr(err, "__notes__", []))
    return " ".join(" ".join(p.split()) for p in parts if p)


def _fail(err: BaseException, code: int) -> int:
    kind = "input error" if code == EXIT_INPUT else "computation failed"
    print(f"ancfpipe: {kind}: {_message(err)}", file=sys.stderr, flush=True)
    return code


# --------------------------------------------------------------------------- commands


def _cmd_run(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    if args.reduced:
        scene = reduce(scene)
    if args.error_estimate:  # the flag overrides the scene's numerics.error_estimate
        scene = replace(scene, numerics=replace(scene.numerics, error_estimate=True))
    names = _selected(scene, args.analyses)
    outdir = Path(args.output) if args.output else Path("out") / Path(args.scene).stem
    budget.check(scene, args.allow_large, names, _Progress(quiet=args.quiet))
    model = build_model(scene)
    preflight(scene, model)  # everything refusable is refused before any output
    progress = _Progress(quiet=args.quiet)
    progress(f"{scene.title}: {', '.join(names) or 'no analyses'}"
             + (" (reduced)" if args.reduced else "")
             + (", no plots (--no-plots)" if args.no_plots else ""))
    summary = run_scene(scene, outdir, names, progress, reduced=args.reduced, model=model,
                        plots=not args.no_plots)
    progress(f"finished in {summary['wall_time']['total']:.1f} s; files written:")
    if not args.quiet:
        for name in summary["files"]:
            print(f"  {outdir / name}", file=sys.stderr)
    if args.json:
        sys.stdout.write(json.dumps(summary, allow_nan=False) + "\n")
        sys.stdout.flush()
    return EXIT_OK


def _gallery_entries(root: Path) -> list[tuple[str, str, str]]:
    """Index entries (title, png, caption) from each scene folder's summary.json, in scene
    order, so that rerunning some scenes (--only) keeps the others in the index."""
    entries = []
    for name in scenes.names():
        path = root / name / "summary.json"
        if not path.exists():
            continue
        summary = json.loads(path.read_text(encoding="utf-8"))
        wall = summary.get("wall_time", {}).get("total", float("nan"))
        note = f"`{name}.toml`, {wall:.1f} s wall time" + (
            ", reduced" if summary.get("reduced") else "")
        pngs = [f for f in summary["files"] if f.endswith(".png")]
        for k, png in enumerate(pngs):  # the description once, under the scene's first plot
            text = summary.get("description") or ""
            caption = f"{text} ({note})" if k == 0 and text else note
            entries.append((f"{summary['title']}: {Path(png).stem}", f"{name}/{png}", caption))
    return entries


def _cmd_gallery(args: argparse.Namespace) -> int:
    names = scenes.names()
    if args.only:
        wanted = [n.strip().removesuffix(".toml") for n in args.only.split(",") if n.strip()]
        unknown = [n for n in wanted if n not in names]
        if unknown:
            raise InputError("--only", f"unknown scene {unknown[0]!r}",
                             f"shipped scenes: {', '.join(names)}")
        names = [n for n in names if n in wanted]
    root = Path(args.output)
    check_output_folder(root)
    progress = _Progress(quiet=args.quiet)
    failed = []
    for name in names:
        scene = load_scene(scenes.path(name))
        if args.reduced:
            scene = reduce(scene)
        progress(f"gallery: {name} ({scene.title})")
        try:
            budget.check(scene, args.allow_large, None, progress)
            run_scene(scene, root / name, None, progress, reduced=args.reduced)
        except (ComputationError, InputError) as err:
            failed.append(name)
            progress(f"gallery: {name} FAILED: {_message(err)}")
            continue
    entries = _gallery_entries(root)  # every scene run so far, also by earlier --only runs
    from .plots import gallery_index  # matplotlib: only the gallery and the plotting runs

    index = gallery_index(root / "index.md", entries, heading="ancfpipe gallery")
    progress(f"gallery: {len(names) - len(failed)} of {len(names)} scenes done; index {index}")
    if failed:
        print(f"ancfpipe: computation failed for {', '.join(failed)}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _cmd_scenes(args: argparse.Namespace) -> int:
    for name in scenes.names():
        scene = load_scene(scenes.path(name))
        print(f"{name:32s} {scene.title}")
    return EXIT_OK


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ancfpipe",
        description="Nonlinear statics, stability and dynamics of planar pipes conveying fluid.")
    parser.add_argument("--version", action="version", version=f"ancfpipe {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="run the analyses of a scene file")
    run.add_argument("scene", metavar="SCENE.toml", help="scene file (see docs/scenes.md)")
    run.add_argument("-o", "--output", metavar="DIR", help="output folder (default out/<stem>)")
    run.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    run.add_argument("--no-plots", action="store_true",
                     help="write no PNG plots (summary: plots false); faster, no matplotlib")
    run.add_argument("--error-estimate", action="store_true",
                     help="also make the expensive error estimates (second mesh, half step); "
                          "overrides numerics.error_estimate")
    run.add_argument("--reduced", action="store_true",
                     help="reduced-resolution variant for smoke tests")
    run.add_argument("--analyses", metavar="NAMES",
                     help="comma-separated subset: " + ",".join(ANALYSES))
    run.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    run.add_argument("--allow-large", action="store_true",
                     help="run even if the estimated time exceeds 1 hour (never beyond memory)")
    run.set_defaults(func=_cmd_run)

    gallery = sub.add_parser("gallery", help="run every shipped scene into a gallery")
    gallery.add_argument("-o", "--output", metavar="DIR", default="gallery",
                         help="gallery folder (default gallery)")
    gallery.add_argument("--reduced", action="store_true", help="reduced-resolution scenes")
    gallery.add_argument("--only", metavar="NAMES", help="comma-separated scene names")
    gallery.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    gallery.add_argument("--allow-large", action="store_true",
                         help="run scenes whose estimated time exceeds 1 hour")
    gallery.set_defaults(func=_cmd_gallery)

    listing = sub.add_parser("scenes", help="list the shipped scenes")
    listing.set_defaults(func=_cmd_scenes)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ancfpipe`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as err:
        return _fail(err, EXIT_INPUT)
    except ComputationError as err:
        return _fail(err, EXIT_FAILED)
    except OSError as err:  # e.g. a disk that filled up during the run
        name = f" {err.filename}" if getattr(err, "filename", None) else ""
        notes = "".join(f"; {n}" for n in getattr(err, "__notes__", []))
        print(f"ancfpipe: cannot write{name}: {err.strerror or err}{notes}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt as err:
        notes = "".join(f"; {n}" for n in getattr(err, "__notes__", []))
        print(f"ancfpipe: interrupted{notes}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
