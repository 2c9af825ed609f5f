# SPDX-License-Identifier: MIT
"""What a time integration records: the tip's slots in the state, the record's memory, the
extremes of a recorded coordinate between its samples.

The stepping loops (stepping.run) record the tip every few steps and whole states
now and then; the buffers are sized, and refused when too large, before any allocation.
"""

from __future__ import annotations

import numpy as np

from .errors import ComputationError
from .memory import memory_limit, size
from .model import Model

BLOW_UP = 1e6  # |coordinate| or |rate| beyond this stops the run (pipe length is 1)


def tip_slots(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """Positions in y of the tip's x and y coordinates (-1 where fixed)."""
    pos = -np.ones(model.pipe.n_coords, dtype=int)
    pos[model.free] = np.arange(model.n_free)
    i = 4 * model.pipe.tip_node
    return pos[i:i + 2], model.q0[i:i + 2]


def sample_bytes(model: Model, rows: int, snaps: int, watched: int) -> int:
    """Bytes of ``rows`` records (a time and ``watched`` components) and ``snaps`` whole
    states in a loop's buffers, plus their copies made in Python (tip and tip rate,
    snapshots in full coordinates)."""
    return 8 * (rows * (1 + watched + 4) + snaps * (2 * model.n_free + model.pipe.n_coords))


def record_bytes(model: Model, nsteps: int, start: int, every: int, snap_every: int,
                 watched: int) -> int:
    """Bytes of the record buffers of a fixed-step run (_core's _Record: times and watched
    coordinates every ``every`` steps, whole states every ``snap_every``) and their copies."""
    n_rec = max(0, nsteps - start)
    rows = n_rec // every + 1 if every > 0 else 0
    snaps = n_rec // snap_every + 1 if snap_every > 0 else 0
    return sample_bytes(model, rows, snaps, watched)


def check_record(model: Model, rows: int, snaps: int, watched: int, what: str) -> None:
    """Refuse, before allocating, record buffers beyond memory.memory_limit(): ``rows``
    records of ``watched`` components and ``snaps`` whole states of the run ``what`` (its
    steps, for the message)."""
    need = sample_bytes(model, rows, snaps, watched)
    if need > memory_limit():
        raise ComputationError(
            f"recording {rows:.3g} samples ({what}) needs {size(need)} of memory, more than "
            f"{size(memory_limit())} (the safe share of this machine's RAM); record less: a "
            "shorter t_end, a later record_from or a larger output_every")


def tip_extremes(t: np.ndarray, x: np.ndarray, xdot: np.ndarray) -> tuple[float, float]:
    """(min, max) of x(t) between samples: each interval where the rate changes sign is
    interpolated by the cubic Hermite polynomial of (x, xdot) at its ends, so the sampling
    error is O(h^4) (raw sample extremes: (omega h)^2 / 8 of the amplitude)."""
    t, x, v = (np.asarray(a, dtype=float) for a in (t, x, xdot))
    lo, hi = float(x.min()), float(x.max())
    h = np.diff(t)
    i = np.flatnonzero(v[:-1] * v[1:] <= 0.0)
    if i.size == 0:
        return lo, hi
    x0, x1, d0, d1 = x[i], x[i + 1], h[i] * v[i], h[i] * v[i + 1]
    a = 6 * x0 + 3 * d0 - 6 * x1 + 3 * d1  # p'(s) = a s^2 + b s + c on s in [0, 1]
    b = -6 * x0 - 4 * d0 + 6 * x1 - 2 * d1
    c = d0
    disc = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        lin = np.where(b != 0, -c / b, 0.0)
        roots = [np.where(np.abs(a) > 1e-14 * (np.abs(b) + np.abs(c)),
                          (-b + sg * disc) / (2 * a), lin) for sg in (1.0, -1.0)]
    for s in roots:
        s = np.clip(np.nan_to_num(s, nan=0.0), 0.0, 1.0)
        p = ((2 * s**3 - 3 * s**2 + 1) * x0 + (s**3 - 2 * s**2 + s) * d0
             + (-2 * s**3 + 3 * s**2) * x1 + (s**3 - s**2) * d1)
        lo, hi = min(lo, float(p.min())), max(hi, float(p.max()))
    return lo, hi
