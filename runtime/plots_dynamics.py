# SPDX-License-Identifier: MIT
"""Pictures of steady motions: a continued branch (amplitude versus parameter), Floquet
multipliers on the unit circle, Poincare maps and the convergence of a Lyapunov exponent.
Amplitudes are dimensionless (lengths / L), time tau of eq. (4)."""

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


def poincare(path: PathLike, x: Sequence[np.ndarray], xdot: Sequence[np.ndarray | None],
             labels: Sequence[str], title: str = "", *, dpi: int = 150):
    """Poincare maps: the strobe samples (tip X, tip X rate), one colour per motion; a
    motion without rates is drawn at X against the next sample X (a return map)."""
    fig = _new_figure(5.5, 4.5)
    ax = fig.add_subplot()
    rates = all(d is not None for d in xdot)
    for xs, ds, label in zip(x, xdot, labels):
        xs = np.asarray(xs, float)
        if rates:
            ax.plot(xs, np.asarray(ds, float), "o", ms=3, label=label)
        else:
            ax.plot(xs[:-1], xs[1:], "o", ms=3, label=label)
    ax.set_xlabel("$X_{tip}$ displacement" if rates else "$X_n$")
    ax.set_ylabel(r"$\dot X_{tip}$" if rates else "$X_{n+1}$")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    return _save(fig, path, dpi)


def exponent_convergence(path: PathLike, runs: Sequence[tuple[np.ndarray, np.ndarray, float,
                                                               float]],
                         labels: Sequence[str], title: str = "", *, dpi: int = 150):
    """The running estimate of the largest Lyapunov exponent against time, one curve per
    run ``(times, running, value, half_width)`` (lyapunov.Exponents), with its final value
    and confidence interval as a band; zero marked."""
    fig = _new_figure(6.0, 4.0)
    ax = fig.add_subplot()
    for (t, run, value, half), label in zip(runs, labels):
        line, = ax.plot(t, run, lw=1.2, label=f"{label}: {value:.3g} +- {half:.2g}")
        ax.axhspan(value - half, value + half, color=line.get_color(), alpha=0.15)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel(r"$\tau$")
    ax.set_ylabel("largest exponent (running)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    return _save(fig, path, dpi)
