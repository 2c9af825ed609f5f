# SPDX-License-Identifier: MIT
"""Every numerical default, in one table (dimensionless unless said).

OPTIONS, in the manner of FFCx's options table (ffcx/options.py), has one Option per key of a
scene's [numerics] table and of every [analysis.*] table: its type, default, range or choices,
a one-line doc and its unit. The scene parser (scene.py, through table_reader._Table.get)
takes each key's default, range and valid keys from it; the Numerics dataclass below and the
analysis specs (scene_types) take their defaults from the constants it is built of, and so do
the solvers' keyword defaults (statics, eigen, continuation, accuracy, ...). docs/scenes.md
documents the keys; tests/unit/test_defaults.py fails when its default column, the parser, the
dataclasses or a solver's signature disagree with the table.

This module imports nothing of ancfpipe (the base layer, docs/architecture.md).

HHT_ALPHA: -0.05. The one implicit loop (_core.genalpha, HHT its case by
stepping.coefficients) has no default of its own and always receives this value from
dynamics.simulate; -0.05 is what every shipped scene and pinned
result uses (numerics.hht_alpha has always defaulted to it). It damps the highest (axial, Pi0)
modes (h omega -> inf) to a spectral radius (1 + alpha) / (1 - alpha) = 0.905 per step, enough
to keep the unresolved axial modes quiet, while damping the resolved bending motion less than
-0.1 would (0.82 at infinity); changing it would move the pinned HHT results.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

# --------------------------------------------------------------------------- [numerics]

#: Gauss points per element (5 is converged: the mass integrand is degree 6, exact from 4).
GAUSS_POINTS = 5
#: Fewest Gauss points per element: the mass matrix integrand S^T S of a straight element is a
#: polynomial of degree 6 in x, and an n-point Gauss rule is exact to degree 2 n - 1 (A.5).
#: With 3 points the element mass matrix has rank 6 of 8 (0.4 % off), with 2 rank 4.
MIN_GAUSS_POINTS = 4
#: Most Gauss points per element accepted.
MAX_GAUSS_POINTS = 20
#: Relative Newton tolerance of the statics (statics module docstring: max |r| <= tol * s).
NEWTON_TOL = 1e-10
#: Largest step in u of the static continuation (docs/model.md, "Static continuation").
U_STEP = 0.25
#: Time integrator: "rk4" (the paper's), "hht", "genalpha" or "newmark".
INTEGRATOR = "rk4"
#: Every time integrator a scene may name (numerics.integrator).
INTEGRATORS = ("rk4", "hht", "genalpha", "newmark")
#: Generalized-alpha spectral radius at infinity (Chung and Hulbert 1993); 0.9 is inside the
#: range [0.5, 0.92] where its step control works with a tolerance (integrators.ADAPTIVE_RHO).
RHO_INF = 0.9
#: HHT-alpha numerical damping parameter in [-1/3, 0] (module docstring for the choice).
HHT_ALPHA = -0.05
#: HHT steps per period of the fastest resolved motion, and the range a scene may give.
STEPS_PER_PERIOD = 40
MIN_STEPS_PER_PERIOD = 8
MAX_STEPS_PER_PERIOD = 100_000
#: Smallest numerics.tolerance accepted. Below it the estimate stops following the
#: tolerance: the local tolerance (0.2 tolerance x tip range) and Newton's (1e-2 of it) near
#: the round-off of a state of size 1 accumulated over the millions of steps such a run
#: takes. Measured on the u = 8 L-pipe (12 elements, window 5..10): 1e-7 met (estimate
#: 4.8e-9, 6 s), 1e-8 reached 1.1e-8 (13 s), 1e-10 5.1e-10 (37 s), 1e-12 1.9e-9 (36 s);
#: RK4 at its default step is at about 1e-9 on the tip-X range for less.
MIN_TOLERANCE = 1e-8
#: Make the expensive error estimates (second mesh, half step) by default: no (they double
#: the cost or more); numerics.error_estimate / ancfpipe run --error-estimate switch them on.
ERROR_ESTIMATE = False

# --------------------------------------------------------------------------- [analysis.*]

#: [analysis.modes] count: modes reported (the paper's figures show four).
MODES_COUNT = 4
#: [analysis.stability] u_min: the scan starts on the static path at u = 0.
STABILITY_U_MIN = 0.0
#: Stability scan: the bracket width in u to which u_cr is refined (its grid step is U_STEP).
STABILITY_TOL = 1e-4
#: [analysis.response]: recorded from the start, unperturbed, every step kept, no exponent.
RECORD_FROM = 0.0
PERTURB_TIP = (0.0, 0.0)
OUTPUT_EVERY = 1
LYAPUNOV = False
#: [analysis.bifurcation]: per swept value 50 samples after a transient of 100 (time), one
#: forcing period apart (stroboscopic) or within at most 100 of recording (peaks); warm starts;
#: tip X sampled; an exponent (if asked) averaged over 30.
SWEEP_PARAMETERS = ("omega", "u")
SWEEP_SAMPLES = 50
SWEEP_T_TRANSIENT = 100.0
SWEEP_PERIODS = 1
SWEEP_T_RECORD = 100.0
SAMPLINGS = ("stroboscopic", "peaks")
WARM_START = True
RECORDS = ("x", "y")
RECORD = "x"
LYAPUNOV_TIME = 30.0
#: [analysis.atlas]: the parameters an atlas may span (scene_types.ATLAS_AXES gives each its
#: range and label: a model parameter joins the atlas there and here), and the per-point
#: settings it shares with [analysis.bifurcation] (their defaults are the sweep's).
ATLAS_PARAMETERS = ("u", "omega", "d0")
ATLAS_POINT_KEYS = ("samples", "t_transient", "periods", "t_record", "sampling", "warm_start",
                    "record", "perturb_tip", "lyapunov", "lyapunov_time")
#: Initial tip displacement of the bifurcation sweeps (the paper's 0.001 along Y, sec. 3.3).
SWEEP_PERTURBATION = (0.0, 0.001)
#: [analysis.continuation]: the limit cycle in u (the default) from a scan to 12, followed to
#: u = 8 in arclength steps of 1, at most 30 points, first cycles at amplitudes 0.2, 0.4, 0.6.
CONTINUATION_PARAMETERS = ("u", "omega")
CONTINUATION_PARAMETER = "u"
CYCLE_U_MAX = 12.0
CYCLE_U_STOP = 8.0
CYCLE_DS = 1.0
CYCLE_MAX_POINTS = 30
CYCLE_EPS = (0.2, 0.4, 0.6)
#: ... and the forced branch in omega: at most 200 points, from the equilibrium at rest.
FORCED_MAX_POINTS = 200
FORCED_TRANSIENT = 0.0
#: Newton tolerance of every point of a continuation (relative residual of the RK4 period
#: map; numerics.newton_tol is the statics'): the limit cycles' and the forced branch's.
CYCLE_TOL = 1e-8
FORCED_TOL = 1e-9

# --------------------------------------------------------------------------- no scene key

#: RK4 step as a fraction of its stability limit when no dt is given.
RK4_SAFETY = 0.8


@dataclass(frozen=True)
class Numerics:
    """The numerical settings: the [numerics] table of a scene, each default from above.

    Attributes:
        gauss_points: Gauss points per element.
        dt: Time step (dimensionless), or None to let the runtime choose.
        newton_tol: Newton convergence tolerance.
        u_step: Flow-velocity step of the continuation.
        integrator: "rk4" (the paper's explicit scheme, step set by the stiff axial modes),
            "hht" (implicit HHT-alpha, step set by accuracy; several times faster for sweeps),
            "genalpha" (generalized-alpha, rho_inf) or "newmark" (average acceleration);
            the last two run in integrators.run.
        hht_alpha: HHT numerical damping parameter in [-1/3, 0].
        steps_per_period: HHT steps per period of the fastest resolved motion.
        rho_inf: generalized-alpha spectral radius at infinity in [0, 1].
        tolerance: relative error wanted for the reported response quantities (adaptive
            steps in integrators.run), or None for a fixed step.
        error_estimate: also make the expensive error estimates (a second mesh for statics,
            modes and u_cr; a second run at dt / 2 for responses); the cheap ones are always
            made (docs/scenes.md, "Errors in summary.json").
    """

    gauss_points: int = GAUSS_POINTS
    dt: float | None = None
    newton_tol: float = NEWTON_TOL
    u_step: float = U_STEP
    integrator: str = INTEGRATOR
    hht_alpha: float = HHT_ALPHA
    steps_per_period: int = STEPS_PER_PERIOD
    rho_inf: float = RHO_INF
    tolerance: float | None = None
    error_estimate: bool = ERROR_ESTIMATE


# --------------------------------------------------------------------------- the table


class _Marker:
    def __init__(self, name: str):
        self.name = name

    def __repr__(self) -> str:
        return self.name


#: The default of a key that must be given.
REQUIRED = _Marker("REQUIRED")
#: The default of a key that the parser takes from elsewhere in the scene (the scene's u,
#: numerics.u_step, ...); Option.default_doc says from where.
FROM_SCENE = _Marker("FROM_SCENE")

#: The value types of a key (table_reader._Table's getters): "numbers" is a number or a
#: non-empty array of numbers, "pair" an array of two numbers.
TYPES = ("integer", "number", "numbers", "string", "bool", "pair")


@dataclass(frozen=True)
class Option:
    """One key of a scene table.

    Attributes:
        table: The table's key path, "numerics" or "analysis.NAME".
        key: The key.
        type: One of TYPES.
        default: The value a scene without the key gets, REQUIRED or FROM_SCENE.
        doc: One line: what it sets.
        unit: The scale it is measured in: every value is dimensionless, times in T0 ("T0"),
            the tip's displacements in pipe lengths ("L"); "" for pure numbers.
        gt, ge, lt, le: The range (numbers and integers): a bound, the name of a key of the
            same table read before this one, or None.
        choices: The values a string may take.
        default_doc: The default in words (docs/scenes.md's default column) where it is not a
            constant: FROM_SCENE, or None or () standing for an absent value.
        fix: The advice of a value out of range, if not the generic one ("{key}" placeholders
            are the values of the keys read before it).
        when: The setting under which this entry holds, e.g. 'parameter = "omega"' (the keys
            of [analysis.continuation] differ by parameter); "" for always.
    """

    table: str
    key: str
    type: str
    default: Any
    doc: str
    unit: str = ""
    gt: float | str | None = None
    ge: float | str | None = None
    lt: float | str | None = None
    le: float | str | None = None
    choices: tuple[str, ...] | None = None
    default_doc: str = ""
    fix: str = ""
    when: str = ""

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"{self.table}.{self.key}: unknown type {self.type!r}")
        if self.type == "integer" and (self.gt is not None or self.lt is not None):
            raise ValueError(f"{self.table}.{self.key}: an integer's range is ge and le")
        words = self.default is FROM_SCENE or self.default is None or self.default == ()
        if words != bool(self.default_doc):
            raise ValueError(f"{self.table}.{self.key}: default_doc is for FROM_SCENE, None "
                             "and () defaults, and only for them")

    @property
    def name(self) -> str:
        """Its key path, e.g. "analysis.modes.count"."""
        return f"{self.table}.{self.key}"


_U = 'parameter = "u"'
_OMEGA = 'parameter = "omega"'
_T = "T0"  # dimensionless time tau = t / T0 (docs/scenes.md, Units)
_L = "L"  # a displacement divided by the pipe's length

OPTIONS: tuple[Option, ...] = (
    # [numerics]
    Option("numerics", "gauss_points", "integer", GAUSS_POINTS, "Gauss points per element",
           ge=MIN_GAUSS_POINTS, le=MAX_GAUSS_POINTS),
    Option("numerics", "dt", "number", None, "time step", _T, gt=0.0,
           default_doc="chosen by the runtime"),
    Option("numerics", "newton_tol", "number", NEWTON_TOL,
           "relative Newton tolerance: max |r| <= newton_tol * s", gt=0.0),
    Option("numerics", "u_step", "number", U_STEP, "flow-velocity step of continuations",
           gt=0.0),
    Option("numerics", "integrator", "string", INTEGRATOR, "time integrator",
           choices=INTEGRATORS),
    Option("numerics", "hht_alpha", "number", HHT_ALPHA, "HHT numerical damping",
           ge=-1.0 / 3.0, le=0.0),
    Option("numerics", "steps_per_period", "integer", STEPS_PER_PERIOD,
           "implicit steps per period of the fastest resolved motion",
           ge=MIN_STEPS_PER_PERIOD, le=MAX_STEPS_PER_PERIOD),
    Option("numerics", "rho_inf", "number", RHO_INF,
           "generalized-alpha spectral radius at infinity", ge=0.0, le=1.0),
    Option("numerics", "tolerance", "number", None,
           "relative error wanted for the response (adaptive steps)", ge=MIN_TOLERANCE,
           lt=1.0, default_doc="none (fixed step)",
           fix=f"give a relative error in [{MIN_TOLERANCE:g}, 1) such as 1e-3 (below "
               f"{MIN_TOLERANCE:g} round-off keeps the estimate above the tolerance: use RK4 "
               "at its default step, about 1e-9), or leave it out"),
    Option("numerics", "error_estimate", "bool", ERROR_ESTIMATE,
           "also make the expensive error estimates"),
    # [analysis.static]
    Option("analysis.static", "u", "numbers", FROM_SCENE,
           "flow velocities at which equilibria are reported", default_doc="the scene's u"),
    # [analysis.modes]
    Option("analysis.modes", "u", "number", FROM_SCENE, "flow velocity",
           default_doc="the scene's u"),
    Option("analysis.modes", "count", "integer", MODES_COUNT, "number of modes", ge=1),
    # [analysis.stability]
    Option("analysis.stability", "u_min", "number", STABILITY_U_MIN, "first flow velocity",
           ge=0.0, fix="the scan starts from the static path at u = 0; give u_min >= 0"),
    Option("analysis.stability", "u_max", "number", REQUIRED, "last flow velocity",
           gt="u_min", fix="give u_max > u_min = {u_min:g}"),
    Option("analysis.stability", "u_step", "number", FROM_SCENE, "flow-velocity step",
           gt=0.0, default_doc="`numerics.u_step`"),
    Option("analysis.stability", "tol", "number", STABILITY_TOL,
           "tolerance on the critical flow velocity", gt=0.0),
    # [analysis.response]
    Option("analysis.response", "t_end", "number", REQUIRED, "end time", _T, gt=0.0),
    Option("analysis.response", "record_from", "number", RECORD_FROM,
           "time from which the history is kept", _T, ge=0.0, le="t_end",
           fix="give 0 <= record_from <= t_end = {t_end:g}"),
    Option("analysis.response", "perturb_tip", "pair", PERTURB_TIP,
           "initial tip displacement (dx, dy)", _L),
    Option("analysis.response", "u", "number", FROM_SCENE, "flow velocity",
           default_doc="the scene's u"),
    Option("analysis.response", "dt", "number", FROM_SCENE, "time step", _T, gt=0.0,
           default_doc="`numerics.dt`"),
    Option("analysis.response", "output_every", "integer", OUTPUT_EVERY,
           "keep every n-th time step", ge=1),
    Option("analysis.response", "lyapunov", "bool", LYAPUNOV,
           "also compute the largest Lyapunov exponent"),
    Option("analysis.response", "lyapunov_time", "number", None,
           "averaging time of the exponent", _T, gt=0.0,
           default_doc="the recorded window, `t_end - record_from`"),
    # [analysis.bifurcation]
    Option("analysis.bifurcation", "parameter", "string", REQUIRED, "swept parameter",
           choices=SWEEP_PARAMETERS),
    Option("analysis.bifurcation", "start", "number", REQUIRED, "first value", gt=0.0,
           when=_OMEGA),
    Option("analysis.bifurcation", "start", "number", REQUIRED, "first value", when=_U),
    Option("analysis.bifurcation", "stop", "number", REQUIRED, "last value, always included",
           ge="start", fix="give stop >= start = {start:g}"),
    Option("analysis.bifurcation", "step", "number", REQUIRED, "increment", gt=0.0),
    Option("analysis.bifurcation", "samples", "integer", SWEEP_SAMPLES,
           "points kept per value", ge=1),
    Option("analysis.bifurcation", "t_transient", "number", SWEEP_T_TRANSIENT,
           "time dropped after every change of the parameter", _T, ge=0.0),
    Option("analysis.bifurcation", "periods", "integer", SWEEP_PERIODS,
           "forcing periods between two stroboscopic samples", ge=1),
    Option("analysis.bifurcation", "t_record", "number", SWEEP_T_RECORD,
           "longest recording time per value (peak sampling)", _T, gt=0.0),
    Option("analysis.bifurcation", "sampling", "string", FROM_SCENE, "how a value is sampled",
           choices=SAMPLINGS,
           default_doc='`"stroboscopic"` with `[excitation]`, else `"peaks"`'),
    Option("analysis.bifurcation", "warm_start", "bool", WARM_START,
           "start every value from the final state of the previous one"),
    Option("analysis.bifurcation", "record", "string", RECORD, "tip coordinate sampled",
           choices=RECORDS),
    Option("analysis.bifurcation", "perturb_tip", "pair", None,
           "initial tip displacement of a cold start", _L,
           default_doc="the response's `perturb_tip`, else `[0.0, 0.001]`"),
    Option("analysis.bifurcation", "lyapunov", "bool", LYAPUNOV,
           "also compute the largest Lyapunov exponent at every value"),
    Option("analysis.bifurcation", "lyapunov_time", "number", LYAPUNOV_TIME,
           "averaging time of the exponent", _T, gt=0.0),
    Option("analysis.bifurcation", "poincare_at", "numbers", (),
           "values whose Poincare map is plotted", default_doc="none"),
    # [analysis.continuation]
    Option("analysis.continuation", "parameter", "string", CONTINUATION_PARAMETER,
           "the branch followed: the flutter limit cycle (u) or the forced response (omega)",
           choices=CONTINUATION_PARAMETERS),
    Option("analysis.continuation", "u_max", "number", CYCLE_U_MAX,
           "upper end of the stability scan that finds the Hopf point", gt=0.0, when=_U),
    Option("analysis.continuation", "u_stop", "number", CYCLE_U_STOP,
           "the branch is followed until u passes this", gt=0.0, when=_U),
    Option("analysis.continuation", "ds", "number", CYCLE_DS,
           "arclength step in the scaled unknowns", gt=0.0, when=_U),
    Option("analysis.continuation", "max_points", "integer", CYCLE_MAX_POINTS,
           "most points on the branch (at least len(eps))", ge=2, when=_U),
    Option("analysis.continuation", "eps", "numbers", CYCLE_EPS,
           "amplitudes of the first cycles along the critical eigenvector", when=_U),
    Option("analysis.continuation", "tol", "number", CYCLE_TOL,
           "Newton tolerance of every point (relative residual of the period map)", gt=0.0,
           lt=1e-2, when=_U),
    Option("analysis.continuation", "start", "number", REQUIRED, "first omega", gt=0.0,
           when=_OMEGA),
    Option("analysis.continuation", "stop", "number", REQUIRED,
           "the branch is followed until omega passes this", gt=0.0, when=_OMEGA,
           fix="give stop > 0, different from start"),
    Option("analysis.continuation", "step", "number", REQUIRED, "largest arclength step",
           gt=0.0, when=_OMEGA),
    Option("analysis.continuation", "max_points", "integer", FORCED_MAX_POINTS,
           "most points on the branch", ge=2, when=_OMEGA),
    Option("analysis.continuation", "transient", "number", FORCED_TRANSIENT,
           "time run from the equilibrium before the first shooting", _T, ge=0.0,
           when=_OMEGA),
    Option("analysis.continuation", "tol", "number", FORCED_TOL,
           "Newton tolerance of every point (relative residual of the period map)", gt=0.0,
           lt=1e-2, when=_OMEGA),
)



def _atlas_options() -> tuple[Option, ...]:
    """[analysis.atlas]: the grid (x inner, warm-started along it; y outer), then the
    per-point keys of [analysis.bifurcation], the same entries under this table."""
    grid = []
    for axis, role in (("x", "inner parameter (each row warm-started along it)"),
                       ("y", "outer parameter (one row per value)")):
        grid += [
            Option("analysis.atlas", axis, "string", REQUIRED, role, choices=ATLAS_PARAMETERS),
            Option("analysis.atlas", f"{axis}_start", "number", REQUIRED, f"first {axis} value"),
            Option("analysis.atlas", f"{axis}_stop", "number", REQUIRED,
                   f"last {axis} value, always included", ge=f"{axis}_start",
                   fix=f"give {axis}_stop >= {axis}_start = {{{axis}_start:g}} (an empty range "
                       "has no point)"),
            Option("analysis.atlas", f"{axis}_step", "number", REQUIRED, f"{axis} increment",
                   gt=0.0),
        ]
    shared = [replace(o, table="analysis.atlas") for o in OPTIONS
              if o.table == "analysis.bifurcation" and o.key in ATLAS_POINT_KEYS]
    return (*grid, *shared)


OPTIONS = OPTIONS + _atlas_options()

_BY_NAME = {(o.table, o.key, o.when): o for o in OPTIONS}
if len(_BY_NAME) != len(OPTIONS):
    raise ValueError("an Option is given twice")

#: The tables of OPTIONS, in order.
TABLES: tuple[str, ...] = tuple(dict.fromkeys(o.table for o in OPTIONS))


def option(table: str, key: str, when: str = "") -> Option:
    """The entry of ``key`` in ``table`` under the setting ``when`` (else the one that holds
    always). Raises KeyError if the table has no such key."""
    found = _BY_NAME.get((table, key, when)) or _BY_NAME.get((table, key, ""))
    if found is None:
        raise KeyError(f"{table}.{key}" + (f" ({when})" if when else ""))
    return found


def keys(table: str) -> tuple[str, ...]:
    """The keys of ``table``, in the table's order, each once."""
    return tuple(dict.fromkeys(o.key for o in OPTIONS if o.table == table))


# -- time stepping: stepping.Options and the compiled loops take these (stepping.py) ---------
#: Newton tolerance of the fixed-step implicit runs: max |delta q| <= this (dimensionless
#: lengths), or the remaining error estimated below it (modified Newton).
STEP_NEWTON_TOL = 1e-10
#: Under step control the Newton tolerance is this times the local tolerance atol (the
#: iteration error then 1 % of the local error allowed per step).
STEP_NEWTON_TOL_LOCAL = 1e-2
#: Newton iterations per attempt of an implicit step.
STEP_MAX_ITER = 12
#: Record spacing (time) under step control when none is given (a fixed step records every
#: step).
RECORD_SPACING = 0.01
#: Modified Newton: the iteration matrix is rebuilt when an iteration contracts by less
#: than this, or when the step differs from the factorised one by more than REFACTOR_RATIO.
NEWTON_SLOW_RATE = 0.2
REFACTOR_RATIO = 0.1
#: Step control: the smallest step, the most steps (accepted and rejected), and the band of
#: step factors within which the step (and with it the factorisation) is kept.
H_MIN = 1e-12
MAX_STEPS = 50_000_000
KEEP_STEP = (1.0, 1.2)
