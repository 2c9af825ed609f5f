# SPDX-License-Identifier: MIT
"""Supports and the map between free and fixed nodal coordinates."""

from __future__ import annotations

import difflib
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .errors import InputError
from .geometry import Pipe, _readonly

#: Local coordinates (0: x, 1: y, 2: tx, 3: ty) fixed by each support kind. "clamped" (the
#: paper's) holds the whole slope vector, so the stretch |r'| stays 1 at the clamp;
#: "clamped-free-stretch" holds the slope's direction only (None: the coordinate across the
#: reference tangent, chosen per node by ``fixed_at``), docs/model.md, "What a clamp holds".
SUPPORT_KINDS = MappingProxyType({
    "clamped": (0, 1, 2, 3),
    "clamped-free-stretch": None,
    "pinned": (0, 1),
    "sliding-x": (1,),
    "sliding-y": (0,),
    "free": (),
})


def check_kind(kind: object, field: str = "kind") -> str:
    """Return ``kind`` if it is a valid support kind, else raise InputError naming ``field``."""
    if isinstance(kind, str) and kind in SUPPORT_KINDS:
        return kind
    valid = ", ".join(SUPPORT_KINDS)
    close = difflib.get_close_matches(str(kind), SUPPORT_KINDS, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise InputError(field, f"unknown support kind {kind!r}{hint}", f"expected one of: {valid}")


@dataclass(frozen=True)
class Support:
    """A support at one node.

    Attributes:
        node: Node index (0 is the start of the pipe).
        kind: One of ``clamped``, ``clamped-free-stretch``, ``pinned``, ``sliding-x``,
            ``sliding-y``, ``free``.
    """

    node: int
    kind: str

    def __post_init__(self) -> None:
        node = self.node
        if not isinstance(node, numbers.Integral) or isinstance(node, bool) or node < 0:
            raise InputError("node", f"must be a node index >= 0, got {node!r}",
                             "give an integer node number (0 is the start)")
        object.__setattr__(self, "node", int(node))
        check_kind(self.kind)

    def fixed_at(self, pipe: Pipe, field: str = "supports") -> tuple[int, ...]:
        """Local coordinates of the node that the support fixes (0: x, 1: y, 2: tx, 3: ty).

        A free-stretch clamp fixes the position and the slope component across the reference
        tangent (ty for a tangent along +-X, tx along +-Y), so the slope keeps its direction and
        its length (the stretch) is free; other tangent directions would need a rotated
        coordinate and are refused.
        """
        local = SUPPORT_KINDS[self.kind]
        if local is not None:
            return local
        tx, ty = pipe.reference_coordinates()[4 * self.node + 2:4 * self.node + 4]
        if abs(ty) <= 1e-12 * abs(tx):
            return (0, 1, 3)
        if abs(tx) <= 1e-12 * abs(ty):
            return (0, 1, 2)
        angle = np.degrees(np.arctan2(ty, tx))
        raise InputError(field, f"a {self.kind} support needs the pipe's tangent along X or Y "
                         f"at node {self.node}; it points at {angle:.6g} degrees",
                         "turn geometry.heading (or the segments) so the tangent there is a "
                         "multiple of 90 degrees, or use \"clamped\"")


@dataclass(frozen=True, eq=False)
class DofMap:
    """Partition of the global coordinates into free and fixed ones.

    Attributes:
        n: Number of global coordinates.
        free: Sorted indices of the free coordinates.
        fixed: Sorted indices of the fixed coordinates.
        fixed_values: Prescribed values of the fixed coordinates (their reference values).
    """

    n: int
    free: np.ndarray
    fixed: np.ndarray
    fixed_values: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "free", _readonly(np.asarray(self.free, dtype=np.intp)))
        object.__setattr__(self, "fixed", _readonly(np.asarray(self.fixed, dtype=np.intp)))
        object.__setattr__(self, "fixed_values", _readonly(np.asarray(self.fixed_values, float)))
        if (self.free.size + self.fixed.size != self.n
                or self.fixed_values.shape != self.fixed.shape):
            raise ValueError("DofMap: free and fixed must partition 0..n-1, one value per fixed")

    @property
    def n_free(self) -> int:
        """Number of free coordinates."""
        return int(self.free.size)

    @property
    def n_fixed(self) -> int:
        """Number of fixed coordinates."""
        return int(self.fixed.size)

    def expand(self, q_free: np.ndarray, fill: float | None = None) -> np.ndarray:
        """Return full coordinates from free ones (last axis).

        Args:
            q_free: Array whose last axis has length ``n_free``.
            fill: Value put at the fixed coordinates; None puts ``fixed_values`` (positions),
                use 0.0 for velocities, accelerations and increments.

        Returns:
            Array whose last axis has length ``n``.
        """
        q_free = np.asarray(q_free, dtype=float)
        if q_free.shape[-1:] != (self.n_free,):
            raise ValueError(f"q_free has shape {q_free.shape}, expected last axis {self.n_free}")
        full = np.empty(q_free.shape[:-1] + (self.n,))
        full[..., self.free] = q_free
        full[..., self.fixed] = self.fixed_values if fill is None else fill
        return full

    def restrict(self, q_full: np.ndarray) -> np.ndarray:
        """Return the free coordinates (last axis) of full coordinates."""
        q_full = np.asarray(q_full, dtype=float)
        if q_full.shape[-1:] != (self.n,):
            raise ValueError(f"q_full has shape {q_full.shape}, expected last axis {self.n}")
        return q_full[..., self.free]


