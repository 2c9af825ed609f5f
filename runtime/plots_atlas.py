# SPDX-License-Identifier: MIT
"""Pictures of a two-parameter atlas: the class map with its legend and the amplitude map,
each with the paper's one-parameter sweeps that lie in the grid drawn as lines."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from .plot_common import PathLike, _new_figure, _save
from .plots import class_colour

#: Legend order of the classes: period-n by n, then the motions without a period.
_LAST = ("quasi-periodic", "chaotic", "unresolved")
#: Periods 5 to 8, which plots.class_colour draws alike, told apart on a map.
_HIGH_PERIODS = ("tab:brown", "tab:olive", "rosybrown", "maroon")


def _colour(name: str) -> str:
    """plots.class_colour, but a colour of its own for each period 5 .. 8."""
    match = re.fullmatch(r"period-(\d+)", name)
    if match and 5 <= int(match.group(1)) <= 4 + len(_HIGH_PERIODS):
        return _HIGH_PERIODS[int(match.group(1)) - 5]
    return class_colour(name)


def _class_order(name: str) -> tuple[int, int]:
    match = re.fullmatch(r"period-(\d+)", name)
    if name == "static":
        return (0, 0)
    if match:
        return (1, int(match.group(1)))
    return (2, _LAST.index(name) if name in _LAST else len(_LAST))


def _edges(values: np.ndarray) -> np.ndarray:
    """Cell edges around grid values (midpoints; half a spacing beyond the ends; a single
    value gets a cell of width 1 or 10 % of it)."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        half = 0.05 * abs(v[0]) or 0.5
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _check(x: np.ndarray, y: np.ndarray, grid: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(grid)
    if arr.shape != (y.size, x.size):
        raise ValueError(f"{name} must have shape (len(y), len(x)) = ({y.size}, {x.size}), "
                         f"got {arr.shape}")
    return arr


def _draw_lines(ax, lines: Sequence[dict]) -> None:
    """The paper's sweeps as white-edged black lines, each labelled with its figure."""
    for line in lines:
        (lo, hi), at = line["range"], next(iter(line["at"].values()))
        xs, ys = ((lo, hi), (at, at)) if line["along"] == "x" else ((at, at), (lo, hi))
        ax.plot(xs, ys, color="white", lw=3.2, solid_capstyle="butt")
        ax.plot(xs, ys, color="black", lw=1.4, solid_capstyle="butt")
        ax.annotate(line["figure"], (xs[0], ys[0]), xytext=(3, 3), textcoords="offset points",
                    fontsize=7, color="black",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                          "alpha": 0.8})


def class_map(path: PathLike, x: np.ndarray, y: np.ndarray, classes: np.ndarray,
              xlabel: str, ylabel: str, *, title: str = "", lines: Sequence[dict] = (),
              dpi: int = 150) -> Path:
    """The class of every grid point as a coloured cell (plots.class_colour; periods 5 to 8
    each a colour of its own), with a legend
    giving each class and its number of points; the paper's sweeps as lines.

    Args:
        path: The PNG file written (atomically).
        x: Inner parameter values (nx,).
        y: Outer parameter values (ny,).
        classes: Class names (ny, nx) (classify.py's).
        xlabel: Label of the x axis.
        ylabel: Label of the y axis.
        title: Axes title.
        lines: analyses.atlas.paper_lines entries (``figure``, ``along``, ``at``, ``range``).
        dpi: The PNG's resolution (dots per inch).
    """
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    names = _check(x, y, classes, "classes").astype(str)
    kinds = sorted(set(names.ravel().tolist()), key=_class_order)
    code = np.vectorize(kinds.index)(names) if names.size else names
    fig = _new_figure(6.4, 4.6)
    ax = fig.add_subplot()
    cmap = ListedColormap([_colour(k) for k in kinds])
    ax.pcolormesh(_edges(x), _edges(y), code, cmap=cmap, vmin=-0.5, vmax=len(kinds) - 0.5,
                  shading="flat", edgecolors="face", linewidth=0)
    _draw_lines(ax, lines)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    handles = [Patch(color=_colour(k), label=f"{k} ({int(np.sum(names == k))})")
               for k in kinds]
    fig.legend(handles=handles, loc="outside right center", fontsize=7,
               title="class (points)", title_fontsize=7)
    return _save(fig, path, dpi)


def amplitude_map(path: PathLike, x: np.ndarray, y: np.ndarray, amplitude: np.ndarray,
                  xlabel: str, ylabel: str, *, title: str = "", lines: Sequence[dict] = (),
                  label: str = "tip peak-to-peak", dpi: int = 150) -> Path:
    """The response amplitude of every grid point as a colour (viridis, a colour bar), with
    the paper's sweeps as lines; non-finite values are left blank.

    Args:
        path: The PNG file written (atomically).
        x: Inner parameter values (nx,).
        y: Outer parameter values (ny,).
        amplitude: The amplitude (ny, nx), dimensionless length.
        xlabel: Label of the x axis.
        ylabel: Label of the y axis.
        title: Axes title.
        lines: As class_map's.
        label: The colour bar's label.
        dpi: The PNG's resolution (dots per inch).
    """
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    amp = np.ma.masked_invalid(_check(x, y, amplitude, "amplitude").astype(float))
    fig = _new_figure(6.4, 4.6)
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(_edges(x), _edges(y), amp, cmap="viridis", shading="flat")
    fig.colorbar(mesh, ax=ax, label=label)
    _draw_lines(ax, lines)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    return _save(fig, path, dpi)
