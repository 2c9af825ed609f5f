# SPDX-License-Identifier: MIT
"""Time-response pictures: history, spectrum and Poincare section.

``response`` takes ``path`` and ``dpi`` as every picture function does (ancfpipe.plots: the
PNG written atomically and its resolution).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plot_common import _NO_FORCING, PathLike, _dot_label, _new_figure, _save
from .spectra import largest_peak, power_spectrum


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
        omega, power = power_spectrum(t, x)
    except ValueError as err:
        ax.text(0.5, 0.5, str(err), ha="center", va="center", transform=ax.transAxes)
        return
    peak_omega, peak_power = largest_peak(omega, power)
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
