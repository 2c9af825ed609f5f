# SPDX-License-Identifier: MIT
"""The [[points]] entries of a scene: springs to ground and lumped masses at nodes, read and
validated into runtime/points.py's PointTerm (docs/scenes.md, "[[points]]")."""

from __future__ import annotations

from .errors import InputError
from .geometry import Pipe
from .points import PointTerm, node_at
from .table_reader import _Table
from .units import Physical, point_to_dimensionless

_POINT_KEYS = ("node", "at", "s", "k", "k_theta", "mass", "rotary_inertia")


def _point_node(p: _Table, pipe: Pipe) -> int:
    """The node of a [[points]] entry: exactly one of node, at ("start", "tip") and s."""
    given = [key for key in ("node", "at", "s") if p.has(key)]
    if len(given) != 1:
        problem = "none is given" if not given else f"{' and '.join(given)} are given"
        raise p.error(given[1] if len(given) > 1 else "node", f"give exactly one of node, at "
                      f"and s; {problem}", f'write node = N (0..{pipe.tip_node}), at = "tip" '
                      "or s = <arc length of a node>")
    if given[0] == "node":
        node = p.integer("node", ge=0)
        if node > pipe.tip_node:
            raise p.error("node", f"node {node} does not exist",
                          f"expected a node index in 0..{pipe.tip_node}")
        return node
    if given[0] == "at":
        return 0 if p.string("at", choices=("start", "tip")) == "start" else pipe.tip_node
    s = p.number("s")
    try:
        return node_at(pipe, s)
    except InputError as err:
        raise p.wrap(err) from None


def points(top: _Table, pipe: Pipe, phys: Physical | None) -> tuple[PointTerm, ...]:
    """[[points]]: springs to ground and lumped masses at nodes, dimensionless (converted from
    SI in a physical scene: N/m, N m/rad, kg, kg m^2; s in m)."""
    out: list[PointTerm] = []
    owner: dict[int, str] = {}
    for path, item in top.items("points", []):
        p = _Table(item, path, top.source, _POINT_KEYS)
        node = _point_node(p, pipe)
        if node in owner:
            raise p.error("node", f"node {node} already has the point term {owner[node]}",
                          "give one [[points]] entry per node (its springs and mass together)")
        k = p.pair("k", (0.0, 0.0))
        for i, c in enumerate(k):
            if c < 0:
                raise p.error(f"k[{i}]", f"must be >= 0, got {c!r}",
                              "a spring to ground needs a stiffness >= 0 (0: none)")
        values = {key: p.number(key, 0.0, ge=0.0, fix=f"give {key} >= 0 (0: none)")
                  for key in ("k_theta", "mass", "rotary_inertia")}
        if not any(k) and not any(values.values()):
            raise p.error("k", "the point term has no spring and no mass (every value is 0)",
                          "give k, k_theta, mass or rotary_inertia, or remove the entry")
        if phys is not None:
            k, kt, m, j = point_to_dimensionless(phys, pipe.total_length, k, *values.values())
            values = {"k_theta": kt, "mass": m, "rotary_inertia": j}
        try:
            out.append(PointTerm(node, k, **values))
        except InputError as err:
            raise p.wrap(err) from None
        owner[node] = path
    return tuple(out)
