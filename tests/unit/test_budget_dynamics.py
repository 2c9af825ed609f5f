# SPDX-License-Identifier: MIT
"""The cost model of the dynamics tools (issue 16, G01-G03): Lyapunov exponents and
continuations are costed and refused before any work, naming the key and a value that fits;
an exponent over too short a time is refused before the run; the per-unit costs against the
measured work of the same calls."""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomllib
from ancfpipe import budget, classify, cli, dynamics, lyapunov, statics, timestep
from ancfpipe.analyses import preflight
from ancfpipe.errors import InputError
from ancfpipe.results import run
from ancfpipe.scene import parse_scene

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "integration"))
from cases import forced_l_pipe  # noqa: E402

FORCED = forced_l_pipe(4, 0.05, 30.0)
SWEEP = "[analysis.bifurcation]\nparameter = 'omega'\nstart = 30\nstop = 32\nstep = 1\n"
RESPONSE = "[analysis.response]\nt_end = 10.0\n"
BRANCH = "[analysis.continuation]\nparameter = 'omega'\nstart = 30\nstop = 32\nstep = 0.5\n"


def scene(extra: str, base: str = FORCED):
    return parse_scene(tomllib.loads(base + extra), "case.toml")


def refusal(tmp_path: Path, extra: str, capsys) -> str:
    """The CLI's one-line refusal (exit 2) of the scene, with nothing written."""
    path = tmp_path / "case.toml"
    path.write_text(FORCED + extra)
    out = tmp_path / "out"
    code = cli.main(["run", os.fspath(path), "-o", os.fspath(out), "-q"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists() or not (out / "summary.json").exists()
    return err


@pytest.mark.parametrize("table", [RESPONSE, SWEEP], ids=["response", "bifurcation"])
def test_a_long_exponent_is_refused_naming_lyapunov_time(tmp_path, capsys, table):
    """G01: lyapunov_time = 1e9 (years of RK4 steps with the tangent) is refused at once
    naming the key, with a value that fits the hour."""
    name = "response" if table is RESPONSE else "bifurcation"
    err = refusal(tmp_path, table + "lyapunov = true\nlyapunov_time = 1e9\n", capsys)
    assert f"analysis.{name}.lyapunov_time: the run would take about" in err
    assert "years" in err and f"lower analysis.{name}.lyapunov_time from 1e+09 to" in err
    fix = float(re.search(r"from 1e\+09 to ([0-9.e+-]+) ", err).group(1))
    fits = scene(table + f"lyapunov = true\nlyapunov_time = {fix}\n")
    assert budget.estimate(fits).seconds <= budget.TIME_LIMIT
    assert budget.estimate(scene(table + f"lyapunov = true\nlyapunov_time = {2 * fix}\n")
                           ).seconds > budget.TIME_LIMIT


def test_an_exponent_costs_what_it_does():
    """The exponent's cost (budget: RK4 steps at the estimated stability step, T_BENETTIN_EL
    per step and element) within a factor 3 of lyapunov.lyapunov's CPU time on the same
    12-element model, and the estimated step within 20 % of timestep.choose_step's."""
    sc = scene(RESPONSE + "lyapunov = true\n")
    model = sc.model()
    q = statics.equilibrium(model, u=5.0)[model.free]
    y0 = dynamics.start_state(model, q, (0.0, 1e-3))
    import scipy.stats  # noqa: F401 (lyapunov.from_logs imports it at its first call: 1 s, not costed)

    model = model.at(u=5.0)
    step = timestep.choose_step(model, q)
    t0 = time.process_time()
    lyapunov.lyapunov(model, y0, 2.0, step=step, renorm=classify.renorm_interval(model, 2.0))
    measured = time.process_time() - t0
    assert budget.rk4_step(sc) == pytest.approx(step.dt, rel=0.2)
    estimated, steps = budget._mesh(sc).benettin(2.0)
    assert steps == pytest.approx(2.0 / step.dt, rel=0.2)
    assert measured / 3 < estimated < 3 * measured, (estimated, measured)


@pytest.mark.parametrize("table", [RESPONSE, SWEEP], ids=["response", "bifurcation"])
def test_a_short_exponent_is_refused_before_the_run(table):
    """G03: lyapunov_time = 1e-6 (fewer re-orthonormalisations than the batch means need) is
    refused by preflight, naming the key and the shortest time that works, instead of
    failing inside lyapunov.from_logs after the work began."""
    sc = scene(table + "lyapunov = true\nlyapunov_time = 1e-6\n")
    name = "response" if table is RESPONSE else "bifurcation"
    with pytest.raises(InputError) as info:
        preflight(sc, sc.model())
    assert info.value.field == f"analysis.{name}.lyapunov_time"
    least = float(str(info.value).split("lyapunov_time >= ")[1].split(";")[0])
    assert least == pytest.approx(12 * 4 * budget.rk4_step(sc), rel=0.05)
    preflight(scene(table + f"lyapunov = true\nlyapunov_time = {least}\n"),
              sc.model())  # the value named passes


def test_a_short_record_is_refused_when_the_exponent_takes_it():
    """Without lyapunov_time the response's exponent runs over its record: a record shorter
    than the exponent needs is named by t_end."""
    sc = scene("[analysis.response]\nt_end = 1e-3\nlyapunov = true\n")
    with pytest.raises(InputError, match=r"analysis\.response\.t_end: the record"):
        preflight(sc, sc.model())


def test_a_continuation_with_a_huge_transient_is_refused_naming_it(tmp_path, capsys):
    """G02: transient = 1e9 before the first forced orbit is refused at once, naming
    analysis.continuation.transient."""
    err = refusal(tmp_path, BRANCH + "transient = 1e9\n", capsys)
    assert "analysis.continuation.transient: the run would take about" in err
    assert "lower analysis.continuation.transient from 1e+09 to" in err


def test_a_continuation_over_long_periods_names_max_points_as_a_whole_number(tmp_path,
                                                                              capsys):
    """G02: omega from 1 to 100 (periods of 40000 RK4 steps, a monodromy matrix of 96 columns
    over each, 100 points) is refused naming max_points, with a whole number that fits."""
    extra = "[analysis.continuation]\nparameter = 'omega'\nstart = 1\nstop = 100\nstep = 1\n"
    err = refusal(tmp_path, extra, capsys)
    assert "analysis.continuation.max_points: the run would take about" in err
    fix = err.split("lower analysis.continuation.max_points from 200 to ")[1].split()[0]
    assert fix.isdigit()
    fits = scene(extra + f"max_points = {fix}\n")
    assert budget.estimate(fits).seconds <= budget.TIME_LIMIT


def test_a_continuation_costs_what_it_does():
    """The forced branch's estimate (points x FORCED_ITERATIONS monodromies over the longest
    period) within a factor 3 of the measured CPU time of the branch on the 1 + 1 + 1
    element L-pipe, omega 14..24 (12 points)."""
    text = forced_l_pipe(1, 1e-4, 14.0) + """[analysis.continuation]
parameter = "omega"
start = 14.0
stop = 24.0
step = 1.0
"""
    sc = parse_scene(tomllib.loads(text), "branch.toml")
    cost = {c.name: c for c in budget.estimate(sc).costs}["continuation"]
    t0 = time.process_time()
    result = run(sc).continuation
    measured = time.process_time() - t0
    assert np.asarray(result.arrays["omega"]).size >= 10
    estimated = cost.seconds - 2 * budget.T_PLOT
    assert measured / 3 < estimated < 3 * measured, (estimated, measured)
