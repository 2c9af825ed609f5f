# SPDX-License-Identifier: MIT
"""No public function changes a model it was given (issue 15, "parameters without mutation").

Every public function of the package that takes a ``model`` is called here with a model
(a 3-element L-pipe) and the model's parameters, kernel variant, compiled parameter vector
and mass are compared before and after. The models are built so that the calls leave their
parameters: one at u = 0 on the plain kernels (the calls go to u != 0, where the kernels
with flow are needed), one forced at u = 3 (the calls go to other omega). A new public
function taking a model fails ``test_every_public_function_taking_a_model_is_called`` until
it is added to CALLS (or to EXEMPT, with the reason).
"""

from __future__ import annotations

import importlib
import inspect
import math
import pkgutil
from collections.abc import Callable

import ancfpipe
import numpy as np
import pytest
from ancfpipe import (
    accuracy,
    classify,
    continuation,
    dynamics,
    eigen,
    integrators,
    lyapunov,
    record,
    shooting,
    statics,
    steady,
    stepping,
    timestep,
)
from ancfpipe.analyses import common, preflight, sweep_point
from ancfpipe.defaults import Numerics
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.scene_types import BifurcationAnalysis
from ancfpipe.stepping import Options
from ancfpipe.supports import Support

FORCED = dict(u=3.0, beta=0.5, Pi0=1e4, d0=0.01, omega=17.5)


def plain() -> Model:
    """u = 0, no flow and no excitation kernels: what a u != 0 call once switched on."""
    return Model(paper_l_pipe(1), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4))


def forced() -> Model:
    return Model(paper_l_pipe(1), (Support(0, "clamped"),), Parameters(**FORCED))


def state(model: Model) -> tuple:
    """What a call must leave as it was."""
    return (model.params, model.flow, model.base, tuple(model.variants),
            tuple(model._asm.parameters), model.mass().tobytes())


def _q(model: Model, u: float) -> np.ndarray:
    return statics.equilibrium(model, u=u)[model.free]


def _y0(model: Model, u: float) -> np.ndarray:
    return dynamics.start_state(model, _q(model, u), (0.0, 1e-3))


def _stability(m: Model):
    return eigen.stability(m, u_max=8.0, tol=1e-2)


def _cycle(m: Model):
    st = _stability(m)
    return continuation.limit_cycle_branch(m, st.u_cr, st.omega_cr, eps=(0.02, 0.04),
                                           u_stop=st.u_cr + 0.05, max_points=2)


def _orbit(m: Model):
    return shooting.shoot(m.at(omega=20.0), np.r_[_q(m, 3.0), np.zeros(m.n_free)], steps=2000,
                          tol=1e-8)


def _run_genalpha(m: Model):
    return integrators.run(m, _y0(m, 3.0), 0.0, 1.0, Options(method="genalpha", tolerance=1e-3))


def _coarse(m: Model):
    y0 = _y0(m, 3.0)
    limit = timestep.choose_step(m.at(u=3.0), y0[:m.n_free]).dt_max
    step = timestep.choose_step(m.at(u=3.0), y0[:m.n_free], dt=0.4 * limit)
    r = dynamics.simulate(m, y0, 1.0, Options(step=step), u=3.0)
    rate = np.gradient(r.tip, r.t, axis=0)
    return accuracy.coarse_step_estimate(m.at(u=3.0), y0, 1.0, step, r.t, r.tip, rate, 0, 1,
                                         "rk4")


