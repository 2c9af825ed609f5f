# SPDX-License-Identifier: MIT
"""Tests of ancfpipe.scene: a valid scene and one-line errors naming the key path."""

import copy
import math
import re

import numpy as np
import pytest
import tomllib
from ancfpipe.defaults import MIN_GAUSS_POINTS
from ancfpipe.errors import InputError
from ancfpipe.model import Parameters
from ancfpipe.scene import (
    BifurcationAnalysis,
    ModesAnalysis,
    Numerics,
    ResponseAnalysis,
    StabilityAnalysis,
    StaticAnalysis,
    load_scene,
    mesh_warnings,
    parse_scene,
)
from ancfpipe.supports import Support
from ancfpipe.units import Physical

R = 2.0 / (3.0 * math.pi)

VALID = """
[geometry]
start = [0.0, 0.0]
heading = -90.0                 # degrees, tangent at the start (-90: along -Y)
segments = [
  { kind = "straight", length = 0.333333333333, elements = 4 },
  { kind = "arc", radius = 0.212206590789, angle = 90.0, elements = 4 },  # + turns ccw
  { kind = "straight", length = 0.333333333333, elements = 4 },
]
[supports]
start = "clamped"
end = "free"
[parameters]
beta = 0.5
Pi0 = 1e4
u = 5.0
[excitation]
d0 = 0.01
omega = 17.5
direction = "x"
[analysis.static]
u = [1.0, 3.0, 8.0]
[analysis.modes]
u = 5.0
count = 4
[analysis.stability]
u_max = 12.0
[analysis.response]
t_end = 50.0
record_from = 30.0
perturb_tip = [0.0, 0.001]
[analysis.bifurcation]
parameter = "omega"
start = 0.5
stop = 100.0
step = 0.5
"""

PHYSICAL = """
title = "Table 1 pipe"
[geometry]
segments = [
  { kind = "straight", length = 0.9, elements = 4 },
  { kind = "arc", radius = 0.127, angle = 90.0, elements = 4 },
  { kind = "straight", length = 0.9, elements = 4 },
]
[physical]
E = 210e9
rho_pipe = 7800
rho_fluid = 1000
d_outer = 0.1
d_inner = 0.09
U = 10
[analysis.modes]
"""


def base() -> dict:
    return tomllib.loads(VALID)


def test_valid_scene(tmp_path):
    path = tmp_path / "paper.toml"
    path.write_text(VALID)
    scene = load_scene(path)
    pipe = scene.pipe()
    assert scene.source == str(path) and scene.title == "paper"
    np.testing.assert_allclose(pipe.total_length, 1.0, rtol=0, atol=1e-9)
    assert pipe.n_elements == 12
    np.testing.assert_allclose(pipe.nodes[-1, :2], [R + 1 / 3, -(1 / 3 + R)], rtol=0, atol=1e-9)
    assert scene.supports == (Support(0, "clamped"), Support(12, "free"))
    assert scene.parameters == Parameters(beta=0.5, Pi0=1e4, u=5.0)
    assert scene.params() == Parameters(beta=0.5, Pi0=1e4, u=5.0, d0=0.01, omega=17.5)
    assert scene.excitation.d0 == 0.01 and scene.excitation.omega == 17.5
    assert scene.excitation.vector() == (1.0, 0.0)
    assert list(scene.analyses) == ["static", "modes", "stability", "response", "bifurcation"]
    assert scene.analyses["static"] == StaticAnalysis(u=(1.0, 3.0, 8.0))
    assert scene.analyses["modes"] == ModesAnalysis(u=5.0, count=4)
    assert scene.analyses["stability"] == StabilityAnalysis(u_min=0.0, u_max=12.0, u_step=0.25,
                                                            tol=1e-4)
    assert scene.analyses["response"] == ResponseAnalysis(
        t_end=50.0, record_from=30.0, perturb_tip=(0.0, 0.001), u=5.0, dt=None, output_every=1)
    bif = scene.analyses["bifurcation"]
    assert isinstance(bif, BifurcationAnalysis)
    assert (bif.parameter, bif.sampling, bif.record, bif.warm_start) == (
        "omega", "stroboscopic", "x", True)
    values = bif.values()
    assert values.size == 200
    np.testing.assert_allclose(values[[0, -1]], [0.5, 100.0], rtol=0, atol=1e-12)
    assert scene.numerics.gauss_points == 5 and scene.numerics.newton_tol == 1e-10
    assert scene.length_scale == 1.0 and scene.time_scale is None and scene.conversion() is None
    assert scene.dofmap().fixed.tolist() == [0, 1, 2, 3]


