# SPDX-License-Identifier: MIT
"""Error entries that never overstate (issue 16): a tolerance sweep reports every value's own
estimate, not a fixed sentence (G04); a tolerance not met is told what is true of the case
(G05); a genalpha response says why its tip extremes carry no number and labels a chaotic
motion's numbers as spreads (G06); a record too short to classify says so, without a NumPy
warning (G25)."""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import pytest
import tomllib
from ancfpipe import cli, dynamics, scenes
from ancfpipe.errors import InputError
from ancfpipe.results import run
from ancfpipe.scene import parse_scene
from ancfpipe.stepping import Options
from cases import COARSE_L_GEOMETRY, forced_l_pipe

SWEEP = forced_l_pipe(1, 0.05, 45.0) + """[numerics]
integrator = "genalpha"
tolerance = TOL
[analysis.bifurcation]
parameter = "omega"
start = 45.0
stop = 80.0
step = 35.0
t_transient = 20.0
samples = 20
"""


def sweep(tolerance: float):
    text = SWEEP.replace("TOL", repr(tolerance))
    return run(parse_scene(tomllib.loads(text), "sweep.toml")).bifurcation


@pytest.mark.slow
def test_a_tolerance_sweep_reports_each_values_estimate_honestly():
    """G04: the coarse L-pipe at omega = 45 (period-2) and 80 (no recurrence) with genalpha at
    tolerance 1e-3. The entry holds each value's own estimate; the worst periodic one is the
    error (its absolute form within a factor 3 of the true error against the same sweep at
    tolerance 1e-5), whether the tolerance is met follows from the numbers, and the other
    value's estimate is a spread, not an error."""
    res = sweep(1e-3)
    err = res.summary["error"]
    classes = [c["class"] for c in res.summary["classes"]]
    assert classes[0] == "period-2" and classes[1] != "period-1"
    assert "meets numerics.tolerance" not in json.dumps(err)
    per = err["per_value"]
    assert [p["omega"] for p in per] == [45.0, 80.0]
    assert err["at"] == 45.0 and err["samples_relative"] == per[0]["estimate"]
    assert err["tolerance_met"] == (per[0]["estimate"] <= 1e-3)
    assert err["spread_at"] == [80.0] and err["spread"] == per[1]["estimate"]
    ref = sweep(1e-5)
    true = float(np.abs(res.samples[0] - ref.samples[0]).max())
    assert true / 3 <= err["samples"] <= 3 * true, (err["samples"], true)


@pytest.mark.slow
def test_a_genalpha_response_says_why_and_labels_chaos():
    """G06, G07: the paper's L-pipe at u = 5, d0 = 0.05, omega = 70.5 (chaotic: a positive
    largest exponent) by genalpha at tolerance 1e-3, window 10..20: the strobe's relative
    error is replaced by what it means; tip_min, tip_max, tip_x_range and frequency are the
    window's statistics and carry their spread, labelled (kind "spread", the note). The
    tip-X range's spread is within a factor 3 of its standard deviation over 24 RK4
    realisations (perturb_tip (0, 0.001 (1 + 1e-4 k)), dt = 2e-4: range 0.5110 +- 0.0072,
    bench/window_report.py, docs/accuracy.md section 2), and the range's distance from their
    mean within 3 spreads (measured: spread 0.0060, range 0.5119)."""
    text = open(scenes.path("fig10c_responses_u5_d005_omega70p5"), encoding="utf-8").read()
    data = tomllib.loads(text)
    data["numerics"] = {"integrator": "genalpha", "tolerance": 1e-3}
    data["analysis"] = {"response": {"t_end": 20.0, "record_from": 10.0,
                                     "perturb_tip": [0.0, 0.001], "lyapunov": True,
                                     "lyapunov_time": 30.0}}
    # 30, not 10: over 10 the exponent's interval (about +-1.3) straddles 0 or not with
    # round-off-level changes of the trajectory (measured 0.35 +- 1.2 and 1.57 +- 1.3 on two
    # builds whose kernels differ only in the order of their sums); over 30: 1.13 +- 0.54
    res = run(parse_scene(data, "chaos.toml")).response
    assert res.classification["class"] == "chaotic"
    err = res.error
    assert err["kind"] == "spread" and "statistics of the window" in err["note"]
    assert "sub-window" in err["spread_how"] and "4 runs" in err["spread_how"]
    assert np.shape(err["tip_min"]) == (2,) and np.shape(err["tip_max"]) == (2,)
    s = res.summary
    rng = s["tip_max"][0] - s["tip_min"][0]
    spread = err["tip_x_range"] * rng  # relative to the range, as the errors
    sigma, mean = 0.0072, 0.5110  # 24 RK4 realisations (docs/accuracy.md, section 2)
    assert sigma / 3 <= spread <= 3 * sigma, spread
    assert abs(rng - mean) <= 3 * spread, (rng, spread)
    assert isinstance(err["strobe"], str) and err["strobe"].startswith("meaningless")
    # G05: not met, and the chaos explanation is given because the class is chaotic
    assert err["tolerance_met"] is False
    assert "NOT met" in err["how"] and "the motion is chaotic (classification)" in err["how"]
    assert err["max"] == max(err["tip_x_range"], err["frequency"])


