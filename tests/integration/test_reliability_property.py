# SPDX-License-Identifier: MIT
"""Scenes drawn at random from the documented key ranges and just outside them (issue 16).

Hypothesis draws a scene: the coarse L-pipe (2 + 2 + 2 elements) with beta, Pi0 and u, the
[numerics] keys and one analysis (static, modes, stability or response) with its keys, every
key from its entry in runtime/defaults.py's OPTIONS (the ranges docs/scenes.md documents):
left out (its default), a value inside its range (kept to the cheap end of it), or a value
just outside a bound or not among the choices. Each scene runs as ``ancfpipe run --reduced
--json`` in a subprocess under a timeout of ten times the cost model's estimate (at least
30 s), and through the library (parse_scene, reduce, budget.check, results.run). Asserted:

- the command line exits 0 with a JSON summary whose every number is finite, or 2 with one
  line on stderr naming a key (the JSON error object naming it too), or 1 (a computation that
  failed, e.g. Newton at a drawn u: one line, kind "computation", naming the scene key to
  change); never a traceback, never a run beyond its timeout;
- the library agrees: InputError where the command line exits 2, ComputationError where 1,
  and results with finite summaries where 0 (the stability arrays mark an absent u_cr by
  NaN, which the summary states in words).

The draws are derandomized (the same examples every run) and few (MAX_EXAMPLES), so that the
test adds about a minute to ``make test``.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from datetime import timedelta

import pytest
import tomllib
from ancfpipe import budget
from ancfpipe import defaults as D
from ancfpipe.errors import ComputationError, InputError
from ancfpipe.reduced import reduce
from ancfpipe.results import run
from ancfpipe.scene import parse_scene
from cases import COARSE_L_GEOMETRY

#: A scene key in a message: a table and a key (numerics.newton_tol, analysis.response.dt).
SCENE_KEY = re.compile(r"\b(numerics|parameters|analysis|geometry|excitation|physical|"
                       r"supports|mesh)\.\w+")

hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

MAX_EXAMPLES = 24
ANALYSES = ("static", "modes", "stability", "response")
#: The cheap end of each range an inside value is drawn from (the documented range is wider):
#: (low, high, log) by key; a key not here is drawn from its own bounds.
CHEAP = {"gauss_points": (4, 8, False), "dt": (1e-4, 1e-2, True),
         "newton_tol": (1e-12, 1e-4, True), "u_step": (0.05, 1.0, True),
         "steps_per_period": (8, 200, False), "tolerance": (1e-6, 1e-2, True),
         "u": (0.0, 8.0, False), "count": (1, 6, False), "u_min": (0.0, 2.0, False),
         "u_max": (2.5, 9.0, False), "tol": (1e-4, 1e-1, True), "t_end": (0.05, 2.0, False),
         "record_from": (0.0, 1.0, False), "output_every": (1, 20, False)}
#: Keys not drawn: the exponent (seconds per unit of time) is the sweeps' cost, not this test's.
SKIP = {"lyapunov", "lyapunov_time"}


def _cheap(key: str, lo: float, hi: float):
    if key in CHEAP:
        a, b, log = CHEAP[key]
        lo, hi = max(lo, a), min(hi, b)
        if log and lo > 0 and hi > lo:
            return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0 ** x)
    hi = min(hi, max(lo, 0.0) + 10.0)
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _bound(value, table: dict, opt: D.Option):
    if isinstance(value, str):  # another key of the table, read before this one
        other = table.get(value, D.option(opt.table, value, opt.when).default)
        if not isinstance(other, (int, float)):  # required or from the scene: not yet drawn
            other = CHEAP.get(value, (0.0, 1.0, False))[1]
        return other
    return value


def draw_value(data, opt: D.Option, table: dict, outside: bool = False):
    """A value for ``opt``: inside its range (at the cheap end), or just outside it."""
    if opt.type == "bool":
        return data.draw(st.booleans()) if not outside else "yes"
    if opt.type == "string":
        return "no-such-choice" if outside else data.draw(st.sampled_from(opt.choices))
    if opt.type == "pair":
        return [data.draw(st.floats(-0.01, 0.01)) for _ in range(3 if outside else 2)]
    if opt.type == "numbers":
        lo, hi = CHEAP.get(opt.key, (0.0, 8.0, False))[:2]
        if outside:
            return []
        return [data.draw(st.floats(lo, hi)) for _ in range(data.draw(st.integers(1, 3)))]
    bounds = {b: _bound(getattr(opt, b), table, opt) for b in ("gt", "ge", "lt", "le")}
    lo = next((bounds[b] for b in ("ge", "gt") if bounds[b] is not None), -10.0)
    hi = next((bounds[b] for b in ("le", "lt") if bounds[b] is not None), math.inf)
    if opt.type == "integer":
        if outside:
            edges = [int(lo) - 1] + ([int(hi) + 1] if math.isfinite(hi) else [])
            return data.draw(st.sampled_from(edges))
        a, b, _ = CHEAP.get(opt.key, (lo, lo + 10, False))
        a, b = max(int(lo), int(a)), int(min(hi, b))
        return data.draw(st.integers(a, max(a, b)))
    if outside:
        edges = [math.nextafter(lo, -math.inf) if bounds["ge"] is not None else lo]
        if math.isfinite(hi):
            edges.append(math.nextafter(hi, math.inf) if bounds["le"] is not None else hi)
        return data.draw(st.sampled_from(edges))
    if bounds["gt"] is not None:
        lo = math.nextafter(lo, math.inf)
    if bounds["lt"] is not None:
        hi = math.nextafter(hi, -math.inf)
    return data.draw(_cheap(opt.key, lo, max(lo, hi)))


#: The [numerics] keys that apply only with some integrators (others refuse them: G15).
FOR_INTEGRATOR = {"rho_inf": ("genalpha",), "hht_alpha": ("hht",),
                  "tolerance": ("genalpha", "hht"), "steps_per_period": ("hht", "genalpha",
                                                                         "newmark")}


def draw_table(data, table_name: str, skip=()) -> dict:
    """Drawn keys of one table, each present or left out (its default), all inside."""
    out: dict = {}
    for key in D.keys(table_name):
        if key in SKIP or key in skip or not data.draw(st.booleans(), label=key):
            continue
        out[key] = draw_value(data, D.option(table_name, key), out)
    return out


def draw_scene(data) -> tuple[dict, str]:
    """Scene data (as parsed TOML) and its TOML text: every key inside its range, or (one
    draw in three) one key just outside it."""
    beta = data.draw(st.floats(0.0, 0.99))
    pi0 = 10.0 ** data.draw(st.floats(2.0, 6.0))
    u = data.draw(st.floats(0.0, 8.0))
    name = data.draw(st.sampled_from(ANALYSES))
    table = draw_table(data, f"analysis.{name}")
    if name == "stability":
        table.setdefault("u_max", data.draw(st.floats(2.5, 9.0)))
        table["u_max"] = max(table["u_max"], table.get("u_min", 0.0) + 0.5)
    if name == "response":
        table.setdefault("t_end", data.draw(st.floats(0.05, 2.0)))
        table["record_from"] = min(table.get("record_from", 0.0), table["t_end"])
    integrator = data.draw(st.sampled_from(D.INTEGRATORS))
    numerics = draw_table(data, "numerics", skip=("integrator",) + tuple(
        k for k, allowed in FOR_INTEGRATOR.items() if integrator not in allowed))
    numerics["integrator"] = integrator
    if integrator == "hht" and "tolerance" in numerics:
        numerics["hht_alpha"] = -0.1  # where its step control works
    params = {"beta": beta, "Pi0": pi0, "u": u}
    if data.draw(st.sampled_from(["inside", "inside", "outside"])) == "outside":
        where = data.draw(st.sampled_from(["parameters", "numerics", f"analysis.{name}"]))
        if where == "parameters":
            key = data.draw(st.sampled_from(["beta", "Pi0"]))
            params[key] = data.draw(st.sampled_from([-1e-9, 1.0] if key == "beta"
                                                    else [0.0, -1e4]))
        else:
            tab = numerics if where == "numerics" else table
            opts = [o for o in (D.option(where, k) for k in D.keys(where)) if o.key not in SKIP
                    and (o.type != "bool")]
            opt = data.draw(st.sampled_from(opts))
            tab[opt.key] = draw_value(data, opt, tab, outside=True)
    text = COARSE_L_GEOMETRY + "[parameters]\n" + "".join(
        f"{k} = {v!r}\n" for k, v in params.items())
    for head, tab in (("numerics", numerics), (f"analysis.{name}", table)):
        text += f"[{head}]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in tab.items())
    return tomllib.loads(text), text


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    return repr(v)


def numbers(obj):
    """Every number in a JSON-like object."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return
    if isinstance(obj, (int, float)):
        yield float(obj)
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from numbers(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from numbers(v)


def timeout_for(data: dict) -> float:
    try:
        return max(30.0, 10.0 * budget.estimate(reduce(parse_scene(data, "s.toml"))).seconds)
    except InputError:
        return 30.0


@pytest.mark.slow  # about a minute: MAX_EXAMPLES scenes, each through the CLI and the library
@hypothesis.settings(max_examples=MAX_EXAMPLES, deadline=timedelta(seconds=120),
                     derandomize=True, database=None, print_blob=True,
                     phases=(hypothesis.Phase.explicit, hypothesis.Phase.generate),
                     suppress_health_check=list(hypothesis.HealthCheck))
@hypothesis.given(st.data())
def test_drawn_scenes_end_right_in_the_cli_and_the_library(tmp_path_factory, data):
    scene_data, text = draw_scene(data)
    folder = tmp_path_factory.mktemp("drawn")
    path = folder / "drawn.toml"
    path.write_text(text, encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "ancfpipe", "run", os.fspath(path), "-o",
                           os.fspath(folder / "out"), "--json", "--no-plots", "-q",
                           "--reduced"], capture_output=True, text=True,
                          timeout=timeout_for(scene_data))
    err = proc.stderr.strip().splitlines()
    assert "Traceback" not in proc.stderr, (text, proc.stderr[-3000:])
    assert proc.returncode in (0, 1, 2), (text, proc.returncode, proc.stderr[-2000:])
    out = json.loads(proc.stdout)
    if proc.returncode == 0:
        assert all(math.isfinite(x) for x in numbers(out)), text
    else:
        assert len(err) == 1, (text, proc.stderr)
        kind = "input" if proc.returncode == 2 else "computation"
        assert out["error"]["kind"] == kind, (text, out)
        if proc.returncode == 2:
            key = out["error"]["key"]
            assert key and key.split(".")[-1].split("[")[0] in err[0], (text, err[0])
        else:  # a failed computation names the setting to change, as a scene key
            assert SCENE_KEY.search(err[0]), (text, err[0])
    library(scene_data, proc.returncode, text)


