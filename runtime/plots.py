# SPDX-License-Identifier: MIT
"""Publication pictures for fluid-conveying pipes (shapes, Argand, bifurcation, responses)."""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from . import atomic

__all__ = [
    "argand",
    "bifurcation",
    "configurations",
    "dominant_frequency",
    "frequencies_vs_u",
    "gallery_index",
    "mode_shapes",
    "oscillating_shapes",
    "response",
]

PathLike = str | os.PathLike
_BLUE_BLACK = LinearSegmentedColormap.from_list("blue_black", ["#1f5bff", "#000000"])
_NO_FORCING = "autonomous: no forcing period"


# --------------------------------------------------------------------------- file output


_atomic_write_bytes = atomic.write_bytes


def _new_figure(width: float, height: float) -> Figure:
    """A stand-alone Agg figure (no pyplot, no global state) with constrained layout."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: PathLike, dpi: int) -> Path:
    """Render ``fig`` to PNG in memory and write it atomically; return the path."""
    target = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    _atomic_write_bytes(target, buffer.getvalue())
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
        path: Output PNG path.
        shapes: Polylines (n_points, 2) of the axis (X, Y).
        labels: Optional legend label per shape.
        reference: Optional undeformed axis (n_points, 2), drawn in red.
        title: Axes title.
        values: Optional parameter value per shape (e.g. flow velocity u); colours shapes
            with viridis and adds a colorbar. Without it shapes go from blue (first) to black.
        value_label: Colorbar label.
        dpi: Resolution.

    Returns:
        The written path.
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
        path: Output PNG path.
        reference: Equilibrium axis (n, 2), drawn grey dashed.
        modes: Displacement fields (n, 2) of the modes (complex allowed), normalised here to
            max point displacement 1.
        titles: Panel titles (default "mode k").
        scale: Plotted displacement = scale * normalised mode (length units of the axis).
        dpi: Resolution.

    Returns:
        The written path.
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
        path: Output PNG path.
        reference: Undeformed axis (n, 2), red.
        static: Static equilibrium axis (n, 2), black.
        snapshots: Axis polylines (n, 2) over time, blue thin lines.
        magnify: Plotted snapshot = static + magnify * (snapshot - static).
        title: Axes title.
        dpi: Resolution.

    Returns:
        The written path.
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
        path: Output PNG path.
        u: Flow velocities (n_u,).
        w: Complex dimensionless frequencies (n_u, n_modes); NaN entries leave gaps.
        n_modes: Number of modes (columns) plotted.
        u_marks: Values of u whose nearest points are marked and labelled with u.
        title: Axes title.
        dpi: Resolution.

    Returns:
        The written path.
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

    Args:
        path: Output PNG path.
        u: Flow velocities (n_u,).
        w: Complex dimensionless frequencies (n_u, n_modes); NaN entries leave gaps.
        n_modes: Number of modes plotted.
        title: Figure title.
        dpi: Resolution.

    Returns:
        The written path.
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


def bifurcation(
    path: PathLike,
    values: np.ndarray,
    samples: Sequence[np.ndarray],
    xlabel: str = "$u$",
    ylabel: str = "$X_{tip}$",
    title: str = "",
    *,
    markersize: float = 1.5,
    dpi: int = 150,
) -> Path:
    """Bifurcation diagram: every sample of each parameter value as a small black dot.

    Used for the paper's Figs. 6, 7, 8, 11, 12, 14 (e.g. Poincare samples or extrema of the
    tip displacement versus u, beta or the excitation amplitude).

    Args:
        path: Output PNG path.
        values: Parameter values (n,).
        samples: One 1-D array of samples per value (ragged; empty allowed; non-finite
            samples are skipped).
        xlabel: Parameter label.
        ylabel: Sample label.
        title: Axes title.
        markersize: Dot size in points.
        dpi: Resolution.

    Returns:
        The written path.
    """
    vals = np.asarray(values, dtype=float).ravel()
    if vals.size != len(samples):
        raise ValueError("samples must have one array per value")
    ys = [np.asarray(s, dtype=float).ravel() for s in samples]
    xs = [np.full(y.size, v) for v, y in zip(vals, ys)]
    x = np.concatenate(xs) if xs else np.empty(0)
    y = np.concatenate(ys) if ys else np.empty(0)
    keep = np.isfinite(x) & np.isfinite(y)
    fig = _new_figure(6.0, 4.5)
    ax = fig.add_subplot()
    ax.plot(x[keep], y[keep], ls="none", marker=".", ms=markersize, mew=0, color="black")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, lw=0.3, alpha=0.5)
    return _save(fig, path, dpi)


# --------------------------------------------------------------------------- time responses


def _uniform_step(t: np.ndarray) -> float:
    """Time step of a uniform, increasing time grid; ValueError otherwise."""
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 4:
        raise ValueError("need at least 4 time samples")
    steps = np.diff(t)
    dt = float(np.mean(steps))
    if not np.isfinite(dt) or dt <= 0 or np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise ValueError("t must be uniformly spaced and increasing")
    return dt


def _power_spectrum(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed |FFT|^2 of x minus its mean versus angular frequency omega = 2 pi f."""
    dt = _uniform_step(t)
    x = np.asarray(x, dtype=float).ravel()
    if x.size != np.asarray(t).size:
        raise ValueError("t and x must have the same length")
    if not np.all(np.isfinite(x)):
        raise ValueError("x has non-finite samples")
    spectrum = np.fft.rfft((x - x.mean()) * np.hanning(x.size))
    omega = 2.0 * np.pi * np.fft.rfftfreq(x.size, dt)
    return omega, np.abs(spectrum) ** 2


