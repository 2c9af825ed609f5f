# SPDX-License-Identifier: MIT
"""Every shipped scene runs in its --reduced variant and writes its summary and plots."""

from __future__ import annotations

import json

import numpy as np
import pytest
from ancfpipe import cli, reduced, scenes
from ancfpipe.scene import load_scene

NAMES = scenes.names()


def test_there_is_a_scene_per_figure():
    figures = {n.split("_")[0].rstrip("abcd") for n in NAMES}
    assert {f"fig{k}" for k in range(2, 15) if k != 3} <= figures  # Fig. 3 is CFD data
    assert {"l_pipe", "table1_empty_l_pipe"} <= set(NAMES)
    for name in NAMES:
        scene = load_scene(scenes.path(name))
        assert scene.title and scene.description and scene.analyses, name


def test_reduce_keeps_the_mesh_and_cuts_the_cost():
    scene = load_scene(scenes.path("fig8a_u5_d0001"))
    small = reduced.reduce(scene)
    a, b = scene.analyses["bifurcation"], small.analyses["bifurcation"]
    assert b.values().tolist() == [a.start, 0.5 * (a.start + a.stop), a.stop]
    assert b.samples <= reduced.REDUCED_SAMPLES and b.t_transient <= reduced.REDUCED_TRANSIENT
    assert small.pipe_given is scene.pipe_given and small.supports == scene.supports
    resp = reduced.reduce(load_scene(scenes.path("l_pipe"))).analyses["response"]
    assert resp.t_end == reduced.REDUCED_T_END
    assert resp.record_from == pytest.approx(40.0 / 60.0 * reduced.REDUCED_T_END)


@pytest.mark.parametrize("name", NAMES)
def test_scene_runs_reduced(tmp_path, name):
    out = tmp_path / name
    assert cli.main(["run", str(scenes.path(name)), "-o", str(out), "--reduced", "-q"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    scene = load_scene(scenes.path(name))
    assert list(summary["analyses"]) == list(scene.analyses)
    assert summary["reduced"] is True
    pngs = [f for f in summary["files"] if f.endswith(".png")]
    assert pngs, "no plot written"
    for f in summary["files"]:
        assert (out / f).stat().st_size > 0, f
    for name_, result in summary["analyses"].items():
        assert (out / f"{name_}.npz").is_file()
        if name_ == "bifurcation":
            assert len(result["values"]) == 3 and all(result["samples"])
        if name_ == "response" and scene.excitation is not None:
            with np.load(out / "response.npz") as data:  # sampled once per forcing period
                assert data["poincare"].shape[0] >= 1