def library(scene_data: dict, code: int, text: str) -> None:
    """The same draw through the library: InputError, ComputationError or finite results,
    as the command line's exit code says."""
    expected = {0: None, 1: ComputationError, 2: InputError}[code]
    try:
        scene = reduce(parse_scene(scene_data, "drawn.toml"))
        budget.check(scene)
        results = run(scene)
    except (InputError, ComputationError) as err:
        assert type(err) is expected or isinstance(err, expected or ()), (text, err)
        return
    assert expected is None, (text, code)
    for name in scene.analyses:  # the summaries (the arrays mark an absent u_cr by NaN)
        assert all(math.isfinite(x) for x in numbers(results[name].summary)), (text, name)


def test_the_draws_cover_inside_and_outside(tmp_path):
    """The strategy reaches both sides of the ranges: at least one drawn scene is refused and
    one accepted by the parser (so the property above tests both)."""
    seen = set()

    @hypothesis.settings(max_examples=60, derandomize=True, database=None, deadline=None,
                         suppress_health_check=list(hypothesis.HealthCheck))
    @hypothesis.given(st.data())
    def probe(data):
        scene_data, _ = draw_scene(data)
        try:
            parse_scene(scene_data, "s.toml")
            seen.add("accepted")
        except InputError:
            seen.add("refused")

    probe()
    assert seen == {"accepted", "refused"}


