# SPDX-License-Identifier: MIT
"""This machine's memory: the share a run may plan to use, sizes for people, MemoryError.

The cost model (``budget``) and the solvers that allocate large records (``dynamics``) both
read it; it depends on nothing else of ancfpipe but ``errors``.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable

from .errors import ComputationError

#: Share of this machine's physical RAM a run may plan to use; more is always refused.
SAFE_RAM_SHARE = 0.5


def size(nbytes: float) -> str:
    """Bytes for people, in powers of 1024: '12 MiB', '36 TiB'."""
    value = float(nbytes)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if value < 1024:
            return f"{value:.0f} {unit}" if value >= 100 else f"{value:.3g} {unit}"
        value /= 1024
    return f"{value:.3g} PiB"


def physical_memory() -> int:
    """This machine's physical RAM in bytes (os.sysconf; 16 GiB if unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 16 * 1024**3


def memory_limit() -> float:
    """Bytes a run may plan to use: SAFE_RAM_SHARE of the physical RAM."""
    return SAFE_RAM_SHARE * physical_memory()


def out_of_memory(what: str, err: MemoryError) -> ComputationError:
    """The ComputationError for a MemoryError raised while doing ``what``."""
    detail = " ".join(str(err).split()) or "MemoryError"
    return ComputationError(
        f"{what} ran out of memory ({detail}); this machine has {size(physical_memory())} of "
        "RAM: use fewer elements, a shorter run or fewer recorded samples (the estimate of "
        "ancfpipe.budget.estimate says which key costs most)")


def memory_guard(what: str) -> Callable[[Callable], Callable]:
    """Decorator: a MemoryError inside the function becomes ``out_of_memory(what)``."""

    def wrap(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def guarded(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except MemoryError as err:
                raise out_of_memory(what, err) from None

        return guarded

    return wrap
