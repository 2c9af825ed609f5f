# SPDX-License-Identifier: MIT
"""Issue 16, F02d: the paper's L-pipe at Pi0 = 1e8. On 12 elements its static path folds four
times before u = 8 (where it stopped, calling it "a fold or divergence point"); on 24 and 48
elements it has no fold. The statics follow it through the folds and the summary says they are
the coarse mesh's (docs/model.md, "Static continuation")."""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import cli, scenes, statics
from ancfpipe.analyses.static import mesh_verdicts
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.static_arclength import Fold
from ancfpipe.steady import tip_reference
from ancfpipe.supports import Support

#: Where the 12-element path turns (u) and whither (-1: to lower u), in path order.
FOLDS_12 = [(7.2117456649, -1), (7.1149572301, 1), (7.9502886402, -1), (7.8572054479, 1)]
#: Tip displacements at u = 8 (the issue's 24 and 48 elements; 48 by statics.path, 2.4 s).
TIP_24 = np.array([-1.222626846070253, 0.03375214805597471])
TIP_48 = np.array([-1.217012311561095, 0.028316011825024634])


def l_pipe(per_segment: int) -> Model:
    return Model(paper_l_pipe(per_segment), (Support(0, "clamped"),),
                 Parameters(beta=0.5, Pi0=1e8), flow=True)


@lru_cache(maxsize=None)
def path_12():
    m = l_pipe(4)
    return m, statics.path(m, [7.0, 8.0])


def tip(model: Model, q: np.ndarray) -> np.ndarray:
    return model.tip(q) - tip_reference(model)


def test_f02d_the_12_element_path_passes_four_folds_to_u8():
    m, path = path_12()
    assert [(f.turns_to, f.index) for f in path.folds] == [(-1, 0), (1, 1), (-1, 2), (1, 3)]
    for fold, (u, _) in zip(path.folds, FOLDS_12):
        assert fold.u_error <= 1e-11
        assert fold.u == pytest.approx(u, abs=1e-9)  # reproducible far below 1e-9
    assert path.branch.tolist() == [0, 4]  # u = 7 before the folds, u = 8 after all four
    assert path.branch_points == ()
    assert np.all(path.relative <= 1e-10)
    t8 = tip(m, path.q[1])
    assert t8 == pytest.approx([-1.275027, 0.097916], abs=1e-5)
    # A coarse approximation of the finer meshes' equilibrium, no other branch: 0.09 from the
    # 48-element tip, which Richardson's estimate from 12 and 24 elements (order 2) covers.
    true_error = np.abs(t8 - TIP_48)
    assert np.all(true_error <= 4.0 / 3.0 * np.abs(t8 - TIP_24))
    assert np.all(true_error >= 0.05)


def test_f02d_the_24_element_path_has_no_fold():
    m = l_pipe(8)
    path = statics.path(m, [8.0])
    assert path.folds == () and path.branch.tolist() == [0]
    assert tip(m, path.q[0]) == pytest.approx(TIP_24, abs=1e-7)
    assert tip(m, path.q[0]) == pytest.approx([-1.2226, 0.0338], abs=5e-5)  # the issue's


def test_f02d_folds_are_turning_points_not_branch_points():
    """At each located fold K is singular to round-off (relative smallest singular value
    1e-17 against 1e-10 at u = 7 and 8: Pi0 = 1e8 makes it stiff) while [K, dR/du] keeps full
    rank: dR/du is not in K's range, so a fold, not a pitchfork."""
    m, path = path_12()

    def conditions(u, q):
        at = m.at(u=u)
        K = at.static_tangent(q[m.free])
        s = np.linalg.svd(K, compute_uv=False)
        b = np.linalg.svd(np.column_stack([K, at.static_du(q[m.free])]), compute_uv=False)
        return s[-1] / s[0], b[-1] / b[0]

    regular = min(conditions(u, q)[0] for u, q in zip(path.u, path.q))
    assert regular >= 1e-11
    for fold in path.folds:
        k, bordered = conditions(fold.u, fold.q)
        assert k <= 1e-6 * regular
        assert bordered >= 0.5 * regular


