# SPDX-License-Identifier: MIT
"""Command line: ``ancfpipe run SCENE.toml``, ``ancfpipe gallery`` and ``ancfpipe scenes``.

It parses the arguments, calls the library and prints; everything else is the library's.
``ancfpipe run SCENE.toml [-o DIR] [--json] [--no-plots] [--error-estimate] [--reduced]
[--allow-large] [--analyses NAMES] [--dask ADDRESS | --dask local:N]`` validates the
scene, refuses what cannot finish (budget.check; ``--allow-large`` lets through a run
estimated at over an hour, never one that exceeds the memory), runs its analyses in file
order and writes into DIR (default
``out/<scene stem>``) by folder.run_scene, whose docstring says what the folder holds and
how it is written; ``--error-estimate`` makes the expensive error estimates whatever
``numerics.error_estimate`` says (docs/scenes.md, "Errors in summary.json"); ``--reduced``
runs reduced.reduce's variant of the scene; ``--dask`` sends the sweeps' chunks to a
dask.distributed cluster (a running scheduler's address, or ``local:N`` workers started and
stopped here: ancfpipe.cluster; docs/scaling.md), the whole run being made with it as the
current executor (pool.using), so every analysis whose points go through sweeps.run_sweep
uses it; checkpoints, resume and the output folder are those of the process pool.

Progress goes to stderr: before the first point the cost model's estimate of the whole run
on the workers available (budget.estimate), then the analyses' lines and, for sweeps and
continuations, a bar with points done, rate and ETA (progress.Bar; a plain line every few
seconds when stderr is not a terminal); ``-q`` silences all of it. ``--json`` prints the
summary as one JSON object on stdout and nothing else; on failure the object is
``{"error": {"kind", "key", "message", "exit"}}``.
Exit status: 0 success, 1 computation failure (Newton, blow-up), 2 bad input (the scene, an
option, a time step above the RK4 limit, an output folder that cannot be written), 130
interrupted, each with a one-line message on stderr.

``ancfpipe gallery [-o gallery] [--reduced] [--only NAMES] [--dask ADDRESS]`` runs every
shipped scene into ``gallery/<name>/`` and writes ``gallery/index.md``; ``ancfpipe scenes``
lists them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path

from . import budget, cluster, scenes
from . import pool as pools
from . import progress as bars
from .analyses import ANALYSES, preflight, selected
from .errors import ComputationError, InputError
from .folder import check_output_folder, message, run_scene
from .reduced import reduce
from .scene import load_scene
from .version import __version__

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2


class _Progress:
    """Timestamped progress lines on stderr."""

    def __init__(self, quiet: bool = False):
        self.t0 = time.monotonic()
        self.quiet = quiet

    def __call__(self, message: str) -> None:
        if not self.quiet:
            bars.echo(f"ancfpipe [{time.monotonic() - self.t0:7.1f} s] {message}")


@contextlib.contextmanager
def _executor(spec: str | None, progress: _Progress) -> Iterator[None]:
    """The run's executor (``--dask``: cluster.executor, closed after), made current."""
    if spec is None:
        yield
        return
    with cluster.executor(spec) as ex, pools.using(ex):
        progress(f"sweeps on {ex.describe()}")
        yield


def _bars(quiet: bool) -> contextlib.AbstractContextManager:
    """The progress bars on stderr, unless ``-q``."""
    return contextlib.nullcontext() if quiet else bars.showing(sys.stderr)


def _names(text: str | None) -> list[str] | None:
    """--analyses: a comma-separated subset, or None for all."""
    return None if text is None else [n.strip() for n in text.split(",") if n.strip()]


#: What each exit status is, in the JSON error object of --json.
KINDS = {EXIT_INPUT: "input", EXIT_FAILED: "computation", 130: "interrupted"}


def _fail(err: BaseException, code: int, as_json: bool, text: str | None = None) -> int:
    """The one-line message on stderr and, under --json, one JSON object on stdout:
    ``{"error": {"kind", "key", "message", "exit"}}``."""
    text = text or ("input error: " if code == EXIT_INPUT else "computation failed: ") + \
        message(err)
    print(f"ancfpipe: {text}", file=sys.stderr, flush=True)
    if as_json:
        error = {"kind": KINDS.get(code, "input"), "key": getattr(err, "field", None),
                 "message": text, "exit": code}
        sys.stdout.write(json.dumps({"error": error}) + "\n")
        sys.stdout.flush()
    return code


# --------------------------------------------------------------------------- commands


def _cmd_run(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    if args.reduced:
        scene = reduce(scene)
    if args.error_estimate:  # the flag overrides the scene's numerics.error_estimate
        scene = replace(scene, numerics=replace(scene.numerics, error_estimate=True))
    names = selected(scene, _names(args.analyses), "--analyses")
    outdir = Path(args.output) if args.output else Path("out") / Path(args.scene).stem
    if args.dask is not None:  # a bad spec or a missing distributed: before any work
        cluster.parse(args.dask)
        cluster.installed()
    progress = _Progress(quiet=args.quiet)
    with _executor(args.dask, progress), _bars(args.quiet):
        estimate = budget.check(scene, args.allow_large, names)
        model = scene.model()
        preflight(scene, model)  # everything refusable is refused before any output
        progress(f"cost estimate on {pools.available()} workers: {estimate.line()}")
        progress(f"{scene.title}: {', '.join(names) or 'no analyses'}"
                 + (" (reduced)" if args.reduced else "")
                 + (", no plots (--no-plots)" if args.no_plots else ""))
        summary = run_scene(scene, outdir, names, progress, reduced=args.reduced,
                            model=model, plots=not args.no_plots)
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
    if args.dask is not None:
        cluster.parse(args.dask)
        cluster.installed()
    check_output_folder(root)
    progress = _Progress(quiet=args.quiet)
    failed = []
    with _executor(args.dask, progress), _bars(args.quiet):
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
                progress(f"gallery: {name} FAILED: {message(err)}")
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
    run.add_argument("-q", "--quiet", action="store_true",
                     help="no progress lines, no progress bar")
    run.add_argument("--dask", metavar="ADDRESS",
                     help="run the sweeps' chunks on a Dask cluster: a running scheduler's "
                          "address (tcp://host:8786), or local:N to start N local workers "
                          "(needs " + cluster.INSTALL + "; docs/scaling.md)")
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
    gallery.add_argument("--dask", metavar="ADDRESS",
                         help="the sweeps on a Dask cluster, as for run")
    gallery.set_defaults(func=_cmd_gallery)

    listing = sub.add_parser("scenes", help="list the shipped scenes")
    listing.set_defaults(func=_cmd_scenes)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ancfpipe`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    as_json = bool(getattr(args, "json", False))
    try:
        return args.func(args)
    except InputError as err:
        return _fail(err, EXIT_INPUT, as_json)
    except ComputationError as err:
        return _fail(err, EXIT_FAILED, as_json)
    except OSError as err:  # e.g. a disk that filled up during the run
        name = f" {err.filename}" if getattr(err, "filename", None) else ""
        notes = "".join(f"; {n}" for n in getattr(err, "__notes__", []))
        return _fail(err, EXIT_INPUT, as_json, f"cannot write{name}: {err.strerror or err}{notes}")
    except KeyboardInterrupt as err:
        notes = "".join(f"; {n}" for n in getattr(err, "__notes__", []))
        return _fail(err, 130, as_json, f"interrupted{notes}")


if __name__ == "__main__":
    sys.exit(main())
