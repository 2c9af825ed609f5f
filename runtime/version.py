# SPDX-License-Identifier: MIT
"""The package version (pyproject.toml's), for summaries and sweep keys."""

__version__ = "0.1.0"
