# SPDX-License-Identifier: MIT
"""The library API: the README's five-line example, Case.load/model/run with typed results,
u passed explicitly (the model is left as it was) and a model without flow kernels that
accepts u later."""

from __future__ import annotations

import re
from pathlib import Path

import ancfpipe
import numpy as np
from ancfpipe import eigen, statics
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.results import Case, ModesResult, StaticResult, run
from ancfpipe.scene import parse_scene
from ancfpipe.supports import Support

ROOT = Path(__file__).resolve().parents[2]


def first_python_block(name: str) -> str:
    """The first python code block of a Markdown file of the repository."""
    text = (ROOT / name).read_text(encoding="utf-8")
    return re.search(r"```python\n(.*?)```", text, re.DOTALL).group(1)


def readme_example() -> str:
    """The five-line example of README.md ('Using it'), shown again in docs/scenes.md."""
    code = first_python_block("README.md")
    assert first_python_block("docs/scenes.md") == code
    return code


def test_readme_example_runs_as_written(monkeypatch):
    """The README block builds the L-pipe, solves the statics at u = 8, gets the modes and
    integrates; the values are those of the lower-level calls (same code, so exact), the
    second mode grows above u_cr = 7.29, and the model's u is the scene's afterwards."""
    code = readme_example()
    assert len([line for line in code.splitlines()
                if line and not line.startswith(("import", "from"))]) == 5
    monkeypatch.chdir(ROOT)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    model, q, w, r = ns["model"], ns["q"], ns["w"], ns["r"]
    assert model.params.u == 8.0  # the scene's u, untouched by the explicit-u calls
    path = statics.continuation(model, [8.0])
    np.testing.assert_array_equal(q, path.q[0])
    np.testing.assert_array_equal(w, eigen.spectrum(model, q[model.free]).w)
    assert w[1].imag < -1.0 and abs(w[1].real - 11.45) < 0.01  # flutter of mode 2 at u = 8
    # nsteps = round(t_end / dt): the run ends within half a step of t_end
    assert abs(r.t_final - 2.0) <= 0.5 * r.step.dt and np.isfinite(r.tip).all()
    assert abs(r.tip[0, 1] - model.tip(q)[1] - 0.001) < 1e-9  # started from the moved tip


SMALL = {
    "geometry": {"segments": [{"kind": "straight", "length": 1.0, "elements": 4}]},
    "supports": {"start": "clamped"}, "parameters": {"beta": 0.2, "Pi0": 1e4, "u": 2.0},
    "analysis": {"static": {"u": [0.0, 2.0]}, "modes": {"count": 3}},
}


def test_scene_run_returns_typed_results_equal_to_the_folder_run(tmp_path):
    """run(scene) (nothing written) and Case.run(outdir) give the same typed results; the
    files are those of the folder's summary.json; full and free coordinates convert."""
    scene = parse_scene(SMALL)
    mem = run(scene)
    disk = Case.of(scene).run(tmp_path / "out")
    assert isinstance(mem.static, StaticResult) and isinstance(mem["modes"], ModesResult)
    assert mem.modes.files == () and disk.modes.files == (tmp_path / "out" / "modes.png",)
    assert (tmp_path / "out" / "summary.json").is_file() and disk.summary["files"]
    np.testing.assert_allclose(disk.modes.w, mem.modes.w, rtol=0, atol=0)
    np.testing.assert_allclose(disk.static.q, mem.static.q, rtol=0, atol=0)
    # equal but for the wall time of the error estimate
    untimed = [{**d, "error": {k: v for k, v in d["error"].items() if k != "wall_time"}}
               for d in (mem.static.summary, disk.summary["analyses"]["static"])]
    assert untimed[0] == untimed[1]
    # straight cantilever at u = 0: tip unmoved; the clamp's 4 coordinates are fixed
    assert np.abs(mem.static.tip_displacement[0]).max() < 1e-12
    q = mem.static.q[1]
    assert mem.static.free(q).size == q.size - 4
    np.testing.assert_array_equal(mem.static.full(mem.static.free(q)), q)
    case = ancfpipe.load(ROOT / "runtime/scenes/l_pipe.toml")
    assert isinstance(case, Case)
    assert case.title == Case.load(ROOT / "runtime/scenes/l_pipe.toml").title
    assert case.title.startswith("Paper L-pipe")


def test_model_at_is_a_new_model_with_the_variant_of_its_parameters():
    """A model built for u = 0 (no flow kernels) stays as it is: ``at(u=3)`` is a new model
    on the flow kernels, whose spectrum equals that of a model built with flow; ``at(u=0)``
    of it is back on the plain kernels; a model built with flow=True keeps them at u = 0."""
    pipe, sup = paper_l_pipe(2), (Support(0, "clamped"),)
    plain = Model(pipe, sup, Parameters(beta=0.5, Pi0=1e4))
    flow = Model(pipe, sup, Parameters(beta=0.5, Pi0=1e4, u=3.0), flow=True)
    assert not plain.flow
    q = statics.equilibrium(plain, u=3.0)
    assert plain.params.u == 0.0 and not plain.flow  # unchanged
    np.testing.assert_allclose(q, statics.equilibrium(flow, u=3.0), rtol=0, atol=1e-12)
    at3 = plain.at(u=3.0)
    assert at3.params.u == 3.0 and at3.flow and plain.params.u == 0.0 and not plain.flow
    assert at3.mass() is plain.mass() or np.array_equal(at3.mass(), plain.mass())
    np.testing.assert_allclose(eigen.spectrum(at3, q[at3.free]).w,
                               eigen.spectrum(flow, q[flow.free]).w, rtol=1e-12)
    assert not at3.at(u=0.0).flow  # the variant follows the parameters
    assert flow.at(u=0.0).flow  # built with flow=True: kept
    assert plain.at() is plain and plain.at(u=None) is plain
    assert plain.at(omega=2.0).params.omega == 2.0 and plain.params.omega == 0.0
