# SPDX-License-Identifier: MIT
"""The two-parameter atlas ([analysis.atlas], issue 18 item 2) of the paper's L-pipe at
d0 = 0.05, on the coarse 1 + 1 + 1-element mesh (each point about a second): a 3 x 3
(omega, u) grid whose u = 5 row equals, sample for sample, the one-parameter
[analysis.bifurcation] sweep of the same settings run independently as one chunk; a d0 axis
and a u axis against the same sweep's cold and warm points; a run interrupted part-way
resumes computing only the missing points, with identical arrays; bad keys are refused
naming the key."""

from __future__ import annotations

import concurrent.futures as cf
import json
import math

import numpy as np
import pytest
import tomllib
from ancfpipe import budget
from ancfpipe import pool as pool_module
from ancfpipe.analyses import atlas, bifurcation
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene
from cases import forced_l_pipe

POINT = "t_transient = 50.0\nsamples = 40\n"
ATLAS = """[analysis.atlas]
x = "omega"
x_start = 20.0
x_stop = 80.0
x_step = 30.0
y = "u"
y_start = 4.0
y_stop = 6.0
y_step = 1.0
""" + POINT
SWEEP = """[analysis.bifurcation]
parameter = "omega"
start = 20.0
stop = 80.0
step = 30.0
""" + POINT


def atlas_table(x: str, xs: tuple, y: str, ys: tuple) -> str:
    """An [analysis.atlas] of x over xs = (start, stop, step) by y over ys, POINT settings."""
    keys = [f'{x!r}'.replace("'", '"')] + [repr(v) for v in xs]
    keys += [f'{y!r}'.replace("'", '"')] + [repr(v) for v in ys]
    names = ["x", "x_start", "x_stop", "x_step", "y", "y_start", "y_stop", "y_step"]
    return "[analysis.atlas]\n" + "".join(f"{k} = {v}\n" for k, v in zip(names, keys)) + POINT


def scene_of(text: str, per: int = 1, u: float = 5.0):
    return parse_scene(tomllib.loads(forced_l_pipe(per, 0.05, 20.0, u) + text), "atlas.toml")


def one_worker() -> cf.Executor:
    """An executor of one worker: run_sweep then runs every chunk in this process, in order
    (a one-parameter sweep as a single chunk, warm-started throughout)."""
    return cf.ThreadPoolExecutor(max_workers=1)


def sweep_of(scene, tmp_path, name="sweep"):
    """The scene's [analysis.bifurcation] as one chunk: (summary, arrays)."""
    model = scene.model()
    with one_worker() as pool:
        summary, arrays, _ = bifurcation.run(scene, model, scene.analyses["bifurcation"],
                                             tmp_path / name, executor=pool, plot=False)
    flat, off = arrays["samples_flat"], arrays["samples_offsets"]
    return summary, [flat[a:b] for a, b in zip(off[:-1], off[1:])]


def points_of(arrays) -> list[np.ndarray]:
    flat, off = arrays["samples_flat"], arrays["samples_offsets"]
    return [flat[a:b] for a, b in zip(off[:-1], off[1:])]


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """The 3 x 3 atlas run once on the process pool (plots on), with the scene and model."""
    tmp = tmp_path_factory.mktemp("atlas")
    scene = scene_of(ATLAS + SWEEP)
    model = scene.model()
    before = (model.params, model.flow, model.base)
    summary, arrays, pngs = atlas.run(scene, model, scene.analyses["atlas"], tmp / "out")
    assert (model.params, model.flow, model.base) == before  # the scene's model as it was
    return scene, summary, arrays, pngs, tmp


def test_the_u5_row_is_the_one_parameter_sweep(grid, tmp_path):
    """Row u = 5 (omega 20, 50, 80, each warm from its neighbour) against [analysis.bifurcation]
    run through bifurcation.run as one chunk: every sample equal (bit for bit), the same
    classes (period-1, period-1 and, without the exponent, unresolved at omega = 80: no
    recurrence, incommensurate lines, no lattice)."""
    scene, summary, arrays, _, _ = grid
    sweep, samples = sweep_of(scene, tmp_path)
    row = list(summary["y_values"]).index(5.0)
    nx = len(summary["x_values"])
    got = points_of(arrays)[row * nx:(row + 1) * nx]
    assert len(got) == len(samples) == 3
    for a, b in zip(got, samples):
        assert a.shape == b.shape == (40,)
        assert np.array_equal(a, b)
    classes = [c["class"] for c in sweep["classes"]]
    assert arrays["classes"][row].tolist() == classes == ["period-1", "period-1", "unresolved"]
    line = summary["paper_sweeps"]
    assert line == [{"figure": "Fig. 8(c)", "along": "x", "at": {"u": 5.0}, "row": row}]