def test_an_unforced_genalpha_response_has_no_strobe_number():
    """An unforced tolerance run has no stroboscopic samples: ``strobe`` says so (it was 0.0)."""
    text = open(scenes.path("l_pipe"), encoding="utf-8").read()
    data = tomllib.loads(text)
    data["numerics"] = {"integrator": "genalpha", "tolerance": 1e-3}
    data["analysis"] = {"response": {"t_end": 5.0, "perturb_tip": [0.0, 0.001]}}
    err = run(parse_scene(data, "u8.toml")).response.error
    assert err["strobe"].startswith("none: the motion is not forced")
    assert isinstance(err["tip_x_range"], float) and isinstance(err["frequency"], float)


def test_a_reduced_sweep_says_its_record_is_too_short(tmp_path, capsys):
    """G25: --reduced keeps 2 samples per value: each value is unresolved because 2 samples
    cannot test a recurrence (not for want of an exponent), and NumPy warns of nothing."""
    out = tmp_path / "out"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = cli.main(["run", os.fspath(scenes.path("fig8a_u5_d0001")), "--reduced",
                         "--json", "--no-plots", "-q", "-o", os.fspath(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "RuntimeWarning" not in captured.err
    summary = json.loads(captured.out)
    for c in summary["analyses"]["bifurcation"]["classes"]:
        assert c["class"] == "unresolved"
        assert c["reason"].startswith("2 samples are too few to test a recurrence"), c
        assert "Lyapunov" not in c["reason"]


@pytest.mark.parametrize("n", [1, 2, 3])
def test_spectral_lines_of_a_tiny_record_are_none(n):
    from ancfpipe.spectra import spectral_lines

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert spectral_lines(np.arange(float(n)), 0.1) == []


TRANSIENT = COARSE_L_GEOMETRY + """[parameters]
beta = 0.5
Pi0 = 1e4
u = 8.0
[numerics]
integrator = "genalpha"
tolerance = TOL
[analysis.response]
t_end = 10.0
record_from = 5.0
perturb_tip = [0.0, 0.001]
"""


def test_a_periodic_transient_not_meeting_its_tolerance_is_told_so():
    """G05: the coarse L-pipe's growing flutter at u = 8 (window 5..10, periodic: its two
    runs converge) at tolerance 1e-3. The estimate falls 0.012 -> 0.009 -> 0.0046 over the
    retries but stays above the tolerance: the message gives the reached estimate and says
    the runs converge; nothing blames chaos (the class is not chaotic)."""
    res = run(parse_scene(tomllib.loads(TRANSIENT.replace("TOL", "1e-3")), "u8.toml")).response
    err = res.error
    assert res.classification["class"] != "chaotic"
    assert err["tolerance_met"] is False
    assert 3e-3 < err["max"] < 6e-3, err["max"]  # 4.6e-3 measured
    assert f"the estimate reached {err['max']:.2g} after 4 runs" in err["how"], err["how"]
    assert "0.012 -> 0.009 -> 0.0046" in err["how"] and "the runs converge" in err["how"]
    assert "chaotic" not in err["how"]


def test_a_met_tolerance_says_so():
    """The same transient at tolerance 1e-2: met (estimate 2.2e-3 measured), no message."""
    res = run(parse_scene(tomllib.loads(TRANSIENT.replace("TOL", "1e-2")), "u8.toml")).response
    assert res.error["tolerance_met"] is True and res.error["max"] <= 1e-2
    assert "NOT met" not in res.error["how"]


@pytest.mark.parametrize("tolerance", [1e-12, 5e-9])
def test_a_tolerance_below_round_off_is_refused_before_any_work(tmp_path, capsys, tolerance):
    """G05: tolerance = 1e-12 ran 36 s to reach 1.9e-9. Below 1e-8 it is refused at once by
    the scene parser (exit 2, one line naming numerics.tolerance and what to do), and by
    dynamics.simulate through the library."""
    scene = tmp_path / "tight.toml"
    scene.write_text(TRANSIENT.replace("TOL", repr(tolerance)), encoding="utf-8")
    code = cli.main(["run", os.fspath(scene), "--no-plots", "-q", "-o",
                     os.fspath(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "numerics.tolerance" in err[0] and "[1e-08, 1)" in err[0], err[0]
    assert "round-off" in err[0] and "RK4" in err[0], err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
    scene_ = parse_scene(tomllib.loads(TRANSIENT.replace("TOL", "1e-3")), "u8.toml")
    model = scene_.model()
    y0 = np.zeros(2 * model.n_free)
    with pytest.raises(InputError, match="numerics.tolerance") as info:
        dynamics.simulate(model, y0, 1.0, Options(method="genalpha", tolerance=tolerance))
    assert "[1e-08, 1)" in str(info.value)
