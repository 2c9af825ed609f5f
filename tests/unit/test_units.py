# SPDX-License-Identifier: MIT
"""Tests of ancfpipe.units against hand-computed values for the paper's Table 1 pipe."""

import math

import numpy as np
import pytest
from ancfpipe.errors import InputError
from ancfpipe.units import (
    Physical,
    hz_to_omega,
    omega_to_hz,
    to_dimensionless,
    u_to_velocity,
    velocity_to_u,
)

L_TABLE1 = 0.9 + 0.9 + 0.127 * math.pi / 2  # = 1.99949113 m


def table1(rho_fluid: float = 0.0, U: float = 0.0) -> Physical:
    return Physical(E=210e9, rho_pipe=7800.0, rho_fluid=rho_fluid, d_outer=0.1, d_inner=0.09, U=U)


def test_section_properties():
    p = table1()
    # do^2 - di^2 = 0.0019 m^2, do^4 - di^4 = 3.439e-5 m^4.
    np.testing.assert_allclose(p.area, math.pi / 4 * 0.0019, rtol=1e-12, atol=0)
    np.testing.assert_allclose(p.inertia, math.pi / 64 * 3.439e-5, rtol=1e-12, atol=0)
    np.testing.assert_allclose(p.area, 1.49226e-3, rtol=1e-5, atol=0)
    np.testing.assert_allclose(p.inertia, 1.68812e-6, rtol=1e-5, atol=0)


def test_table1_empty_pipe():
    d = to_dimensionless(table1(), L_TABLE1)
    assert d.beta == 0.0 and d.u == 0.0 and d.M == 0.0
    # Pi0 = A L^2 / I = 16 * 0.0019 / 3.439e-5 * L^2 = 883.978 * 3.997965 = 3534.11.
    np.testing.assert_allclose(d.Pi0, 16 * 0.0019 / 3.439e-5 * L_TABLE1**2, rtol=1e-12, atol=0)
    np.testing.assert_allclose(d.Pi0, 3534.11, rtol=1e-5, atol=0)
    # T0 = L^2 sqrt(rho_pipe A / (E I)) = 3.997965 * sqrt(7800 / 210e9 * 883.978) = 0.0229085 s.
    np.testing.assert_allclose(d.time_scale, 0.0229085, rtol=1e-5, atol=0)
    np.testing.assert_allclose(d.EI, 210e9 * math.pi / 64 * 3.439e-5, rtol=1e-12, atol=0)
    assert d.length == L_TABLE1


def test_table1_water_filled():
    d = to_dimensionless(table1(rho_fluid=1000.0, U=10.0), L_TABLE1)
    # beta = rho_f di^2 / (rho_f di^2 + rho_p (do^2 - di^2)) = 8.1 / (8.1 + 14.82).
    np.testing.assert_allclose(d.beta, 8.1 / 22.92, rtol=1e-12, atol=0)
    # u = sqrt(M / EI) U L with M / EI = 16 * 1000 * 0.0081 / (210e9 * 3.439e-5).
    np.testing.assert_allclose(d.u, math.sqrt(129.6 / (210e9 * 3.439e-5)) * 10 * L_TABLE1,
                               rtol=1e-12, atol=0)
    np.testing.assert_allclose(d.u, 0.0847024, rtol=1e-5, atol=0)
    np.testing.assert_allclose(d.M, 1000 * math.pi / 4 * 0.0081, rtol=1e-12, atol=0)


def test_frequency_and_velocity_conversions():
    p = table1(rho_fluid=1000.0)
    T0 = to_dimensionless(p, L_TABLE1).time_scale
    np.testing.assert_allclose(omega_to_hz(2 * math.pi * T0, p, L_TABLE1), 1.0, rtol=1e-14, atol=0)
    np.testing.assert_allclose(hz_to_omega(omega_to_hz(17.5, p, L_TABLE1), p, L_TABLE1), 17.5,
                               rtol=1e-14, atol=0)
    U = u_to_velocity(5.0, p, L_TABLE1)
    np.testing.assert_allclose(U, 5.0 / 0.0847024 * 10, rtol=1e-5, atol=0)
    np.testing.assert_allclose(velocity_to_u(U, p, L_TABLE1), 5.0, rtol=1e-14, atol=0)
    with pytest.raises(InputError, match=r"^rho_fluid: is 0 \(empty pipe\)"):
        u_to_velocity(1.0, table1(), L_TABLE1)


@pytest.mark.parametrize("changes, field", [
    ({"E": 0.0}, "E"),
    ({"rho_pipe": -1.0}, "rho_pipe"),
    ({"rho_fluid": -1.0}, "rho_fluid"),
    ({"d_outer": 0.0}, "d_outer"),
    ({"d_inner": 0.0}, "d_inner"),
    ({"d_inner": 0.1}, "d_inner"),
    ({"U": float("nan")}, "U"),
    ({"E": True}, "E"),
])
def test_physical_validation(changes, field):
    values = dict(E=210e9, rho_pipe=7800.0, rho_fluid=0.0, d_outer=0.1, d_inner=0.09, U=-3.0)
    values.update(changes)
    with pytest.raises(InputError) as info:
        Physical(**values)
    assert info.value.field == field


def test_length_must_be_positive():
    with pytest.raises(InputError, match=r"^length: must be > 0"):
        to_dimensionless(table1(), 0.0)