#: name -> (which model, the call). Each reaches a u (or omega) other than the model's own.
CALLS: dict[str, tuple[Callable[[], Model], Callable[[Model], object]]] = {
    "statics.tangent_and_scale": (plain, lambda m: statics.tangent_and_scale(m, _q(m, 3.0))),
    "statics.solve": (plain, lambda m: statics.solve(m, m.q0[m.free])),
    "statics.newton": (plain, lambda m: statics.newton(m, m.q0[m.free])),
    "statics.failure": (plain, lambda m: statics.failure(m, statics.solve(m, m.q0[m.free]),
                                                         1e-10)),
    "statics.continuation": (plain, lambda m: statics.continuation(m, [1.0, 3.0])),
    "statics.path": (plain, lambda m: statics.path(m, [3.0, -2.0])),
    "statics.equilibrium": (plain, lambda m: statics.equilibrium(m, u=3.0)),
    "eigen.spectrum": (plain, lambda m: eigen.spectrum(m, _q(m, 3.0), u=3.0, count=2)),
    "eigen.stability": (plain, _stability),
    "continuation.limit_cycle_branch": (plain, _cycle),
    "continuation.pipe_period_map": (forced, lambda m: continuation.pipe_period_map(m, 2000)(
        np.r_[_q(m, 3.0), np.zeros(m.n_free)], 20.0)),
    "continuation.forced_branch": (forced, lambda m: continuation.forced_branch(
        m, _q(m, 3.0), 14.0, 15.0, 0.5, max_points=2, transient=0.0)),
    "dynamics.simulate": (plain, lambda m: dynamics.simulate(m, _y0(m, 3.0), 0.5, u=3.0)),
    "dynamics.simulate_with": (forced, lambda m: dynamics.simulate_with(
        Numerics(), m.at(omega=20.0), _y0(m, 3.0), 0.5,
        timestep.choose_step(m, _q(m, 3.0)))),
    "dynamics.tip_perturbation": (plain, lambda m: dynamics.tip_perturbation(
        m, _q(m, 3.0), (0.0, 1e-3))),
    "dynamics.start_state": (plain, lambda m: _y0(m, 3.0)),
    "accuracy.refined": (plain, lambda m: accuracy.refined(m).at(u=3.0)),
    "accuracy.static_estimate": (plain, lambda m: accuracy.static_estimate(m, [3.0, -1.0])),
    "accuracy.modes_estimate": (plain, lambda m: accuracy.modes_estimate(m, 3.0, count=2)),
    "accuracy.critical_velocity_estimate": (plain, lambda m: accuracy.critical_velocity_estimate(
        m, 8.0, tol=1e-2, window=0.5)),
    "accuracy.critical_estimates": (plain, lambda m: accuracy.critical_estimates(
        m, 8.0, tol=1e-2, window=0.5)),
    "accuracy.newton_tip_error": (plain, lambda m: accuracy.newton_tip_error(
        m, [3.0], statics.equilibrium(m, u=3.0)[None, :])),
    "accuracy.response_estimate": (plain, lambda m: accuracy.response_estimate(
        m.at(u=3.0), _y0(m, 3.0), 1.0, record_from=0.0)),
    "accuracy.coarse_step_estimate": (plain, _coarse),
    "shooting.period_map": (forced, lambda m: shooting.period_map(
        m.at(omega=20.0), np.r_[_q(m, 3.0), np.zeros(m.n_free)], 0.0, 2 * math.pi / 20.0, 2000)),
    "shooting.shoot": (forced, _orbit),
    "shooting.orbit_tip": (forced, lambda m: shooting.orbit_tip(m, _orbit(m))),
    "lyapunov.lyapunov": (plain, lambda m: lyapunov.lyapunov(m.at(u=3.0), _y0(m, 3.0), 1.0,
                                                             align=0.0, renorm=0.05)),
    "steady.tip_reference": (plain, steady.tip_reference),
    "steady.stroboscopic": (forced, lambda m: steady.stroboscopic(
        Numerics(), m.at(omega=20.0), _y0(m, 3.0), _q(m, 3.0), 1.0, 2, 1, 0)),
    "steady.peaks": (plain, lambda m: steady.peaks(
        Numerics(), m.at(u=3.0), _y0(m, 3.0), _q(m, 3.0), 1.0, 2.0, 2, 0)),
    "timestep.choose_step": (plain, lambda m: timestep.choose_step(m, _q(m, 3.0), u=3.0)),
    "timestep.step_for": (plain, lambda m: timestep.step_for(Numerics(), m.at(u=3.0),
                                                             _q(m, 3.0), None)),
    "integrators.step_of": (plain, lambda m: integrators.step_of(m.at(u=3.0), _y0(m, 3.0),
                                                                 Options())),
    "integrators.run": (plain, _run_genalpha),
    "classify.renorm_interval": (forced, lambda m: classify.renorm_interval(m, 2.0)),
    "classify.steady_motion": (forced, lambda m: classify.steady_motion(
        m.at(omega=20.0), np.r_[_q(m, 3.0), np.zeros(m.n_free)], 2.0, 2.0, 2.0)[0]),
    "classify.classify_response": (plain, lambda m: classify.classify_response(
        m, np.linspace(0.0, 1.0, 50), np.sin(np.linspace(0.0, 6.0, 50)), _y0(m, 3.0), 1.0)),
    "analyses.sweep_point.step_cost": (forced, lambda m: sweep_point.step_cost(
        m, BifurcationAnalysis("omega", 10.0, 40.0, 30.0, samples=2, t_transient=1.0,
                               sampling="stroboscopic"),
        Numerics(integrator="hht"), _q(m, 3.0), np.array([10.0, 40.0]))),
    "analyses.common.static_path": (plain, lambda m: common.static_path(m, [3.0])),
    "analyses.common.equilibria": (plain, lambda m: common.equilibria(m, [3.0])),
    "analyses.common.tip_is_free": (plain, common.tip_is_free),
    "stepping.run": (plain, lambda m: stepping.run(
        m.at(u=3.0).first_order(), m.at(u=3.0), _y0(m, 3.0), 0.0, 0.2, Options(),
        timestep.choose_step(m, _q(m, 3.0), u=3.0))),
    "record.tip_slots": (plain, record.tip_slots),
    "record.sample_bytes": (plain, lambda m: record.sample_bytes(m, 10, 1, 2)),
    "record.record_bytes": (plain, lambda m: record.record_bytes(m, 100, 0, 1, 10, 2)),
    "record.check_record": (plain, lambda m: record.check_record(m, 10, 1, 2, "a test")),
}

