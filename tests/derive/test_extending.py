# SPDX-License-Identifier: MIT
"""The worked examples of docs/extending.md: an elastic foundation (a potential term) and a
viscous foundation (a non-potential one), each added in derive/ only.

Each patch printed in docs/extending.md must apply to the shipped tree; both are applied to
one copy of the repository in a temporary folder (the second merged onto the first, as two
contributors' changes would be), generated/ is regenerated there and that copy is built into
its own folder (offline, without build isolation) and run in a subprocess; the shared build
is never touched. One build for both terms halves the test's time and shows they compose. The
change must stay inside derive/ and generated/, and the foundation, potential kf |r - r0|^2/2
per unit reference length, must act in statics, eigen analysis and both integrators as its
energy says: its stiffness is kf times the mass matrix (the same integral over ds0), so at
u = 0 every squared frequency moves by exactly kf. The viscous foundation, dissipation
cf |v|^2/2, has the damping matrix cf M: every mode decays at cf/2, w = sqrt(w0^2 - cf^2/4) +
i cf/2, in the eigen analysis and in both integrators.

A model change keeps the suite green: on the patched build the kernel, lambdify and ABI
tests of the patched copy run unchanged (they find kernels by role and parameters by name),
and a scene with every analysis kind (static, modes, stability, response, bifurcation,
continuation; small settings) runs with both terms off, giving the shipped build's numbers,
and with each one on.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ancfpipe import eigen
from ancfpipe.geometry import paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support

pytestmark = [pytest.mark.slow, pytest.mark.derive]

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "extending.md"
KF = 10.0  # w1^2 of the straight cantilever is 12.4: the shift is of the same size
CF = 0.4  # decay rate cf/2 = 0.2: a tenth of mode 1's frequency (3.5), well underdamped
TIMEOUT = 600  # s, per step (derivation ~10 s, build ~30 s on an idle machine)

# The imports every probe starts with.
PROBE_HEAD = r"""
import json, sys
import numpy as np
import ancfpipe
from ancfpipe import _core, dynamics, eigen
from ancfpipe.stepping import Options
from ancfpipe.geometry import paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support
"""

# Run by the patched build: every figure the test checks, as JSON on stdout.
PROBE = PROBE_HEAD + r"""

kf = float(sys.argv[1])
out = {"module": ancfpipe.__file__, "parameters": [n for n, _, _ in _core.parameters()]}
for name, pipe in (("straight", straight_pipe(1.0, 8)), ("l_pipe", paper_l_pipe(4))):
    m = Model(pipe, (Support(0, "clamped"),), Parameters(beta=0.2))
    w0 = eigen.spectrum(m, m.q0[m.free]).w
    m = m.at(kf=kf)
    w = eigen.spectrum(m, m.q0[m.free]).w
    out[name] = {"w0": w0.real.tolist(), "w": w.real.tolist(), "imag": float(abs(w.imag).max())}

m = Model(straight_pipe(1.0, 8), (Support(0, "clamped"),), Parameters(beta=0.2), flow=True)
n = m.n_free
modes = eigen.spectrum(m, m.q0[m.free], with_modes=True).modes.real[m.free]
modes /= abs(modes).max(axis=0)
q = m.q0[m.free] + 1e-2 * (modes[:, 0] + modes[:, 1])  # bending: no stiff axial forces
y = np.r_[q, 1e-2 * modes[:, 2]]
m = m.at(u=3.0)
r0, f0 = m.static_residual(q), m.first_order()(0.3, y)
m = m.at(kf=kf)
r1, f1 = m.static_residual(q), m.first_order()(0.3, y)
expect = kf * (m.mass() @ (m.full(q) - m.q0))[m.free]  # the foundation force kf M (q - q0)
scale = abs(r0).max() + abs(expect).max()
out["statics"] = [float(abs(r1 - r0 - expect).max() / scale), float(abs(expect).max() / scale)]
accel = -kf * (q - m.q0[m.free])  # M a changes by -kf M (q - q0): a by -kf (q - q0)
scale = abs(f0).max() + abs(accel).max()
out["rhs"] = [float(max(abs(f1[:n] - f0[:n]).max(), abs(f1[n:] - f0[n:] - accel).max())
                    / scale), float(abs(accel).max() / scale)]