def rigid_body_modes(pipe: Pipe) -> np.ndarray:
    """Return the (n_coords, 3) planar rigid motions: translation X, translation Y, rotation.

    The rotation is about the origin: positions get (-y, x) and tangents (-ty, tx).
    """
    nodes = pipe.nodes
    modes = np.zeros((pipe.n_nodes, 4, 3))
    modes[:, 0, 0] = 1.0
    modes[:, 1, 1] = 1.0
    modes[:, 0, 2], modes[:, 1, 2] = -nodes[:, 1], nodes[:, 0]
    modes[:, 2, 2], modes[:, 3, 2] = -nodes[:, 3], nodes[:, 2]
    return modes.reshape(pipe.n_coords, 3)


def _fmt(value: float) -> str:
    return f"{(0.0 if abs(value) < 1e-12 else value) + 0.0:.6g}"


def _free_motions(restricted: np.ndarray) -> str:
    """Describe the rigid motions that the fixed rows leave free."""
    if restricted.shape[0] == 0:
        return "all rigid motions (translation along X and Y and rotation)"
    _, sv, vt = np.linalg.svd(restricted)
    tol = max(restricted.shape) * np.finfo(float).eps * sv[0]
    null = vt[int(np.sum(sv > tol)):]
    if null.shape[0] == 1:
        a, b, c = null[0] / np.max(np.abs(null[0]))
        if abs(c) < 1e-12:
            if abs(b) < 1e-12:
                return "translation along X"
            if abs(a) < 1e-12:
                return "translation along Y"
            return f"translation along ({a:.3g}, {b:.3g})"
        return f"rotation about ({_fmt(-b / c)}, {_fmt(a / c)})"
    names = [name for k, name in enumerate(("translation along X", "translation along Y"))
             if np.all(np.abs(restricted[:, k]) <= tol)]
    if len(names) < null.shape[0]:
        names.append("a rotation")
    return " and ".join(names)


def _suggestion(free: str) -> str:
    if free.startswith("all"):
        return "clamp one end, or pin two nodes"
    tips = []
    if "X" in free:
        tips.append("fix x somewhere (clamped, pinned or sliding-y)")
    if "Y" in free:
        tips.append("fix y somewhere (clamped, pinned or sliding-x)")
    if "rotation" in free:
        tips.append("clamp a support or pin a second node")
    return "; ".join(tips) if tips else "add a support"


def _check_held(pipe: Pipe, fixed: np.ndarray) -> None:
    restricted = rigid_body_modes(pipe)[fixed]
    if restricted.shape[0] >= 3 and np.linalg.matrix_rank(restricted) == 3:
        return
    free = _free_motions(restricted)
    verb = "are" if free.startswith("all") or " and " in free else "is"
    raise InputError("supports", f"the pipe is not held: {free} {verb} left free",
                     _suggestion(free))


def build_dofmap(pipe: Pipe, supports: Sequence[Support],
                 fields: Sequence[str] | None = None) -> DofMap:
    """Fix the coordinates held by the supports at their reference values.

    Args:
        pipe: The meshed pipe.
        supports: Supports; at most one kind per node (exact repeats are ignored).
        fields: The input field naming each support in errors (default ``supports[i].kind``).

    Returns:
        The DofMap.

    Raises:
        InputError: Unknown kind, node out of range, two different supports on one node, or
            supports that leave a planar rigid-body motion free.
    """
    kinds: dict[int, tuple[int, str]] = {}
    for i, sup in enumerate(supports):
        if not isinstance(sup, Support):
            raise InputError(f"supports[{i}]", f"must be a Support, got {sup!r}",
                             "build it with Support(node, kind)")
        check_kind(sup.kind, f"supports[{i}].kind")
        if not 0 <= sup.node < pipe.n_nodes:
            raise InputError(f"supports[{i}].node", f"node {sup.node} does not exist",
                             f"expected a node index in 0..{pipe.n_nodes - 1}")
        if sup.node in kinds and kinds[sup.node][1] != sup.kind:
            j, other = kinds[sup.node]
            raise InputError(f"supports[{i}]",
                             f"node {sup.node} already has a {other!r} support (supports[{j}])",
                             "give one support per node (use clamped to fix everything)")
        kinds.setdefault(sup.node, (i, sup.kind))
    names = list(fields) if fields is not None else [f"supports[{i}].kind"
                                                     for i in range(len(supports))]
    fixed = np.array(sorted(4 * node + k for node, (i, kind) in kinds.items()
                            for k in Support(node, kind).fixed_at(pipe, names[i])),
                     dtype=np.intp)
    _check_held(pipe, fixed)
    held = np.zeros(pipe.n_coords, dtype=bool)
    held[fixed] = True
    free = np.flatnonzero(~held)  # (np.setdiff1d would import numpy.ma: 20 ms of a run)
    return DofMap(pipe.n_coords, free, fixed, pipe.reference_coordinates()[fixed])
