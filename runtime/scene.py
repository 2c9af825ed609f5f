# SPDX-License-Identifier: MIT
"""Scene files: parse and validate a TOML case description before any computation.

The types of a scene are in scene_types (re-exported here), the typed TOML getters in
table_reader and the location of TOML syntax errors in toml_errors.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import tomllib

from . import checks
from . import defaults as D
from .defaults import Numerics
from .errors import InputError
from .geometry import MAX_HEADING, Arc, Pipe, Segment, Spline, Straight, build_pipe
from .integrators import check_adaptive
from .model import TERM_PARAMETERS, Parameters
from .scene_points import points as _points
from .scene_types import (  # noqa: F401 (re-exported with the others)
    ATLAS_AXES,
    Analysis,
    AtlasAnalysis,
    BifurcationAnalysis,
    ContinuationAnalysis,
    Excitation,
    GeometrySpec,
    ModesAnalysis,
    ResponseAnalysis,
    Scene,
    StabilityAnalysis,
    StaticAnalysis,
    _sweep_count,
)
from .supports import SUPPORT_KINDS, DofMap, Support, build_dofmap
from .table_reader import _describe, _is_number, _Table
from .toml_errors import _toml_error
from .units import Physical, velocity_to_u

#: Relative tolerance on the total length (1) of a dimensionless scene.
LENGTH_TOL = 1e-6
#: Largest number of parameter values a bifurcation sweep may have.
MAX_SWEEP_POINTS = 100_000

_TOP_KEYS = ("title", "description", "geometry", "supports", "points", "parameters",
             "physical", "excitation", "analysis", "numerics")
_SEGMENT_KEYS = {"straight": ("kind", "length", "elements"),
                 "arc": ("kind", "radius", "angle", "elements"),
                 "spline": ("kind", "points", "elements", "end_heading")}
_ANALYSES = ("static", "modes", "stability", "response", "bifurcation", "continuation",
             "atlas")


# --------------------------------------------------------------------------- sections


def _segment(path: str, item: Any, source: str | None) -> Segment:
    every_key = tuple(dict.fromkeys(k for keys in _SEGMENT_KEYS.values() for k in keys))
    kind = item.get("kind") if isinstance(item, Mapping) else None
    allowed = _SEGMENT_KEYS[kind] if isinstance(kind, str) and kind in _SEGMENT_KEYS else every_key
    t = _Table(item, path, source, allowed)
    kind = t.string("kind", choices=tuple(_SEGMENT_KEYS))
    if kind == "straight":
        values = (t.number("length"), t.integer("elements"))
    elif kind == "spline":  # the points are checked by Spline (geometry_spline)
        if not t.has("points"):
            raise t.error("points", "is missing", "add points = [[x, y], ...]")
        values = (t.data["points"], t.integer("elements"),
                  t.number("end_heading", None, ge=-MAX_HEADING, le=MAX_HEADING))
    else:
        values = (t.number("radius"), t.number("angle"), t.integer("elements"))
    try:
        return {"straight": Straight, "arc": Arc, "spline": Spline}[kind](*values)
    except InputError as err:
        raise t.wrap(err) from None


def _geometry(top: _Table) -> GeometrySpec:
    t = top.table("geometry", ("start", "heading", "segments", "end"))
    if t is None:
        raise top.error("geometry", "is missing", "add a [geometry] table with segments")
    start = t.pair("start", (0.0, 0.0))
    heading = t.number("heading", -90.0, ge=-MAX_HEADING, le=MAX_HEADING,
                       fix="give the direction of the start tangent in degrees, e.g. "
                       "heading = -90.0 (along -Y) or 0.0 (along +X)")
    items = t.items("segments")
    if not items:
        raise t.error("segments", "is empty", "give at least one straight, arc or spline segment")
    segments = tuple(_segment(path, item, top.source) for path, item in items)
    end = t.pair("end", None)
    return GeometrySpec(start, heading, segments, end)


def _build_pipe(spec: GeometrySpec, source: str | None, diameter: float | None) -> Pipe:
    try:
        return build_pipe(spec.start, spec.heading, spec.segments, end=spec.end,
                          diameter=diameter)
    except InputError as err:
        raise err.within("geometry").with_source(source) from None


def _check_unit_length(pipe: Pipe, source: str | None) -> None:
    total = pipe.total_length
    if abs(total - 1.0) > LENGTH_TOL:
        raise InputError(
            "geometry.segments",
            f"the total length of a dimensionless scene must be 1, got {total:.12g}",
            f"divide all lengths, radii and points by {total:.12g}, or give a [physical] table",
            source,
        )


def _check_unit_direction(t: _Table, given: dict[str, float]) -> None:
    """The direction of gravity (gx, gy), where given, is a unit vector."""
    if "gx" not in TERM_PARAMETERS or not ({"gx", "gy"} & set(given)):
        return
    gx, gy = (given.get(k, TERM_PARAMETERS[k][0]) for k in ("gx", "gy"))
    if abs(math.hypot(gx, gy) - 1.0) > 1e-9:
        raise t.error("gx" if "gx" in given else "gy",
                      f"(gx, gy) = ({gx:g}, {gy:g}) is not a unit vector",
                      "give the unit direction of gravity, e.g. gx = 0.0, gy = -1.0 (along -Y)")


def _parameters(top: _Table) -> Parameters | Physical:
    has_dimless, has_phys = top.has("parameters"), top.has("physical")
    if has_dimless == has_phys:
        problem = "both are given" if has_dimless else "neither is given"
        raise top.error("parameters", f"give exactly one of [parameters] and [physical]; {problem}",
                        "use [parameters] (beta, Pi0, u) or [physical] (E, rho_pipe, ...)")
    if has_dimless:
        # the paper's groups, and any parameter of a term added in derive/ (by its generated
        # name, default the generated one): a new term needs no edit here
        t = top.table("parameters", ("beta", "Pi0", "u", *sorted(TERM_PARAMETERS)))
        extra = tuple((name, t.number(name)) for name in sorted(TERM_PARAMETERS)
                      if t.has(name))
        _check_unit_direction(t, dict(extra))
        values = {k: t.number(k) for k in ("beta", "Pi0")}
        try:  # the ranges: Parameters' own checks, as in the library
            return Parameters(u=t.number("u", 0.0), **values, extra=extra)
        except InputError as err:
            raise t.wrap(err) from None
    t = top.table("physical", ("E", "rho_pipe", "rho_fluid", "d_outer", "d_inner", "U", "g",
                               "g_direction"))
    values = [t.number(k) for k in ("E", "rho_pipe", "rho_fluid", "d_outer", "d_inner")]
    # read before the try: their errors are already under physical.
    U, g, g_dir = t.number("U", 0.0), t.number("g", 0.0), t.number("g_direction", -90.0)
    try:
        return Physical(*values, U=U, g=g, g_direction=g_dir)
    except InputError as err:
        raise t.wrap(err) from None


#: The [numerics] keys only some integrators read, and which.
INTEGRATOR_KEYS = {"rho_inf": ("genalpha",), "hht_alpha": ("hht",)}


def _numerics(top: _Table) -> Numerics:
    t = top.table("numerics", D.keys("numerics"))
    if t is None:
        return Numerics()
    gauss_points = t.get("gauss_points", ranged=False)
    if not D.MIN_GAUSS_POINTS <= gauss_points <= D.MAX_GAUSS_POINTS:
        why = (": fewer points do not integrate the element's mass matrix exactly (S^T S is of "
               "degree 6, an n-point Gauss rule is exact to degree 2 n - 1) and leave it singular"
               if gauss_points < D.MIN_GAUSS_POINTS else "")
        raise t.error("gauss_points", f"must be in {D.MIN_GAUSS_POINTS}..{D.MAX_GAUSS_POINTS}, got "
                      f"{gauss_points}{why}", f"give gauss_points in {D.MIN_GAUSS_POINTS}.."
                      f"{D.MAX_GAUSS_POINTS} (the default is {D.GAUSS_POINTS})")
    numerics = Numerics(gauss_points=gauss_points, **{
        key: t.get(key) for key in D.keys("numerics") if key != "gauss_points"})
    for key, user in INTEGRATOR_KEYS.items():  # a key the chosen integrator does not read
        if t.has(key) and numerics.integrator not in user:
            raise t.error(key, f"does not apply to integrator = {numerics.integrator!r} (it "
                          f"sets {' and '.join(repr(u) for u in user)})",
                          f"remove {key}, or choose integrator = {user[0]!r}")
    if numerics.tolerance is not None:
        _check_tolerance(t, numerics)
    return numerics


#: The analyses that integrate in time with numerics.integrator (and its tolerance); the
#: continuations shoot on the RK4 period map, whose exact derivative (the variational
#: equations) their Newton needs, and the others do not integrate.
INTEGRATING = ("response", "bifurcation", "atlas")


def _integrator_used(top: _Table, numerics: Numerics, analyses: Mapping[str, Analysis]) -> None:
    """Refuse numerics.integrator (not RK4) or numerics.tolerance in a scene where no
    analysis reads them: a continuation alone shoots on the RK4 period map."""
    if "continuation" not in analyses or any(a in analyses for a in INTEGRATING):
        return
    t = top.table("numerics", D.keys("numerics"))
    for key, unused in (("integrator", numerics.integrator != "rk4"),
                        ("tolerance", numerics.tolerance is not None)):
        if unused:
            raise t.error(key, "is read by no analysis of this scene: "
                          "[analysis.continuation] shoots on the RK4 period map (the Newton "
                          "of every point needs its exact derivative)",
                          f"remove {key} (the continuation's own Newton tolerance is "
                          "analysis.continuation.tol)")


def _check_tolerance(t: _Table, numerics: Numerics) -> None:
    """Refuse a tolerance where integrators.run would (RK4 is fixed-step; the step
    control fails for Newmark and for rho_inf outside integrators.ADAPTIVE_RHO)."""
    if numerics.integrator == "rk4":
        raise t.error("tolerance", "RK4 is fixed-step (the paper's scheme)",
                      'use integrator = "genalpha" with a tolerance, or leave tolerance out')
    try:
        check_adaptive(numerics.integrator, numerics.rho_inf, numerics.hht_alpha)
    except InputError as err:
        raise err.with_source(t.source) from None


def _supports(top: _Table, pipe: Pipe) -> tuple[tuple[Support, ...], DofMap]:
    t = top.table("supports", ("start", "end", "intermediate"))
    if t is None:
        t = _Table({}, "supports", top.source, ())
    kinds = tuple(SUPPORT_KINDS)
    supports = [Support(0, t.string("start", "clamped", kinds)),
                Support(pipe.tip_node, t.string("end", "free", kinds))]
    owner = {0: ("supports.start", supports[0].kind),
             pipe.tip_node: ("supports.end", supports[1].kind)}
    fields = ["supports.start", "supports.end"]
    for path, item in t.items("intermediate", []):
        s = _Table(item, path, top.source, ("node", "type"))
        node = s.integer("node", ge=0)
        if node > pipe.tip_node:
            raise s.error("node", f"node {node} does not exist",
                          f"expected a node index in 0..{pipe.tip_node}")
        kind = s.string("type", choices=kinds)
        if node in owner and owner[node][1] != kind:
            raise s.error("node", f"node {node} already has the {owner[node][1]!r} support of "
                          f"{owner[node][0]}", "give one support per node")
        owner.setdefault(node, (path, kind))
        supports.append(Support(node, kind))
        fields.append(f"{path}.type")
    try:
        dofmap = build_dofmap(pipe, supports, fields)
    except InputError as err:
        raise err.with_source(top.source) from None
    return tuple(supports), dofmap


def _excitation(top: _Table) -> Excitation | None:
    t = top.table("excitation", ("d0", "omega", "direction"))
    if t is None:
        return None
    d0, omega = t.number("d0"), t.number("omega", gt=0.0)
    value = t.data.get("direction", "x")
    if value in ("x", "y"):
        direction = 0.0 if value == "x" else 90.0
    elif _is_number(value) and math.isfinite(value):
        direction = float(value)
    else:
        raise t.error("direction", f"expected \"x\", \"y\" or an angle in degrees, got "
                      f"{_describe(value)}", "write direction = \"x\", \"y\" or e.g. 45.0")
    return Excitation(d0, omega, direction)


def _static(t: _Table, ctx: dict) -> StaticAnalysis:
    return StaticAnalysis(t.get("u", (ctx["u"],)))


def _modes(t: _Table, ctx: dict) -> ModesAnalysis:
    count = t.get("count")
    if count > ctx["n_free"]:
        raise t.error("count", f"{count} modes requested but the model has {ctx['n_free']} free "
                      "coordinates", f"give count <= {ctx['n_free']} or use more elements")
    return ModesAnalysis(t.get("u", ctx["u"]), count)


def _stability(t: _Table, ctx: dict) -> StabilityAnalysis:
    return StabilityAnalysis(t.get("u_min"), t.get("u_max"),
                             t.get("u_step", ctx["numerics"].u_step), t.get("tol"))


def _exponent_keys(t: _Table) -> None:
    """lyapunov_time without lyapunov = true would be read by nothing: refused."""
    if t.has("lyapunov_time") and not t.get("lyapunov"):
        raise t.error("lyapunov_time", "is given but lyapunov is not true, so no exponent is "
                      "computed", "set lyapunov = true, or remove lyapunov_time")


def _response(t: _Table, ctx: dict) -> ResponseAnalysis:
    _exponent_keys(t)
    return ResponseAnalysis(
        t_end=t.get("t_end"),
        record_from=t.get("record_from"),
        perturb_tip=t.get("perturb_tip"),
        u=t.get("u", ctx["u"]),
        dt=t.get("dt", ctx["numerics"].dt),
        output_every=t.get("output_every"),
        lyapunov=t.get("lyapunov"),
        lyapunov_time=t.get("lyapunov_time"),
    )


def _bifurcation(t: _Table, ctx: dict) -> BifurcationAnalysis:
    _exponent_keys(t)
    parameter = t.get("parameter")
    forced = ctx["excitation"] is not None
    if parameter == "omega" and not forced:
        raise t.error("parameter", "sweeping omega needs an [excitation] table",
                      "add [excitation] with d0, omega and direction")
    start = t.get("start", when=f'parameter = "{parameter}"')
    stop, step = t.get("stop"), t.get("step")
    span = (stop - start) / step  # inf for a step below 1e-308 of the range: no int of it
    if span >= MAX_SWEEP_POINTS or _sweep_count(start, stop, step) > MAX_SWEEP_POINTS:
        count = _sweep_count(start, stop, step) if span < 1e15 else f"{span:.3g}"
        raise t.error("step", f"gives {count} parameter values",
                      f"use a step that gives at most {MAX_SWEEP_POINTS} values")
    point = _point_settings(t, forced)
    return BifurcationAnalysis(
        parameter=parameter, start=start, stop=stop, step=step, **point,
        poincare_at=_sweep_values_at(t, "poincare_at", start, stop, point["sampling"]),
    )


def _point_settings(t: _Table, forced: bool) -> dict:
    """The per-point keys of a sweep (defaults.ATLAS_POINT_KEYS), read in their order:
    [analysis.bifurcation]'s and [analysis.atlas]'s alike."""
    point = {}
    for key in D.ATLAS_POINT_KEYS:
        if key == "sampling":
            point[key] = t.get("sampling", "stroboscopic" if forced else "peaks")
            if point[key] == "stroboscopic" and not forced:
                raise t.error("sampling", "stroboscopic sampling needs a forcing period",
                              "add an [excitation] table or use sampling = \"peaks\"")
        else:
            point[key] = t.get(key)
    return point


def _atlas(t: _Table, ctx: dict) -> AtlasAnalysis:
    """[analysis.atlas]: two different parameters of ATLAS_AXES, each a range in its bounds,
    at most MAX_SWEEP_POINTS points in all; the per-point keys as [analysis.bifurcation]'s."""
    _exponent_keys(t)
    names = ", ".join(ATLAS_AXES)
    grid: dict = {}
    for axis in ("x", "y"):
        name = t.get(axis)
        if axis == "y" and name == grid["x"]:
            raise t.error("y", f"is the same parameter as x = {name!r}",
                          f"give the two axes different parameters of: {names}")
        bound = ATLAS_AXES[name]
        start = t.get(f"{axis}_start")
        if (bound.gt is not None and not start > bound.gt) or (bound.ge is not None
                                                               and not start >= bound.ge):
            rel = f"> {bound.gt:g}" if bound.gt is not None else f">= {bound.ge:g}"
            raise t.error(f"{axis}_start", f"{name} (the {bound.meaning}) must be {rel}, got "
                          f"{start:g}", f"give {axis}_start {rel}")
        grid.update({axis: name, f"{axis}_start": start, f"{axis}_stop": t.get(f"{axis}_stop"),
                     f"{axis}_step": t.get(f"{axis}_step")})
    if ctx["excitation"] is None:
        raise t.error("x", "an atlas needs an [excitation] table (omega and d0 are its "
                      "parameters, and every atlas spans one of them)",
                      "add [excitation] with d0, omega and direction")
    counts = {axis: grid[f"{axis}_stop"] - grid[f"{axis}_start"] for axis in ("x", "y")}
    counts = {axis: (_sweep_count(grid[f"{axis}_start"], grid[f"{axis}_stop"],
                                  grid[f"{axis}_step"]) if span / grid[f"{axis}_step"] < 1e15
                     else math.inf) for axis, span in counts.items()}
    if counts["x"] * counts["y"] > MAX_SWEEP_POINTS:
        axis = max(counts, key=lambda k: counts[k])
        raise t.error(f"{axis}_step", f"gives {counts['x']:g} x {counts['y']:g} points",
                      f"use steps that give at most {MAX_SWEEP_POINTS} points in all")
    return AtlasAnalysis(**grid, **_point_settings(t, True))


