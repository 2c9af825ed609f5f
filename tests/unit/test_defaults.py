# SPDX-License-Identifier: MIT
"""Every default in one table (ancfpipe.defaults.OPTIONS): docs/scenes.md's default column,
the scene parser, the dataclasses and the solvers' signatures agree with it."""

import ast
import dataclasses
import importlib
import inspect
import math
import re
from pathlib import Path

import pytest
import tomllib
from ancfpipe import defaults as D
from ancfpipe import scene_types
from ancfpipe.errors import InputError
from ancfpipe.scene import parse_scene

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs" / "scenes.md"
RUNTIME = ROOT / "runtime"

_U = 'parameter = "u"'
_OMEGA = 'parameter = "omega"'


def _id(opt: D.Option) -> str:
    return opt.name + (f"[{opt.when}]" if opt.when else "")


# --------------------------------------------------------------------------- docs/scenes.md


def docs_rows() -> dict[tuple[str, str, str], str]:
    """(table, key, when) -> the Default cell of every key table of docs/scenes.md under a
    heading "## [table]" ("### parameter = ..." below it sets ``when``)."""
    rows: dict[tuple[str, str, str], str] = {}
    table = when = None
    column = None
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        heading = re.match(r"^(#+) (.*)$", line)
        if heading:
            level, text = len(heading.group(1)), heading.group(2).strip()
            if level == 2:
                m = re.match(r"^\[([a-z_.]+)\]", text)
                table, when = (m.group(1), "") if m else (None, None)
            elif level == 3 and table is not None:
                when = text if text.startswith("parameter = ") else ""
            column = None
            continue
        if table is None or not line.startswith("|"):
            if not line.startswith("|"):
                column = None
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if cells and cells[0] == "Key":
            column = cells.index("Default") if "Default" in cells else None
            continue
        key = re.fullmatch(r"`([a-z_0-9]+)`", cells[0]) if cells else None
        if column is None or key is None:
            continue
        name = (table, key.group(1), when)
        assert name not in rows, f"docs/scenes.md documents {name} twice"
        rows[name] = cells[column]
    return rows


ROWS = docs_rows()


def docs_cell(opt: D.Option) -> str:
    """The docs row of an entry: its own setting's, else the table's (when "")."""
    for when in (opt.when, ""):
        if (opt.table, opt.key, when) in ROWS:
            return ROWS[opt.table, opt.key, when]
    raise AssertionError(f"docs/scenes.md has no row for {_id(opt)}")


def cell_value(cell: str):
    """A default cell that is one TOML value in backticks, as Python."""
    m = re.fullmatch(r"`([^`]+)`", cell)
    assert m, f"expected one TOML value in backticks, got {cell!r}"
    return tomllib.loads(f"v = {m.group(1)}")["v"]


@pytest.mark.parametrize("opt", D.OPTIONS, ids=_id)
def test_docs_default_column(opt):
    cell = docs_cell(opt)
    if opt.default is D.REQUIRED:
        assert cell == "required", (opt.name, cell)
    elif opt.default_doc:
        assert cell == opt.default_doc, (opt.name, cell)
    else:
        value = cell_value(cell)
        want = list(opt.default) if isinstance(opt.default, tuple) else opt.default
        assert value == want, f"{_id(opt)}: docs/scenes.md says {cell}, the table {want!r}"
        kind = {"integer": int, "number": float, "bool": bool, "string": str}.get(opt.type)
        if kind is not None:
            assert type(value) is kind, f"{_id(opt)}: docs {cell} is not a TOML {opt.type}"


def test_docs_document_no_other_key():
    """Every key row under [numerics] and [analysis.*] is an entry of the table."""
    entries = {(o.table, o.key, w) for o in D.OPTIONS for w in {o.when, ""}}
    extra = [name for name in ROWS if name[0] in D.TABLES and name not in entries]
    assert not extra, f"docs/scenes.md documents keys the table does not have: {extra}"
    assert set(D.TABLES) == {"numerics"} | {f"analysis.{a}" for a in (
        "static", "modes", "stability", "response", "bifurcation", "continuation", "atlas")}


# --------------------------------------------------------------------------- the parser

SCENE_U = 2.0
NUMERICS_U_STEP, NUMERICS_DT = 0.5, 0.01