def test_defaults_ints_for_floats_and_intermediate_supports():
    data = base()
    data["parameters"] = {"beta": 0, "Pi0": 10000}
    data["supports"] = {"start": "pinned", "intermediate": [{"node": 8, "type": "pinned"}]}
    del data["geometry"]["heading"], data["geometry"]["start"]
    data["numerics"] = {"gauss_points": 4, "dt": 0.01, "u_step": 0.5}
    data["analysis"] = {"stability": {"u_max": 4}, "response": {"t_end": 10}}
    scene = parse_scene(data)
    assert scene.parameters == Parameters(beta=0.0, Pi0=10000.0, u=0.0)
    assert scene.supports == (Support(0, "pinned"), Support(12, "free"), Support(8, "pinned"))
    np.testing.assert_allclose(scene.pipe().nodes[4], [0.0, -1 / 3, 0.0, -1.0], rtol=0, atol=1e-9)
    assert scene.analyses["stability"].u_step == 0.5
    assert scene.analyses["response"].dt == 0.01 and scene.analyses["response"].u == 0.0


def test_physical_scene():
    scene = parse_scene(tomllib.loads(PHYSICAL))
    L = 1.8 + 0.127 * math.pi / 2
    assert isinstance(scene.parameters, Physical) and scene.title == "Table 1 pipe"
    np.testing.assert_allclose(scene.pipe_given.total_length, L, rtol=1e-14, atol=0)
    np.testing.assert_allclose(scene.pipe().total_length, 1.0, rtol=1e-14, atol=0)
    np.testing.assert_allclose(scene.pipe().nodes[-1, :2], [(0.127 + 0.9) / L, -(0.9 + 0.127) / L],
                               rtol=1e-14, atol=0)
    scaled = scene.params()
    np.testing.assert_allclose(scene.length_scale, L, rtol=1e-14, atol=0)
    assert scene.time_scale == scene.conversion().time_scale > 0
    np.testing.assert_allclose(scaled.beta, 8.1 / 22.92, rtol=1e-12, atol=0)
    np.testing.assert_allclose(scaled.Pi0, 16 * 0.0019 / 3.439e-5 * L**2, rtol=1e-12, atol=0)
    u = math.sqrt(129.6 / (210e9 * 3.439e-5)) * 10 * L
    np.testing.assert_allclose(scaled.u, u, rtol=1e-12, atol=0)
    np.testing.assert_allclose(scene.analyses["modes"].u, u, rtol=1e-12, atol=0)


def set_key(path: str, value):
    """Return a modifier that sets data[a][b]... (integers index arrays)."""
    def apply(data):
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        target = data
        for key in keys[:-1]:
            target = target.setdefault(key, {}) if isinstance(key, str) else target[key]
        target[keys[-1]] = value
    return apply


def drop_key(path: str):
    def apply(data):
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        target = data
        for key in keys[:-1]:
            target = target[key]
        del target[keys[-1]]
    return apply


