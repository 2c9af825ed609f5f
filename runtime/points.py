# SPDX-License-Identifier: MIT
"""Point terms at nodes: springs to ground and lumped masses, as rows for the Assembly.

The physics is derived in derive/points.py and generated (generated/ap_points.c); here a
``PointTerm`` holds the dimensionless constants of one node and ``rows`` turns the terms into
"elements" of the Assembly: the point variant, the ref row (the node's reference coordinates
and the constants, bound by the generated slot names ``_core.point_ref_names()``) and the dofs
(the node's four coordinates, twice: the point kernels' outputs 4..7 are zero).

Scales (eq. 4): stiffness k in EI/L^3, rotational stiffness k_theta in EI/L, mass in (M + m) L
(pipe and fluid mass of the whole pipe), rotary inertia in (M + m) L^3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import checks
from ._core import find_point_variant, point_ref_names
from .errors import InputError
from .geometry import Pipe

#: Relative tolerance on an arc-length position s that must fall on a node (scene key s).
NODE_TOL = 1e-9


@dataclass(frozen=True)
class PointTerm:
    """Springs to ground and a lumped rigid body at one node (dimensionless, eq. 4).

    Attributes:
        node: Node index (0 .. tip).
        k: (kx, ky) translational stiffness to ground, >= 0, in EI/L^3.
        k_theta: Rotational stiffness on the slope's angle, >= 0, in EI/L.
        mass: Lumped mass, >= 0, in (M + m) L (no fluid in it).
        rotary_inertia: Its rotary inertia, >= 0, in (M + m) L^3.
    """

    node: int
    k: tuple[float, float] = (0.0, 0.0)
    k_theta: float = 0.0
    mass: float = 0.0
    rotary_inertia: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "node", checks.integer("node", self.node, ge=0))
        if len(self.k) != 2:
            raise InputError("k", f"needs two values [kx, ky], got {len(self.k)}",
                             "write k = [kx, ky]")
        fix = "a spring to ground needs a stiffness >= 0 (0: none)"
        k = tuple(checks.number(f"k[{i}]", c, ge=0.0, fix=fix) for i, c in enumerate(self.k))
        object.__setattr__(self, "k", k)
        for name in ("k_theta", "mass", "rotary_inertia"):
            object.__setattr__(self, name, checks.number(
                name, getattr(self, name), ge=0.0, fix=f"give {name} >= 0 (0: none)"))

    def constants(self) -> dict[str, float]:
        """The constants by their generated slot names."""
        return {"kx": self.k[0], "ky": self.k[1], "k_theta": self.k_theta, "mass": self.mass,
                "rotary_inertia": self.rotary_inertia}


def node_at(pipe: Pipe, s: float) -> int:
    """The node at arc length s (0 <= s <= total length), or InputError naming ``s``."""
    s = checks.number("s", s, ge=0.0, le=pipe.total_length)
    nodes_s = np.r_[0.0, np.cumsum(pipe.element_length)]
    i = int(np.argmin(np.abs(nodes_s - s)))
    if abs(nodes_s[i] - s) > NODE_TOL * pipe.total_length:
        below = nodes_s[nodes_s <= s].max()
        above = nodes_s[nodes_s >= s].min()
        raise InputError("s", f"{s:g} is not at a node (the nearest are s = {below:.6g} and "
                         f"{above:.6g})", "give the arc length of a node, or node = N")
    return i


def check_nodes(pipe: Pipe, terms: tuple[PointTerm, ...]) -> None:
    """Every term's node exists."""
    for t in terms:
        if t.node > pipe.tip_node:
            raise InputError("node", f"node {t.node} does not exist",
                             f"expected a node index in 0..{pipe.tip_node}")


def rows(pipe: Pipe, terms: tuple[PointTerm, ...],
         base: bool) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(variants, refs (n, 9), dofs (n, 8)) of the point terms, for the Assembly."""
    check_nodes(pipe, terms)
    names = point_ref_names()
    variant = find_point_variant(base)
    refs = np.zeros((len(terms), len(names)))
    dofs = np.zeros((len(terms), 8), dtype=np.intp)
    for i, t in enumerate(terms):
        values = dict(zip(names[:4], pipe.nodes[t.node])) | t.constants()
        refs[i] = [values[name] for name in names]
        dofs[i] = np.tile(4 * t.node + np.arange(4, dtype=np.intp), 2)
    return [variant] * len(terms), refs, dofs
