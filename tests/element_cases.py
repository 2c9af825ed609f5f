# SPDX-License-Identifier: MIT
"""Element test cases: straight and curved references, states near and far (large rotation)."""

from __future__ import annotations

import numpy as np
from ancfpipe import _core
from ancfpipe.model import TERM_PARAMETERS

#: The generated parameter table (``_core.parameters()``): slot of each name, and defaults.
SLOT = {name: i for i, (name, _, _) in enumerate(_core.parameters())}
DEFAULT = {name: default for name, default, _ in _core.parameters()}


def parameters(base: np.ndarray | None = None, **values: float) -> np.ndarray:
    """A kernels' parameter vector by generated name: ``base`` (default: the generated
    defaults) with ``values`` put in the slots the table names. No slot positions: a term
    added in derive/ (docs/extending.md) adds a slot with its default."""
    unknown = sorted(set(values) - set(SLOT))
    assert not unknown, f"not in the generated parameter table: {unknown}"
    p = np.array([DEFAULT[name] for name in SLOT], dtype=float) if base is None else base.copy()
    for name, value in values.items():
        p[SLOT[name]] = value
    return p


#: The element cases' parameters: the paper's model, any further parameter (a term added in
#: derive/, docs/extending.md) at its generated default, i.e. that term off.
P = parameters(u=6.3, beta=0.5, Pi0=1.0e4, d0=0.02, omega=17.5, ex=0.6, ey=0.8)
#: The same with every further term on (0.7 each), for the checks of the derivation and the
#: lowering (Jacobians, roles, variants, lambdify): they then test the new term too. Equal to
#: P in the paper's model.
P_ALL_TERMS = parameters(P, **{name: 0.7 for name in TERM_PARAMETERS})
#: The kernels whose output is the residual's derivative by q, qd and qdd: jac_q, and by
#: eq. (5) d f_nc/dqd (only f_nc depends on qd) and the mass matrix (only M qdd on qdd).
RESIDUAL_JACOBIANS = {"q": _core.kernel_name("residual", "q"),
                      "qd": _core.kernel_name("nonconservative", "qd"),
                      "qdd": _core.kernel_name("mass", "qdd")}


def masked(variant: str, p: np.ndarray | None = None) -> np.ndarray:
    """P (or p) with what a specialised variant leaves out set to zero (u without flow, d0
    without excitation)."""
    p = P if p is None else p
    if "noflow" in variant:
        p = parameters(p, u=0.0)
    if variant.endswith("none"):
        p = parameters(p, d0=0.0)
    return p.copy()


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
