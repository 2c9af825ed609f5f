# SPDX-License-Identifier: MIT
"""The one validator of numbers, for the scene parser and the library alike.

The scene parser (table_reader) checks every value through ``number`` and ``integer``, and
the library's public functions check their arguments through the same functions (and
``option``, a value against its entry in defaults.OPTIONS), so a bad value gives the same
InputError, naming the field and the fix, from a scene or from Python.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from . import defaults as D
from .errors import InputError


def describe(value: object) -> str:
    """A value as a user wrote it: "an integer (4)", "a string ('x')", ..."""
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, int):
        return f"an integer ({value})"
    if isinstance(value, float):
        return f"a float ({value!r})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, list):
        n = len(value)
        return "an empty array" if n == 0 else f"an array of {n} value{'s' * (n != 1)}"
    if isinstance(value, Mapping):
        return "a table"
    return f"a date/time ({value})"


def is_number(value: object) -> bool:
    """An int or float (NumPy's included), not a bool."""
    return (isinstance(value, (int, float)) or _is_numpy_real(value)) and not isinstance(
        value, bool)


def _is_numpy_real(value: object) -> bool:
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    return kind in ("i", "u", "f") and getattr(value, "ndim", 1) == 0


def interval(gt=None, ge=None, lt=None, le=None) -> str:
    """The range as written in messages: "(0, 1)", "[0.5, inf)"."""
    low = f"({gt:g}" if gt is not None else f"[{ge:g}" if ge is not None else "(-inf"
    high = f"{lt:g})" if lt is not None else f"{le:g}]" if le is not None else "inf)"
    return f"{low}, {high}"


def number(field: str, value: object, *, gt=None, ge=None, lt=None, le=None, fix: str = "",
           source: str | None = None) -> float:
    """``value`` as a finite float within the bounds given, else InputError naming ``field``."""
    if not is_number(value):
        raise InputError(field, f"expected a number, got {describe(value)}",
                         "write a number such as 1.0 (no quotes)", source)
    value = float(value)
    if not math.isfinite(value):
        raise InputError(field, f"must be finite, got {value!r}", "give a finite number", source)
    if ((gt is not None and not value > gt) or (ge is not None and not value >= ge)
            or (lt is not None and not value < lt) or (le is not None and not value <= le)):
        span = interval(gt, ge, lt, le)
        raise InputError(field, f"must be in {span}, got {value!r}",
                         fix or f"give a value in {span}", source)
    return value


def integer(field: str, value: object, *, ge=None, le=None, source: str | None = None) -> int:
    """``value`` as an int within [ge, le], else InputError naming ``field``."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
        raise InputError(field, f"expected an integer, got {describe(value)}",
                         "write a whole number such as 4 (no decimal point)", source)
    value = int(value)
    if (ge is not None and value < ge) or (le is not None and value > le):
        bounds = f">= {ge}" if le is None else f"in {ge}..{le}"
        raise InputError(field, f"must be an integer {bounds}, got {value}",
                         f"give an integer {bounds}", source)
    return value


def option(table: str, key: str, value: object, field: str | None = None) -> object:
    """``value`` checked against its entry in defaults.OPTIONS (type and constant bounds):
    a solver's argument refused as the scene key would be (``field``, default the key)."""
    opt = D.option(table, key)
    name = field or key
    bounds = {b: getattr(opt, b) for b in ("gt", "ge", "lt", "le")
              if not isinstance(getattr(opt, b), str)}
    fix = "" if "{" in opt.fix else opt.fix  # a fix naming other keys: the generic one
    if opt.type == "number":
        return number(name, value, fix=fix, **bounds)
    if opt.type == "integer":
        return integer(name, value, ge=bounds.get("ge"), le=bounds.get("le"))
    if opt.type == "string" and value not in opt.choices:
        raise InputError(name, f"unknown value {value!r}", f"use one of {', '.join(opt.choices)}")
    return value


def cycle_amplitudes(eps) -> tuple[float, ...]:
    """The first limit cycles' amplitudes (analysis.continuation.eps): at least two, > 0 and
    increasing (the branch's secant starts from the first two; each cycle from the one
    before it, scaled up)."""
    eps = tuple(eps)
    if len(eps) >= 2 and any(b <= a for a, b in zip(eps, eps[1:])):
        raise InputError("eps", f"must increase, got {list(eps)} (each first cycle starts from "
                         "the one before it, scaled up)", f"give increasing amplitudes, e.g. "
                         f"eps = {list(D.CYCLE_EPS)}")
    if len(eps) < 2 or any(not e > 0 for e in eps):
        raise InputError("eps", f"needs at least two amplitudes > 0, got {list(eps)}",
                         f"give e.g. eps = {list(D.CYCLE_EPS)}")
    return eps


def finite_array(field: str, values, size: int | None = None):
    """``values`` as a float array, refused (naming ``field``) if not finite or not ``size``."""
    a = np.asarray(values, dtype=float)
    if size is not None and a.shape != (size,):
        raise InputError(field, f"needs {size} values, got shape {a.shape}",
                         f"give {size} values")
    if not np.isfinite(a).all():
        raise InputError(field, "holds a NaN or an infinity", "give finite values")
    return a
