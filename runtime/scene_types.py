# SPDX-License-Identifier: MIT
"""The types of a validated scene: its tables as given, the analyses asked for, and Scene.

Built by ancfpipe.scene (parse_scene, load_scene), which re-exports every name here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass, fields, replace
from typing import Union

import numpy as np

from . import defaults as D
from .defaults import Numerics
from .geometry import Pipe, Segment, unit_vector
from .memory import memory_guard
from .model import Model, Parameters
from .points import PointTerm
from .supports import DofMap, Support, build_dofmap
from .units import Dimensionless, Physical, to_dimensionless

__all__ = [
    "ATLAS_AXES",
    "Analysis",
    "AtlasAnalysis",
    "AtlasAxis",
    "BifurcationAnalysis",
    "ContinuationAnalysis",
    "Excitation",
    "GeometrySpec",
    "ModesAnalysis",
    "Numerics",
    "ResponseAnalysis",
    "Scene",
    "StabilityAnalysis",
    "StaticAnalysis",
]


def _sweep_grid(start: float, stop: float, step: float) -> tuple[int, bool]:
    """Number of grid values start + k step up to stop, and whether stop must be appended."""
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    return n, abs(start + step * (n - 1) - stop) > 1e-9 * step


def _sweep_count(start: float, stop: float, step: float) -> int:
    n, append = _sweep_grid(start, stop, step)
    return n + append


def _sweep_values(start: float, stop: float, step: float) -> np.ndarray:
    n, append = _sweep_grid(start, stop, step)
    values = start + step * np.arange(n + append, dtype=float)
    values[-1] = stop
    return values


@dataclass(frozen=True)
class GeometrySpec:
    """The [geometry] table, in the scene's length unit.

    Attributes:
        start: Position of node 0.
        heading: Tangent direction at the start (degrees from +X).
        segments: Straight, Arc and Spline segments in order.
        end: Expected end of the chain, or None.
    """

    start: tuple[float, float]
    heading: float
    segments: tuple[Segment, ...]
    end: tuple[float, float] | None


@dataclass(frozen=True)
class Excitation:
    """Base excitation w_b = d0 sin(omega tau) along a fixed direction.

    Attributes:
        d0: Amplitude (dimensionless, divided by the pipe length).
        omega: Circular frequency (dimensionless), > 0.
        direction: Direction of the motion in degrees from +X ("x" is 0, "y" is 90).
    """

    d0: float
    omega: float
    direction: float

    def vector(self) -> tuple[float, float]:
        """Unit vector of the excitation direction."""
        return unit_vector(self.direction)


@dataclass(frozen=True)
class StaticAnalysis:
    """Static equilibria at the given flow velocities (continued from u = 0)."""

    u: tuple[float, ...]


@dataclass(frozen=True)
class ModesAnalysis:
    """Eigenfrequencies and mode shapes about the equilibrium at ``u``."""

    u: float
    count: int = D.MODES_COUNT


@dataclass(frozen=True)
class StabilityAnalysis:
    """Eigenvalue tracking over u_min..u_max in steps u_step; critical u refined to ``tol``.

    u_min (defaults.STABILITY_U_MIN in a scene) has no default here: u_max, required,
    follows it; u_step's is the scene's numerics.u_step.
    """

    u_min: float
    u_max: float
    u_step: float
    tol: float = D.STABILITY_TOL


@dataclass(frozen=True)
class ResponseAnalysis:
    """Time history to ``t_end`` after a tip perturbation, recorded from ``record_from``.

    Attributes:
        t_end: End time (dimensionless).
        record_from: Time from which the history is kept.
        perturb_tip: Initial tip displacement (dx, dy), dimensionless.
        u: Flow velocity.
        dt: Time step, or None to let the runtime choose.
        output_every: Keep every n-th step.
        lyapunov: Compute the largest Lyapunov exponent for the classification.
        lyapunov_time: Its averaging time (None: the recorded window t_end - record_from).

    record_from and perturb_tip (defaults.RECORD_FROM, PERTURB_TIP in a scene) have no
    default here: u, the scene's, follows them.
    """

    t_end: float
    record_from: float
    perturb_tip: tuple[float, float]
    u: float
    dt: float | None
    output_every: int = D.OUTPUT_EVERY
    lyapunov: bool = D.LYAPUNOV
    lyapunov_time: float | None = None


@dataclass(frozen=True)
class PointSettings:
    """How one value of a sweep is computed (BifurcationAnalysis' and AtlasAnalysis'
    per-point settings, keyword-only; defaults.ATLAS_POINT_KEYS names them; their meaning
    is in BifurcationAnalysis' attributes). ``sampling``, whose default depends on the
    scene's excitation, has none.
    """

    _: KW_ONLY
    samples: int = D.SWEEP_SAMPLES
    t_transient: float = D.SWEEP_T_TRANSIENT
    periods: int = D.SWEEP_PERIODS
    t_record: float = D.SWEEP_T_RECORD
    sampling: str
    warm_start: bool = D.WARM_START
    record: str = D.RECORD
    perturb_tip: tuple[float, float] | None = None
    lyapunov: bool = D.LYAPUNOV
    lyapunov_time: float = D.LYAPUNOV_TIME


if tuple(f.name for f in fields(PointSettings)) != D.ATLAS_POINT_KEYS:
    raise ValueError("scene_types.PointSettings and defaults.ATLAS_POINT_KEYS differ")


@dataclass(frozen=True)
class BifurcationAnalysis(PointSettings):
    """Sweep of omega or u; the steady motion is sampled at every value.

    Attributes:
        parameter: "omega" or "u".
        start: First value.
        stop: Last value (>= start).
        step: Increment (> 0).
        samples: Points kept per value.
        t_transient: Time dropped after each change of the parameter.
        periods: Forcing periods between two stroboscopic samples.
        t_record: Longest recording time per value when sampling peaks.
        sampling: "stroboscopic" (once per forcing period) or "peaks" (local maxima).
        warm_start: Start each value from the end state of the previous one.
        record: Tip coordinate sampled, "x" or "y".
        perturb_tip: Initial tip displacement (dx, dy) of a cold start, or None: the
            response's perturb_tip if the scene has one, else (0, 0.001).
        lyapunov: Also compute the largest Lyapunov exponent at every value (classify).
        lyapunov_time: Its averaging time (dimensionless).
        poincare_at: Values whose Poincare map (tip X vs X rate at the strobe) is plotted.

    The fields after ``step`` are keyword-only (``sampling``, whose default depends on the
    scene's excitation, has none).
    """

    parameter: str
    start: float
    stop: float
    step: float
    _: KW_ONLY
    poincare_at: tuple[float, ...] = ()

    def values(self) -> np.ndarray:
        """Return the swept values start, start + step, ..., ending exactly at stop.

        A grid value within 1e-9 step of stop is replaced by stop; if the grid falls short of
        it, stop is appended (the last interval is then shorter than step).
        """
        return _sweep_values(self.start, self.stop, self.step)


@dataclass(frozen=True)
class ContinuationAnalysis:
    """A branch of periodic orbits followed by pseudo-arclength (continuation.py).

    ``parameter = "u"``: the flutter limit cycle of the unforced pipe from its Hopf point;
    ``"omega"``: the forced period-1 response of the scene's excitation in omega.

    Attributes:
        u_max: The stability scan (0..u_max) that finds the Hopf point u_cr (u only).
        u_stop: The branch is followed until u passes this (a point lands on it exactly).
        ds: Pseudo-arclength step (scaled unknowns: RMS of y0, T / T_cr and u).
        max_points: Most points on the branch (the first ones included).
        eps: Amplitudes along the critical eigenvector of the first cycles.
        parameter: "u" or "omega".
        start, stop: omega range of the forced branch (it starts at ``start``).
        step: largest arclength step of the forced branch (Euclidean in (y0, omega)).
        transient: time run from the equilibrium before the first shooting (omega only).
        tol: Newton tolerance of every point (relative residual of the RK4 period map; the
            statics use numerics.newton_tol).
    """

    u_max: float = D.CYCLE_U_MAX
    u_stop: float = D.CYCLE_U_STOP
    ds: float = D.CYCLE_DS
    max_points: int = D.CYCLE_MAX_POINTS
    eps: tuple[float, ...] = D.CYCLE_EPS
    parameter: str = D.CONTINUATION_PARAMETER
    start: float | None = None
    stop: float | None = None
    step: float | None = None
    transient: float = D.FORCED_TRANSIENT
    tol: float = D.CYCLE_TOL


@dataclass(frozen=True)
class AtlasAxis:
    """A parameter an atlas may span: its lower bound and the label of its axis.

    Attributes:
        name: The parameter's generated name (model.Parameters), e.g. "omega".
        label: Mathtext label of the axis.
        gt, ge: Lower bound of its values (exclusive, inclusive), or None.
        meaning: What it is, for messages.
    """

    name: str
    label: str
    gt: float | None
    ge: float | None
    meaning: str


#: The parameters an atlas may span, one row each (defaults.ATLAS_PARAMETERS names them): u
#: moves the equilibrium (continued to it, sweep_point), omega and d0 the excitation only.
ATLAS_AXES = {a.name: a for a in (
    AtlasAxis("u", "$u$", None, None, "flow velocity"),
    AtlasAxis("omega", r"$\omega$", 0.0, None, "forcing frequency"),
    AtlasAxis("d0", "$d_0$", None, 0.0, "base excitation amplitude"),
)}
if tuple(ATLAS_AXES) != D.ATLAS_PARAMETERS:
    raise ValueError("scene_types.ATLAS_AXES and defaults.ATLAS_PARAMETERS differ")


@dataclass(frozen=True)
class AtlasAnalysis(PointSettings):
    """A two-parameter atlas: a grid of x (inner) by y (outer) values, each point a sweep
    point of [analysis.bifurcation] (classified, sampled), each row warm-started along x.

    Attributes:
        x, y: The parameters of the axes (ATLAS_AXES), different.
        x_start, x_stop, x_step: The x values (as BifurcationAnalysis.values: stop included).
        y_start, y_stop, y_step: The y values, likewise.

    The per-point settings are PointSettings', as BifurcationAnalysis' (keyword-only).
    """

    x: str
    x_start: float
    x_stop: float
    x_step: float
    y: str
    y_start: float
    y_stop: float
    y_step: float

    def x_values(self) -> np.ndarray:
        """The x values, x_start .. x_stop (stop included, as BifurcationAnalysis.values)."""
        return _sweep_values(self.x_start, self.x_stop, self.x_step)

    def y_values(self) -> np.ndarray:
        """The y values, y_start .. y_stop (stop included)."""
        return _sweep_values(self.y_start, self.y_stop, self.y_step)

    def point(self) -> BifurcationAnalysis:
        """The per-point settings as the sweep of the inner parameter that sweep_point
        computes: a u sweep along x = "u", else an omega sweep (at the point's d0)."""
        return BifurcationAnalysis(
            "u" if self.x == "u" else "omega", self.x_start, self.x_stop, self.x_step,
            **{key: getattr(self, key) for key in D.ATLAS_POINT_KEYS})


Analysis = Union[StaticAnalysis, ModesAnalysis, StabilityAnalysis, ResponseAnalysis,
                 BifurcationAnalysis, ContinuationAnalysis, AtlasAnalysis]


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene.

    Attributes:
        title: Title of the case.
        description: Free text.
        geometry: The [geometry] table as given.
        pipe_given: The pipe in the scene's length unit (m for physical scenes).
        supports: Supports; "start" is node 0, "end" the tip node.
        parameters: The [parameters] table as model.Parameters (beta, Pi0, u and any term's
            parameters; no excitation) or the [physical] table (Physical). ``params()`` is
            the one parameter set of the model, either way.
        excitation: Base excitation, or None.
        analyses: Analyses present, by name, in file order.
        numerics: Numerical settings.
        source: File the scene was read from, or None.
        points: The [[points]] entries: springs and lumped masses at nodes, dimensionless
            (runtime/points.py; converted from SI in a physical scene).
    """

    title: str
    description: str
    geometry: GeometrySpec
    pipe_given: Pipe
    supports: tuple[Support, ...]
    parameters: Parameters | Physical
    excitation: Excitation | None
    analyses: Mapping[str, Analysis]
    numerics: Numerics
    source: str | None = None
    points: tuple[PointTerm, ...] = ()

    @property
    def is_physical(self) -> bool:
        """True if the scene gives a [physical] table (lengths in m)."""
        return isinstance(self.parameters, Physical)

    @property
    def length_scale(self) -> float:
        """Length scale L: the total pipe length in m, or 1.0 for dimensionless scenes."""
        return self.pipe_given.total_length if self.is_physical else 1.0

    def pipe(self) -> Pipe:
        """Return the dimensionless pipe (lengths divided by the length scale)."""
        if self.is_physical:
            return self.pipe_given.scaled(1.0 / self.length_scale)
        return self.pipe_given

    def conversion(self) -> Dimensionless | None:
        """The physical scene's conversion (the groups, EI, masses, the time scale T0 in s),
        None for a dimensionless scene."""
        if isinstance(self.parameters, Physical):
            return to_dimensionless(self.parameters, self.length_scale)
        return None

    @property
    def time_scale(self) -> float | None:
        """T0 in s (physical time t = T0 tau) for physical scenes, None for dimensionless."""
        d = self.conversion()
        return None if d is None else d.time_scale

    def params(self) -> Parameters:
        """The scene's parameters, keyed by the generated names: the dimensionless groups
        (from [parameters], or converted from [physical]) and the excitation (d0, omega,
        direction; none: d0 = 0)."""
        d = self.conversion()
        p = self.parameters if d is None else Parameters(u=d.u, beta=d.beta, Pi0=d.Pi0)
        if d is not None and d.gamma != 0.0:  # the weight: a term of derive/energies.py
            gx, gy = unit_vector(self.parameters.g_direction)
            p = p.replace(gamma=d.gamma, gx=gx, gy=gy)
        exc = self.excitation
        if exc is None:
            return p
        return replace(p, d0=exc.d0, omega=exc.omega, direction=exc.vector())

    def dofmap(self) -> DofMap:
        """Return the DofMap of the dimensionless pipe and the supports."""
        return build_dofmap(self.pipe(), self.supports)

    def model(self) -> Model:
        """The scene's Model: flow kernels if any analysis needs u != 0 (``needs_flow``),
        excitation kernels if forced, at the scene's u (0 without flow kernels) and
        excitation."""
        return _build_model(self)


def needs_flow(scene: Scene) -> bool:
    """True if any analysis of the scene runs at u != 0 or scans u (flow kernels needed)."""
    base_u = scene.params().u
    for a in scene.analyses.values():
        if isinstance(a, StabilityAnalysis):
            return True
        if isinstance(a, BifurcationAnalysis) and (a.parameter == "u" or base_u != 0.0):
            return True
        if isinstance(a, AtlasAnalysis) and ("u" in (a.x, a.y) or base_u != 0.0):
            return True
        if isinstance(a, StaticAnalysis) and any(u != 0.0 for u in a.u):
            return True
        if isinstance(a, (ModesAnalysis, ResponseAnalysis)) and a.u != 0.0:
            return True
    return not scene.analyses and base_u != 0.0


@memory_guard("building the model")
def _build_model(scene: Scene) -> Model:
    """The scene's Model: flow kernels if any analysis needs u != 0, excitation kernels if forced.

    Args:
        scene: A validated scene.

    Returns:
        The Model at the scene's u (0 without flow kernels) and excitation.
    """
    flow = needs_flow(scene)
    params = scene.params()
    if not flow:
        params = replace(params, u=0.0)
    return Model(scene.pipe(), scene.supports, params, flow=flow,
                 base=scene.excitation is not None,
                 gauss_points=scene.numerics.gauss_points, points=scene.points)
