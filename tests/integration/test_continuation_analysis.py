# SPDX-License-Identifier: MIT
"""[analysis.continuation] on a reduced L-pipe (2 + 2 + 2 elements, a short branch)."""

from __future__ import annotations

import math

import ancfpipe
import numpy as np
import pytest
import tomllib
from ancfpipe import eigen
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene
from cases import COARSE_L_GEOMETRY, l_geometry

SCENE = """
""" + COARSE_L_GEOMETRY + """[parameters]
beta = 0.5
Pi0 = 1e4
[numerics]
error_estimate = true
[analysis.continuation]
u_max = 9.0
u_stop = 7.6
max_points = 8
eps = [0.2, 0.4]
"""


def test_reduced_branch_from_the_hopf_point(tmp_path):
    """The branch starts at the eigen analysis' u_cr (to the scan's 1e-6 bracket) with period
    2 pi / omega_cr; the Hopf fit of the two small cycles extrapolates to both within 1e-3
    (supercritical: above u_cr and stable); a point lands on u_stop = 7.6 exactly; every
    point has the trivial multiplier at 1 within 1e-6 (exact monodromy of the RK4 map) and
    is stable; the branch plot and the multiplier plot are written."""
    path = tmp_path / "cont.toml"
    path.write_text(SCENE)
    scene = ancfpipe.load(path)
    res = scene.run(tmp_path / "out").continuation
    st = eigen.stability(scene.model(), u_max=9.0, tol=1e-6)
    assert res.u_cr == pytest.approx(st.u_cr, abs=2e-6)
    # the error entry: the points' Newton tolerance and the Hopf bracket always; with the
    # switch the last point shot again at twice the steps (measured: amplitude 9.0e-9, the
    # Newton tolerance 1e-8 of the points; period 1.8e-11: RK4 at 0.8 of its limit)
    err = res.error
    assert err["newton_tol"] == 1e-8 and err["hopf_bracket"] == 1e-6
    assert 0.0 < err["amplitude"] < 1e-7 and 0.0 <= err["period"] < 1e-9
    s = res.summary
    assert s["period_cr"] == pytest.approx(2 * math.pi / st.omega_cr, rel=1e-9)
    assert abs(s["hopf"]["u0"] - res.u_cr) < 1e-3
    assert abs(s["hopf"]["T0"] - s["period_cr"]) < 1e-3
    assert s["hopf"]["criticality"] == "supercritical"
    assert np.any(np.abs(res.u - 7.6) < 1e-9) and res.u.max() > 7.6
    assert s["stop_reason"] == "u_stop = 7.6 reached"
    assert np.all(res.stable) and res.bifurcations == []
    for mu in res.multipliers:
        assert np.abs(mu - 1.0).min() < 1e-6
        assert np.sort(np.abs(mu))[-2] <= 1.0 + 1e-6  # the rest on or inside the circle
    assert np.all(np.diff(res.amplitude[np.argsort(res.u)]) > 0)  # grows with u
    names = sorted(p.name for p in res.files)
    assert names == ["continuation.png", "continuation_multipliers.png"]


def test_refused_with_an_excitation():
    with pytest.raises(InputError) as info:
        parse_scene(__import__("tomllib").loads(
            SCENE + '[excitation]\nd0 = 0.01\nomega = 17.5\n'))
    assert info.value.field.startswith("analysis.continuation")


FORCED = """
""" + l_geometry(1) + """[parameters]
beta = 0.5
Pi0 = 1e4
u = 5
[excitation]
d0 = 1e-4
omega = 14.0
[analysis.continuation]
parameter = "omega"
start = 14.0
stop = 24.0
step = 1.0
"""


def test_forced_branch_in_omega_from_a_scene(tmp_path):
    """parameter = "omega" continues the scene's forced response: the same branch as
    continuation.forced_branch called directly (amplitudes to 1e-12), from omega = 14 to
    24 exactly, stable and without bifurcations at this weak forcing (the linear response:
    tests/unit/test_forced_continuation.py); summary, arrays and both plots written."""
    from ancfpipe.continuation import forced_branch
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.statics import continuation as static_path
    from ancfpipe.supports import Support

    path = tmp_path / "forced.toml"
    path.write_text(FORCED)
    scene = ancfpipe.load(path)
    res = scene.run(tmp_path / "out").continuation
    s = res.summary
    assert s["parameter"] == "omega" and s["stop_reason"] == "omega = 24 reached"
    assert s["bifurcations"] == [] and all(p["stable"] for p in s["points"])
    # without numerics.error_estimate: the points' Newton tolerance, no temporal estimate
    assert s["error"]["newton_tol"] == 1e-9 and s["error"]["bifurcation_test"].startswith(
        "none: no bifurcation located")
    assert s["error"]["amplitude"].startswith("not estimated")
    omega = res.arrays["omega"]
    assert omega[0] == 14.0 and omega[-1] == pytest.approx(24.0, abs=1e-12)
    assert np.diff(omega).min() > 1e-3  # G13: no second point a round-off before 24
    m = Model(paper_l_pipe(1), (Support(0, "clamped"),),
              Parameters(u=5.0, beta=0.5, Pi0=1e4, d0=1e-4, omega=14.0), flow=True, base=True)
    q = static_path(m, [5.0]).q[0][m.free]
    direct = forced_branch(m, q, 14.0, 24.0, 1.0)
    assert np.allclose(res.amplitude, [p.amplitude for p in direct.points], rtol=1e-12)
    assert sorted(p.name for p in res.files) == ["continuation.png",
                                                 "continuation_multipliers.png"]