@pytest.mark.slow  # 6 s: the 12-element path twice and the 24-element one twice
def test_f02d_summary_names_the_folds_as_artefacts_of_the_mesh(tmp_path, capsys):
    """With the refined mesh (24 elements) of numerics.error_estimate, every fold is "not on
    the refined mesh"; the tip's error estimate covers the distance to 48 elements."""
    text = Path(scenes.path("l_pipe")).read_text()
    for old, new in (("Pi0 = 1e4", "Pi0 = 1e8"),
                     ("u = [1.0, 3.0, 5.0, 8.0, 10.0, 12.0]", "u = [8.0]\n\n[numerics]\n"
                                                             "error_estimate = true")):
        assert old in text
        text = text.replace(old, new)
    scene = tmp_path / "f02d.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", os.fspath(scene), "--no-plots", "--analyses", "static", "-o",
                     os.fspath(out)]) == 0
    capsys.readouterr()
    static = json.loads((out / "summary.json").read_text())["analyses"]["static"]
    assert static["branch"] == [4] and static["branch_points"] == []
    assert [f["u"] for f in static["folds"]] == pytest.approx([u for u, _ in FOLDS_12],
                                                              abs=1e-9)
    assert [f["turns_to"] for f in static["folds"]] == ["lower u", "higher u"] * 2
    for fold in static["folds"]:
        assert fold["refined_u"] is None
        assert fold["mesh"].startswith("not on the refined mesh (24 elements): a "
                                       "discretisation artefact of the 12-element mesh")
        assert "use more elements" in fold["mesh"]
    assert static["tip_displacement"][0] == pytest.approx([-1.275027, 0.097916], abs=1e-5)
    estimate = np.array(static["error"]["tip_discretisation"][0])
    assert np.all(np.abs(np.array(static["tip_displacement"][0]) - TIP_48) <= estimate)


def test_mesh_verdicts_pair_the_folds_that_turn_the_same_way():
    """A refined fold within 1 in u turning the same way is the coarse one moved; each is
    used once; none such: an artefact."""
    def fold(u, turns_to, index=0):
        return Fold(u, np.zeros(1), turns_to, 1e-12, index)

    coarse = [fold(5.0, -1, 0), fold(4.6, 1, 1), fold(5.4, -1, 2), fold(9.0, -1, 3)]
    fine = [fold(5.3, -1), fold(4.3, 1), fold(5.2, 1)]
    verdicts = mesh_verdicts(coarse, fine, 12)
    assert [v["refined_u"] for v in verdicts] == [5.3, 4.3, None, None]
    assert verdicts[0]["mesh"] == "moves with the mesh: at u = 5 on 12 elements, 5.3 on 24"
    assert verdicts[2]["mesh"].startswith("not on the refined mesh (24 elements)")


@pytest.mark.slow  # 7 s: 1000 arclength steps, the path back to u = 0
def test_a_path_that_turns_back_for_good_names_its_folds(capsys, tmp_path):
    """On 6 elements the Pi0 = 1e8 path folds at u = 5.194 and 5.141, passes a branch point
    near u = 5.84 and, past a third fold near u = 6.0 (6.0125 or 6.0337: the branch taken
    at the branch point depends on the steps), goes back to u = 0, where the residual is
    even in u (the rest would mirror it): u = 8 is never reached. Exit 1, the folds located,
    and the fix."""
    text = Path(scenes.path("l_pipe")).read_text()
    for old, new in (("Pi0 = 1e4", "Pi0 = 1e8"), ("elements = 4 }", "elements = 2 }"),
                     ("u = [1.0, 3.0, 5.0, 8.0, 10.0, 12.0]", "u = [8.0]")):
        assert old in text
        text = text.replace(old, new)
    scene = tmp_path / "six.toml"
    scene.write_text(text)
    code = cli.main(["run", os.fspath(scene), "--no-plots", "--analyses", "static", "-o",
                     os.fspath(tmp_path / "out")])
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 1 and "computation failed" in line
    assert ("turns back at the folds u = 5.19398 (turning to lower u), u = 5.14093 (turning "
            "to higher u), u = 6.0") in line
    assert "(turning to lower u) and comes back to u = 0" in line
    assert "the equilibria at u = 8 do not exist on this branch (it passed branch points" in line
    assert "ask for u below 5.19398 (the first fold)" in line and "more elements" in line
