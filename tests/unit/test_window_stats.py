# SPDX-License-Identifier: MIT
"""window_stats.window_spread on records whose statistics are known, and the peak
interpolation's error that bounds the frequency's spread from below (spectra.PEAK_BIAS)."""

from __future__ import annotations

import numpy as np
import pytest
from ancfpipe.spectra import PEAK_BIAS, bin_width, dominant_frequency
from ancfpipe.window_stats import SUB_WINDOWS, window_spread

T, DT = 10.0, 2e-3  # the chaotic window of docs/accuracy.md, section 2: 10 time units


def test_peak_bias_bounds_the_interpolated_peak_of_a_pure_tone():
    """Over offsets of a tone within its bin (41 offsets, 3 phases), the interpolated peak
    is within PEAK_BIAS bins of the tone, and PEAK_BIAS is tight (the worst is above 0.9 of
    it: the bound is the interpolation's, not a margin)."""
    t = np.arange(0.0, T, DT)
    width = bin_width(t)
    assert width == pytest.approx(2 * np.pi / T, rel=1e-12)
    worst = max(abs(dominant_frequency(t, np.sin(w * t + phase)) - w) / width
                for w in (112 + np.linspace(0.0, 1.0, 41)) * width
                for phase in (0.0, 0.7, 1.9))
    assert 0.9 * PEAK_BIAS < worst <= PEAK_BIAS, worst


def test_a_steady_tone_has_the_floor_as_its_frequency_spread():
    """A tone of constant frequency: both halves peak at the same place to 1e-3 of the floor
    (by symmetry of their offsets), so the spread is the interpolation's floor, not zero."""
    t = np.arange(0.0, T, DT)
    w = 112.25 * bin_width(t)  # a quarter bin off: the halves' offsets are equal
    tip = np.c_[np.sin(w * t), 0.1 * np.cos(w * t)]
    rate = np.c_[w * np.cos(w * t), -0.1 * w * np.sin(w * t)]
    spread = window_spread(t, tip, rate)
    assert spread["dominant_omega"] == pytest.approx(PEAK_BIAS * 2 * np.pi / T, rel=1e-9)
    assert "at least 0.016 of a spectral bin" in spread["method"]
    # every sub-window holds whole cycles' extremes +-1 and +-0.1: no gap between them
    np.testing.assert_allclose(spread["tip_max"], 0.0, atol=1e-9)
    np.testing.assert_allclose(spread["tip_min"], 0.0, atol=1e-9)


def test_the_gap_between_the_two_largest_sub_window_maxima():
    """Sub-window k of a tone of amplitude 1 + 0.01 k: the largest maximum is 1.07, the next
    1.06, a gap of 0.01 (the minima likewise); the range's part is their root sum square."""
    t = np.arange(0.0, T, DT)
    w = 60.0
    k = np.minimum((t / (T / SUB_WINDOWS)).astype(int), SUB_WINDOWS - 1)
    amp = 1.0 + 0.01 * k
    tip = np.c_[amp * np.sin(w * t), np.zeros_like(t)]
    rate = np.c_[amp * w * np.cos(w * t), np.zeros_like(t)]
    spread = window_spread(t, tip, rate)
    assert spread["tip_max"][0] == pytest.approx(0.01, rel=1e-3)
    assert spread["tip_min"][0] == pytest.approx(0.01, rel=1e-3)
    assert spread["tip_x_range"] == pytest.approx(0.01 * np.sqrt(2), rel=1e-3)


def test_the_runs_made_join_by_root_mean_square_and_the_floor_holds():
    """With runs: each statistic's spread is the RMS of the within-record gap and the runs'
    standard deviation; a frequency spread below the floor is raised to it."""
    t = np.arange(0.0, T, DT)
    w = 112.25 * bin_width(t)
    tip = np.c_[np.sin(w * t), np.zeros_like(t)]
    rate = np.c_[w * np.cos(w * t), np.zeros_like(t)]
    runs = [{"tip_min": [-1.0 - d, 0.0], "tip_max": [1.0 + d, 0.0], "dominant_omega": w + 1e-6 * d}
            for d in (0.0, 0.02)]
    spread = window_spread(t, tip, rate, runs)
    sd = np.std([0.0, 0.02], ddof=1)
    assert spread["tip_max"][0] == pytest.approx(np.sqrt(0.5) * sd, rel=1e-6)
    assert spread["tip_x_range"] == pytest.approx(np.sqrt(0.5) * 2 * sd, rel=1e-6)
    assert spread["dominant_omega"] == pytest.approx(PEAK_BIAS * 2 * np.pi / T, rel=1e-9)
    assert "2 runs made" in spread["method"]