@pytest.mark.parametrize("extra, key", [
    ('u_stop = 8.0\n', "u_stop"),          # a key of the u continuation
    ('step = 0.0\n', "step"),               # must be > 0
])
def test_forced_branch_keys_are_checked(extra, key):
    text = FORCED.replace("step = 1.0\n", "") + extra
    if key == "u_stop":
        text += "step = 1.0\n"
    with pytest.raises(InputError) as info:
        parse_scene(__import__("tomllib").loads(text))
    assert info.value.field == f"analysis.continuation.{key}"


def test_forced_branch_needs_an_excitation():
    text = FORCED.replace("[excitation]\nd0 = 1e-4\nomega = 14.0\n", "")
    with pytest.raises(InputError) as info:
        parse_scene(__import__("tomllib").loads(text))
    assert info.value.field == "analysis.continuation.parameter"


def test_a_u_stop_below_the_hopf_point_is_refused_before_the_cycles(tmp_path):
    """G09 (issue 16): u_stop = 5 below u_cr (7.41) gave two cycles above 7.4 and exit 0,
    saying it followed the cycle "to u = 5"; now the key is named with the bound, before any
    cycle is shot (limit_cycle_branch refuses it at once)."""
    from ancfpipe.continuation import limit_cycle_branch

    path = tmp_path / "cont.toml"
    path.write_text(SCENE.replace("u_stop = 7.6", "u_stop = 5.0"))
    scene = ancfpipe.load(path)
    with pytest.raises(InputError) as info:
        scene.run()
    assert info.value.field == "analysis.continuation.u_stop"
    assert "5 is not above the Hopf point u_cr = 7.5" in str(info.value)
    with pytest.raises(InputError, match="give u_stop > 7.4"):
        limit_cycle_branch(scene.model(), 7.4, 11.4, u_stop=7.4)


def test_a_forced_step_beyond_the_range_is_refused(tmp_path):
    """G12 (issue 16): step = 1e6 on omega 14..24 gave a one-point branch and exit 0."""
    path = tmp_path / "forced.toml"
    path.write_text(FORCED.replace("step = 1.0", "step = 1e6"))
    with pytest.raises(InputError) as info:
        ancfpipe.load(path).run()
    assert info.value.field == "analysis.continuation.step"
    assert "1e+06 is larger than the omega range |stop - start| = 10" in str(info.value)


def test_first_cycles_too_large_name_eps(tmp_path):
    """G11 (issue 16): eps = [5, 10] failed with "blew up ... (a longer transient)", a key the
    u branch refuses; the failure now names analysis.continuation.eps."""
    from ancfpipe.errors import ComputationError

    path = tmp_path / "cont.toml"
    path.write_text(SCENE.replace("eps = [0.2, 0.4]", "eps = [5.0, 10.0]"))
    with pytest.raises(ComputationError) as info:
        ancfpipe.load(path).run()
    text = str(info.value)
    assert "no limit cycle found at the amplitude 5 along the critical eigenvector" in text
    assert "give smaller, increasing analysis.continuation.eps" in text
    assert "transient" not in text.split("...")[-1]


SHORT = FORCED.replace("stop = 24.0\nstep = 1.0", "stop = 15.0\nstep = 0.5")


def test_the_continuation_tolerance_is_its_own_key_and_reaches_every_point(tmp_path):
    """G14: analysis.continuation.tol is the Newton tolerance of every point (the summary's
    error.newton_tol), 1e-9 by default for the forced branch; the statics' newton_tol is
    not it; the summary says the branch is shot on the RK4 map."""
    for extra, tol in (("", 1e-9), ("tol = 1e-6\n", 1e-6)):
        path = tmp_path / f"forced{len(extra)}.toml"
        path.write_text(SHORT + extra)
        res = ancfpipe.load(path).run().continuation
        assert res.error["newton_tol"] == tol and res.summary["integrator"] == "rk4"
    with pytest.raises(InputError, match=r"analysis.continuation.tol: must be in \(0, 0.01\)"):
        parse_scene(tomllib.loads(SHORT + "tol = 0.5\n"))


@pytest.mark.parametrize("numerics", ['integrator = "genalpha"',
                                      'integrator = "genalpha"\ntolerance = 1e-3'])
def test_an_integrator_only_a_continuation_would_read_is_refused(numerics):
    """G14: a continuation shoots on the RK4 map: numerics.integrator (and tolerance) in a
    scene whose only time-stepping analysis is a continuation is refused, naming the key;
    with a response beside it the key is read (by the response) and accepted."""
    text = SHORT.replace("[analysis.continuation]", f"[numerics]\n{numerics}\n"
                          "[analysis.continuation]")
    with pytest.raises(InputError, match=r"numerics.integrator: is read by no analysis"):
        parse_scene(tomllib.loads(text))
    with_response = text + "[analysis.response]\nt_end = 1.0\n"
    assert parse_scene(tomllib.loads(with_response)).numerics.integrator == "genalpha"
