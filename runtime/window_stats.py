# SPDX-License-Identifier: MIT
"""The spread of a chaotic window's statistics (issue 16, G07): what its tip-X range, tip
extremes and dominant frequency may differ by from a converged run's, where pointwise
errors have no meaning. docs/accuracy.md, section 2, scores it against an ensemble of RK4
realisations. Time is dimensionless (tau of eq. 4).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .record import tip_extremes
from .spectra import PEAK_BIAS, bin_width, dominant_frequency

#: Sub-windows of a record whose extremes give window_spread's part within the record.
SUB_WINDOWS = 8


def window_spread(t: np.ndarray, tip: np.ndarray, rate: np.ndarray,
                  runs: Sequence[dict] = ()) -> dict:
    """The spread of the window statistics of a chaotic record (t, tip [X, Y] and its
    rate): about one standard deviation of each statistic over realisations of the motion,
    what its value may differ by from a converged run's, given for a statistic in place of
    an error. Returns ``tip_min``, ``tip_max`` ([X, Y]), ``tip_x_range`` and
    ``dominant_omega`` (absolute, in their own units) and ``method``.

    Two estimates of that standard deviation, combined by their root mean square (each
    alone is a sample of one or two gaps, off by up to 4 times; together they stay within
    a factor 3: docs/accuracy.md, section 2):

    - between runs: the standard deviation of each statistic over ``runs`` (dicts with
      tip_min, tip_max and dominant_omega: the runs made for the error estimate, parted
      realisations of the motion), where there are two or more;
    - within the record: cut into SUB_WINDOWS equal sub-windows, the gap between the
      largest and the second largest sub-window maximum (the smallest minima likewise) for
      each extreme, the root sum square of the two X gaps for the range, and for
      dominant_omega half the difference of the spectral peaks of the record's halves.

    dominant_omega's spread is at least the peak interpolation's own error, PEAK_BIAS of the
    record's bin (2 pi / window): two windows' peaks cannot be told apart more finely (the
    two estimates above, each of one or two gaps, gave 0.26 of the ensemble's standard
    deviation for RK4 at the default step; docs/accuracy.md, section 2).
    """
    t, tip, rate = (np.asarray(a, dtype=float) for a in (t, tip, rate))
    edges = np.linspace(t[0], t[-1], SUB_WINDOWS + 1)
    maxima, minima = np.zeros((SUB_WINDOWS, 2)), np.zeros((SUB_WINDOWS, 2))
    for k, (a, b) in enumerate(zip(edges, edges[1:])):
        sel = (t >= a) & (t <= b)
        for c in range(2):
            minima[k, c], maxima[k, c] = tip_extremes(t[sel], tip[sel, c], rate[sel, c])
    top, bottom = -np.sort(-maxima, axis=0), np.sort(minima, axis=0)
    gap_max, gap_min = top[0] - top[1], bottom[1] - bottom[0]
    half = t.size // 2
    halves = [dominant_frequency(t[i * half:(i + 1) * half], tip[i * half:(i + 1) * half, 0])
              for i in range(2)]
    within = {"tip_min": gap_min, "tip_max": gap_max,
              "tip_x_range": float(np.hypot(gap_max[0], gap_min[0])),
              "dominant_omega": 0.5 * abs(halves[0] - halves[1])}
    floor = PEAK_BIAS * bin_width(t)
    usable = [r for r in runs if r]
    if len(usable) < 2:
        within["dominant_omega"] = _at_least(within["dominant_omega"], floor)
        return {**within, "method": (
            f"spread of a chaotic window's statistics: the gaps between the two largest of "
            f"{SUB_WINDOWS} sub-window extremes (half the difference of the halves' spectral "
            f"peaks for dominant_omega, at least {PEAK_BIAS:g} of a spectral bin: the peak "
            "interpolation's error)")}
    between = {}
    for k in ("tip_min", "tip_max", "dominant_omega"):
        values = np.array([np.asarray(r[k], dtype=float) for r in usable])
        between[k] = values.std(axis=0, ddof=1)
    ranges = [float(r["tip_max"][0]) - float(r["tip_min"][0]) for r in usable]
    between["tip_x_range"] = float(np.std(ranges, ddof=1))
    out = {}
    for k, w in within.items():  # a part that is not finite (no spectral peak) is left out
        b = between[k]
        both = np.sqrt(0.5 * (np.square(w) + np.square(b)))
        v = np.where(np.isfinite(b), np.where(np.isfinite(w), both, b), w)
        out[k] = float(v) if np.ndim(v) == 0 else v
    out["dominant_omega"] = _at_least(out["dominant_omega"], floor)
    out["method"] = (f"spread of a chaotic window's statistics: root mean square of their "
                     f"standard deviation over the {len(usable)} runs made and of the gaps "
                     f"between the two largest of {SUB_WINDOWS} sub-window extremes (half "
                     "the difference of the halves' spectral peaks for dominant_omega, at least "
                     f"{PEAK_BIAS:g} of a spectral bin: the peak interpolation's error)")
    return out


def _at_least(spread: float, floor: float) -> float:
    """The spread, raised to the floor (a spread that is not finite stays as it is)."""
    return float(max(spread, floor)) if np.isfinite(spread) else float(spread)