def test_every_point_has_its_class_evidence_and_amplitude(grid):
    """Per point the class, its evidence (JSON) and the tip-X peak-to-peak; a period-1 point's
    40 strobe samples recur within 1e-9 of its motion, and its peak-to-peak (two periods at
    every step) is at least the samples' own spread; codes as documented; the two PNGs."""
    _, summary, arrays, pngs, _ = grid
    classes, p2p = arrays["classes"], arrays["peak_to_peak"]
    assert classes.shape == p2p.shape == arrays["class_code"].shape == (3, 3)
    assert summary["class_counts"] == {c: int((classes == c).sum()) for c in set(classes.flat)}
    samples = points_of(arrays)
    for k, (name, amp) in enumerate(zip(classes.flat, p2p.flat)):
        ev = json.loads(arrays["evidence"].flat[k])
        assert ev["class"] == name and ev["peak_to_peak"] == amp
        assert ev["omega"] == summary["x_values"][k % 3] and ev["u"] == summary["y_values"][k // 3]
        assert amp >= np.ptp(samples[k]) > 0
        if name == "period-1":
            assert ev["clusters"] == 1 and ev["spread"] < 1e-9 * amp
            assert arrays["class_code"].flat[k] == 1
        else:
            assert arrays["class_code"].flat[k] == atlas.CLASS_CODES[name]
    assert np.isnan(arrays["exponent"]).all()  # no lyapunov
    assert sorted(p.name for p in pngs) == ["atlas_amplitude.png", "atlas_classes.png"]
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_an_interrupted_atlas_resumes_with_identical_arrays(grid, monkeypatch):
    """The same atlas in a fresh folder, in this process, stopped by Ctrl-C (KeyboardInterrupt)
    at its fifth point: four points stay checkpointed; the rerun computes the five missing
    ones only (counted), warm-starting from the checkpointed states, and gives the pool run's
    arrays exactly (rows are chunks, whatever the workers)."""
    scene, _, reference, _, tmp = grid
    calls = []
    real = atlas.classified_point

    def counted(spec, value, warm, stop_at=None):
        calls.append(value)
        if stop_at is not None and len(calls) == stop_at:
            raise KeyboardInterrupt
        return real(spec, value, warm)

    out = tmp / "resume"
    # one core and no executor: run_sweep runs the rows here, in order (an executor given,
    # even of one thread, is always used, and its thread may start the next row's point
    # before the interrupt reaches this one)
    monkeypatch.setattr(pool_module, "workers", lambda: 1)
    monkeypatch.setattr(atlas, "classified_point", lambda *a: counted(*a, stop_at=5))
    with pytest.raises(KeyboardInterrupt):
        atlas.run(scene, scene.model(), scene.analyses["atlas"], out, plot=False)
    folder = next((out / ".sweep-bifurcation").iterdir())
    assert len(list(folder.glob("point_*.npz"))) == 4
    calls.clear()
    monkeypatch.setattr(atlas, "classified_point", counted)
    _, arrays, _ = atlas.run(scene, scene.model(), scene.analyses["atlas"], out, plot=False)
    assert len(calls) == 5
    for key in ("classes", "class_code", "peak_to_peak", "samples_flat", "samples_offsets",
                "evidence", "x_values", "y_values"):
        assert np.array_equal(arrays[key], reference[key]), key


def test_a_d0_axis_and_a_u_axis(tmp_path):
    """x = d0 (one value, 0.05) by y = omega (20, 50): each point starts its row cold, as
    the omega sweep's first value does: omega = 20 equals it bit for bit. x = u (4.5, 5) by
    y = omega (20): the row is the one-chunk u sweep at omega = 20 (the statics continued
    from the neighbour's equilibrium, the motion from its final state): equal bit for bit."""
    d0 = scene_of(atlas_table("d0", (0.05, 0.05, 1.0), "omega", (20.0, 50.0, 30.0))
                  + SWEEP.replace("stop = 80.0", "stop = 20.0"))
    _, arrays, _ = atlas.run(d0, d0.model(), d0.analyses["atlas"], tmp_path / "d0", plot=False)
    _, sweep = sweep_of(d0, tmp_path)
    assert arrays["classes"].shape == (2, 1)
    assert np.array_equal(points_of(arrays)[0], sweep[0])
    assert not np.array_equal(points_of(arrays)[1], sweep[0])  # omega = 50 is another motion
    text = atlas_table("u", (4.5, 5.0, 0.5), "omega", (20.0, 20.0, 1.0))
    sweep_u = SWEEP.replace('"omega"', '"u"').replace("start = 20.0", "start = 4.5").replace(
        "stop = 80.0", "stop = 5.0").replace("step = 30.0", "step = 0.5")
    u = scene_of(text + sweep_u)
    _, arrays, _ = atlas.run(u, u.model(), u.analyses["atlas"], tmp_path / "u", plot=False)
    _, sweep = sweep_of(u, tmp_path, "sweep_u")
    assert [s.size for s in points_of(arrays)] == [s.size for s in sweep] == [40, 40]
    for a, b in zip(points_of(arrays), sweep):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(("change", "field", "words"), [
    (('y = "u"', 'y = "omega"'), "analysis.atlas.y", "same parameter as x = 'omega'"),
    (('x = "omega"', 'x = "beta"'), "analysis.atlas.x", "unknown value 'beta'"),
    (("y_stop = 6.0", "y_stop = 3.0"), "analysis.atlas.y_stop", "empty range"),
    (("x_start = 20.0", "x_start = 0.0"), "analysis.atlas.x_start", "must be > 0"),
    (("y_step = 1.0", "y_step = 0.0"), "analysis.atlas.y_step", "must be in (0, inf)"),
    (("x_step = 30.0", "x_step = 1e-4"), "analysis.atlas.x_step", "at most 100000 points"),
])
def test_bad_keys_are_refused_naming_the_key(change, field, words):
    with pytest.raises(InputError) as info:
        scene_of(ATLAS.replace(*change))
    assert info.value.field == field and words in str(info.value), str(info.value)


def test_an_atlas_needs_an_excitation_and_a_budget():
    """Without [excitation] (no omega, no d0): refused naming analysis.atlas.x. A 200 x 100
    atlas of the 12-element L-pipe (HHT at 40 steps per period, about 0.3 s a point): refused
    by the budget naming x_step, the longer axis's step."""
    text = forced_l_pipe(1, 0.05, 20.0).split("[excitation]")[0] + ATLAS
    with pytest.raises(InputError) as info:
        parse_scene(tomllib.loads(text), "atlas.toml")
    assert info.value.field == "analysis.atlas.x" and "[excitation]" in str(info.value)
    big = scene_of(ATLAS.replace("x_step = 30.0", "x_step = 0.3").replace(
        "y_step = 1.0", "y_step = 0.02") + '[numerics]\nintegrator = "hht"\n', per=4)
    assert budget.estimate(big).seconds > 3600
    with pytest.raises(InputError) as info:
        budget.check(big)
    assert info.value.field == "analysis.atlas.x_step", str(info.value)
    assert math.isfinite(budget.estimate(big).seconds)


def test_the_error_estimate_against_a_finer_step(tmp_path):
    """numerics.error_estimate on a one-point atlas (omega = 50, u = 5, period-1, cold start):
    the samples' error estimate (runs at the atlas's RK4 step h and h / 2, Richardson with
    p = 4) against the true error, the difference from the same point run at h / 4 as a
    one-value [analysis.bifurcation] (error 256 times smaller): within a factor 3 (measured:
    estimate 1.51e-5, true 1.36e-5 at h = 8.0e-4)."""
    grid = atlas_table("omega", (50.0, 50.0, 1.0), "u", (5.0, 5.0, 1.0))
    scene = scene_of(grid + "[numerics]\nerror_estimate = true\n")
    summary, arrays, _ = atlas.run(scene, scene.model(), scene.analyses["atlas"], tmp_path / "a",
                                   plot=False)
    err = summary["error"]
    assert arrays["classes"].tolist() == [["period-1"]] and err["at"] == {"omega": 50.0, "u": 5.0}
    fine = scene_of(SWEEP.replace("start = 20.0", "start = 50.0").replace("stop = 80.0",
                    "stop = 50.0") + f"[numerics]\ndt = {err['dt'] / 4!r}\n")
    _, ref = sweep_of(fine, tmp_path)
    true = float(np.abs(points_of(arrays)[0] - ref[0]).max())
    assert 0 < true / 3 < err["samples"] < 3 * true, (err["samples"], true)
