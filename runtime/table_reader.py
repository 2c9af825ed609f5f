# SPDX-License-Identifier: MIT
"""Reading a TOML table with typed getters whose every error names the key path and a fix."""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from typing import Any

from . import checks
from . import defaults as D
from .checks import describe as _describe
from .errors import InputError

_MISSING = object()
_TABLES = object()  # Table.get: the default is the defaults table's
_BOUNDS = ("gt", "ge", "lt", "le")


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _suggest(word: str, valid: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, list(valid), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


_interval = checks.interval
_is_number = checks.is_number


class _Table:
    """A TOML table being read: typed getters that name the key path in every error."""

    def __init__(self, data: Any, path: str, source: str | None, allowed: Sequence[str]):
        self.path, self.source = path, source
        if not isinstance(data, Mapping):
            fix = ("write it as { key = value, ... }" if path.endswith("]")
                   else f"write it as a [{path}] table")
            raise InputError(path or "scene", f"must be a table, got {_describe(data)}", fix,
                             source)
        self.data = data
        self.read: dict[str, Any] = {}  # the values get has returned, by key
        for key in data:
            if key not in allowed:
                raise self.error(key, f"unknown key {key!r}{_suggest(key, allowed)}",
                                 f"valid keys here: {', '.join(allowed)}")

    def field(self, key: str | int) -> str:
        return _join(self.path, key)

    def error(self, key: str | int, problem: str, fix: str = "") -> InputError:
        return InputError(self.field(key), problem, fix, self.source)

    def wrap(self, err: InputError, key: str | int | None = None) -> InputError:
        """Re-raise an error from a constructor under this table's key path."""
        path = self.path if key is None else self.field(key)
        return err.within(path).with_source(self.source)

    def has(self, key: str) -> bool:
        return key in self.data

    def _absent(self, key: str, default: Any, what: str) -> Any:
        if default is _MISSING:
            raise self.error(key, "is missing", f"add {key} = <{what}>")
        return default

    def _number(self, field: str, value: Any) -> float:
        return checks.number(field, value, source=self.source)

    def number(self, key: str, default: Any = _MISSING, *, gt=None, ge=None, lt=None, le=None,
               fix: str = "") -> float:
        if key not in self.data:
            return self._absent(key, default, "number")
        return checks.number(self.field(key), self.data[key], gt=gt, ge=ge, lt=lt, le=le,
                             fix=fix, source=self.source)

    def integer(self, key: str, default: Any = _MISSING, *, ge=None, le=None) -> int:
        if key not in self.data:
            return self._absent(key, default, "integer")
        return checks.integer(self.field(key), self.data[key], ge=ge, le=le, source=self.source)

    def get(self, key: str, default: Any = _TABLES, *, when: str = "", ranged: bool = True,
            **narrow) -> Any:
        """The value at ``key`` as defaults.OPTIONS declares it for this table (its path):
        type, default, range or choices and fix.

        A FROM_SCENE default is the caller's ``default`` (the scene's u, numerics.dt, ...);
        no other default may be given. ``when`` selects the entry of a setting (e.g.
        'parameter = "omega"'). ``narrow`` tightens a bound with what the table cannot say
        (max_points >= len(eps)); it never widens one. With ``ranged`` False the range is not
        checked (the caller checks it, with its own message).
        """
        opt = D.option(self.path, key, when)
        if opt.default is D.FROM_SCENE:
            if default is _TABLES:
                raise TypeError(f"{opt.name}: its default is from the scene; pass it")
        elif default is not _TABLES:
            raise TypeError(f"{opt.name}: its default is the table's ({opt.default!r})")
        else:
            default = _MISSING if opt.default is D.REQUIRED else opt.default
        bounds = {}
        for b in _BOUNDS:
            value = getattr(opt, b)
            bounds[b] = self.read[value] if isinstance(value, str) else value
        for b, value in narrow.items():
            old = bounds[b]
            if old is not None and (value < old if b in ("gt", "ge") else value > old):
                raise ValueError(f"{opt.name}: {b}={value!r} widens the table's {old!r}")
            bounds[b] = value
        if not ranged:
            bounds = dict.fromkeys(_BOUNDS)
        if opt.type == "number":
            value = self.number(key, default, fix=opt.fix.format(**self.read), **bounds)
        elif opt.type == "integer":
            value = self.integer(key, default, ge=bounds["ge"], le=bounds["le"])
        elif opt.type == "string":
            value = self.string(key, default, opt.choices)
        elif opt.type == "bool":
            value = self.boolean(key, default)
        elif opt.type == "pair":
            value = self.pair(key, default)
        else:
            value = self.numbers(key, default)
        self.read[key] = value
        return value

    def string(self, key: str, default: Any = _MISSING, choices: Sequence[str] | None = None,
               ) -> str:
        if key not in self.data:  # a default is not checked against the choices
            return self._absent(key, default, "string")
        value = self._typed(key, default, "string", "a string", str, "write text in double quotes")
        if choices is not None and value not in choices:
            raise self.error(key, f"unknown value {value!r}{_suggest(value, choices)}",
                             f"expected one of: {', '.join(choices)}")
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        return self._typed(key, default, "true or false", "true or false", bool,
                           "write true or false (no quotes)")

    def _typed(self, key: str, default: Any, what: str, expected: str, kind: type,
               fix: str) -> Any:
        """The value at ``key`` if it is a ``kind``; ``default`` if absent (_absent)."""
        if key not in self.data:
            return self._absent(key, default, what)
        value = self.data[key]
        if not isinstance(value, kind):
            raise self.error(key, f"expected {expected}, got {_describe(value)}", fix)
        return value

    def numbers(self, key: str, default: Any = _MISSING) -> tuple[float, ...]:
        """A number or a non-empty array of numbers."""
        if key not in self.data:
            return self._absent(key, default, "number or array of numbers")
        value = self.data[key]
        if _is_number(value):
            return (self._number(self.field(key), value),)
        if not isinstance(value, list) or not value:
            raise self.error(key, f"expected a number or a non-empty array, got {_describe(value)}",
                             "write e.g. [1.0, 2.0]")
        return tuple(self._number(_join(self.field(key), i), v) for i, v in enumerate(value))

    def pair(self, key: str, default: Any = _MISSING) -> tuple[float, float]:
        if key not in self.data:
            return self._absent(key, default, "[x, y]")
        value = self.data[key]
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(key, f"expected an array of two numbers, got {_describe(value)}",
                             "write e.g. [0.0, 0.0]")
        x, y = (self._number(_join(self.field(key), i), v) for i, v in enumerate(value))
        return x, y

    def table(self, key: str, allowed: Sequence[str]) -> _Table | None:
        if key not in self.data:
            return None
        return _Table(self.data[key], self.field(key), self.source, allowed)

    def items(self, key: str, default: Any = _MISSING) -> list[tuple[str, Any]]:
        """An array of tables: (key path, raw item) pairs."""
        if key not in self.data:
            return self._absent(key, default, "array of tables")
        value = self.data[key]
        if not isinstance(value, list):
            raise self.error(key, f"expected an array of tables, got {_describe(value)}",
                             f"write {key} = [{{ ... }}, ...]")
        return [(_join(self.field(key), i), item) for i, item in enumerate(value)]
