# SPDX-License-Identifier: MIT
"""ancfpipe.budget: the cost model against what the runtime actually does (time step, record
and dense-matrix sizes), its scaling, the limits and the messages."""

from __future__ import annotations

import re
import tracemalloc
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest
from ancfpipe import analyses, budget, dynamics, eigen, record, scenes, statics, timestep
from ancfpipe.errors import InputError
from ancfpipe.scene import load_scene

L_PIPE = Path(scenes.path("l_pipe")).read_text()


def l_pipe(tmp_path: Path, per_segment: int = 4, *changes: tuple[str, str]):
    text = L_PIPE.replace("elements = 4 }", f"elements = {per_segment} }}")
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"l_{per_segment}.toml"
    path.write_text(text)
    return load_scene(path)


def with_analysis(scene, name, **changes):
    a = dict(scene.analyses)
    a[name] = replace(a[name], **changes)
    return replace(scene, analyses=MappingProxyType(a))


@pytest.mark.parametrize("per", [4, 16])
def test_rk4_step_rule_matches_the_runtime(tmp_path, per):
    """The |lambda|max rule of docs/model.md, "Stiffness and the RK4 step" gives the step
    timestep.choose_step takes (0.8 of the limit) within 3 %, at 12 and 48 elements."""
    scene = l_pipe(tmp_path, per)
    model = scene.model()
    model = model.at(u=8.0)
    actual = timestep.choose_step(model, model.q0[model.free]).dt
    assert budget._mesh(scene).rk4_dt() == pytest.approx(actual, rel=0.03)


def test_recorded_output_matches_the_arrays(tmp_path):
    """The response's estimated output bytes against the arrays a short run returns."""
    scene = with_analysis(load_scene(scenes.path("l_pipe")), "response", t_end=0.5,
                          record_from=0.1)
    cost = {c.name: c for c in budget.estimate(scene).costs}["response"]
    model = scene.model()
    _, arrays, _ = analyses.response.run(scene, model, scene.analyses["response"], tmp_path)
    stored = sum(np.asarray(v).nbytes for v in arrays.values())
    assert 0.5 * stored < cost.output < 2.0 * stored


def test_record_bytes_match_the_core_buffers():
    """record.record_bytes counts _core's buffers (times + watched every `every` steps,
    snapshots) and their copies: 8 (rows (1 + watched + 4) + snaps (2 n_free + n))."""
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.supports import Support

    model = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4))
    got = record.record_bytes(model, nsteps=1000, start=100, every=10, snap_every=300,
                                watched=4)
    rows, snaps = 900 // 10 + 1, 900 // 300 + 1
    assert got == 8 * (rows * 9 + snaps * (2 * model.n_free + model.pipe.n_coords))


def test_dense_matrix_counts_bound_the_measured_peaks(tmp_path):
    """Peak traced memory of a Newton solve and of an eigen-solution, in dense n x n float
    matrices, stays within the counts the estimate uses (48 elements)."""
    scene = l_pipe(tmp_path, 16)
    model = scene.model()
    model = model.at(u=5.0)
    q = model.q0[model.free]
    dense = 8.0 * model.pipe.n_coords ** 2
    peaks = {}
    for name, fn in (("newton", lambda: statics.solve(model, q)),
                     ("eig", lambda: eigen.spectrum(model, q))):
        tracemalloc.start()
        fn()
        peaks[name] = tracemalloc.get_traced_memory()[1] / dense
        tracemalloc.stop()
    assert 1.0 < peaks["newton"] <= budget.DENSE_NEWTON * 1.1
    assert 4.0 < peaks["eig"] <= budget.DENSE_EIG * 1.1


def test_costs_scale_with_their_keys(tmp_path):
    """Stability time ~ 1 / u_step, response time ~ t_end, dense memory ~ n^2 (48 elements,
    where computing outweighs the fixed costs of plotting)."""
    scene = l_pipe(tmp_path, 16)
    base = {c.name: c for c in budget.estimate(scene).costs}
    fine = {c.name: c for c in budget.estimate(
        with_analysis(scene, "stability", u_step=0.025)).costs}
    assert 5.0 < fine["stability"].seconds / base["stability"].seconds < 12.0
    long = {c.name: c for c in budget.estimate(
        with_analysis(scene, "response", t_end=600.0)).costs}
    assert 8.0 < long["response"].seconds / base["response"].seconds < 11.0
    big = budget.estimate(l_pipe(tmp_path, 40))
    assert big.coordinates == 4 * 121
    model = {c.name: c for c in big.costs}["model"]
    assert model.memory == pytest.approx(budget.DENSE_MODEL * 8 * 484 ** 2)


def test_shipped_scenes_are_all_accepted():
    """No shipped scene is refused or near the limit (the gallery must run unattended)."""
    for name in scenes.names():
        b = budget.check(load_scene(scenes.path(name)))
        assert b.seconds < 0.25 * budget.TIME_LIMIT, name
        assert b.memory < 0.01 * budget.memory_limit(), name


