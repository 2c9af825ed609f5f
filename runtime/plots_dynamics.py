# SPDX-License-Identifier: MIT
"""Pictures of periodic orbits: a continued branch (amplitude versus parameter) and Floquet
multipliers on the unit circle. Amplitudes are dimensionless (lengths / L)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .plot_common import PathLike, _new_figure, _save


#: Marker per bifurcation kind on a branch plot.
KIND_MARKERS = {"fold": ("v", "tab:red"), "period-doubling": ("D", "tab:purple"),
                "neimark-sacker": ("*", "tab:green"), None: ("x", "tab:orange")}


def branch(path: PathLike, u: np.ndarray, amplitude: np.ndarray, stable: np.ndarray,
           bifurcations: Sequence[dict] = (), hopf: float | None = None, title: str = "",
           *, xlabel: str = "$u$", ylabel: str = "tip-X amplitude", dpi: int = 150):
    """A continued branch in its arclength order (it may fold back in the parameter ``u``,
    e.g. omega): solid where stable, dashed where unstable, a marker per bifurcation kind
    with a legend (each at its ``value`` (or ``u``) and ``amplitude`` if given, else placed
    by interpolation) and a square at the Hopf point (amplitude 0) if ``hopf`` is given."""
    u, amplitude = np.asarray(u, float), np.asarray(amplitude, float)
    stable = np.asarray(stable, bool)
    fig = _new_figure(6.0, 4.0)
    ax = fig.add_subplot()
    for i in range(u.size - 1):  # each segment in the style of its more unstable end
        solid = stable[i] and stable[i + 1]
        ax.plot(u[i:i + 2], amplitude[i:i + 2], "-" if solid else "--", color="k", lw=1.5)
    ax.plot(u, amplitude, "o", color="k", ms=2)
    ax.plot([], [], "-", color="k", label="stable")
    ax.plot([], [], "--", color="k", label="unstable")
    if hopf is not None:
        ax.plot([hopf], [0.0], "s", color="tab:blue", label="Hopf")
    shown = set()
    for b in bifurcations:
        x = float(b.get("value", b.get("u")))
        a = b.get("amplitude")
        a = float(np.interp(x, np.sort(u), amplitude[np.argsort(u)])) if a is None else float(a)
        kind = b.get("kind")
        marker, colour = KIND_MARKERS.get(kind, KIND_MARKERS[None])
        label = None if kind in shown else str(kind or "change of stability")
        shown.add(kind)
        ax.plot([x], [a], marker, color=colour, ms=8, label=label)
        ax.annotate(f"{x:.4g}", (x, a), textcoords="offset points", xytext=(5, 5), fontsize=7)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path, dpi)


def multipliers(path: PathLike, mu: Sequence[np.ndarray], labels: Sequence[str],
                title: str = "", *, dpi: int = 150):
    """Floquet multipliers in the complex plane with the unit circle (inside: stable), one
    marker colour per orbit."""
    fig = _new_figure(5.0, 5.0)
    ax = fig.add_subplot()
    s = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(np.cos(s), np.sin(s), color="0.5", lw=1)
    for m, label in zip(mu, labels):
        m = np.asarray(m, complex)
        ax.plot(m.real, m.imag, "o", ms=4, mfc="none", label=label)
    ax.set_aspect("equal")
    ax.set_xlabel(r"Re $\mu$")
    ax.set_ylabel(r"Im $\mu$")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path, dpi)