def scene_data(opt: D.Option, table: dict) -> dict:
    """A valid dimensionless scene around ``table`` (the option's own table)."""
    data = {
        "geometry": {"segments": [{"kind": "straight", "length": 1.0, "elements": 3}]},
        "parameters": {"beta": 0.5, "Pi0": 1e4, "u": SCENE_U},
    }
    if opt.table == "numerics":
        data["numerics"] = table
    else:
        data["numerics"] = {"u_step": NUMERICS_U_STEP, "dt": NUMERICS_DT}
        data["analysis"] = {opt.table.split(".")[1]: table}
    if _forced(opt):
        data["excitation"] = {"d0": 0.01, "omega": 17.5}
    return data


def _forced(opt: D.Option) -> bool:
    return opt.when == _OMEGA or opt.key == "sampling" or opt.table == "analysis.atlas"


def minimal(opt: D.Option) -> dict:
    """The option's table with its required keys only (and the setting ``when``)."""
    sweep = {"start": 1.0, "stop": 2.0, "step": 0.5}
    return {
        "numerics": {},
        "analysis.static": {},
        "analysis.modes": {},
        "analysis.stability": {"u_max": 5.0},
        "analysis.response": {"t_end": 1.0},
        "analysis.bifurcation": {"parameter": "omega" if opt.when == _OMEGA else "u", **sweep},
        "analysis.continuation": ({"parameter": "omega", "start": 14.0, "stop": 24.0,
                                   "step": 1.0} if opt.when == _OMEGA else {}),
        "analysis.atlas": {"x": "omega", "x_start": 20.0, "x_stop": 21.0, "x_step": 1.0,
                           "y": "u", "y_start": 4.0, "y_stop": 5.0, "y_step": 1.0},
    }[opt.table]


def parsed(opt: D.Option, table: dict):
    """The parsed value of the option's key, from a scene around ``table``."""
    scene = parse_scene(scene_data(opt, table), source="case.toml")
    spec = scene.numerics if opt.table == "numerics" else scene.analyses[opt.table[9:]]
    return getattr(spec, opt.key)


def from_scene(opt: D.Option):
    """What a FROM_SCENE default is in the scenes built here."""
    if opt.key == "u":
        return (SCENE_U,) if opt.type == "numbers" else SCENE_U
    return {"u_step": NUMERICS_U_STEP, "dt": NUMERICS_DT,
            "sampling": "stroboscopic" if _forced(opt) else "peaks"}[opt.key]


@pytest.mark.parametrize("opt", D.OPTIONS, ids=_id)
def test_parser_default(opt):
    """A scene without the key gets the table's default (or is refused if required)."""
    table = {k: v for k, v in minimal(opt).items() if k != opt.key}
    if opt.default is D.REQUIRED:
        with pytest.raises(InputError) as info:
            parsed(opt, table)
        assert info.value.field == opt.name and "is missing" in str(info.value)
        return
    want = from_scene(opt) if opt.default is D.FROM_SCENE else opt.default
    got = parsed(opt, table)
    assert got == want and type(got) is type(want), f"{_id(opt)}: {got!r}, table {want!r}"


def _bound(opt: D.Option, value, table: dict) -> float:
    """A bound as a number: a key name is that key's value in ``table`` or its default."""
    if isinstance(value, str):
        return table[value] if value in table else D.option(opt.table, value, opt.when).default
    return value


#: Keys an accepted value needs besides the required ones (the tolerance is refused with
#: RK4; max_points >= len(eps) narrows the table's >= 2; a step of 5e-324 sweeps one value).
INSIDE_NEEDS = {"numerics.tolerance": {"integrator": "genalpha"},
                "numerics.rho_inf": {"integrator": "genalpha"},  # read by genalpha alone
                "numerics.hht_alpha": {"integrator": "hht"},
                "analysis.response.lyapunov_time": {"lyapunov": True},
                "analysis.bifurcation.lyapunov_time": {"lyapunov": True},
                "analysis.bifurcation.step": {"stop": 1.0},
                "analysis.atlas.lyapunov_time": {"lyapunov": True},
                "analysis.atlas.x_step": {"x_stop": 20.0}, "analysis.atlas.y_step": {"y_stop": 4.0},
                f"analysis.continuation.max_points[{_U}]": {"eps": [0.2, 0.4]}}


