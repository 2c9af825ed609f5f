# SPDX-License-Identifier: MIT
"""Shipped scenes: one TOML file per figure of the paper (and Table 1)."""

import re
from pathlib import Path

DIR = Path(__file__).resolve().parent


def path(name: str) -> Path:
    """Path of a shipped scene by name (without .toml)."""
    return DIR / f"{name}.toml"


def names() -> list[str]:
    """Names of all shipped scenes, in natural order (fig2 before fig10)."""
    def key(name: str) -> list:
        return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]

    return sorted((p.stem for p in DIR.glob("*.toml")), key=key)
