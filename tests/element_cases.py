# SPDX-License-Identifier: MIT
"""Element test cases: straight and curved references, states near and far (large rotation)."""

from __future__ import annotations

import numpy as np

# parameter slots: u, beta, Pi0, d0, omega, ex, ey
P = np.array([6.3, 0.5, 1.0e4, 0.02, 17.5, 0.6, 0.8])


def straight_ref(l: float = 1 / 12, angle: float = -0.4, start=(0.2, -0.1)) -> np.ndarray:
    """Straight element of length l at an angle, unit tangent slopes: [q0(8), l]."""
    t = np.array([np.cos(angle), np.sin(angle)])
    a = np.asarray(start, float)
    return np.r_[a, t, a + l * t, t, l]


def arc_ref(R: float = 2 / (3 * np.pi), sweep: float = np.pi / 8, theta0: float = -0.3,
            sign: float = 1.0) -> np.ndarray:
    """Arc element: nodes on a circle of radius R, unit tangents, l = R * sweep."""
    def node(th):
        pos = R * np.array([np.sin(th), -sign * np.cos(th)])
        tan = np.array([np.cos(th), sign * np.sin(th)])
        return np.r_[pos, tan]
    return np.r_[node(theta0), node(theta0 + sweep), R * sweep]


def rotate(q: np.ndarray, phi: float, shift=(0.0, 0.0)) -> np.ndarray:
    """Rigid rotation by phi about the origin plus a translation of an element state."""
    c, s = np.cos(phi), np.sin(phi)
    Rm = np.array([[c, -s], [s, c]])
    out = q.copy()
    for a in range(2):
        out[4 * a:4 * a + 2] = Rm @ q[4 * a:4 * a + 2] + shift
        out[4 * a + 2:4 * a + 4] = Rm @ q[4 * a + 2:4 * a + 4]
    return out


def states(ref: np.ndarray, rng: np.random.Generator, far: bool) -> tuple[np.ndarray, ...]:
    """(q, qd, qdd): near the reference, or rotated by ~2 rad and stretched/bent."""
    q0, l = ref[:8], ref[8]
    scale = np.tile([l, l, 1.0, 1.0], 2)
    if far:
        q = rotate(q0, 2.1, (0.3, -0.2)) + 0.05 * scale * rng.standard_normal(8)
    else:
        q = q0 + 1e-3 * scale * rng.standard_normal(8)
    return q, rng.standard_normal(8), rng.standard_normal(8)


CASES = {
    "straight": straight_ref(),
    "curved": arc_ref(),
    "curved_cw": arc_ref(sign=-1.0),
}