#: Public functions taking a model that are not called above, and why.
EXEMPT = {
    # the analyses' run(scene, model, ...) and their helpers take the scene's model:
    # test_every_analysis_leaves_the_scene_model_as_it_was runs each of them
    "analyses.common.equilibrium": "scene-level (the analyses test)",
    "folder.run_scene": "scene-level (the analyses test runs it with the scene's model)",
    "analyses.common.scene_u": "scene-level (the analyses test)",
    "analyses.preflight.preflight": "scene-level (the analyses test)",
    "analyses.response_error.response_error": "scene-level (the analyses test)",
    "analyses.sweep_point.point_class": "takes the worker's own model (sweep_point.worker_model)",
    **{f"analyses.{name}.run": "scene-level (the analyses test)"
       for name in ("static", "modes", "stability", "response", "bifurcation", "continuation")},
    "analyses.atlas.run": "scene-level, forced (tests/integration/test_atlas.py: the scene's "
                          "model as it was after the atlas)",
}


def _public_model_functions() -> set[str]:
    """'module.function' (package prefix dropped) of every public function with a ``model``
    parameter, over every module of the package."""
    found = set()
    for info in pkgutil.walk_packages(ancfpipe.__path__, "ancfpipe."):
        if info.name.rsplit(".", 1)[-1].startswith("_") or info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if (name.startswith("_") or not inspect.isfunction(obj)
                    or obj.__module__ != module.__name__):
                continue
            if "model" in inspect.signature(obj).parameters:
                found.add(f"{info.name.removeprefix('ancfpipe.')}.{name}")
    return found


def test_every_public_function_taking_a_model_is_called():
    found = _public_model_functions()
    assert found - set(CALLS) - set(EXEMPT) == set(), "add them to CALLS (or EXEMPT, why)"
    assert set(CALLS) | set(EXEMPT) <= found, "a listed function is gone: remove it"


@pytest.mark.parametrize("name", sorted(CALLS))
def test_the_function_leaves_the_model_as_it_was(name):
    build, call = CALLS[name]
    model = build()
    before = state(model)
    call(model)
    assert state(model) == before, name


SCENE = """\
title = "no mutation"
[geometry]
heading = -90.0
segments = [
  { kind = "straight", length = 0.3333333333333333, elements = 1 },
  { kind = "arc", radius = 0.21220659078919377, angle = 90.0, elements = 1 },
  { kind = "straight", length = 0.3333333333333333, elements = 1 },
]
[supports]
start = "clamped"
[parameters]
beta = 0.5
Pi0 = 1e4
u = 3.0
[numerics]
error_estimate = true
[analysis.static]
u = [1.0, 3.0]
[analysis.modes]
u = 4.0
count = 2
[analysis.stability]
u_max = 8.0
tol = 0.01
[analysis.response]
u = 5.0
t_end = 1.0
[analysis.bifurcation]
parameter = "u"
start = 2.0
stop = 2.5
step = 0.5
samples = 2
t_transient = 1.0
t_record = 1.0
sampling = "peaks"
[analysis.continuation]
parameter = "u"
u_max = 8.0
u_stop = 7.6
max_points = 3
"""


def test_every_analysis_leaves_the_scene_model_as_it_was(tmp_path):
    """One model, as folder.run_scene hands it to each analysis in turn (preflight first):
    each analysis goes to its own u, and the model is the scene's after every one."""
    import tomllib
    from ancfpipe import analyses
    from ancfpipe.folder import run_scene
    from ancfpipe.scene import parse_scene

    scene = parse_scene(tomllib.loads(SCENE))
    model = scene.model()
    before = state(model)
    preflight(scene, model)
    assert state(model) == before, "preflight"
    for name in scene.analyses:
        analyses.ANALYSES[name](scene, model, scene.analyses[name], tmp_path, plot=False)
        assert state(model) == before, name
    run_scene(scene, tmp_path / "run", model=model, plots=False)
    assert state(model) == before, "folder.run_scene"
