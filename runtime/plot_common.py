# SPDX-License-Identifier: MIT
"""What every plot module shares: stand-alone Agg figures, atomic PNG output, checked arrays.

Matplotlib is imported when the first figure is made, not with this module: the array
helpers serve runs without plots (``--no-plots``).
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PathLike = str | os.PathLike
_NO_FORCING = "autonomous: no forcing period"


# --------------------------------------------------------------------------- file output


def _new_figure(width: float, height: float) -> Figure:
    """A stand-alone Agg figure (no pyplot, no global state) with constrained layout."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: PathLike, dpi: int) -> Path:
    """Render ``fig`` to PNG in memory and write it atomically; return the path."""
    target = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    atomic.write_bytes(target, buffer.getvalue())
    return target


# --------------------------------------------------------------------------- array helpers


def _polyline(shape: np.ndarray, name: str = "shape") -> np.ndarray:
    """Validate an (n_points, 2) polyline of the pipe axis (X, Y)."""
    arr = np.asarray(shape, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n_points, 2), got {arr.shape}")
    return arr


def _complex_frequencies(u: np.ndarray, w: np.ndarray, n_modes: int) -> tuple[np.ndarray, ...]:
    """Validate u (n_u,) and w (n_u, n_modes) complex; keep at most ``n_modes`` columns."""
    u = np.asarray(u, dtype=float).ravel()
    w = np.asarray(w, dtype=complex)
    if w.ndim == 1:
        w = w[:, None]
    if w.ndim != 2 or w.shape[0] != u.size:
        raise ValueError(f"w must have shape (len(u), n_modes) = ({u.size}, m), got {w.shape}")
    return u, w[:, : max(1, min(int(n_modes), w.shape[1]))]


def _mode_colour(k: int) -> str:
    return f"C{k % 10}"


def _shape_axes(ax, title: str = "") -> None:
    """Equal-aspect axes labelled with the paper's coordinates X, Y."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$X$")
    ax.set_ylabel("$Y$")
    ax.grid(True, lw=0.3, alpha=0.5)
    if title:
        ax.set_title(title)


def _dot_label(label: str) -> str:
    """Time-derivative label d(label)/d tau in mathtext."""
    inner = label[1:-1] if len(label) > 1 and label[0] == label[-1] == "$" else label
    return rf"$\mathrm{{d}}{inner}/\mathrm{{d}}\tau$"
