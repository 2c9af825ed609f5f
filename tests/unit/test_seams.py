# SPDX-License-Identifier: MIT
"""Seams of the runtime: numerics raise neutral errors, translated to scene keys in one place;
one table of numerical defaults."""

from __future__ import annotations

import pytest
from ancfpipe import analyses, defaults, eigen, statics, timestep
from ancfpipe.errors import ComputationError, InputError, param
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.scene import Numerics, parse_scene
from ancfpipe.stepping import Options
from ancfpipe.supports import Support


def _model() -> Model:
    return Model(paper_l_pipe(2), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
                 flow=True)


def test_defaults_table_is_what_every_caller_uses():
    """Numerics, statics, eigen and dynamics take their defaults from ancfpipe.defaults."""
    n = Numerics()
    assert (n.u_step, n.newton_tol, n.gauss_points, n.hht_alpha, n.steps_per_period) == (
        0.25, 1e-10, 5, -0.05, 40)
    assert statics.continuation.__defaults__[0] == defaults.U_STEP
    assert eigen.stability.__defaults__[1] == defaults.U_STEP
    options = Options.__dataclass_fields__  # what dynamics.simulate runs with by default
    assert options["hht_alpha"].default == defaults.HHT_ALPHA
    assert (options["rho_inf"].default, options["method"].default) == (defaults.RHO_INF,
                                                                        defaults.INTEGRATOR)
    assert Model.__dataclass_fields__["gauss_points"].default == defaults.GAUSS_POINTS


def test_refused_dt_is_neutral_in_the_numerics_and_a_scene_key_in_the_analyses():
    """choose_step names the parameter dt; the analyses name the scene key that set it."""
    model = _model()
    with pytest.raises(InputError) as err:
        timestep.choose_step(model, model.q0[model.free], dt=1.0)
    assert err.value.field == "dt" and "above the RK4 stability limit" in err.value.problem
    scene = parse_scene({
        "geometry": {"segments": [{"kind": "straight", "length": 1.0, "elements": 4}]},
        "supports": {"start": "clamped"}, "parameters": {"beta": 0.5, "Pi0": 1e4},
        "numerics": {"dt": 1.0}, "analysis": {"response": {"t_end": 1.0}}})
    with pytest.raises(InputError) as err:
        analyses.preflight(scene, scene.model())
    assert err.value.field == "numerics.dt"


def test_computation_error_names_settings_neutrally_until_translated():
    """A numerics message prints bare names; naming() spells them as scene keys."""
    err = ComputationError(f"reduce {param('dt')} or raise {param('steps_per_period')}")
    err.add_note(f"at {param('newton_tol')}")
    assert str(err) == "reduce dt or raise steps_per_period"
    named = err.naming(analyses.keys.SCENE_KEYS)
    assert type(named) is ComputationError
    assert str(named) == "reduce numerics.dt or raise numerics.steps_per_period"
    assert named.__notes__ == ["at numerics.newton_tol"]
    stalled = statics.SingularTangent(f"use {param('gauss_points')} = 5")
    assert type(stalled.naming(analyses.keys.SCENE_KEYS)) is statics.SingularTangent