def _sweep_values_at(t: _Table, key: str, start: float, stop: float,
                     sampling: str) -> tuple[float, ...]:
    """Parameter values within [start, stop] (each plotted at the nearest swept value)."""
    values = t.get(key)
    bad = [v for v in values if not start <= v <= stop]
    if bad:
        raise t.error(key, f"{bad[0]:g} is outside the sweep {start:g} .. {stop:g}",
                      "give values between start and stop")
    if values and sampling != "stroboscopic":
        raise t.error(key, "a Poincare map needs stroboscopic sampling",
                      "remove poincare_at, or use sampling = \"stroboscopic\"")
    return values


def _setting_keys(when: str, other: str) -> tuple[str, ...]:
    """The keys of [analysis.continuation] under ``when`` that ``other`` does not have."""
    theirs = {o.key for o in D.OPTIONS if o.table == "analysis.continuation" and o.when == other}
    return tuple(o.key for o in D.OPTIONS if o.table == "analysis.continuation"
                 and o.when == when and o.key not in theirs)


_U_KEYS = _setting_keys('parameter = "u"', 'parameter = "omega"')
_OMEGA_KEYS = _setting_keys('parameter = "omega"', 'parameter = "u"')


def _continuation(t: _Table, ctx: dict) -> ContinuationAnalysis:
    parameter = t.get("parameter")
    when = f'parameter = "{parameter}"'
    forced = ctx["excitation"] is not None
    other = _OMEGA_KEYS if parameter == "u" else _U_KEYS
    wrong = next((k for k in other if t.has(k)), None)
    if wrong is not None:
        raise t.error(wrong, f"is a key of the {'omega' if parameter == 'u' else 'u'} "
                      "continuation", f"remove it, or set parameter = "
                      f"\"{'omega' if parameter == 'u' else 'u'}\"")
    if parameter == "omega":
        if not forced:
            raise t.error("parameter", "continuing the forced response in omega needs an "
                          "[excitation] table", "add [excitation] with d0, omega and direction")
        start, stop = t.get("start", when=when), t.get("stop", when=when)
        if stop == start:
            raise t.error("stop", f"equals start = {start:g}", "give stop != start")
        step = t.get("step", when=when)
        span = abs(stop - start)
        if step > span:  # the first arclength step would leave the range: a one-point branch
            raise t.error("step", f"{step:g} is larger than the omega range |stop - start| = "
                          f"{span:g}", f"give step <= {span:g} (a tenth of it or less follows "
                          "the response)")
        return ContinuationAnalysis(u_max=0.0, u_stop=0.0, ds=0.0,
                                    max_points=t.get("max_points", when=when), eps=(),
                                    parameter="omega", start=start, stop=stop, step=step,
                                    transient=t.get("transient", when=when),
                                    tol=t.get("tol", when=when))
    if forced:
        raise t.error("u_stop", "the limit-cycle continuation is of the unforced pipe",
                      "remove [excitation] from this scene, or set parameter = \"omega\" "
                      "to continue the forced response")
    u_max = t.get("u_max", when=when)
    eps = t.get("eps", when=when)
    try:  # the rule continuation.limit_cycle_branch checks too
        checks.cycle_amplitudes(eps)
    except InputError as err:
        raise t.wrap(err) from None
    return ContinuationAnalysis(u_max=u_max, u_stop=t.get("u_stop", when=when),
                                ds=t.get("ds", when=when),
                                max_points=t.get("max_points", when=when, ge=len(eps)),
                                eps=eps, tol=t.get("tol", when=when))