m = m.at(u=0.0)
spec = eigen.spectrum(m, m.q0[m.free])
y0 = np.r_[m.q0[m.free] + 1e-4 * modes[:, 0], np.zeros(n)]
out["w1"] = float(spec.w[0].real)
lateral = int(np.argmax(abs(m.tip(m.full(y0[:n]) - m.q0))))  # the tip moves across the pipe
for integrator in ("rk4", "hht"):
    r = dynamics.simulate(m, y0, 4.0 * 2 * np.pi / spec.w[0].real, Options(method=integrator))
    s = r.tip[:, lateral] - m.tip(m.q0)[lateral]
    up = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    tc = r.t[up] - s[up] * (r.t[up + 1] - r.t[up]) / (s[up + 1] - s[up])
    out[integrator] = float(np.diff(tc).mean())
# the scene key: [parameters] takes the new parameter by its generated name, no runtime edit
import pathlib, tempfile
scene = pathlib.Path(tempfile.mkdtemp()) / "foundation.toml"
scene.write_text(
    '[geometry]\nheading = -90.0\nsegments = [{ kind = "straight", length = 1.0, '
    'elements = 8 }]\n\n[parameters]\nbeta = 0.2\nPi0 = 1e4\nkf = %r\n\n'
    '[analysis.modes]\ncount = 3\n' % kf)
res = ancfpipe.load(scene).run()
out["scene_modes"] = [float(w) for w in np.asarray(res.modes.w).real]
print(json.dumps(out))
"""


# Run by the build with the viscous foundation.
DAMPED_PROBE = PROBE_HEAD + r"""

cf = float(sys.argv[1])
out = {"module": ancfpipe.__file__, "parameters": [n for n, _, _ in _core.parameters()]}
for name, pipe in (("straight", straight_pipe(1.0, 8)), ("l_pipe", paper_l_pipe(4))):
    m = Model(pipe, (Support(0, "clamped"),), Parameters(beta=0.2))
    w0 = eigen.spectrum(m, m.q0[m.free]).w
    m = m.at(cf=cf)
    w = eigen.spectrum(m, m.q0[m.free]).w
    out[name] = {"w0": w0.real.tolist(), "re": w.real.tolist(), "im": w.imag.tolist()}
m = Model(straight_pipe(1.0, 8), (Support(0, "clamped"),),
          Parameters(beta=0.2, extra=(("cf", cf),)))
n = m.n_free
mode = eigen.spectrum(m, m.q0[m.free], with_modes=True).modes.real[m.free][:, 0]
y0 = np.r_[m.q0[m.free] + 1e-4 * mode / abs(mode).max(), np.zeros(n)]
for integrator in ("rk4", "hht"):
    r = dynamics.simulate(m, y0, 20.0, Options(method=integrator))
    d = r.tip - m.tip(m.q0)
    s = d[:, int(np.argmax(abs(d).max(axis=0)))]  # the tip moves across the pipe
    peaks = np.flatnonzero((s[1:-1] > s[:-2]) & (s[1:-1] >= s[2:])) + 1
    out[integrator] = float(np.polyfit(r.t[peaks], np.log(s[peaks]), 1)[0])
print(json.dumps(out))
"""


# Every analysis kind on a 2 + 2 + 2 element L-pipe with small settings (about 10 s a run);
# TERM is the new parameter's line (empty: the shipped model). No excitation: a continuation
# in u follows the flutter cycle of the unforced pipe.
SMOKE_SCENE = """
[geometry]
heading = -90.0
segments = [
  { kind = "straight", length = 0.3333333333333333, elements = 2 },
  { kind = "arc", radius = 0.21220659078919377, angle = 90.0, elements = 2 },
  { kind = "straight", length = 0.3333333333333333, elements = 2 },
]

[parameters]
beta = 0.5
Pi0 = 1e4
u = 8.0
TERM

[analysis.static]
u = [2.0, 6.0]

