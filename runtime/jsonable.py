# SPDX-License-Identifier: MIT
"""The one conversion of results to JSON data, for summary.json, --json and sweep keys.

``plain`` turns NumPy arrays and scalars, tuples, paths and complex numbers (as [re, im])
into JSON data, with NaN and infinities as None (JSON has neither): what every summary
holds. ``hook`` is the ``default=`` of ``json.dumps`` where NaN must survive (the hash of a
sweep's settings).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np


def json_float(value: float | None) -> float | None:
    """A float for JSON: NaN and infinities become None."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def plain(obj: Any) -> Any:
    """``obj`` as JSON data: dicts (keys as str), lists, str, int, bool, finite floats and
    None; arrays become nested lists, complex values [re, im], NaN and infinities None."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            obj = np.stack([obj.real, obj.imag], axis=-1)
        return plain(obj.tolist())
    if isinstance(obj, np.generic):
        return plain(obj.item())
    if isinstance(obj, complex):
        return [json_float(obj.real), json_float(obj.imag)]
    if isinstance(obj, float):
        return json_float(obj)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def hook(obj: Any) -> Any:
    """``json.dumps(..., default=hook)``: arrays and NumPy scalars as lists and numbers (NaN
    kept), sets sorted, paths as str; TypeError for anything else."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"cannot hash settings value of type {type(obj).__name__}")
