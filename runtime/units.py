# SPDX-License-Identifier: MIT
"""Conversion between physical SI quantities and the paper's dimensionless groups (eq. 4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import checks
from .errors import InputError


def _real(value: object, field: str) -> float:
    return checks.number(field, value)  # the one validator of numbers


@dataclass(frozen=True)
class Physical:
    """Physical data of a uniform pipe conveying fluid (SI units).

    Attributes:
        E: Young's modulus of the pipe wall (Pa), > 0.
        rho_pipe: Density of the pipe wall (kg/m^3), > 0.
        rho_fluid: Density of the fluid (kg/m^3), >= 0 (0: empty pipe).
        d_outer: Outer diameter (m), > 0.
        d_inner: Inner diameter (m), 0 < d_inner < d_outer.
        U: Mean flow velocity (m/s), any real.
        g: Gravitational acceleration (m/s^2), >= 0 (0: no gravity).
        g_direction: Direction of gravity, degrees from +X (-90: along -Y, the default).
    """

    E: float
    rho_pipe: float
    rho_fluid: float
    d_outer: float
    d_inner: float
    U: float = 0.0
    g: float = 0.0
    g_direction: float = -90.0

    def __post_init__(self) -> None:
        for name in ("E", "rho_pipe", "rho_fluid", "d_outer", "d_inner", "U", "g",
                     "g_direction"):
            object.__setattr__(self, name, _real(getattr(self, name), name))
        for name, unit in (("E", "Pa"), ("rho_pipe", "kg/m^3"), ("d_outer", "m"), ("d_inner", "m")):
            if getattr(self, name) <= 0:
                raise InputError(name, f"must be > 0, got {getattr(self, name)!r}",
                                 f"give a positive value in {unit}")
        if self.g < 0:
            raise InputError("g", f"must be >= 0, got {self.g!r}",
                             "give the gravitational acceleration in m/s^2 (9.81), its "
                             "direction in g_direction")
        if self.rho_fluid < 0:
            raise InputError("rho_fluid", f"must be >= 0, got {self.rho_fluid!r}",
                             "give the fluid density in kg/m^3 (0 for an empty pipe)")
        if self.d_inner >= self.d_outer:
            raise InputError("d_inner", f"must be smaller than d_outer = {self.d_outer!r}, got "
                             f"{self.d_inner!r}", "give the inner (bore) diameter in m")

    @property
    def area(self) -> float:
        """Wall cross-section area A_p = pi/4 (do^2 - di^2) (m^2)."""
        return math.pi / 4.0 * (self.d_outer**2 - self.d_inner**2)

    @property
    def inertia(self) -> float:
        """Second moment of area I = pi/64 (do^4 - di^4) (m^4)."""
        return math.pi / 64.0 * (self.d_outer**4 - self.d_inner**4)

    @property
    def EI(self) -> float:
        """Bending stiffness EI (N m^2)."""
        return self.E * self.inertia

    @property
    def m(self) -> float:
        """Pipe mass per unit length m = rho_pipe A_p (kg/m)."""
        return self.rho_pipe * self.area

    @property
    def M(self) -> float:
        """Fluid mass per unit length M = rho_fluid pi/4 di^2 (kg/m)."""
        return self.rho_fluid * math.pi / 4.0 * self.d_inner**2


@dataclass(frozen=True)
class Dimensionless:
    """Dimensionless groups of a physical pipe and the scales used.

    Attributes:
        beta: Mass ratio M / (M + m).
        Pi0: Slenderness A_p L^2 / I.
        u: Flow velocity sqrt(M / EI) U L.
        EI: Bending stiffness (N m^2).
        m: Pipe mass per unit length (kg/m).
        M: Fluid mass per unit length (kg/m).
        time_scale: T0 = sqrt((M + m) L^4 / EI) (s); physical time t = T0 tau.
        length: Length scale L (m), the total pipe length.
        gamma: Gravity, (M + m) g L^3 / EI (Paidoussis' notation).
    """

    beta: float
    Pi0: float
    u: float
    EI: float
    m: float
    M: float
    time_scale: float
    length: float
    gamma: float = 0.0


def _length(length: object) -> float:
    value = _real(length, "length")
    if value <= 0:
        raise InputError("length", f"must be > 0, got {value!r}", "give the total pipe length in m")
    return value


def time_scale(phys: Physical, length: float) -> float:
    """Return T0 = sqrt((M + m) L^4 / EI) in s, so that tau = t / T0."""
    L = _length(length)
    return math.sqrt((phys.M + phys.m) * L**4 / phys.EI)


def velocity_to_u(U: float, phys: Physical, length: float) -> float:
    """Return the dimensionless flow velocity u = sqrt(M / EI) U L for U in m/s."""
    return math.sqrt(phys.M / phys.EI) * U * _length(length)


def u_to_velocity(u: float, phys: Physical, length: float) -> float:
    """Return the flow velocity U (m/s) for a dimensionless u; needs a fluid (rho_fluid > 0)."""
    if phys.M == 0:
        raise InputError("rho_fluid", "is 0 (empty pipe), so u is 0 for every flow velocity",
                         "give rho_fluid > 0 to convert u to a velocity")
    return u / (math.sqrt(phys.M / phys.EI) * _length(length))


def omega_to_hz(omega: float, phys: Physical, length: float) -> float:
    """Return the frequency in Hz of a dimensionless circular frequency omega = Omega T0."""
    return omega / (2.0 * math.pi * time_scale(phys, length))


def hz_to_omega(hz: float, phys: Physical, length: float) -> float:
    """Return the dimensionless circular frequency omega = 2 pi f T0 of a frequency f in Hz."""
    return 2.0 * math.pi * hz * time_scale(phys, length)


def to_dimensionless(phys: Physical, length: float) -> Dimensionless:
    """Return beta, Pi0, u and the scales for a pipe of total length ``length`` (m)."""
    L = _length(length)
    return Dimensionless(
        beta=phys.M / (phys.M + phys.m),
        Pi0=phys.area * L**2 / phys.inertia,
        u=velocity_to_u(phys.U, phys, L),
        EI=phys.EI,
        m=phys.m,
        M=phys.M,
        time_scale=time_scale(phys, L),
        length=L,
        gamma=(phys.M + phys.m) * phys.g * L**3 / phys.EI,
    )


#: Beyond these the dimensionless groups of a physical scene are implausible for a pipe
#: (flutter of pipes conveying fluid lies at u of order 1 to 20; Pi0 = A L^2 / I below 100
#: is a pipe whose length is a few diameters, outside a beam model).
PLAUSIBLE_U = 50.0
PLAUSIBLE_PI0 = 100.0


def plausibility(phys: Physical, length: float) -> list[str]:
    """Warnings, naming the [physical] keys, for groups far outside what a pipe gives: a huge
    u (E given in Pa for GPa, U in km/h) or a tiny Pi0 (diameters given in mm as m)."""
    d = to_dimensionless(phys, length)
    out = []
    if abs(d.u) > PLAUSIBLE_U:
        out.append(f"u = {d.u:.4g} (from physical.U = {phys.U:g} m/s, physical.E = {phys.E:g} "
                   "Pa and the diameters) is far above the flutter range of pipes (u of order "
                   "1 to 20): is physical.E in Pa (steel: 2.1e11) and physical.U in m/s?")
    if d.Pi0 < PLAUSIBLE_PI0:
        out.append(f"Pi0 = {d.Pi0:.3g} (from physical.d_outer = {phys.d_outer:g} m and "
                   f"physical.d_inner = {phys.d_inner:g} m on a {length:g} m pipe) is below "
                   f"{PLAUSIBLE_PI0:g}: a pipe only a few diameters long, outside the beam "
                   "model; are the diameters in m?")
    return out


def point_to_dimensionless(phys: Physical, length: float, k: tuple[float, float],
                           k_theta: float, mass: float,
                           rotary_inertia: float) -> tuple[tuple[float, float], float, float,
                                                           float]:
    """A point term's constants in SI (k in N/m, k_theta in N m/rad, mass in kg, rotary
    inertia in kg m^2) as the dimensionless ones of derive/points.py: k L^3/EI, k_theta L/EI,
    mass / ((M + m) L), rotary inertia / ((M + m) L^3); L the total length in m."""
    L = _length(length)
    mu = (phys.M + phys.m) * L  # the mass of pipe and fluid
    return ((k[0] * L**3 / phys.EI, k[1] * L**3 / phys.EI), k_theta * L / phys.EI,
            mass / mu, rotary_inertia / (mu * L**2))