[analysis.modes]
count = 3
u = 0.0

[analysis.stability]
u_max = 9.5
u_step = 0.5
tol = 1e-3

[analysis.response]
t_end = 1.0
perturb_tip = [0.0, 0.001]

[analysis.bifurcation]
parameter = "u"
start = 8.0
stop = 8.5
step = 0.5
samples = 5
t_transient = 2.0
t_record = 5.0

[analysis.continuation]
u_max = 9.5
u_stop = 9.0
max_points = 2
eps = [0.05, 0.1]
"""
ANALYSES = ("static", "modes", "stability", "response", "bifurcation", "continuation")
# The numbers each example's term moves: the foundation every one, the dissipation all but the
# statics.
ACTS = {"extended": ("static.q", "modes.w", "response.tip"), "damped": ("modes.w", "response.tip")}


def smoke_figures(scene_text: str) -> dict[str, list]:
    """Run a scene (nothing written) and return the numbers of each analysis as lists."""
    import pathlib
    import tempfile

    import ancfpipe
    import numpy as np

    path = pathlib.Path(tempfile.mkdtemp()) / "smoke.toml"
    path.write_text(scene_text)
    res = ancfpipe.load(path).run()
    keys = {"static": ("q",), "modes": ("w",), "stability": ("u_cr", "w"),
            "response": ("tip",), "bifurcation": ("samples_flat",),
            "continuation": ("u", "period", "amplitude")}
    out = {}
    for name, names in keys.items():
        for key in names:
            a = np.asarray(getattr(res, name).arrays[key])
            out[f"{name}.{key}"] = (np.stack([a.real, a.imag]) if np.iscomplexobj(a)
                                    else a.astype(float)).tolist()
    return out


# Run by the patched build: the smoke scene with the new terms off (their defaults), then
# each one on alone.
SMOKE_PROBE = inspect.getsource(smoke_figures) + r"""
import json, sys
import ancfpipe
scene, terms = sys.argv[1], sys.argv[2:]  # name value name value ...
out = {"module": ancfpipe.__file__, "off": smoke_figures(scene.replace("TERM", ""))}
for name, value in zip(terms[::2], terms[1::2]):
    out[name] = smoke_figures(scene.replace("TERM", f"{name} = {float(value)!r}"))
print(json.dumps(out))
"""
# The tests the patched copy runs on its own build, unchanged.
PATCHED_TESTS = ("tests/unit/test_kernels.py", "tests/derive/test_lambdify.py",
                 "tests/unit/test_abi.py")


def patch_text(block: int = 0) -> str:
    """The ``block``-th ```diff block of docs/extending.md (0: the elastic foundation, 1: the
    viscous one): the whole change, as a contributor makes it."""
    blocks = re.findall(r"^```diff\n(.*?)^```", DOC.read_text(encoding="utf-8"), re.S | re.M)
    assert len(blocks) == 2, "docs/extending.md must hold exactly two ```diff blocks"
    return blocks[block]


def tracked_files() -> list[str]:
    """The repository's files (git ls-files; the source folders when not a checkout)."""
    try:
        out = subprocess.run(["git", "-C", str(REPO), "ls-files"], capture_output=True,
                             text=True, check=True, timeout=60).stdout.split()
        return [f for f in out if (REPO / f).is_file()]
    except (OSError, subprocess.CalledProcessError):
        return [str(p.relative_to(REPO)) for d in ("derive", "generated", "runtime", "docs")
                for p in (REPO / d).rglob("*") if p.is_file() and "__pycache__" not in p.parts
                and p.suffix != ".so"] + ["pyproject.toml", "README.md"]


def digests(root: Path, files: list[str]) -> dict[str, str]:
    return {f: hashlib.sha256((root / f).read_bytes()).hexdigest() for f in files
            if (root / f).is_file()}


def run(cmd: list[str], cwd: Path, **env) -> str:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT,
                          env=os.environ | env)
    assert proc.returncode == 0, (f"{' '.join(cmd)} failed:\n"
                                  f"{proc.stdout[-2000:]}{proc.stderr[-3000:]}")
    return proc.stdout


