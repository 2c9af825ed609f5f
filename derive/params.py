# SPDX-License-Identifier: MIT
"""The one table of model parameters: symbol, unit, meaning, equation (feeds the C, the docs
and the runtime)."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class Param:
    """A dimensionless model parameter, in the slot order of the kernels' ``p`` input.

    ``default`` is the value the runtime binds when none is given (generated into the C
    parameter table; a term switched off has default 0).
    """

    name: str
    latex: str
    unit: str
    meaning: str
    eq: str
    default: float = 0.0

    @property
    def symbol(self) -> sp.Symbol:
        """The SymPy symbol of the parameter (real)."""
        return sp.Symbol(self.name, real=True)

    @property
    def c_enum(self) -> str:
        """The C enum constant naming the slot, e.g. ``AP_P_U``."""
        return "AP_P_" + self.name.upper()


PARAMS: tuple[Param, ...] = (
    Param("u", "u", "1", "flow velocity, u = (M/EI)^(1/2) U L", "(4)"),
    Param("beta", r"\beta", "1", "mass ratio, beta = M/(M+m)", "(4)"),
    Param("Pi0", r"\Pi_0", "1", "axial stiffness, Pi0 = A_p L^2 / I", "(4)", 1.0e4),
    Param("d0", "d_0", "1", "base excitation amplitude, d0 = D0/L", "(4)"),
    Param("omega", r"\omega", "1", "excitation frequency, omega = Omega ((M+m) L^4/EI)^(1/2)",
          "(4)"),
    Param("ex", "e_x", "1", "X component of the unit excitation direction e", "(A.1)", 1.0),
    Param("ey", "e_y", "1", "Y component of the unit excitation direction e", "(A.1)"),
    Param("gamma", r"\gamma", "1", "gravity, gamma = (M+m) g L^3/EI", "docs/model.md"),
    Param("gx", "g_x", "1", "X component of the unit direction of gravity", "docs/model.md"),
    Param("gy", "g_y", "1", "Y component of the unit direction of gravity", "docs/model.md",
          -1.0),
)

OTHER_SYMBOLS: tuple[tuple[str, str, str], ...] = (
    ("tau", r"\tau", "dimensionless time, tau = (EI/(M+m))^(1/2) t / L^2 (eq. 4, with L^2)"),
    ("x", "x", "element parameter, 0 <= x <= l (dimensionless length)"),
    ("l", "l", "element parameter length = reference arc length of the element"),
    ("q", r"\mathbf{q}", "element nodal coordinates [r_a, r_a', r_b, r_b'] (8)"),
    ("q0", r"\mathbf{q}_0", "reference (stress-free) nodal coordinates (8)"),
    ("w_b", "w_b", "base motion, w_b = d0 sin(omega tau) e"),
)


def symbols() -> dict[str, sp.Symbol]:
    """All parameter symbols by name."""
    return {p.name: p.symbol for p in PARAMS}