def _edges(opt: D.Option, table: dict):
    """(just outside, just inside) for every bound of the option; choices too."""
    step = (lambda b, d: b + d) if opt.type == "integer" else (
        lambda b, d: math.nextafter(b, d * math.inf))
    for name, out, inside in (("gt", 0, 1), ("ge", -1, 0), ("lt", 0, -1), ("le", 1, 0)):
        b = getattr(opt, name)
        if b is None:
            continue
        b = _bound(opt, b, table)
        yield (b if out == 0 else step(b, out)), (b if inside == 0 else step(b, inside))
    if opt.choices:
        yield "no-such-choice", opt.default if opt.default in opt.choices else opt.choices[-1]


ranged = [o for o in D.OPTIONS if any(getattr(o, b) is not None for b in ("gt", "ge", "lt", "le"))
          or o.choices]


def test_unforced_sweep_samples_peaks():
    opt = D.option("analysis.bifurcation", "sampling")
    data = scene_data(opt, minimal(opt))
    del data["excitation"]
    assert parse_scene(data).analyses["bifurcation"].sampling == "peaks"


@pytest.mark.parametrize("opt", ranged, ids=_id)
def test_parser_range(opt):
    """A value just outside the range is refused naming the key; one just inside is not."""
    table = minimal(opt)
    for outside, inside in _edges(opt, table):
        with pytest.raises(InputError) as info:
            parsed(opt, {**table, opt.key: outside})
        assert info.value.field == opt.name, (_id(opt), outside, str(info.value))
        accepted = {**table, **INSIDE_NEEDS.get(_id(opt), {}), opt.key: inside}
        assert parsed(opt, accepted) == inside, (_id(opt), inside)


def test_parser_reads_every_key_of_the_table():
    """The keys a scene table accepts are the table's (an unknown key is refused)."""
    for table in D.TABLES:
        opt = next(o for o in D.OPTIONS if o.table == table)
        with pytest.raises(InputError) as info:
            parsed(opt, {**minimal(opt), "no_such_key": 1})
        assert ", ".join(D.keys(table)) in str(info.value), str(info.value)


# --------------------------------------------------------------------------- the dataclasses

SPECS = {"numerics": D.Numerics, "analysis.static": scene_types.StaticAnalysis,
         "analysis.modes": scene_types.ModesAnalysis,
         "analysis.stability": scene_types.StabilityAnalysis,
         "analysis.response": scene_types.ResponseAnalysis,
         "analysis.bifurcation": scene_types.BifurcationAnalysis,
         "analysis.continuation": scene_types.ContinuationAnalysis,
         "analysis.atlas": scene_types.AtlasAnalysis}
#: Fields without a default although the table has one: a field without one follows them.
NO_FIELD_DEFAULT = {"analysis.stability.u_min", "analysis.response.record_from",
                    "analysis.response.perturb_tip"}
#: Fields of one setting that the other leaves None (the omega branch's range).
NONE_OTHERWISE = {"analysis.continuation.start", "analysis.continuation.stop",
                  "analysis.continuation.step"}


@pytest.mark.parametrize("opt", [o for o in D.OPTIONS if o.when != _OMEGA
                                 or o.key not in {"max_points", "tol"}], ids=_id)
def test_dataclass_default(opt):
    """Numerics and the analysis specs default to the table (where a field can have one;
    ContinuationAnalysis's max_points and tol are the default parameter's, u)."""
    field = {f.name: f for f in dataclasses.fields(SPECS[opt.table])}[opt.key]
    if opt.name in NONE_OTHERWISE:
        assert field.default is None, opt.name
    elif opt.default in (D.REQUIRED, D.FROM_SCENE) or opt.name in NO_FIELD_DEFAULT:
        assert field.default is dataclasses.MISSING, opt.name
    else:
        assert field.default == opt.default, f"{_id(opt)}: {field.default!r}, {opt.default!r}"


# --------------------------------------------------------------------------- the solvers