def test_time_limit_needs_allow_large_but_memory_never(tmp_path):
    """Time over the limit: refused without allow_large, with a fix that mentions it;
    memory over the limit: refused with allow_large too."""
    slow = with_analysis(load_scene(scenes.path("l_pipe")), "response", t_end=1e6,
                         record_from=1e6 - 1.0)
    with pytest.raises(InputError) as err:
        budget.check(slow)
    assert err.value.field == "analysis.response.t_end"
    assert "--allow-large" in err.value.fix and "limit" in err.value.problem
    assert budget.check(slow, allow_large=True).seconds > budget.TIME_LIMIT
    huge = with_analysis(slow, "response", t_end=1e9, record_from=0.0)
    with pytest.raises(InputError, match="refused, also with --allow-large"):
        budget.check(huge, allow_large=True)


def test_the_mesh_is_blamed_when_the_paper_mesh_would_fit(tmp_path):
    """3000 elements: the key is the largest segment's elements, and the suggested total
    passes the check."""
    scene = l_pipe(tmp_path, 1000)
    with pytest.raises(InputError) as err:
        budget.check(scene)
    assert err.value.field == "geometry.segments[0].elements"
    total = int(re.search(r"at most about (\d+) in all", err.value.fix).group(1))
    assert 12 <= total < 3000
    per = max(1, total // 3)
    assert budget.check(l_pipe(tmp_path, per)).seconds <= budget.TIME_LIMIT


def test_progress_line_only_for_long_runs():
    """The estimate is reported when above PROGRESS_AFTER, and not for the 12-element scene."""
    scene = load_scene(scenes.path("l_pipe"))
    lines: list[str] = []
    budget.check(scene, progress=lines.append)
    assert lines == []
    budget.check(with_analysis(scene, "response", t_end=3000.0), progress=lines.append)
    assert len(lines) == 1 and lines[0].startswith("estimated ")
    assert "response" in lines[0] and "12 elements (52 coordinates)" in lines[0]


def test_formatting():
    assert budget.duration(12.0) == "12 s"
    assert budget.duration(7200.0) == "2 h"
    assert budget.duration(3e9).endswith("years")
    assert budget.size(40e12) == "36.4 TiB"
    assert budget.size(512) == "512 B" and budget.size(1020 * 1024) == "1020 KiB"
    assert budget.memory_limit() == budget.SAFE_RAM_SHARE * budget.physical_memory() > 0


def test_tolerance_runs_and_error_estimates_are_costed(tmp_path):
    """A generalized-alpha run at a tolerance is costed by its steps, not by the RK4 rule (it
    was 15 times too dear, enough to refuse a long run that takes minutes): the u = 8 limit
    cycle's response estimate (run and set-up, without plotting) is within a factor 3 of the
    integration measured; a tighter tolerance costs more as tolerance^(-1/3); the error
    estimates' second mesh is costed too."""
    import time

    from ancfpipe.stepping import Options

    scene = load_scene(scenes.path("l_pipe"))
    scene = replace(scene, numerics=replace(scene.numerics, integrator="genalpha",
                                            tolerance=1e-3))
    scene = with_analysis(scene, "response", t_end=50.0, record_from=30.0)
    cost = {c.name: c for c in budget.estimate(scene).costs}["response"]
    model = scene.model()
    q = analyses.common.equilibrium(scene, model, 8.0, None)[model.free]
    model = model.at(u=8.0)
    y0 = dynamics.start_state(model, q, (0.0, 1e-3))
    runs = []  # the least of three: one run's process time swings by half on a busy machine
    for _ in range(3):
        t0 = time.process_time()
        dynamics.simulate(model, y0, 50.0, Options(method="genalpha", tolerance=1e-3,
                                                   record_from=30.0, estimate=True))
        runs.append(time.process_time() - t0)
    measured = min(runs)
    estimated = cost.seconds - 2 * budget.T_PLOT
    assert measured / 3 < estimated < 3 * measured, (estimated, measured)
    tight = replace(scene, numerics=replace(scene.numerics, tolerance=1e-6))
    ratio = ({c.name: c for c in budget.estimate(tight).costs}["response"].seconds
             - 2 * budget.T_PLOT) / estimated
    assert 5.0 < ratio < 10.5  # 1000^(1/3) = 10 on the run, the set-up unchanged
    both = replace(scene, numerics=replace(scene.numerics, error_estimate=True))
    plain = {c.name: c.seconds for c in budget.estimate(scene).costs}
    with_estimates = {c.name: c.seconds for c in budget.estimate(both).costs}
    plots = 3 * budget.T_PLOT  # the stability scan's plots are made once
    assert with_estimates["stability"] - plots == pytest.approx(
        (1 + budget.ESTIMATE_MESH) * (plain["stability"] - plots))
    assert with_estimates["response"] == plain["response"]  # its estimate is its own
