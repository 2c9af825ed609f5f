# SPDX-License-Identifier: MIT
"""Every point of a bifurcation sweep classified (sweep_point.point_class): the coarse
L-pipe (1 + 1 + 1 elements) at u = 5, d0 = 0.05, four omegas, each class with its evidence;
checkpoints keep the class, and checkpoints written without one are computed again on
resume."""

from __future__ import annotations

import ancfpipe
import numpy as np
from ancfpipe.analyses.bifurcation import _sweep_settings
from cases import l_geometry

SCENE = """
""" + l_geometry(1) + """[parameters]
beta = 0.5
Pi0 = 1e4
u = 5
[excitation]
d0 = 0.05
omega = 20.0
[analysis.bifurcation]
parameter = "omega"
start = 20.0
stop = 80.0
step = 25.0
t_transient = 50.0
samples = 40
"""


def _run(tmp_path, extra=""):
    path = tmp_path / "sweep.toml"
    path.write_text(SCENE + extra)
    scene = ancfpipe.load(path)
    return scene, scene.run(tmp_path / "out").bifurcation


def test_every_point_is_classified_with_its_evidence(tmp_path):
    """omega = 20, 45, 70, 80 (the last value is stop): period-1 (one Poincare cluster, spread
    below 1e-9 of the motion), period-2 (two clusters; the sample sequence's line at
    omega / 2 = 22.5 within its resolution omega / 40), period-1, chaotic (no recurrence up
    to 8, incommensurate lines, exponent 5.2 +- 0.8 > 0 beyond its 95 % interval); the
    periodic ones have a negative exponent beyond their interval. summary.json counts the
    classes; the plot coloured by class and the Poincare maps of poincare_at are written."""
    _, res = _run(tmp_path, "lyapunov = true\nlyapunov_time = 20.0\n"
                            "poincare_at = [45.0, 70.0]\n")
    s = res.summary
    assert res.values.tolist() == [20.0, 45.0, 70.0, 80.0]
    got = [c["class"] for c in s["classes"]]
    assert got == ["period-1", "period-2", "period-1", "chaotic"]
    assert s["class_counts"] == {"chaotic": 1, "period-1": 2, "period-2": 1}
    assert res.arrays["classes"].tolist() == got
    one, two, _, chaos = s["classes"]
    assert one["clusters"] == 1 and one["spread"] < 1e-9
    assert two["clusters"] == 2 and abs(two["lines"][0] - 22.5) < 45.0 / 40
    assert two["commensurate"] is True and chaos["commensurate"] is False
    assert chaos["clusters"] is None
    for c in (one, two):
        assert c["exponent"] + c["half_width"] < 0
    assert chaos["exponent"] - chaos["half_width"] > 0
    assert all(c["source"] == "computed" for c in s["classes"])
    assert sorted(p.name for p in res.files) == ["bifurcation.png",
                                                 "bifurcation_poincare.png"]


def test_checkpoints_keep_the_class_and_old_ones_are_computed_again(tmp_path):
    """Without the exponent the sweep key is the one a sweep had before the classification
    existed (no lyapunov keys hashed), so its checkpoints resume. A rerun loads every class
    from the checkpoints (nothing recomputed: the point files are untouched); with the
    class removed from the files (as written before), the rerun computes those points
    again (the files rewritten, with their class) and finds the same classes; the chaotic
    point stays unresolved (no exponent), its reason naming analysis.bifurcation.lyapunov."""
    scene, res = _run(tmp_path)
    a = scene.analyses["bifurcation"]
    assert "lyapunov" not in _sweep_settings(scene, scene.model(), a, (0.0, 0.001))["analysis"]
    first = [c["class"] for c in res.summary["classes"]]
    assert first == ["period-1", "period-2", "period-1", "unresolved"]
    assert "analysis.bifurcation.lyapunov" in res.summary["classes"][3]["reason"]
    folder = tmp_path / "out" / ".sweep-bifurcation"
    files = sorted(folder.glob("*/point_*.npz"))
    assert len(files) == 4
    stamps = [f.stat().st_mtime_ns for f in files]
    _, again = _run(tmp_path)
    assert [c["class"] for c in again.summary["classes"]] == first
    assert [f.stat().st_mtime_ns for f in files] == stamps
    for f in files[:2]:  # as a checkpoint written before the class existed
        with np.load(f) as data:
            arrays = {k: data[k] for k in data.files if k != "info"}
        np.savez(f, **arrays)
    stamps = [f.stat().st_mtime_ns for f in files]
    _, old = _run(tmp_path)
    classes = old.summary["classes"]
    assert [c["source"] for c in classes] == ["computed"] * 4
    assert [c["class"] for c in classes] == first
    assert "analysis.bifurcation.lyapunov" in classes[3]["reason"]
    after = [f.stat().st_mtime_ns for f in files]
    assert after[:2] != stamps[:2] and after[2:] == stamps[2:]  # only those two recomputed
    for f in files:
        with np.load(f) as data:
            assert "info" in data.files
    np.testing.assert_array_equal(np.concatenate(old.samples), np.concatenate(res.samples))


def test_sweep_error_estimate_is_the_samples_temporal_error(tmp_path):
    """numerics.error_estimate: the samples' error at the largest periodic omega (70 here),
    by the runs at the sweep's dt and dt / 2, against the true error of the dt run (a run at
    dt / 4 as the reference, RK4: its own error is 16 times smaller). Measured on this
    3-element pipe: estimate 9.2e-4, true 9.0e-4 (RK4 at 0.8 of its limit is not accurate
    to more than 1e-3 here: the estimate shows it)."""
    import dataclasses

    from ancfpipe.analyses.sweep_point import PointSpec, sweep_point

    scene, res = _run(tmp_path, "[numerics]\nerror_estimate = true\n")
    err = res.summary["error"]
    assert err["at"] == 70.0
    spy = {}
    import ancfpipe.analyses as an

    model = scene.model()
    q = an.common.equilibrium(scene, model, 5.0, None)[model.free]
    base = PointSpec(token="t", pipe=model.pipe, supports=tuple(model.supports),
                        params=model.params, flow=model.flow, base=model.base,
                        gauss_points=model.gauss_points, analysis=scene.analyses["bifurcation"],
                        numerics=scene.numerics,
                        perturb=an.bifurcation._sweep_perturbation(scene, model),
                        q_eq=q)
    warm = None
    for v in (20.0, 45.0):  # the state the sweep hands to omega = 70
        _, warm = sweep_point(base, v, warm)
    for k, dt in enumerate((err["dt"], err["dt"] / 4)):
        sp = dataclasses.replace(base, numerics=dataclasses.replace(scene.numerics, dt=dt),
                                 token=f"t{k}")
        spy[k] = np.asarray(sweep_point(sp, 70.0, warm)[0])
    true = float(np.abs(spy[0] - spy[1]).max())
    assert true > 1e-5  # a real error, not round-off
    assert 1 / 3 <= err["samples"] / true <= 3, (err["samples"], true)