#: Solver parameters whose default is a table constant: (module, function, parameter) ->
#: the constant's name. Each must be written as ``D.NAME``.
SIGNATURES = {
    ("stepping", "coefficients", "rho_inf"): "RHO_INF",
    ("stepping", "coefficients", "alpha"): "HHT_ALPHA",
    ("statics", "solve", "tol"): "NEWTON_TOL",
    ("statics", "newton", "tol"): "NEWTON_TOL",
    ("statics", "continuation", "u_step"): "U_STEP",
    ("statics", "continuation", "tol"): "NEWTON_TOL",
    ("statics", "path", "u_step"): "U_STEP",
    ("statics", "path", "tol"): "NEWTON_TOL",
    ("statics", "equilibrium", "u_step"): "U_STEP",
    ("statics", "equilibrium", "tol"): "NEWTON_TOL",
    ("eigen", "stability", "u_min"): "STABILITY_U_MIN",
    ("eigen", "stability", "u_step"): "U_STEP",
    ("eigen", "stability", "tol"): "STABILITY_TOL",
    ("eigen", "stability", "newton_tol"): "NEWTON_TOL",
    ("continuation", "limit_cycle_branch", "eps"): "CYCLE_EPS",
    ("continuation", "limit_cycle_branch", "u_stop"): "CYCLE_U_STOP",
    ("continuation", "limit_cycle_branch", "ds"): "CYCLE_DS",
    ("continuation", "limit_cycle_branch", "max_points"): "CYCLE_MAX_POINTS",
    ("continuation", "forced_branch", "max_points"): "FORCED_MAX_POINTS",
    ("continuation", "forced_branch", "transient"): "FORCED_TRANSIENT",
    ("continuation", "limit_cycle_branch", "tol"): "CYCLE_TOL",
    ("continuation", "forced_branch", "tol"): "FORCED_TOL",
    ("map_continuation", "continue_map", "max_points"): "FORCED_MAX_POINTS",
    ("map_continuation", "continue_map", "tol"): "FORCED_TOL",
    ("accuracy", "static_estimate", "u_step"): "U_STEP",
    ("accuracy", "static_estimate", "tol"): "NEWTON_TOL",
    ("accuracy", "modes_estimate", "count"): "MODES_COUNT",
    ("accuracy", "modes_estimate", "u_step"): "U_STEP",
    ("accuracy", "modes_estimate", "tol"): "NEWTON_TOL",
    ("accuracy", "critical_velocity_estimate", "u_min"): "STABILITY_U_MIN",
    ("accuracy", "critical_velocity_estimate", "u_step"): "U_STEP",
    ("accuracy", "critical_velocity_estimate", "newton_tol"): "NEWTON_TOL",
    ("accuracy", "critical_estimates", "u_min"): "STABILITY_U_MIN",
    ("accuracy", "critical_estimates", "u_step"): "U_STEP",
    ("accuracy", "critical_estimates", "newton_tol"): "NEWTON_TOL",
    ("accuracy", "response_estimate", "record_from"): "RECORD_FROM",
    ("accuracy", "response_estimate", "integrator"): "INTEGRATOR",
    ("accuracy", "response_estimate", "hht_alpha"): "HHT_ALPHA",
    ("accuracy", "coarse_step_estimate", "hht_alpha"): "HHT_ALPHA",
    ("accuracy", "linearised_error", "hht_alpha"): "HHT_ALPHA",
    ("sweeps", "run_sweep", "warm_start"): "WARM_START",
    ("analyses.common", "static_path", "u_step"): "U_STEP",
    ("analyses.common", "static_path", "tol"): "NEWTON_TOL",
    ("analyses.common", "equilibria", "u_step"): "U_STEP",
    ("analyses.common", "equilibria", "tol"): "NEWTON_TOL",
    ("timestep", "choose_step", "safety"): "RK4_SAFETY",
    ("timestep", "choose_step", "integrator"): "INTEGRATOR",
    ("timestep", "choose_step", "steps_per_period"): "STEPS_PER_PERIOD",
}
#: Literals restating a table value in the time-stepping modules, which are being rewritten
#: elsewhere: to become ``D.NAME`` when that work lands (then remove them here).
PENDING = {
    ("dynamics", "start_state", "perturb_tip"): "PERTURB_TIP",
    ("shooting", "shoot", "tol"): "NEWTON_TOL",
}
#: Literal defaults named like a table key with its value, that are another quantity.
UNRELATED = {
    ("shooting", "shoot", "periods"): "the orbit's forcing periods (period-n), not a sampling",
    ("lyapunov", "lyapunov", "transient"): "time run before the exponent's vectors start",
    ("continuation", "limit_cycle_branch", "tol"): "the shooting's Newton tolerance, not "
                                                   "numerics.tolerance's floor",
}
SOLVERS = ("statics", "eigen", "continuation", "map_continuation", "accuracy", "shooting",
           "lyapunov", "integrators", "dynamics", "stepping", "steady", "classify", "sweeps",
           "timestep",
           "analyses.common", "analyses.sweep_point", "analyses.response_error")