def _peak(omega: np.ndarray, power: np.ndarray) -> tuple[float, float]:
    """Largest non-DC peak: (interpolated omega, peak power); (nan, 0) for a flat signal."""
    if power.size < 2 or not np.any(power[1:] > 0):
        return float("nan"), 0.0
    k = int(np.argmax(power[1:])) + 1
    shift = 0.0
    if k + 1 < power.size:
        a, b, c = np.log(np.maximum(power[k - 1 : k + 2], np.finfo(float).tiny))
        denom = a - 2.0 * b + c
        shift = 0.5 * (a - c) / denom if denom < 0 else 0.0
    d_omega = omega[1] - omega[0]
    return float(omega[k] + shift * d_omega), float(power[k])


def dominant_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Angular frequency omega of the largest spectral peak of x(t).

    Uses the Hann-windowed power spectrum of x minus its mean and a parabolic interpolation of
    the log spectrum around the peak bin.

    Args:
        t: Uniformly spaced dimensionless time tau.
        x: Signal samples, same length.

    Returns:
        omega (rad per unit of tau); NaN if x is constant.

    Raises:
        ValueError: If t is not uniform, lengths differ or x is not finite.
    """
    return _peak(*_power_spectrum(t, x))[0]


def _spectrum_limit(omega: np.ndarray, power: np.ndarray, peak_omega: float) -> float:
    """Upper omega shown: where power drops below 1e-8 of its peak, at least 3 x the peak."""
    strong = np.nonzero(power >= 1e-8 * np.max(power))[0]
    upper = omega[strong[-1]] if strong.size else omega[-1]
    if np.isfinite(peak_omega):
        upper = max(upper, 3.0 * peak_omega)
    return float(min(upper, omega[-1]))


def _spectrum_panel(ax, t: np.ndarray, x: np.ndarray, omega_max: float | None) -> None:
    ax.set_title("power spectrum")
    ax.set_xlabel(r"$\omega$")
    try:
        omega, power = _power_spectrum(t, x)
    except ValueError as err:
        ax.text(0.5, 0.5, str(err), ha="center", va="center", transform=ax.transAxes)
        return
    peak_omega, peak_power = _peak(omega, power)
    if peak_power <= 0:
        ax.text(0.5, 0.5, "constant signal", ha="center", va="center", transform=ax.transAxes)
        return
    ax.semilogy(omega[1:], np.maximum(power[1:], peak_power * 1e-16), color="black", lw=0.8)
    ax.plot(peak_omega, peak_power, "v", color="red", ms=6)
    ax.annotate(
        rf"$\omega$ = {peak_omega:.4g}",
        (peak_omega, peak_power),
        textcoords="offset points",
        xytext=(6, -2),
        color="red",
        fontsize=8,
    )
    ax.set_xlim(0.0, omega_max or _spectrum_limit(omega, power, peak_omega))
    ax.set_ylabel(r"$|X(\omega)|^2$")


def _poincare_panel(ax, poincare: np.ndarray | None, x_label: str) -> None:
    ax.set_title("Poincaré map")
    if poincare is None:
        ax.text(0.5, 0.5, _NO_FORCING, ha="center", va="center", transform=ax.transAxes)
        ax.set_xticks([])
        ax.set_yticks([])
        return
    pts = np.asarray(poincare, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"poincare must have shape (k, 2), got {pts.shape}")
    ax.plot(pts[:, 0], pts[:, 1], ls="none", marker=".", ms=3, color="black")
    ax.set_xlabel(x_label)
    ax.set_ylabel(_dot_label(x_label))


def response(
    path: PathLike,
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray | None = None,
    title: str = "",
    *,
    xdot: np.ndarray | None = None,
    poincare: np.ndarray | None = None,
    x_label: str = "$X_{tip}$",
    y_label: str = "$Y_{tip}$",
    omega_max: float | None = None,
    dpi: int = 150,
) -> Path:
    """Four-panel response of one signal (paper Figs. 10, 13).

    Panels: time history x(tau) (and y(tau) if given); phase portrait x versus dx/dtau;
    power spectrum versus omega with the dominant peak marked; Poincare map.

    Args:
        path: Output PNG path.
        t: Uniform dimensionless time tau (n,).
        x: Signal (n,), e.g. the tip displacement.
        y: Optional second signal (n,) added to the time history.
        title: Figure title.
        xdot: dx/dtau (n,); default np.gradient(x, t).
        poincare: (k, 2) samples of (x, dx/dtau) once per forcing period; None for an
            autonomous system.
        x_label: Symbol of x.
        y_label: Symbol of y.
        omega_max: Upper omega of the spectrum panel (default: automatic).
        dpi: Resolution.

    Returns:
        The written path.
    """
    t = np.asarray(t, dtype=float).ravel()
    x = np.asarray(x, dtype=float).ravel()
    if x.size != t.size:
        raise ValueError("t and x must have the same length")
    v = np.gradient(x, t) if xdot is None else np.asarray(xdot, dtype=float).ravel()
    fig = _new_figure(9.0, 7.0)
    (history, phase), (spectrum, section) = fig.subplots(2, 2)
    history.plot(t, x, color="black", lw=0.8, label=x_label)
    if y is not None:
        history.plot(t, np.asarray(y, dtype=float).ravel(), color="blue", lw=0.8, label=y_label)
        history.legend(fontsize=8, loc="best")
    history.set(title="time history", xlabel=r"$\tau$", ylabel=x_label)
    phase.plot(x, v, color="black", lw=0.6)
    phase.set(title="phase portrait", xlabel=x_label, ylabel=_dot_label(x_label))
    _spectrum_panel(spectrum, t, x, omega_max)
    _poincare_panel(section, poincare, x_label)
    for ax in (history, phase, spectrum):
        ax.grid(True, lw=0.3, alpha=0.5)
    if title:
        fig.suptitle(title)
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
    _atomic_write_bytes(target, "\n".join(lines).encode("utf-8"))
    return target
