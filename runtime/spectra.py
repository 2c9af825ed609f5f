# SPDX-License-Identifier: MIT
"""Signal processing of recorded time series: spectra, their peaks, extrema and sections.

One place for the Hann-windowed spectra and the peak interpolation that the plots, the
classification (spectral lines) and the integrators' error estimates (dominant frequency)
all use. Time is dimensionless (tau of eq. 4), frequencies are angular (rad per unit tau).
"""

from __future__ import annotations

import numpy as np

#: Below this oscillation amplitude (dimensionless length) a signal is static.
STATIC_AMPLITUDE = 1e-6
#: Largest error of the interpolated peak of a pure tone, in bins (2 pi / (N dt)): the
#: parabola through the log Hann spectrum, over every offset of the tone within a bin
#: (measured 0.0160 at 0.5 bin; tests/unit/test_window_stats.py).
PEAK_BIAS = 0.016


def uniform_step(t: np.ndarray) -> float:
    """Time step of a uniform, increasing time grid; ValueError otherwise."""
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 4:
        raise ValueError("need at least 4 time samples")
    steps = np.diff(t)
    dt = float(np.mean(steps))
    if not np.isfinite(dt) or dt <= 0 or np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise ValueError("t must be uniformly spaced and increasing")
    return dt


def _hann_fft(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(omega, rfft of the Hann-windowed x minus its mean, the window)."""
    x = np.asarray(x, dtype=float).ravel()
    win = np.hanning(x.size)
    return 2.0 * np.pi * np.fft.rfftfreq(x.size, dt), np.fft.rfft((x - x.mean()) * win), win


def hann_power(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(omega, Hann-windowed |FFT|^2 of x minus its mean) of samples x at step dt."""
    omega, spectrum, _ = _hann_fft(x, dt)
    return omega, np.abs(spectrum) ** 2


def _refined(omega: np.ndarray, level: np.ndarray, k: int) -> float:
    """omega of bin k moved by the parabola through log(level) at bins k - 1, k, k + 1
    (a peak of the spectrum; at the last bin, or where the three are collinear: unmoved)."""
    if k + 1 >= level.size:
        return float(omega[k])
    a, b, c = np.log(np.maximum(level[k - 1:k + 2], np.finfo(float).tiny))
    denom = a - 2.0 * b + c
    shift = 0.5 * (a - c) / denom if denom < 0 else 0.0
    return float(omega[k] + shift * (omega[1] - omega[0]))


def bin_width(t: np.ndarray) -> float:
    """The spectral bin of a uniform record t: 2 pi / (N dt), rad per unit tau."""
    return 2.0 * np.pi / (np.asarray(t).size * uniform_step(t))


def power_spectrum(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed |FFT|^2 of x minus its mean versus angular frequency omega = 2 pi f."""
    dt = uniform_step(t)
    x = np.asarray(x, dtype=float).ravel()
    if x.size != np.asarray(t).size:
        raise ValueError("t and x must have the same length")
    if not np.all(np.isfinite(x)):
        raise ValueError("x has non-finite samples")
    omega, spectrum, _ = _hann_fft(x, dt)
    return omega, np.abs(spectrum) ** 2


def largest_peak(omega: np.ndarray, power: np.ndarray) -> tuple[float, float]:
    """Largest non-DC peak: (interpolated omega, peak power); (nan, 0) for a flat signal."""
    if power.size < 2 or not np.any(power[1:] > 0):
        return float("nan"), 0.0
    k = int(np.argmax(power[1:])) + 1
    return _refined(omega, power, k), float(power[k])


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
    return largest_peak(*power_spectrum(t, x))[0]


def spectral_lines(x: np.ndarray, dt: float, count: int = 6,
                   floor: float = 1e-3) -> list[tuple[float, float]]:
    """Up to ``count`` dominant lines (frequency in rad / unit time, amplitude) of x, the
    local maxima of its Hann-windowed amplitude spectrum above ``floor`` of the largest;
    none for fewer than 4 samples (no window to speak of)."""
    if np.asarray(x).size < 4:
        return []
    omega, spectrum, win = _hann_fft(x, dt)
    X = np.abs(spectrum) * 2 / win.sum()
    if np.asarray(x).size % 2 == 0 and X.size > 2:
        # the Nyquist bin: mirrored (a sequence alternating between two values, e.g. period-2
        # strobe samples)
        X = np.r_[X, X[-2]]
        omega = np.r_[omega, 2 * omega[-1] - omega[-2]]
    peaks = np.flatnonzero((X[1:-1] > X[:-2]) & (X[1:-1] >= X[2:])) + 1
    peaks = peaks[X[peaks] >= floor * X.max()] if peaks.size else peaks
    peaks = peaks[np.argsort(-X[peaks])][:count]
    return [(_refined(omega, X, int(k)), float(X[k])) for k in peaks]


def extrema(x: np.ndarray, limit: int) -> np.ndarray:
    """The last ``limit`` local maxima and minima of x, in time order.

    A signal whose amplitude (max - min) / 2 is below STATIC_AMPLITUDE, or that has no
    extremum, gives its final value only.
    """
    x = np.asarray(x, dtype=float)
    if x.size < 3 or 0.5 * (x.max() - x.min()) < STATIC_AMPLITUDE:
        return x[-1:].copy()
    d = np.diff(x)
    peaks = np.flatnonzero(((d[:-1] > 0) & (d[1:] <= 0)) | ((d[:-1] < 0) & (d[1:] >= 0))) + 1
    if peaks.size == 0:
        return x[-1:].copy()
    return x[peaks[-limit:]]


def maxima(x: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of x (a sample above its left and not below its right
    neighbour): the Poincare section of an unforced oscillation."""
    x = np.asarray(x, dtype=float)
    return np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1


def on_period(t: np.ndarray, dt: float, per_period: int) -> np.ndarray:
    """Mask of the times t that are whole multiples of the forcing period (per_period steps
    of dt each): the Poincare section of a forced response."""
    return np.round(np.asarray(t) / dt).astype(np.int64) % per_period == 0
