# SPDX-License-Identifier: MIT
"""Where the mesh order drops to one: a jump of the reference curvature (docs/model.md,
"What a clamp holds").

The curvature of (A.8) is per current arc length, so the axial force conjugate to the stretch
f carries the bending moment times kappa; where kappa0 jumps the exact stretch jumps, and the
C1 elements, which share r' at the node, keep it continuous: first-order convergence.
"""

from __future__ import annotations

import math

import numpy as np
from ancfpipe import eigen
from ancfpipe.geometry import Arc, build_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support


def _orders(second_radius: float, second_angle: float) -> list[float]:
    """log2 of consecutive ratios of successive differences of the four lowest |w| (relative,
    max) at u = 0, Pi0 = 100, two arcs of 4..32 elements each, the clamp's stretch free."""
    w = []
    for k in (4, 8, 16, 32):
        pipe = build_pipe((0.0, 0.0), -90.0, [Arc(1 / math.pi, 90.0, k),
                                              Arc(second_radius, second_angle, k)])
        m = Model(pipe, (Support(0, "clamped-free-stretch"),), Parameters(beta=0.5, Pi0=1e2),
                  flow=True)
        w.append(np.sort(np.abs(eigen.spectrum(m, m.q0[m.free]).w))[:4])
    d = [float(np.max(np.abs(a - b) / b)) for a, b in zip(w, w[1:])]
    return [math.log2(a / b) for a, b in zip(d, d[1:])]


def test_smooth_curvature_keeps_fourth_order_and_a_jump_drops_it_to_first():
    """Measured: one radius 4.0, 4.0 (a smooth reference: fourth order); R then 2R 2.0, 1.3
    and R then -R (an S bend) 1.4, 1.1 on the finest meshes (the first-order tail)."""
    smooth = _orders(1 / math.pi, 90.0)
    jump = _orders(2 / math.pi, 45.0)
    s_bend = _orders(1 / math.pi, -90.0)
    assert all(o > 3.7 for o in smooth), smooth
    assert jump[-1] < 1.6 and s_bend[-1] < 1.3, (jump, s_bend)