MISTAKES = [
    # (id, modifier, key path expected in the message, further expected text)
    ("unknown top key", set_key("anaylsis", {}), "anaylsis", "did you mean 'analysis'"),
    ("unknown segment key", set_key("geometry.segments.0.lenght", 1.0),
     "geometry.segments[0].lenght", "did you mean 'length'"),
    ("key of another kind", set_key("geometry.segments.0.radius", 1.0),
     "geometry.segments[0].radius", "valid keys here: kind, length, elements"),
    ("string for number", set_key("geometry.segments.0.length", "0.33"),
     "geometry.segments[0].length", "expected a number, got a string"),
    ("bool for number", set_key("parameters.beta", True), "parameters.beta", "got a boolean"),
    ("empty segments", set_key("geometry.segments", []), "geometry.segments", "is empty"),
    ("unknown segment kind", set_key("geometry.segments.1.kind", "bend"),
     "geometry.segments[1].kind", "expected one of: straight, arc"),
    ("negative length", set_key("geometry.segments.0.length", -0.3),
     "geometry.segments[0].length", "> 0"),
    ("zero radius", set_key("geometry.segments.1.radius", 0.0),
     "geometry.segments[1].radius", "> 0"),
    ("zero angle", set_key("geometry.segments.1.angle", 0), "geometry.segments[1].angle",
     "0 < |angle| < 360"),
    ("zero elements", set_key("geometry.segments.2.elements", 0),
     "geometry.segments[2].elements", ">= 1"),
    ("float elements", set_key("geometry.segments.2.elements", 2.5),
     "geometry.segments[2].elements", "expected an integer"),
    ("beta = 1", set_key("parameters.beta", 1.0), "parameters.beta", "[0, 1)"),
    ("beta < 0", set_key("parameters.beta", -0.1), "parameters.beta", "[0, 1)"),
    ("Pi0 = 0", set_key("parameters.Pi0", 0), "parameters.Pi0", "(0, inf)"),
    ("Pi0 missing", drop_key("parameters.Pi0"), "parameters.Pi0", "is missing"),
    ("intermediate node", set_key("supports.intermediate", [{"node": 13, "type": "pinned"}]),
     "supports.intermediate[0].node", "expected a node index in 0..12"),
    ("intermediate type", set_key("supports.intermediate", [{"node": 6, "type": "roller"}]),
     "supports.intermediate[0].type", "expected one of: clamped, clamped-free-stretch, pinned"),
    ("free-stretch clamp off the axes",
     lambda d: (set_key("geometry.heading", -60.0)(d),
                set_key("supports.start", "clamped-free-stretch")(d)),
     "supports.start", "tangent along X or Y at node 0; it points at -60 degrees"),
    ("support clash", set_key("supports.intermediate", [{"node": 0, "type": "pinned"}]),
     "supports.intermediate[0].node", "already has the 'clamped' support of supports.start"),
    ("unknown end type", set_key("supports.end", "fixed"), "supports.end", "expected one of"),
    ("not held", set_key("supports.start", "free"), "supports", "the pipe is not held"),
    ("both parameter tables", set_key("physical", {"E": 1.0}), "parameters", "both are given"),
    ("no parameter table", drop_key("parameters"), "parameters", "neither is given"),
    ("stop < start", set_key("analysis.bifurcation.stop", 0.1), "analysis.bifurcation.stop",
     "stop >= start"),
    ("step = 0", set_key("analysis.bifurcation.step", 0.0), "analysis.bifurcation.step",
     "(0, inf)"),
    ("unknown sweep", set_key("analysis.bifurcation.parameter", "d0"),
     "analysis.bifurcation.parameter", "expected one of: omega, u"),
    ("omega sweep unforced", drop_key("excitation"), "analysis.bifurcation.parameter",
     "needs an [excitation] table"),
    ("negative u_min", set_key("analysis.stability.u_min", -1.0), "analysis.stability.u_min",
     "give u_min >= 0"),
    ("bad sweep perturbation", set_key("analysis.bifurcation.perturb_tip", [0.001]),
     "analysis.bifurcation.perturb_tip", "two numbers"),
    ("integrator", set_key("numerics.integrator", "euler"), "numerics.integrator", "rk4"),
    ("record_from > t_end", set_key("analysis.response.record_from", 60.0),
     "analysis.response.record_from", "record_from <= t_end"),
    ("bad direction", set_key("excitation.direction", "z"), "excitation.direction",
     "\"x\", \"y\" or an angle"),
    ("bool direction", set_key("excitation.direction", False), "excitation.direction",
     "got a boolean"),
    ("unknown analysis", set_key("analysis.statics", {}), "analysis.statics",
     "did you mean 'static'"),
    ("missing u_max", drop_key("analysis.stability.u_max"), "analysis.stability.u_max",
     "is missing"),
    ("too many modes", set_key("analysis.modes.count", 100), "analysis.modes.count",
     "48 free coordinates"),
    ("bad static u", set_key("analysis.static.u", [1.0, "fast"]), "analysis.static.u[1]",
     "expected a number"),
    ("infinite value", set_key("excitation.omega", math.inf), "excitation.omega", "finite"),
    ("gauss points 0", set_key("numerics.gauss_points", 0), "numerics.gauss_points",
     "must be in 4..20, got 0: fewer points do not integrate the element's mass matrix exactly"),
    ("gauss points 3", set_key("numerics.gauss_points", 3), "numerics.gauss_points",
     "got 3: fewer points do not integrate the element's mass matrix exactly (S^T S is of "
     "degree 6, an n-point Gauss rule is exact to degree 2 n - 1) and leave it singular; give "
     "gauss_points in 4..20 (the default is 5)"),
    ("gauss points 21", set_key("numerics.gauss_points", 21), "numerics.gauss_points",
     "must be in 4..20, got 21; give gauss_points in 4..20"),
    ("unusable heading", set_key("geometry.heading", 1e308), "geometry.heading",
     "must be in [-360, 360], got 1e+308; give the direction of the start tangent in degrees"),
    ("pair of three", set_key("geometry.start", [0, 0, 0]), "geometry.start",
     "expected an array of two numbers, got an array of 3 values"),
    ("end mismatch", set_key("geometry.end", [0.5, -0.5]), "geometry.end", "the chain ends at"),
    ("length not 1", set_key("geometry.segments.2.length", 1.0), "geometry.segments",
     "total length of a dimensionless scene must be 1"),
    ("self crossing", set_key("geometry.segments.1.angle", 300.0), "geometry.segments",
     "crosses itself"),
    ("physical diameters", lambda d: d.update(
        {"physical": {"E": 210e9, "rho_pipe": 7800, "rho_fluid": 0, "d_outer": 0.1,
                      "d_inner": 0.1}}) or d.pop("parameters"),
     "physical.d_inner", "smaller than d_outer"),
    ("segment not a table", set_key("geometry.segments.0", 3), "geometry.segments[0]",
     "must be a table"),
]


