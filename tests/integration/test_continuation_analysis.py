# SPDX-License-Identifier: MIT
"""[analysis.continuation] on a reduced L-pipe (2 + 2 + 2 elements, a short branch)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ancfpipe
from ancfpipe import eigen
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene
from cases import COARSE_L_GEOMETRY

SCENE = """
""" + COARSE_L_GEOMETRY + """[parameters]
beta = 0.5
Pi0 = 1e4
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
    s = res.summary
    assert s["period_cr"] == pytest.approx(2 * math.pi / st.omega_cr, rel=1e-9)
    assert abs(s["hopf"]["u0"] - res.u_cr) < 1e-3
    assert abs(s["hopf"]["T0"] - s["period_cr"]) < 1e-3
    assert s["hopf"]["criticality"] == "supercritical"
    assert np.any(np.abs(res.u - 7.6) < 1e-9) and res.u.max() > 7.6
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