def shipped_base(copy: Path, tmp: Path) -> bool:
    """Reverse in the copy each example of docs/extending.md that the tree it was copied from
    already carries (a tree with the foundation applied runs this suite too: the whole suite
    passes on it); True if one was, and generated/ must then be regenerated."""
    reverted = False
    for block in (1, 0):
        patch = tmp / f"applied{block}.patch"
        patch.write_text(patch_text(block), encoding="utf-8")
        check = subprocess.run(["git", "apply", "-R", "--check", str(patch)], cwd=copy,
                               capture_output=True, text=True, timeout=TIMEOUT)
        if check.returncode == 0:
            run(["git", "apply", "-R", str(patch)], copy)
            reverted = True
    return reverted


def union_merge(copy: Path, tmp: Path, block: int) -> None:
    """Apply the ``block``-th diff on top of the change already in ``copy``: the diff is
    applied to a pristine copy of the files it names and the result merged into ``copy`` by
    a three-way merge that keeps both sides' lines (``git merge-file --union``; the examples
    insert at the same places, each written against the shipped tree)."""
    base, theirs = tmp / f"base{block}", tmp / f"theirs{block}"
    patch = tmp / f"term{block}.patch"
    patch.write_text(patch_text(block), encoding="utf-8")
    for f in re.findall(r"^\+\+\+ b/(\S+)", patch_text(block), re.M):
        for root in (base, theirs):
            (root / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(tmp / "pristine" / f, root / f)
    run(["git", "apply", "--verbose", str(patch)], theirs)
    for f in re.findall(r"^\+\+\+ b/(\S+)", patch_text(block), re.M):
        run(["git", "merge-file", "--union", str(copy / f), str(base / f), str(theirs / f)], copy)


@pytest.fixture(scope="module")
def patched(tmp_path_factory) -> dict:
    """Both examples applied to one copy, regenerated, built apart and probed: each probe's
    figures, the files the patches name, and the files that changed. One build for both
    keeps the suite's time down and shows the two terms compose (each diff alone must also
    apply to the shipped tree: checked here)."""
    pytest.importorskip("sympy")
    pytest.importorskip("Cython")
    if shutil.which("git") is None or shutil.which("gcc") is None:
        pytest.skip("needs git (to apply the patch) and gcc")
    tmp = tmp_path_factory.mktemp("extending")
    copy, site = tmp / "repo", tmp / "site"
    files = tracked_files()
    for f in files:
        (copy / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / f, copy / f)
    if shipped_base(copy, tmp):  # the tree carries an example already: start from without
        run([sys.executable, "-m", "derive", "-o", "generated"], copy)
    before = digests(copy, files)
    for f in ("derive/energies.py", "derive/params.py"):
        (tmp / "pristine" / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(copy / f, tmp / "pristine" / f)
    for block in (0, 1):  # each example alone applies to the shipped tree, as the doc says
        (tmp / f"alone{block}.patch").write_text(patch_text(block), encoding="utf-8")
        run(["git", "apply", "--check", str(tmp / f"alone{block}.patch")], copy)
    run(["git", "apply", "--verbose", str(tmp / "alone0.patch")], copy)
    union_merge(copy, tmp, 1)
    run([sys.executable, "-m", "derive", "-o", "generated"], copy)
    after = digests(copy, files)
    run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
         "--no-index", "--target", str(site), str(copy)], copy)
    probes = {name: json.loads(run([sys.executable, "-c", probe, str(arg)], tmp,
                                   PYTHONPATH=str(site)))
              for name, probe, arg in (("extended", PROBE, KF), ("damped", DAMPED_PROBE, CF))}
    return {"probes": probes, "copy": copy, "site": site,
            "patched": [re.findall(r"^\+\+\+ b/(\S+)", patch_text(b), re.M) for b in (0, 1)],
            "changed": sorted(f for f in files if before.get(f) != after.get(f))}


@pytest.fixture(scope="module")
def extended(patched) -> dict:
    """The elastic foundation's figures (the viscous one at its default, cf = 0)."""
    return {"probe": patched["probes"]["extended"], "patched": patched["patched"][0],
            "changed": patched["changed"], "parameter": "kf", "value": KF}