@pytest.mark.parametrize("modify, path, text", [m[1:] for m in MISTAKES],
                         ids=[m[0] for m in MISTAKES])
def test_mistakes(modify, path, text):
    data = copy.deepcopy(base())
    modify(data)
    with pytest.raises(InputError) as info:
        parse_scene(data, source="case.toml")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"case.toml: {path}: "), msg
    assert text in msg, msg
    assert info.value.field == path and info.value.source == "case.toml"


def test_toml_syntax_error_reports_line_and_column(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[geometry]\nstart = [0.0, 0.0]\nheading = \n")
    with pytest.raises(InputError) as info:
        load_scene(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: TOML syntax: ") and "line 3, column" in msg, msg
    assert "\n" not in msg


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"file: cannot read it \(FileNotFoundError"):
        load_scene(tmp_path / "nope.toml")


def test_no_source_omits_prefix():
    data = base()
    data["parameters"]["Pi0"] = -1.0
    with pytest.raises(InputError) as info:
        parse_scene(data)
    assert str(info.value).startswith("parameters.Pi0: must be in (0, inf), got -1.0; ")


def test_physical_pipe_closer_to_itself_than_its_outer_diameter_is_refused():
    # A U-pipe whose legs are 0.08 m apart: the walls of a 0.1 m pipe overlap.
    data = tomllib.loads(PHYSICAL)
    data["geometry"]["segments"][1].update(radius=0.04, angle=180.0)
    with pytest.raises(InputError) as info:
        parse_scene(data, source="u.toml")
    msg = str(info.value)
    assert msg.startswith("u.toml: geometry.segments: the pipe touches itself: segments[0] "
                          "(straight) and segments[2] (straight) come within 0.08 of each"), msg
    assert "smallest allowed gap 0.1 (the pipe's outer diameter)" in msg
    data["physical"].update(d_outer=0.07, d_inner=0.06)
    assert parse_scene(data).pipe_given.n_elements == 12


@pytest.mark.parametrize("old, new, key, line", [
    ("beta = 0.5\n", "beta = 0.5\nbeta = 0.4\n", "parameters.beta", r"beta ="),
    ("[analysis.modes]\n", "[analysis.static]\n[analysis.modes]\n", "analysis.static",
     r"\[analysis\.static\]"),
    ("[supports]\n", "segments = [\n  { kind = 'straight', length = 1.0, elements = 1 },  # [\n]\n"
     "[supports]\n", "geometry.segments", r"segments = \["),
    ('title = "x"\n', 'title = "x"\n"title" = "y"  # a comment\n', "title", r'"?title"? ='),
], ids=["key", "table", "multi-line array", "quoted key"])
def test_key_given_twice_is_named(tmp_path, old, new, key, line):
    path = tmp_path / "twice.toml"
    text = ('title = "x"\n' + VALID).replace(old, new, 1)
    path.write_text(text)
    first, second = [n for n, s in enumerate(text.splitlines(), 1) if re.match(line, s)]
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert str(info.value) == (f"{path}: {key}: is given twice (lines {first} and {second}); "
                               "remove one of the two")
    assert info.value.field == key


def test_key_given_twice_in_an_inline_table(tmp_path):
    path = tmp_path / "twice.toml"
    path.write_text(VALID.replace('{ kind = "straight", length', '{ kind = "straight", kind = '
                                  '"arc", length', 1))
    with pytest.raises(InputError, match=r": TOML syntax: Duplicate inline table key 'kind' "
                       r"\(at line 6, column \d+\); remove one of the two$"):
        load_scene(path)


@pytest.mark.parametrize("start, stop, step, values", [
    (1.0, 2.0, 5.0, [1.0, 2.0]),  # was [1.0]: stop dropped
    (1.0, 2.0, 0.3, [1.0, 1.3, 1.6, 1.9, 2.0]),  # last interval 0.1
    (0.1, 0.3, 0.1, [0.1, 0.2, 0.3]),  # 0.1 + 2 * 0.1 = 0.30000000000000004 -> 0.3
    (0.5, 0.5, 1.0, [0.5]),
])
def test_sweep_values_end_exactly_at_stop(start, stop, step, values):
    data = base()
    data["analysis"]["bifurcation"].update(start=start, stop=stop, step=step)
    got = parse_scene(data).analyses["bifurcation"].values()
    np.testing.assert_allclose(got, values, rtol=0, atol=1e-15)
    assert got[-1] == stop  # exactly


def test_sweep_count_limit_counts_the_appended_stop():
    data = base()
    data["analysis"]["bifurcation"].update(start=1.0, stop=1.0 + 99_999.5, step=1.0)
    with pytest.raises(InputError, match=r"analysis\.bifurcation\.step: gives 100001 parameter"):
        parse_scene(data)
    data["analysis"]["bifurcation"]["stop"] = 1.0 + 99_999.0
    assert parse_scene(data).analyses["bifurcation"].values().size == 100_000


def test_shipped_scenes_integrate_the_mass_matrix_exactly_and_have_no_mesh_warning():
    from ancfpipe import scenes
    for name in scenes.names():
        scene = load_scene(scenes.path(name))
        assert scene.numerics.gauss_points >= MIN_GAUSS_POINTS, name
        assert mesh_warnings(scene) == [], name
    assert MIN_GAUSS_POINTS == 4 and Numerics().gauss_points == 5


STRAIGHT = """
[geometry]
segments = [{ kind = "straight", length = 1.0, elements = 1 }]
[parameters]
beta = 0.5
Pi0 = 1e4
[analysis.stability]
u_max = 15.0
"""


def _straight(elements: int, extra: str = "") -> dict:
    return tomllib.loads(STRAIGHT.replace("elements = 1", f"elements = {elements}") + extra)


def test_mesh_warning_for_a_stability_scan_on_too_few_elements():
    (warning,) = mesh_warnings(parse_scene(_straight(1)))
    assert warning.startswith("analysis.stability: the mesh has 1 element; finding flutter "
                              "needs at least 3"), warning
    assert warning.endswith("give more elements in geometry.segments")
    assert len(mesh_warnings(parse_scene(_straight(2)))) == 1
    assert mesh_warnings(parse_scene(_straight(3))) == []
    sweep = '[analysis.bifurcation]\nparameter = "u"\nstart = 1.0\nstop = 2.0\nstep = 1.0\n'
    (warning,) = mesh_warnings(parse_scene(_straight(2, sweep)))
    assert warning.startswith("analysis.stability and analysis.bifurcation: the mesh has 2 "
                              "elements"), warning


def test_mesh_warning_for_more_modes_than_elements():
    data = _straight(3, "[analysis.modes]\ncount = 4\n")
    del data["analysis"]["stability"]
    (warning,) = mesh_warnings(parse_scene(data))
    assert warning.startswith("analysis.modes: 4 modes asked but the mesh has 3 elements; mode "
                              "k needs at least k elements"), warning
    data["analysis"]["modes"]["count"] = 3
    assert mesh_warnings(parse_scene(data)) == []


def test_mesh_warning_for_single_element_segments_of_a_bent_chain():
    data = base()
    for seg in data["geometry"]["segments"]:
        seg["elements"] = 1
    data["geometry"]["segments"][1]["elements"] = 2
    warnings = mesh_warnings(parse_scene(data))
    assert warnings == [
        "geometry.segments[0], geometry.segments[2]: fewer than 2 elements in a segment of a "
        "chain with bends (the paper's L-pipe with 1 element per segment has modes 2-4 off by "
        "9-24 %, within 2 % with 2): give elements >= 2"], warnings
    data["geometry"]["segments"][0]["elements"] = data["geometry"]["segments"][2]["elements"] = 2
    assert mesh_warnings(parse_scene(data)) == []


def test_mesh_warning_thresholds_follow_the_convergence_check():
    """The premise of the stability rule, on the straight cantilever (beta = 0.5)."""
    from ancfpipe import eigen
    from ancfpipe.model import Model
    from ancfpipe.model import Parameters as ModelParameters

    def u_cr(elements):
        scene = parse_scene(_straight(elements))
        model = Model(scene.pipe(), scene.supports, ModelParameters(beta=0.5, Pi0=1e4),
                      flow=True)
        return eigen.stability(model, u_max=16.0, tol=1e-3).u_cr

    fine = 9.3224  # Gregory and Paidoussis (tests/data/benchmarks.toml); 12 elements: 9.3247
    assert u_cr(1) is None  # one element: "stable" to u = 16
    assert u_cr(2) > 1.15 * fine  # two: 20 % high
    assert u_cr(3) == pytest.approx(fine, rel=0.01)  # three: within 1 %
    assert u_cr(6) == pytest.approx(fine, rel=0.005)


@pytest.mark.parametrize("value, problem", [('"fast"', "expected a number, got a string"),
                                            ("inf", "must be finite"),
                                            ("-3.0", None)])
def test_physical_values_are_named_once(value, problem):
    """G18: a bad [physical] U is reported as physical.U (it was physical.physical.U: the
    key was read inside the block that nests the Physical constructor's errors); a wall
    value's error is nested once too; U = -3 (flow the other way) is accepted."""
    text = PHYSICAL.replace("U = 10", f"U = {value}")
    if problem is None:
        assert parse_scene(tomllib.loads(text)).parameters.U == -3.0
        return
    with pytest.raises(InputError) as err:
        parse_scene(tomllib.loads(text))
    assert err.value.field == "physical.U" and problem in err.value.problem
    with pytest.raises(InputError) as wall:
        parse_scene(tomllib.loads(PHYSICAL.replace("d_inner = 0.09", "d_inner = 0.2")))
    assert wall.value.field == "physical.d_inner"