_PARSERS = {
    "static": _static,
    "modes": _modes,
    "stability": _stability,
    "response": _response,
    "bifurcation": _bifurcation,
    "continuation": _continuation,
    "atlas": _atlas,
}


def _analyses(top: _Table, ctx: dict) -> Mapping[str, Analysis]:
    t = top.table("analysis", _ANALYSES)
    result: dict[str, Analysis] = {}
    if t is not None:
        for name in t.data:
            parse = _PARSERS[name]
            result[name] = parse(t.table(name, D.keys(f"analysis.{name}")), ctx)
    return MappingProxyType(result)


# --------------------------------------------------------------------------- entry points


def parse_scene(data: Mapping[str, Any], source: str | os.PathLike[str] | None = None) -> Scene:
    """Validate a scene given as a dict (as returned by tomllib).

    Args:
        data: The scene's top-level table.
        source: File the data came from, used in error messages.

    Returns:
        The validated Scene.

    Raises:
        InputError: The first problem found, naming the key path.
    """
    source = None if source is None else os.fspath(source)
    top = _Table(data, "", source, _TOP_KEYS)
    default_title = Path(source).stem if source else ""
    title = top.string("title", default_title)
    description = top.string("description", "")
    spec = _geometry(top)
    numerics = _numerics(top)
    parameters = _parameters(top)
    physical = isinstance(parameters, Physical)
    pipe = _build_pipe(spec, source, parameters.d_outer if physical else None)
    if physical:
        base_u = velocity_to_u(parameters.U, parameters, pipe.total_length)
    else:
        _check_unit_length(pipe, source)
        base_u = parameters.u
    supports, dofmap = _supports(top, pipe)
    points = _points(top, pipe, parameters if physical else None)
    excitation = _excitation(top)
    ctx = {"u": base_u, "numerics": numerics, "excitation": excitation,
           "n_free": dofmap.n_free}
    analyses = _analyses(top, ctx)
    _integrator_used(top, numerics, analyses)
    return Scene(title, description, spec, pipe, supports, parameters, excitation, analyses,
                 numerics, source, points=points)


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a TOML scene file.

    Args:
        path: Path of the .toml file.

    Returns:
        The validated Scene.

    Raises:
        InputError: Unreadable file, TOML syntax error or invalid content.
    """
    source = os.fspath(path)
    try:
        text = Path(source).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError("file", f"cannot read it ({err.__class__.__name__}: "
                         f"{getattr(err, 'strerror', None) or err})",
                         "check the path and that the file is UTF-8 text", source) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise _toml_error(text, str(err), source) from None
    return parse_scene(data, source)


# --------------------------------------------------------------------------- mesh warnings

#: Fewest elements in total for a stability scan or a sweep in u (flutter).
MIN_ELEMENTS_STABILITY = 3
#: Fewest elements per segment of a chain with bends.
MIN_ELEMENTS_PER_BENT_SEGMENT = 2


def mesh_warnings(scene: Scene) -> list[str]:
    """Warnings, one line each, where the mesh is obviously too coarse for what is asked.

    The rules and the convergence check behind them (Pi0 = 1e4; u_cr to 1e-3, from
    eigen.stability; |w_k| at u = 0 against Euler-Bernoulli's (k - 1/2)^2 pi^2 roughly):

    * a stability scan, or a bifurcation sweep in u, needs at least MIN_ELEMENTS_STABILITY = 3
      elements in total. Straight cantilever u_cr with 1, 2, 3, 4, 6, 12 elements:
      beta = 0.2: none up to u = 16, 5.58, 5.62, 5.60, 5.59, 5.59;
      beta = 0.5: none, 11.17, 9.36, 9.45, 9.35, 9.32;
      beta = 0.65: none, 12.21, 10.27, 10.64, 10.45, 10.41.
      One element misses the flutter, two are up to 20 % high, three are within 1 %.
    * ``count`` modes need at least ``count`` elements: mode k of the straight cantilever is
      16-58 % off with k - 1 elements and within 1.5 % with k (modes 1-4, 1-6 elements).
    * in a chain with bends (more than one segment, one of them an arc) every segment needs at
      least MIN_ELEMENTS_PER_BENT_SEGMENT = 2 elements: the paper's L-pipe with 1 element per
      segment has modes 1-4 off by 2.4, 8.7, 18 and 24 % (2 per segment: within 2 %; u_cr
      7.41, 7.54, 7.32, 7.29, 7.28 with 1, 2, 3, 4, 8 per segment).

    Args:
        scene: A validated scene.

    Returns:
        Human-readable warnings (empty if none applies), each naming the key to change.
    """
    n = scene.pipe_given.n_elements
    segments = scene.geometry.segments
    elements = f"{n} element{'s' * (n != 1)}"
    warnings = []
    scans = [f"analysis.{name}" for name, a in scene.analyses.items()
             if isinstance(a, StabilityAnalysis)
             or (isinstance(a, BifurcationAnalysis) and a.parameter == "u")
             or (isinstance(a, AtlasAnalysis) and "u" in (a.x, a.y))]
    if scans and n < MIN_ELEMENTS_STABILITY:
        warnings.append(
            f"{' and '.join(scans)}: the mesh has {elements}; finding flutter needs at least "
            f"{MIN_ELEMENTS_STABILITY} (the straight cantilever shows no flutter up to u = 16 "
            "with 1 element and a u_cr up to 20 % high with 2, within 1 % with 3): give more "
            "elements in geometry.segments")
    modes = scene.analyses.get("modes")
    if isinstance(modes, ModesAnalysis) and n < modes.count:
        warnings.append(
            f"analysis.modes: {modes.count} modes asked but the mesh has {elements}; mode k "
            "needs at least k elements (the straight cantilever's mode k is 16-58 % off with "
            "k - 1): give more elements in geometry.segments or a smaller count")
    if len(segments) > 1 and any(isinstance(seg, Arc) for seg in segments):
        coarse = [i for i, seg in enumerate(segments)
                  if seg.elements < MIN_ELEMENTS_PER_BENT_SEGMENT]
        if coarse:
            keys = ", ".join(f"geometry.segments[{i}]" for i in coarse)
            warnings.append(
                f"{keys}: fewer than {MIN_ELEMENTS_PER_BENT_SEGMENT} elements in a segment of a "
                "chain with bends (the paper's L-pipe with 1 element per segment has modes 2-4 "
                "off by 9-24 %, within 2 % with 2): give elements >= "
                f"{MIN_ELEMENTS_PER_BENT_SEGMENT}")
    return warnings
