# SPDX-License-Identifier: MIT
"""Keys accepted and then ignored are refused, naming the key and the fix (issue 16, G15,
G10): rho_inf with an integrator other than genalpha, hht_alpha other than hht,
lyapunov_time without lyapunov = true, first-cycle amplitudes that do not increase."""

from __future__ import annotations

import pytest
import tomllib
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene
from cases import l_geometry

BASE = l_geometry(2) + "[parameters]\nbeta = 0.5\nPi0 = 1e4\nu = 5\n"
RESPONSE = "[analysis.response]\nt_end = 1.0\n"


def refused(extra: str) -> InputError:
    with pytest.raises(InputError) as info:
        parse_scene(tomllib.loads(BASE + extra), "case.toml")
    return info.value


@pytest.mark.parametrize("integrator", ["rk4", "hht", "newmark"])
def test_rho_inf_needs_genalpha(integrator):
    err = refused(f'[numerics]\nintegrator = "{integrator}"\nrho_inf = 0.8\n' + RESPONSE)
    assert err.field == "numerics.rho_inf"
    assert f"does not apply to integrator = '{integrator}'" in str(err)
    assert "choose integrator = 'genalpha'" in str(err)


@pytest.mark.parametrize("integrator", ["rk4", "genalpha", "newmark"])
def test_hht_alpha_needs_hht(integrator):
    err = refused(f'[numerics]\nintegrator = "{integrator}"\nhht_alpha = -0.1\n' + RESPONSE)
    assert err.field == "numerics.hht_alpha" and "remove hht_alpha" in str(err)


def test_each_integrator_takes_its_own_key():
    for text in ('integrator = "genalpha"\nrho_inf = 0.8\n', 'integrator = "hht"\n'
                 'hht_alpha = -0.1\n'):
        parse_scene(tomllib.loads(BASE + "[numerics]\n" + text + RESPONSE), "case.toml")


@pytest.mark.parametrize("table", [RESPONSE, "[excitation]\nd0 = 0.01\nomega = 20.0\n"
                                   "[analysis.bifurcation]\nparameter = 'omega'\nstart = 20\n"
                                   "stop = 21\nstep = 1\n"], ids=["response", "bifurcation"])
def test_lyapunov_time_needs_lyapunov(table):
    name = "response" if table is RESPONSE else "bifurcation"
    err = refused(table + "lyapunov_time = 10.0\n")
    assert err.field == f"analysis.{name}.lyapunov_time"
    assert "set lyapunov = true, or remove lyapunov_time" in str(err)
    parse_scene(tomllib.loads(BASE + table + "lyapunov = true\nlyapunov_time = 10.0\n"), "ok")


@pytest.mark.parametrize("eps", ["[0.2, 0.2]", "[0.4, 0.2]", "[0.2, 0.6, 0.4]"])
def test_first_cycles_must_increase(eps):
    """G10: eps = [0.2, 0.2] was accepted, then Newton failed naming no key."""
    err = refused(f"[analysis.continuation]\neps = {eps}\n")
    assert err.field == "analysis.continuation.eps" and "must increase" in str(err)
