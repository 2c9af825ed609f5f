# SPDX-License-Identifier: MIT
"""Publication pictures for fluid-conveying pipes (shapes, Argand, bifurcation, responses).

Time responses are drawn by plots_response (re-exported here); shared helpers in plot_common.
Every picture function (here, in plots_response and in plots_dynamics) takes ``path``, the PNG
file it writes (atomically: a temporary name in the same folder, then renamed), and the
keyword ``dpi``, the PNG's resolution in dots per inch (150 by default), and returns the path
written. These two are described here once, not in each function's Args, which describe the
others (tests/unit/test_plots.py checks that they do).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.lines import Line2D

from . import atomic
from .plot_common import (
    PathLike,
    _complex_frequencies,
    _mode_colour,
    _new_figure,
    _polyline,
    _save,
    _shape_axes,
)
from .plots_response import response

_BLUE_BLACK = LinearSegmentedColormap.from_list("blue_black", ["#1f5bff", "#000000"])

__all__ = [
    "argand",
    "bifurcation",
    "configurations",
    "frequencies_vs_u",
    "gallery_index",
    "mode_shapes",
    "oscillating_shapes",
    "response",
]


# --------------------------------------------------------------------------- shapes


def configurations(
    path: PathLike,
    shapes: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    reference: np.ndarray | None = None,
    title: str = "",
    *,
    values: Sequence[float] | None = None,
    value_label: str = "$u$",
    dpi: int = 150,
) -> Path:
    """Plot equilibrium configurations of the pipe axis (paper Figs. 4, 5a).

    Args:
        shapes: Polylines (n_points, 2) of the axis (X, Y).
        labels: Optional legend label per shape.
        reference: Optional undeformed axis (n_points, 2), drawn in red.
        title: Axes title.
        values: Optional parameter value per shape (e.g. flow velocity u); colours shapes
            with viridis and adds a colorbar. Without it shapes go from blue (first) to black.
        value_label: Colorbar label.
    """
    polylines = [_polyline(s, "each shape") for s in shapes]
    if labels is not None and len(labels) != len(polylines):
        raise ValueError("labels must have one entry per shape")
    fig = _new_figure(6.0, 5.0)
    ax = fig.add_subplot()
    if values is not None:
        vals = np.asarray(values, dtype=float)
        if vals.size != len(polylines):
            raise ValueError("values must have one entry per shape")
        lo, hi = (float(np.min(vals)), float(np.max(vals))) if vals.size else (0.0, 1.0)
        norm = Normalize(lo, hi if hi > lo else lo + 1.0)
        cmap = matplotlib.colormaps["viridis"]
        colours = [cmap(norm(v)) for v in vals]
        fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label=value_label)
    else:
        steps = np.linspace(0.0, 1.0, len(polylines)) if len(polylines) > 1 else [0.0]
        colours = [_BLUE_BLACK(s) for s in steps]
    if reference is not None:
        ref = _polyline(reference, "reference")
        ax.plot(ref[:, 0], ref[:, 1], color="red", lw=1.6, label="reference")
    for k, (line, colour) in enumerate(zip(polylines, colours)):
        label = labels[k] if labels is not None else None
        ax.plot(line[:, 0], line[:, 1], color=colour, lw=1.0, label=label)
    _shape_axes(ax, title)
    if labels is not None or reference is not None:
        ax.legend(fontsize=7, loc="best")
    return _save(fig, path, dpi)


def _normalised_mode(mode: np.ndarray) -> np.ndarray:
    """Real displacement field (n, 2) scaled to max point displacement 1.

    Complex modes are rotated so their largest component is real, then the real part is kept.
    """
    arr = np.asarray(mode)
    if np.iscomplexobj(arr):
        peak = arr.flat[int(np.argmax(np.abs(arr)))]
        arr = (arr * np.exp(-1j * np.angle(peak))).real if peak != 0 else arr.real
    arr = _polyline(arr, "each mode")
    amplitude = float(np.max(np.hypot(arr[:, 0], arr[:, 1]))) if arr.size else 0.0
    return arr / amplitude if amplitude > 0 else arr


def mode_shapes(
    path: PathLike,
    reference: np.ndarray,
    modes: Sequence[np.ndarray],
    titles: Sequence[str] | None = None,
    scale: float = 0.1,
    *,
    dpi: int = 150,
) -> Path:
    """One panel per mode shape (paper Fig. 2).

    Args:
        reference: Equilibrium axis (n, 2), drawn grey dashed.
        modes: Displacement fields (n, 2) of the modes (complex allowed), normalised here to
            max point displacement 1.
        titles: Panel titles (default "mode k").
        scale: Plotted displacement = scale * normalised mode (length units of the axis).
    """
    ref = _polyline(reference, "reference")
    fields = [_normalised_mode(m) for m in modes]
    if any(f.shape != ref.shape for f in fields):
        raise ValueError("each mode must have the shape of reference")
    if titles is not None and len(titles) != len(fields):
        raise ValueError("titles must have one entry per mode")
    n = max(1, len(fields))
    ncols = min(n, 4)
    nrows = -(-n // ncols)
    fig = _new_figure(3.2 * ncols, 3.0 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for k, ax in enumerate(axes):
        if k >= len(fields):
            ax.set_axis_off()
            continue
        shape = ref + scale * fields[k]
        ax.plot(ref[:, 0], ref[:, 1], color="0.55", ls="--", lw=1.0)
        ax.plot(shape[:, 0], shape[:, 1], color="blue", lw=1.3)
        _shape_axes(ax, titles[k] if titles is not None else f"mode {k + 1}")
    return _save(fig, path, dpi)


def oscillating_shapes(
    path: PathLike,
    reference: np.ndarray,
    static: np.ndarray,
    snapshots: Sequence[np.ndarray],
    magnify: float = 1.0,
    title: str = "",
    *,
    dpi: int = 150,
) -> Path:
    """Snapshots of an oscillation about the static shape (paper Fig. 9).

    Args:
        reference: Undeformed axis (n, 2), red.
        static: Static equilibrium axis (n, 2), black.
        snapshots: Axis polylines (n, 2) over time, blue thin lines.
        magnify: Plotted snapshot = static + magnify * (snapshot - static).
        title: Axes title.
    """
    ref = _polyline(reference, "reference")
    base = _polyline(static, "static")
    frames = [_polyline(s, "each snapshot") for s in snapshots]
    if any(f.shape != base.shape for f in frames):
        raise ValueError("each snapshot must have the shape of static")
    fig = _new_figure(6.0, 5.0)
    ax = fig.add_subplot()
    for frame in frames:
        shown = base + magnify * (frame - base)
        ax.plot(shown[:, 0], shown[:, 1], color="blue", lw=0.5, alpha=0.8)
    ax.plot(ref[:, 0], ref[:, 1], color="red", lw=1.5)
    ax.plot(base[:, 0], base[:, 1], color="black", lw=1.5)
    handles = [
        Line2D([], [], color="red", lw=1.5, label="reference"),
        Line2D([], [], color="black", lw=1.5, label="static"),
        Line2D([], [], color="blue", lw=0.8, label=rf"oscillation ($\times${magnify:g})"),
    ]
    ax.legend(handles=handles, fontsize=7, loc="best")
    _shape_axes(ax, title)
    return _save(fig, path, dpi)


# --------------------------------------------------------------------------- stability


def _annotate_u_marks(ax, u: np.ndarray, w: np.ndarray, u_marks: Sequence[float]) -> None:
    """Mark and label the points of each mode nearest to every value of ``u_marks``."""
    for mark in u_marks:
        i = int(np.argmin(np.abs(u - float(mark))))
        for k in range(w.shape[1]):
            z = w[i, k]
            if not np.isfinite(z):
                continue
            ax.plot(z.real, z.imag, "o", color="black", ms=3.0, zorder=3)
            ax.annotate(
                f"{u[i]:.3g}",
                (z.real, z.imag),
                textcoords="offset points",
                xytext=(3, 3),
                fontsize=7,
            )


def argand(
    path: PathLike,
    u: np.ndarray,
    w: np.ndarray,
    n_modes: int = 4,
    u_marks: Sequence[float] | None = None,
    *,
    title: str = "",
    dpi: int = 150,
) -> Path:
    """Argand (complex frequency) diagram Im(w) versus Re(w) (paper Fig. 5b).

    Args:
        u: Flow velocities (n_u,).
        w: Complex dimensionless frequencies (n_u, n_modes); NaN entries leave gaps.
        n_modes: Number of modes (columns) plotted.
        u_marks: Values of u whose nearest points are marked and labelled with u.
        title: Axes title.
    """
    u, w = _complex_frequencies(u, w, n_modes)
    fig = _new_figure(6.0, 5.0)
    ax = fig.add_subplot()
    every = max(1, u.size // 12)
    for k in range(w.shape[1]):
        ax.plot(
            w[:, k].real,
            w[:, k].imag,
            "-",
            marker=".",
            ms=4,
            markevery=every,
            lw=1.0,
            color=_mode_colour(k),
            label=f"mode {k + 1}",
        )
    ax.axhline(0.0, color="0.3", ls="--", lw=0.8)
    if u_marks is not None:
        _annotate_u_marks(ax, u, w, u_marks)
    ax.set_xlabel(r"$\mathrm{Re}(w)$")
    ax.set_ylabel(r"$\mathrm{Im}(w)$")
    ax.set_title(title or ("labels: $u$" if u_marks is not None else ""))
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path, dpi)


def frequencies_vs_u(
    path: PathLike,
    u: np.ndarray,
    w: np.ndarray,
    n_modes: int = 4,
    *,
    title: str = "",
    dpi: int = 150,
) -> Path:
    """Re(w) and Im(w) of the complex frequencies versus flow velocity u (two panels).

    Args: ``u``, ``w`` and ``n_modes`` as for ``argand``; ``title``: the figure's title.
    """
    u, w = _complex_frequencies(u, w, n_modes)
    fig = _new_figure(6.0, 6.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k in range(w.shape[1]):
        top.plot(u, w[:, k].real, color=_mode_colour(k), lw=1.0, label=f"mode {k + 1}")
        bottom.plot(u, w[:, k].imag, color=_mode_colour(k), lw=1.0)
    bottom.axhline(0.0, color="0.3", ls="--", lw=0.8)
    top.set_ylabel(r"$\mathrm{Re}(w)$")
    bottom.set_ylabel(r"$\mathrm{Im}(w)$")
    bottom.set_xlabel("$u$")
    for ax in (top, bottom):
        ax.grid(True, lw=0.3, alpha=0.5)
    top.legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    return _save(fig, path, dpi)


#: Colour per motion class in a classified bifurcation diagram (classify.py's classes).
CLASS_COLOURS = {"static": "0.45", "period-1": "black", "period-2": "tab:blue",
                 "period-3": "tab:cyan", "period-4": "tab:purple",
                 "quasi-periodic": "tab:green", "chaotic": "tab:red",
                 "unresolved": "tab:orange"}
_OTHER_PERIOD = "tab:brown"  # period-5 .. period-8


def class_colour(name: str) -> str:
    """The colour of a motion class (period-5 and beyond share one)."""
    return CLASS_COLOURS.get(name, _OTHER_PERIOD if name.startswith("period-") else "tab:pink")


def bifurcation(
    path: PathLike,
    values: np.ndarray,
    samples: Sequence[np.ndarray],
    xlabel: str = "$u$",
    ylabel: str = "$X_{tip}$",
    title: str = "",
    *,
    classes: Sequence[str] | None = None,
    markersize: float = 1.5,
    dpi: int = 150,
) -> Path:
    """Bifurcation diagram: every sample of each parameter value as a small dot, black, or
    coloured by the class of its motion (``classes``, one per value) with a legend.

    Used for the paper's Figs. 6, 7, 8, 11, 12, 14 (e.g. Poincare samples or extrema of the
    tip displacement versus u, beta or the excitation amplitude).

    Args:
        values: Parameter values (n,).
        samples: One 1-D array of samples per value (ragged; empty allowed; non-finite
            samples are skipped).
        xlabel: Parameter label.
        ylabel: Sample label.
        title: Axes title.
        classes: The class of each value (classify.py), or None for black dots.
        markersize: Dot size in points.
    """
    vals = np.asarray(values, dtype=float).ravel()
    if vals.size != len(samples):
        raise ValueError("samples must have one array per value")
    if classes is not None and len(classes) != vals.size:
        raise ValueError("classes must have one entry per value")
    ys = [np.asarray(s, dtype=float).ravel() for s in samples]
    xs = [np.full(y.size, v) for v, y in zip(vals, ys)]
    fig = _new_figure(6.0, 4.5)
    ax = fig.add_subplot()
    groups = ({None: range(vals.size)} if classes is None else
              {c: [i for i in range(vals.size) if classes[i] == c] for c in dict.fromkeys(classes)})
    for name, index in groups.items():
        x = np.concatenate([xs[i] for i in index]) if index else np.empty(0)
        y = np.concatenate([ys[i] for i in index]) if index else np.empty(0)
        keep = np.isfinite(x) & np.isfinite(y)
        colour = "black" if name is None else class_colour(name)
        ax.plot(x[keep], y[keep], ls="none", marker=".", ms=markersize, mew=0, color=colour,
                label=None if name is None else f"{name} ({len(index)})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, lw=0.3, alpha=0.5)
    if classes is not None and vals.size:
        ax.legend(loc="best", fontsize=7, markerscale=6, title="class (values)",
                  title_fontsize=7)
    return _save(fig, path, dpi)


# --------------------------------------------------------------------------- gallery


def _markdown_target(rel_path: str) -> str:
    """Link target; angle brackets keep paths with spaces valid CommonMark."""
    target = rel_path.replace(os.sep, "/")
    return f"<{target}>" if any(ch.isspace() for ch in target) else target


def gallery_index(
    path: PathLike, entries: Sequence[tuple[str, str, str]], heading: str = "Gallery"
) -> Path:
    """Write a Markdown page showing each picture under a heading with its caption.

    Args:
        path: Output .md path.
        entries: (title, PNG path relative to the page, caption) per picture.
        heading: Top-level page heading (empty for none).

    Returns:
        The written path.
    """
    lines = [f"# {heading}", ""] if heading else []
    for title, rel_path, caption in entries:
        alt = title.replace("[", "(").replace("]", ")")
        lines += [f"## {title}", "", f"![{alt}]({_markdown_target(rel_path)})", ""]
        if caption:
            lines += [caption, ""]
    target = Path(path)
    atomic.write_text(target, "\n".join(lines))
    return target