def constants() -> dict[str, object]:
    """The table's constants: every upper-case value of ancfpipe.defaults."""
    return {name: v for name, v in vars(D).items() if name.isupper()
            and isinstance(v, (bool, int, float, str, tuple))}


def signature_defaults(module: str):
    """(function, parameter, default's AST node) of every public function of a module."""
    tree = ast.parse((RUNTIME / (module.replace(".", "/") + ".py")).read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not (
                node.name.startswith("_")):
            a = node.args
            pos = a.posonlyargs + a.args
            pairs = list(zip(pos[len(pos) - len(a.defaults):], a.defaults))
            pairs += [(k, d) for k, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None]
            for arg, d in pairs:
                yield node.name, arg.arg, d


def _literal(node):
    try:
        return True, ast.literal_eval(node)
    except ValueError:
        return False, None


def _same(a, b) -> bool:
    return type(a) is type(b) and a == b


def _distinctive(value) -> bool:
    """A value that restates the table whatever the parameter's name (not 0, 1, a flag)."""
    if isinstance(value, float):
        return value not in (0.0, 1.0)
    return isinstance(value, tuple) and len(value) > 0


@pytest.mark.parametrize("module", SOLVERS)
def test_no_signature_restates_a_default(module):
    """Solver defaults that the table holds are its constants, written D.NAME; no other
    literal default equals a table value (a distinctive one, or one of a key of that name)."""
    table = constants()
    keyed: dict[str, list] = {}
    for o in D.OPTIONS:
        if o.default not in (D.REQUIRED, D.FROM_SCENE, None, ()):
            keyed.setdefault(o.key, []).append(o.default)
    mod = importlib.import_module(f"ancfpipe.{module}")
    seen = set()
    for function, param, node in signature_defaults(module):
        where = (module, function, param)
        is_literal, value = _literal(node)
        if where in SIGNATURES:
            seen.add(where)
            name = SIGNATURES[where]
            assert ast.unparse(node) == f"D.{name}", f"{where}: write D.{name}"
            default = inspect.signature(getattr(mod, function)).parameters[param].default
            assert _same(default, table[name]), where
        elif where in PENDING:
            seen.add(where)
            if is_literal:  # not yet switched: the value at least is the table's
                assert _same(value, table[PENDING[where]]), where
        elif is_literal and where not in UNRELATED:
            named = any(_same(value, v) for v in keyed.get(param, ()))
            same = [n for n, v in table.items() if _distinctive(value) and _same(value, v)]
            assert not (named or same), (f"{module}.{function}({param}={value!r}) restates "
                                         f"the table ({same or param}): write D.NAME")
    mine = {w for w in (*SIGNATURES, *PENDING, *UNRELATED) if w[0] == module}
    assert not mine - seen - set(UNRELATED), f"{module}: no such parameter {mine - seen}"


def test_pending_literals_are_still_literals():
    """When the time-stepping rewrite writes them as D.NAME, move them to SIGNATURES."""
    switched = []
    for module, function, param in PENDING:
        for f, p, node in signature_defaults(module):
            if (f, p) == (function, param) and not _literal(node)[0]:
                switched.append((module, function, param))
    assert not switched, f"move to SIGNATURES: {switched}"


def test_table_is_self_consistent():
    """Every bound naming a key names one of its table read before it; defaults are in
    range and among the choices."""
    for opt in D.OPTIONS:
        keys = D.keys(opt.table)
        for b in ("gt", "ge", "lt", "le"):
            value = getattr(opt, b)
            if isinstance(value, str):
                assert keys.index(value) < keys.index(opt.key), opt.name
        d = opt.default
        if opt.choices and isinstance(d, str):
            assert d in opt.choices, opt.name
        if isinstance(d, (int, float)) and not isinstance(d, bool):
            for b, ok in (("gt", d.__gt__), ("ge", d.__ge__), ("lt", d.__lt__),
                          ("le", d.__le__)):
                value = getattr(opt, b)
                if isinstance(value, (int, float)):
                    assert ok(value), (opt.name, b)