@pytest.fixture(scope="module")
def damped(patched) -> dict:
    """The viscous foundation's figures (the elastic one at its default, kf = 0)."""
    return {"probe": patched["probes"]["damped"], "patched": patched["patched"][1],
            "changed": patched["changed"], "parameter": "cf", "value": CF}


def test_the_change_is_in_derive_and_generated_only(extended):
    """The patch edits derive/ only; regenerating rewrites generated/ only; nothing in
    runtime/ (nor the build, docs or tests) changes, and the new parameter is bound by name."""
    assert extended["patched"] == ["derive/energies.py", "derive/params.py"]
    outside = [f for f in extended["changed"] if not f.startswith(("derive/", "generated/"))]
    assert outside == [], outside
    assert "generated/ancfpipe_kernels.h" in extended["changed"]
    probe = extended["probe"]
    assert str(REPO) not in probe["module"]  # the patched build, not the shared one
    assert probe["parameters"][-2:] == ["kf", "cf"]  # appended, in the examples' order


@pytest.mark.parametrize("case", ["straight", "l_pipe"])
def test_foundation_shifts_every_squared_frequency_by_kf(extended, case):
    """u = 0, empty pipe: w^2 = w0^2 + kf for every mode, to 1e-8 relative (the foundation's
    stiffness is kf M to roundoff); with kf = 0 the patched build gives the shipped spectrum."""
    res = extended["probe"][case]
    w0, w = np.array(res["w0"]), np.array(res["w"])
    assert w.size == w0.size > 0 and res["imag"] < 1e-8 * w.max()
    np.testing.assert_allclose(w**2, w0**2 + KF, rtol=1e-8)
    pipe = straight_pipe(1.0, 8) if case == "straight" else paper_l_pipe(4)
    shipped = Model(pipe, (Support(0, "clamped"),), Parameters(beta=0.2))
    ours = eigen.spectrum(shipped, shipped.q0[shipped.free]).w.real
    np.testing.assert_allclose(w0, ours, rtol=1e-10)


def test_foundation_reaches_statics_and_dynamics(extended):
    """The static residual and the compiled right-hand side change by exactly the foundation
    force kf M (q - q0) (errors relative to the whole residual / right-hand side, 1e-12:
    roundoff of the stiff elastic part; the change itself is far above that), and free
    vibration in the first mode, integrated by RK4 and by HHT, has the period
    2 pi / sqrt(w1^2 + kf) of the shifted spectrum (1e-3: zero crossings over four periods)."""
    probe = extended["probe"]
    for part in ("statics", "rhs"):
        error, change = probe[part]
        assert error < 1e-12 and change > 1e-6, (part, error, change)  # change >> error
    w1 = probe["w1"]
    np.testing.assert_allclose(w1**2, probe["straight"]["w0"][0] ** 2 + KF, rtol=1e-8)
    for integrator in ("rk4", "hht"):
        np.testing.assert_allclose(probe[integrator], 2 * np.pi / w1, rtol=1e-3)


def test_scene_takes_the_new_parameter_by_its_generated_name(extended):
    """A scene file gives kf in [parameters] (scene.py reads every generated parameter that
    the paper's model does not name): the modes of the scene's run are the shifted ones."""
    probe = extended["probe"]
    w0 = np.asarray(probe["straight"]["w0"][:3])
    np.testing.assert_allclose(np.asarray(probe["scene_modes"]) ** 2, w0**2 + KF, rtol=1e-8)


def test_the_dissipation_is_in_derive_and_generated_only(damped):
    """The non-potential term too: the patch edits derive/ only and nothing in runtime/
    changes; the new parameter is bound by name."""
    assert damped["patched"] == ["derive/energies.py", "derive/params.py"]
    outside = [f for f in damped["changed"] if not f.startswith(("derive/", "generated/"))]
    assert outside == [], outside
    assert str(REPO) not in damped["probe"]["module"]
    assert damped["probe"]["parameters"][-2:] == ["kf", "cf"]


@pytest.mark.parametrize("case", ["straight", "l_pipe"])
def test_viscous_foundation_damps_every_mode_by_cf_over_2(damped, case):
    """C = cf M: w = sqrt(w0^2 - cf^2/4) + i cf/2 for every (underdamped) mode at u = 0."""
    f = damped["probe"][case]
    w0, re, im = (np.asarray(f[k]) for k in ("w0", "re", "im"))
    np.testing.assert_allclose(im, CF / 2, rtol=1e-8)
    np.testing.assert_allclose(re**2, w0**2 - CF**2 / 4, rtol=1e-8)


@pytest.mark.parametrize("integrator", ["rk4", "hht"])
def test_both_integrators_decay_at_cf_over_2(damped, integrator):
    """Free vibration in mode 1 decays at -cf/2 per unit time (envelope fit over t = 0..20;
    measured -0.1999994 RK4, -0.2000021 HHT)."""
    assert damped["probe"][integrator] == pytest.approx(-CF / 2, rel=1e-4)


@pytest.fixture(scope="module")
def shipped_smoke() -> dict[str, list]:
    """The smoke scene on the shipped build (this process)."""
    return smoke_figures(SMOKE_SCENE.replace("TERM", ""))


def test_patched_build_passes_the_kernel_lambdify_and_abi_tests(patched):
    """The patched copy's own kernel, lambdify and ABI tests, unchanged, on its build: they
    bind parameters by name and find kernels by role, so the new slots and the new terms
    change none of them (the ABI test checks the build is the copy's: its derive hash)."""
    out = run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *PATCHED_TESTS],
              patched["copy"], PYTHONPATH=str(patched["site"]))
    summary = out.strip().splitlines()[-1]
    assert re.search(r"\d+ passed", summary) and not re.search(r"failed|error", summary), out


@pytest.fixture(scope="module")
def smoke(patched) -> dict:
    """The smoke scene on the patched build: both terms off, then each one on."""
    return json.loads(run([sys.executable, "-c", SMOKE_PROBE, SMOKE_SCENE, "kf", str(KF), "cf",
                           str(CF)], patched["copy"].parent, PYTHONPATH=str(patched["site"])))


def test_patched_build_with_the_terms_off_is_the_shipped_one(smoke, shipped_smoke):
    """Static, modes, stability, response, bifurcation and continuation run on the patched
    build with both new terms off (their defaults) give the shipped build's numbers (to
    roundoff and the solvers' tolerances: the regenerated C evaluates the same sums in
    another order; measured 2e-10 at most)."""
    assert str(REPO) not in smoke["module"]
    off = smoke["off"]
    assert {k.split(".")[0] for k in off} == set(ANALYSES)
    for key, shipped in shipped_smoke.items():
        a, b = (np.asarray(x, dtype=float) for x in (shipped, off[key]))
        assert a.shape == b.shape, key
        np.testing.assert_allclose(b, a, rtol=1e-7, atol=1e-10 * max(1.0, np.abs(a).max()),
                                   err_msg=key)


@pytest.mark.parametrize("example", ["extended", "damped"])
def test_patched_build_runs_every_analysis_kind(example, request, smoke):
    """Every analysis kind runs with the new term on, where its numbers move (finite, the
    shape of the term-off run); a dissipation leaves the statics as they were."""
    parameter = request.getfixturevalue(example)["parameter"]
    off, on = smoke["off"], smoke[parameter]
    assert {k.split(".")[0] for k in on} == set(ANALYSES)
    for key, a in off.items():
        a, c = np.asarray(a, dtype=float), np.asarray(on[key], dtype=float)
        assert a.shape == c.shape and np.all(np.isfinite(c)), key
    for key in ACTS[example]:  # the term acts
        a, c = np.asarray(off[key]), np.asarray(on[key])
        assert np.abs(c - a).max() > 1e-6 * np.abs(a).max(), key
    if example == "damped":  # a dissipation does not load a state at rest
        np.testing.assert_allclose(on["static.q"], off["static.q"], rtol=0, atol=1e-12)
