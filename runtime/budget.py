# SPDX-License-Identifier: MIT
"""What a scene will cost, from the scene alone, before anything is allocated.

``estimate(scene)`` gives the peak memory (bytes) and wall time (s) of every analysis and of
the model; ``check(scene, allow_large)`` refuses a run whose memory exceeds SAFE_RAM_SHARE of
this machine's RAM (always: it would end in a MemoryError or swapping) or whose time exceeds
TIME_LIMIT (unless ``allow_large``: the CLI's ``--allow-large``), naming the scene key that
drives the cost, and reports the estimate when the run is long (PROGRESS_AFTER).

The model (docs/model.md, "Static continuation" and "Stiffness and the RK4 step"): n = 4
(n_el + 1) coordinates; the Model and the statics and eigen-solvers use dense n x n matrices
(statics: LU, n^3 / 3 flops per Newton iteration; stability and modes: the 2n x 2n state
matrix's eigenvalues, about 10 (2n)^3 flops); RK4 steps at
0.8 of its stability limit 2.83 / |lambda|max with |lambda|max ~ max(9.55 sqrt(Pi0) n_e,
60 n_e^2), n_e = 1 / (shortest element) (12 elements: 2.0e-4); HHT steps at 2 pi /
(steps_per_period * max(omega_4, 2 omega)) with omega_4 ~ 121 (the cantilever's 4th mode, 78.8
for the L-pipe at u = 5); each step costs a fixed time per element; a run at a tolerance
takes TOLERANCE_STEPS (tolerance / 1e-3)^(-1/3) steps per unit time, once and a half for its
estimate; numerics.error_estimate's second mesh multiplies statics, modes and stability by
1 + ESTIMATE_MESH, a fixed-step response by 1 + ESTIMATE_HALF_STEP. Per-unit costs are
measured on this project's machine (x86_64 Xeon, 2 cores shared) by ``python -m
ancfpipe.budget_measure`` (``budget_measure.measure``). Against whole runs on a quiet
machine (L-pipe, static + stability + response to t = 2): 12 elements 2.6 s estimated /
3.2 s measured, 48: 13 / 14 s, 96: 71 / 77 s; the Fig. 8(a) sweep 2.2 / 2.9 min. A loaded
machine is slower (up to 13 times at load 8 on 2 cores, where BLAS threads contend): the
estimate tells minutes from days, and the limits are set far from the shipped scenes (at
most a few minutes each). Lyapunov exponents cost RK4 steps with their tangent
(T_BENETTIN_EL), continuations a few monodromy matrices per point (T_MONODROMY_EL).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from . import defaults as D
from . import pool as pools
from .defaults import Numerics
from .errors import InputError
from .memory import SAFE_RAM_SHARE, memory_limit, physical_memory, size
from .scene import (
    AtlasAnalysis,
    BifurcationAnalysis,
    ContinuationAnalysis,
    ModesAnalysis,
    ResponseAnalysis,
    Scene,
    StabilityAnalysis,
    StaticAnalysis,
)
from .timestep import step_onto

#: Estimated wall time (s) above which a run is refused unless allow_large (--allow-large).
TIME_LIMIT = 3600.0
#: Estimated wall time (s) above which the estimate is printed as a progress line.
PROGRESS_AFTER = 60.0

# ---- per-unit costs, measured with ``python -m ancfpipe.budget`` (``measure``) on the
# project's machine (x86_64 Xeon, 2 cores, OpenBLAS) for the L-pipe with 12 .. 192 elements,
# least squares over the sizes, best of 3 runs each.
#: One tangent (K_u + K_T and the force scale s) for n coordinates: T_TANGENT_N2 n^2 + ..._EL n_el.
T_TANGENT_N2 = 5.5e-9
T_TANGENT_EL = 1.0e-6
#: LU factorisation of the free tangent: T_LU_N3 n^3.
T_LU_N3 = 3.0e-11
#: Tangent evaluations (factorised) per continuation step, path tangent and polish included.
TANGENTS_PER_STEP = 7.5
#: spectrum() without modes: T_EIG_N3 n^3 + T_EIG_N2 n^2 (the 2n x 2n state matrix; the n^2
#: term is the overhead that dominates below 50 elements); with modes x EIG_MODES.
T_EIG_N3 = 3.0e-9
T_EIG_N2 = 1.3e-6
EIG_MODES = 2.0
#: One time step per element at 5 Gauss points (scaled by gauss_points / 5): RK4, and HHT in
#: a forced motion (2 to 3 Newton iterations per step; 1.7e-6 .. 2.5e-6 measured).
T_RK4_EL = 9.0e-7
T_HHT_EL = 2.0e-6
#: Fixed costs: importing and building a model, and one PNG plot.
T_START = 1.0
T_PLOT = 0.2
# ---- peak dense n x n float arrays alive at once (tracemalloc, same measurement).
#: The Model itself (the mass matrix).
DENSE_MODEL = 1.0
#: A Newton iteration (flow and elastic tangents, their sum, the free rows, |K|, LU).
DENSE_NEWTON = 5.0
#: spectrum() (M, C, K on the free coordinates, the 2n x 2n state matrix and eig's copy).
DENSE_EIG = 12.0
#: extra for the complex eigenvectors of spectrum(with_modes=True).
DENSE_MODES = 8.0
#: Model.first_order() for time stepping (C and K dense before banding).
DENSE_STEPPING = 6.0
#: Bytes stored per recorded response sample (t, tip, tip rate, displacement, poincare).
SAMPLE_BYTES = 9 * 8
#: Snapshots kept of a response (analyses.SNAPSHOTS).
SNAPSHOTS = 60
#: Omega_4 used for the HHT step when estimating (the straight cantilever's 4th mode).
OMEGA_4 = 121.0
#: A tolerance-driven implicit run (numerics.tolerance): steps per unit time of its reported
#: run at tolerance 1e-3 (the u = 8 limit cycle: 7000 over t = 50), scaling as
#: tolerance^(-1/3) (local error ~ h^3); the estimate run adds half as many (8 times looser).
TOLERANCE_STEPS = 140.0
#: One step of such a run per element (7000 steps in 83 ms at 12 elements).
T_ADAPTIVE_EL = 1.0e-6
#: numerics.error_estimate: the second mesh (elements doubled) costs 2^p times the first for
#: statics, modes and stability (p about 1.3-2.4: bench_scaling), taken as 4; a fixed-step
#: response's second run at dt / 2 twice its run.
ESTIMATE_MESH = 4.0
ESTIMATE_HALF_STEP = 2.0
#: The largest Lyapunov exponent (lyapunov.lyapunov: state and one tangent vector by RK4 at
#: the stability step, the exact Jacobian): one step per element. Measured on this machine
#: (process time, 6 to 24 elements): 5.7e-6.
T_BENETTIN_EL = 5.7e-6
#: A monodromy matrix (Variational.monodromy: the state and 2 n_free tangent columns by RK4):
#: one step per element per column. Measured alike (6 to 24 elements): 1.0e-6.
T_MONODROMY_EL = 1.0e-6
#: Corrector iterations per point of a continuation (each one monodromy over the period, and
#: for the limit cycle two period maps for dP/du): about 4-8 on the limit-cycle branch, 3-4 on
#: the forced one (tests/unit/test_continuation_predictor.py); located bifurcations add a few
#: points' worth.
LIMIT_CYCLE_ITERATIONS = 8.0
FORCED_ITERATIONS = 4.0
#: Hopf frequency taken for the limit cycle's period when estimating (the L-pipe's is 11.4;
#: a lower one is a longer period, a dearer monodromy).
OMEGA_HOPF = 10.0


@dataclass(frozen=True)
class Cost:
    """The estimated cost of one analysis (or of building the model).

    Attributes:
        name: "model" or the analysis name.
        seconds: wall time (s).
        memory: peak bytes while it runs (the model's own matrices included).
        output: bytes of the arrays it keeps and writes.
        key: the scene key that drives the cost (what to change to make it cheaper).
        what: what it consists of, e.g. "5.0e12 RK4 steps of dt 2e-04".
        grows: the cost grows with ``key``'s value (else it falls).
    """

    name: str
    seconds: float
    memory: float
    output: float
    key: str
    what: str
    grows: bool = True


@dataclass(frozen=True)
class Budget:
    """Costs of a scene: ``costs`` per analysis (the model first), in run order.

    Attributes:
        elements: number of elements; coordinates: 4 (elements + 1).
        costs: one Cost for the model and one per analysis.
    """

    elements: int
    coordinates: int
    costs: tuple[Cost, ...]

    @property
    def seconds(self) -> float:
        """Estimated wall time of the whole run (s)."""
        return sum(c.seconds for c in self.costs)

    @property
    def memory(self) -> float:
        """Estimated peak memory (bytes): the largest analysis (they run one after another)."""
        return max(c.memory + c.output for c in self.costs)

    @property
    def output(self) -> float:
        """Estimated bytes of all arrays written."""
        return sum(c.output for c in self.costs)

    def line(self) -> str:
        """One line: the whole estimate and its largest parts."""
        parts = ", ".join(f"{c.name} {duration(c.seconds)}" for c in self.costs
                          if c.name != "model")
        return (f"estimated {duration(self.seconds)} and {size(self.memory)} of memory for "
                f"{self.elements} elements ({self.coordinates} coordinates): {parts}")


def duration(seconds: float) -> str:
    """A wall time for people: '12 s', '3.5 min', '2.1 h', '40 days', '3e+05 years'."""
    if not math.isfinite(seconds):
        return "forever"
    for unit, size_ in (("years", 3.15e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size_:
            value = seconds / size_
            return f"{value:.2g} {unit}" if value < 1e4 else f"{value:.1e} {unit}"
    return f"{seconds:.2g} s"


# --------------------------------------------------------------------------- the model


@dataclass(frozen=True)
class _Mesh:
    """What the costs depend on: elements, shortest element (dimensionless), Gauss points."""

    elements: int
    l_min: float
    gauss_points: int
    Pi0: float

    @property
    def n(self) -> int:
        return 4 * (self.elements + 1)

    @property
    def dense(self) -> float:
        """Bytes of one dense n x n float matrix."""
        return 8.0 * self.n * self.n

    def tangent(self) -> float:
        """Seconds of one factorised tangent."""
        return T_TANGENT_N2 * self.n**2 + T_TANGENT_EL * self.elements + T_LU_N3 * self.n**3

    def spectrum(self, modes: bool = False) -> float:
        eig = T_EIG_N3 * self.n**3 + T_EIG_N2 * self.n**2
        return eig * (EIG_MODES if modes else 1.0) + self.tangent()

    def step(self, integrator: str) -> float:
        """Seconds of one time step."""
        per = T_RK4_EL if integrator == "rk4" else T_HHT_EL
        return per * self.elements * self.gauss_points / 5.0

    def benettin(self, duration: float) -> tuple[float, float]:
        """(seconds, RK4 steps) of a largest Lyapunov exponent over ``duration``."""
        steps = duration / self.rk4_dt()
        return steps * T_BENETTIN_EL * self.elements * self.gauss_points / 5.0, steps

    def monodromy(self, period: float) -> float:
        """Seconds of one monodromy matrix over ``period`` (RK4 at the stability step)."""
        steps = math.ceil(period / self.rk4_dt())
        return steps * T_MONODROMY_EL * self.elements * 2 * (self.n - 4) * self.gauss_points / 5

    def rk4_dt(self) -> float:
        """defaults.RK4_SAFETY (0.8) of the RK4 limit 2.83 / |lambda|max (docs/model.md,
        "Stiffness and the RK4 step")."""
        n_e = 1.0 / self.l_min
        rho = max(9.55 * math.sqrt(self.Pi0) * n_e, 60.0 * n_e**2)
        return D.RK4_SAFETY * 2.83 / rho

    def coarse(self, elements: int = 12) -> _Mesh:
        """The same pipe with at most ``elements`` elements (the paper's mesh)."""
        if self.elements <= elements:
            return self
        return replace(self, elements=elements, l_min=self.l_min * self.elements / elements)


def _mesh(scene: Scene) -> _Mesh:
    pipe = scene.pipe_given
    total = float(pipe.element_length.sum())
    return _Mesh(int(pipe.n_elements), float(pipe.element_length.min()) / total,
                 int(scene.numerics.gauss_points), float(scene.params().Pi0))


def _elements_key(scene: Scene) -> str:
    segs = scene.geometry.segments
    k = max(range(len(segs)), key=lambda i: segs[i].elements)
    return f"geometry.segments[{k}].elements"


def _continuation_steps(u: float, u_step: float) -> float:
    return math.ceil(abs(u) / u_step) + 1 if u_step > 0 else math.inf


def _dt(scene: Scene, mesh: _Mesh, dt: float | None, period: float | None) -> float:
    """The time step the run will take (timestep.choose_step's rules, estimated)."""
    num = scene.numerics
    if dt is None and num.integrator in ("hht", "genalpha", "newmark"):
        fast = max(OMEGA_4, 2.0 * 2.0 * math.pi / period) if period else OMEGA_4
        dt = 2.0 * math.pi / (num.steps_per_period * fast)
    elif dt is None:
        dt = mesh.rk4_dt()
    if period:
        dt = step_onto(period, dt)
    return dt


def _second_mesh(num: Numerics) -> float:
    """Factor on an analysis's cost for numerics.error_estimate's second mesh (1 without)."""
    return 1.0 + ESTIMATE_MESH if num.error_estimate else 1.0


def _analysis_costs(scene: Scene, mesh: _Mesh, names: Sequence[str]) -> list[Cost]:
    """Costs of the model and of each named analysis on ``mesh`` (the pure cost model)."""
    num = scene.numerics
    integrator = num.integrator
    elements = _elements_key(scene)
    model_mem = DENSE_MODEL * mesh.dense
    newton = DENSE_NEWTON * mesh.dense
    costs = [Cost("model", T_START + T_TANGENT_N2 * mesh.n**2, model_mem, 0.0, elements,
                  f"{mesh.n} coordinates, dense {size(mesh.dense)} matrices")]
    exc = scene.excitation
    period = 2.0 * math.pi / exc.omega if exc is not None else None
    for name in names:
        a = scene.analyses[name]
        field = f"analysis.{name}"
        if isinstance(a, StaticAnalysis):
            steps = _continuation_steps(max((abs(u) for u in a.u), default=0.0), num.u_step)
            t = steps * TANGENTS_PER_STEP * mesh.tangent() * _second_mesh(num) + T_PLOT
            out = 8.0 * len(a.u) * (mesh.n + 4)
            costs.append(Cost(name, t, model_mem + newton, out, "numerics.u_step",
                              f"{steps:.3g} continuation steps", grows=False))
        elif isinstance(a, ModesAnalysis):
            steps = _continuation_steps(a.u, num.u_step)
            t = ((steps * TANGENTS_PER_STEP * mesh.tangent() + mesh.spectrum(True))
                 * _second_mesh(num) + T_PLOT)
            mem = model_mem + (DENSE_EIG + DENSE_MODES) * mesh.dense
            costs.append(Cost(name, t, mem, 16.0 * a.count * mesh.n, elements,
                              "one eigen-solution with mode shapes"))
        elif isinstance(a, StabilityAnalysis):
            points = math.floor((a.u_max - a.u_min) / a.u_step) + 2
            t = _scan(mesh, a.u_min, a.u_max, a.u_step, a.tol) * _second_mesh(num) + 3 * T_PLOT
            out = points * (8.0 * mesh.n + 16.0 * (6 + 4 * mesh.n))  # q, w and the spectra
            costs.append(Cost(name, t, model_mem + DENSE_EIG * mesh.dense, out,
                              f"{field}.u_step", f"{points:.3g} values of u", grows=False))
        elif isinstance(a, ResponseAnalysis):
            dt = _dt(scene, mesh, a.dt, None if period is None else period / a.output_every)
            recorded = (a.t_end - a.record_from) / dt / a.output_every
            setup = (_continuation_steps(a.u, num.u_step) * TANGENTS_PER_STEP * mesh.tangent()
                     + mesh.spectrum())
            if num.tolerance is not None and a.dt is None:  # adaptive: two runs (integrators)
                nsteps = TOLERANCE_STEPS * a.t_end * (num.tolerance / 1e-3) ** (-1.0 / 3.0)
                run = 1.5 * nsteps * T_ADAPTIVE_EL * mesh.elements * mesh.gauss_points / 5.0
                what = (f"about {nsteps:.3g} {integrator} steps at tolerance "
                        f"{num.tolerance:g} (and half as many for its estimate)")
            else:
                nsteps = a.t_end / dt
                run = nsteps * mesh.step(integrator)
                if num.error_estimate:
                    run *= 1.0 + ESTIMATE_HALF_STEP
                what = (f"{nsteps:.3g} {integrator.upper()} steps of dt {dt:.3g}, "
                        f"{recorded:.3g} recorded")
            key = f"{field}.t_end"
            if a.lyapunov:  # the exponent over lyapunov_time (default: the record) by RK4
                exponent, steps = mesh.benettin(a.lyapunov_time or (a.t_end - a.record_from))
                what += f"; the Lyapunov exponent, {steps:.3g} RK4 steps with its tangent"
                if exponent > run and a.lyapunov_time is not None:
                    key = f"{field}.lyapunov_time"
                run += exponent
            t = setup + run + 2 * T_PLOT
            out = recorded * SAMPLE_BYTES + 8.0 * SNAPSHOTS * mesh.n
            mem = model_mem + max(DENSE_EIG, DENSE_STEPPING) * mesh.dense
            costs.append(Cost(name, t, mem, out, key, what))
        elif isinstance(a, BifurcationAnalysis):
            costs.append(_bifurcation_cost(scene, mesh, a, name, model_mem))
        elif isinstance(a, AtlasAnalysis):
            costs.append(_atlas_cost(scene, mesh, a, name, model_mem))
        elif isinstance(a, ContinuationAnalysis):
            costs.append(_continuation_cost(scene, mesh, a, name, model_mem))
    return costs


def _scan(mesh: _Mesh, u_min: float, u_max: float, u_step: float, tol: float) -> float:
    """Seconds of eigen.stability over u_min..u_max: the static continuation, one spectrum
    per grid value and the bisection of u_cr to ``tol``."""
    points = math.floor((u_max - u_min) / u_step) + 2
    steps = _continuation_steps(u_max, u_step)  # eigen.stability's continuation
    bisect = max(0.0, math.log2(max(u_step / tol, 1.0))) + 1
    return ((steps + 2 * bisect) * TANGENTS_PER_STEP * mesh.tangent()
            + (points + bisect) * mesh.spectrum())


def _continuation_cost(scene: Scene, mesh: _Mesh, a: ContinuationAnalysis, name: str,
                       model_mem: float) -> Cost:
    """A branch of periodic orbits (continuation.py): per point a few corrector iterations,
    each a monodromy matrix over the period by RK4 at the stability step. The limit cycle
    (u): the stability scan to u_max that finds the Hopf point first, the period taken at
    OMEGA_HOPF; the forced response (omega): the transient first, the period fixed along the
    branch at its longest, 2 pi / (omega_min / 1.25)."""
    field = f"analysis.{name}"
    mem = model_mem + (DENSE_EIG + 4.0) * mesh.dense  # the monodromy and its Newton system
    if a.parameter == "u":
        scan = _scan(mesh, 0.0, a.u_max, scene.numerics.u_step, 1e-6)
        points = a.max_points + len(a.eps)
        per_point = LIMIT_CYCLE_ITERATIONS * mesh.monodromy(2.0 * math.pi / OMEGA_HOPF)
        t = scan + points * per_point + 2 * T_PLOT
        return Cost(name, t, mem, 0.0, f"{field}.max_points",
                    f"the Hopf point's scan and up to {points} limit cycles, "
                    f"{LIMIT_CYCLE_ITERATIONS:g} monodromies each")
    span = abs(a.stop - a.start)
    points = min(a.max_points, math.ceil(span / a.step) + 1)
    period = 2.0 * math.pi / (min(a.start, a.stop) / 1.25)
    branch = points * FORCED_ITERATIONS * mesh.monodromy(period)
    transient, _ = mesh.benettin(a.transient)  # RK4 steps; the tangent's share left out:
    transient *= T_RK4_EL / T_BENETTIN_EL  # the plain RK4 run of the transient
    key = f"{field}.transient" if transient > branch else f"{field}.max_points"
    return Cost(name, branch + transient + 2 * T_PLOT, mem, 0.0, key,
                f"{points} forced orbits at up to {math.ceil(period / mesh.rk4_dt())} RK4 "
                f"steps per period, {FORCED_ITERATIONS:g} monodromies each, after a transient "
                f"of {a.transient:g}")


def _bifurcation_cost(scene: Scene, mesh: _Mesh, a: BifurcationAnalysis, name: str,
                      model_mem: float) -> Cost:
    """A sweep: per value one eigen-solution for the step (and a continuation for u sweeps)
    and its time steps (sweep_point.sweep_point's rules), on min(cpus, values) workers."""
    num = scene.numerics
    values = a.values()
    count = int(values.size)
    if a.sampling == "stroboscopic":
        omega = values if a.parameter == "omega" else np.full(count, scene.excitation.omega)
        p = 2.0 * np.pi / omega
        if num.dt is not None:
            dt0 = np.full(count, num.dt)
        elif num.integrator == "hht":
            dt0 = 2.0 * np.pi / (num.steps_per_period * np.maximum(OMEGA_4, 2.0 * omega))
        else:
            dt0 = np.full(count, mesh.rk4_dt())
        per = np.ceil(p / dt0 - 1e-9)
        steps = float(((np.ceil(a.t_transient / p - 1e-9) + a.samples * a.periods) * per).sum())
        recorded = float(a.samples)
    else:
        dt = _dt(scene, mesh, num.dt, None)
        recorded = max(3, math.ceil(a.t_record / dt))
        steps = count * (math.ceil(a.t_transient / dt) + recorded)
    workers = max(1, min(pools.available(), count))  # the current executor's (--dask)
    per_point = mesh.spectrum() + (TANGENTS_PER_STEP * mesh.tangent() if a.parameter == "u"
                                   else 0.0)
    key = f"analysis.{name}.step"
    exponents = 0.0
    if a.lyapunov:  # every value's exponent over lyapunov_time
        exponents = count * mesh.benettin(a.lyapunov_time)[0]
        if exponents > steps * mesh.step(num.integrator):
            key = f"analysis.{name}.lyapunov_time"
    t = (count * per_point + steps * mesh.step(num.integrator) + exponents) / workers + T_PLOT
    mem = workers * (model_mem + DENSE_EIG * mesh.dense + recorded * SAMPLE_BYTES)
    exponent = (f", each value's Lyapunov exponent over {a.lyapunov_time:g}" if a.lyapunov
                else "")
    return Cost(name, t, mem, count * a.samples * 8.0, key,
                f"{count} values of {a.parameter}, {steps:.3g} {num.integrator.upper()} steps"
                f"{exponent} on {workers} workers", grows=key.endswith(".lyapunov_time"))


def _atlas_cost(scene: Scene, mesh: _Mesh, a: AtlasAnalysis, name: str, mem: float) -> Cost:
    """An atlas: its rows, each the sweep of x at its y (d0 as u: at the scene's omega)."""
    point = a.point() if a.x != "d0" else replace(a.point(), parameter="u")
    rows = [_bifurcation_cost(replace(scene, excitation=replace(scene.excitation, omega=y)) if
            a.y == "omega" else scene, mesh, point, name, mem) for y in a.y_values()]
    key = rows[0].key.replace(".step", ".x_step" if a.x_values().size >= len(rows) else ".y_step")
    return Cost(name, sum(c.seconds for c in rows), max(c.memory for c in rows), sum(
        c.output for c in rows), key, f"{len(rows)} rows, each {rows[0].what}", rows[0].grows)


# --------------------------------------------------------------------------- interface


def rk4_step(scene: Scene) -> float:
    """The RK4 step of the scene's mesh, estimated by the rule of
    docs/model.md, "Stiffness and the RK4 step" (no dense eigen analysis is made)."""
    return _mesh(scene).rk4_dt()


def estimate(scene: Scene, analyses: Sequence[str] | None = None) -> Budget:
    """Memory and wall time of the model and of each analysis (all if ``analyses`` is None),
    from the scene alone; nothing proportional to the problem is allocated."""
    names = list(scene.analyses) if analyses is None else list(analyses)
    mesh = _mesh(scene)
    return Budget(mesh.elements, mesh.n, tuple(_analysis_costs(scene, mesh, names)))


def _driver(scene: Scene, cost: Cost, names: Sequence[str], seconds: bool) -> str:
    """The key to blame: the mesh if the paper's 12-element mesh would make ``cost`` fit, else
    the analysis's own key."""
    mesh = _mesh(scene)
    if cost.name == "model" or mesh.elements <= 12:
        return cost.key
    coarse = {c.name: c for c in _analysis_costs(scene, mesh.coarse(), names)}[cost.name]
    fits = (coarse.seconds <= TIME_LIMIT if seconds
            else coarse.memory + coarse.output <= memory_limit())
    return _elements_key(scene) if fits else cost.key


def _fits(budget: Budget, allow_large: bool) -> bool:
    return budget.memory <= memory_limit() and (allow_large or budget.seconds <= TIME_LIMIT)


def _trial(scene: Scene, names: Sequence[str], key: str, value: float) -> Budget:
    """The estimate with ``key`` set to ``value`` (elements: the total, spread alike)."""
    if key.endswith(".elements"):
        mesh = _mesh(scene)
        total = max(1, int(value))
        mesh = replace(mesh, elements=total, l_min=mesh.l_min * mesh.elements / total)
        return Budget(mesh.elements, mesh.n, tuple(_analysis_costs(scene, mesh, names)))
    if key == "numerics.u_step":
        return estimate(replace(scene, numerics=replace(scene.numerics, u_step=value)), names)
    _, name, field = key.split(".")
    a = replace(scene.analyses[name], **{field: value})
    if isinstance(a, ResponseAnalysis) and a.record_from > a.t_end:
        a = replace(a, record_from=a.t_end)
    analyses = dict(scene.analyses)
    analyses[name] = a
    return estimate(replace(scene, analyses=MappingProxyType(analyses)), names)


def _fix(scene: Scene, names: Sequence[str], key: str, grows: bool, allow_large: bool) -> str:
    """Advice: the value of ``key`` nearest to the scene's that fits the limits (a geometric
    bisection on the estimate). ``grows``: the cost grows with the value."""
    what = "to fit in memory" + ("" if allow_large else f" and about {duration(TIME_LIMIT)}")
    if key.endswith(".elements"):
        current = float(scene.pipe_given.n_elements)
    else:
        current = _key_value(scene, key)
    if current is None or current <= 0:
        return f"change {key} ({what})"
    ok, bad = (current * 1e-12, current) if grows else (current * 1e12, current)
    if not _fits(_trial(scene, names, key, ok), allow_large):
        return f"no value of {key} alone is enough: make the whole run smaller"
    for _ in range(60):
        mid = math.sqrt(ok * bad)
        ok, bad = (mid, bad) if _fits(_trial(scene, names, key, mid), allow_large) else (ok, mid)
        if abs(ok / bad - 1.0) < 1e-3:
            break
    if key.endswith(".elements"):
        return f"use fewer elements (at most about {max(1, int(ok))} in all, {what})"
    verb = "lower" if grows else "raise"
    value = f"{_round(ok, down=grows):.3g}"
    if _is_count(scene, key):  # a whole number: the nearest one that fits
        value = f"{max(1, math.floor(ok) if grows else math.ceil(ok))}"
    text = f"{verb} {key} from {current:g} to {value} ({what})"
    if key.endswith(".t_end") and scene.analyses[key.split(".")[1]].record_from > ok:
        text += ", with record_from below it"
    return text


def _round(value: float, down: bool) -> float:
    """``value`` to 3 significant digits, rounded towards the side that still fits."""
    unit = 10.0 ** (math.floor(math.log10(value)) - 2)
    return (math.floor if down else math.ceil)(value / unit * (1 + 1e-12 * (-1 if down else 1))) \
        * unit


def _is_count(scene: Scene, key: str) -> bool:
    """True if ``key`` is an analysis's whole-number key (max_points, samples, ...)."""
    parts = key.split(".")
    if len(parts) != 3 or parts[0] != "analysis" or parts[1] not in scene.analyses:
        return False
    value = getattr(scene.analyses[parts[1]], parts[2], None)
    return isinstance(value, int) and not isinstance(value, bool)


def _key_value(scene: Scene, key: str) -> float | None:
    if key == "numerics.u_step":
        return scene.numerics.u_step
    parts = key.split(".")
    if len(parts) == 3 and parts[0] == "analysis" and parts[1] in scene.analyses:
        value = getattr(scene.analyses[parts[1]], parts[2], None)
        return float(value) if isinstance(value, (int, float)) else None
    return None


def check(scene: Scene, allow_large: bool = False, analyses: Sequence[str] | None = None,
          progress: Callable[[str], None] | None = None) -> Budget:
    """Refuse what cannot finish, before any allocation; return the estimate.

    ``analyses``: the names that will run (default all). ``progress``: gets ``Budget.line()``
    when the estimate exceeds PROGRESS_AFTER.

    Raises:
        InputError: naming the key that drives the cost, with the estimate and a fix (a value
            that fits both limits), when the memory exceeds SAFE_RAM_SHARE of the RAM (refused
            even with allow_large) or the time exceeds TIME_LIMIT and not ``allow_large``.
    """
    names = list(scene.analyses) if analyses is None else list(analyses)
    budget = estimate(scene, names)
    limit = memory_limit()
    over_memory = budget.memory > limit
    if over_memory or (budget.seconds > TIME_LIMIT and not allow_large):
        if over_memory:
            worst = max(budget.costs, key=lambda c: c.memory + c.output)
        else:
            worst = max(budget.costs, key=lambda c: c.seconds)
        key = _driver(scene, worst, names, seconds=not over_memory)
        need = worst.memory + worst.output
        grows = key.endswith(".elements") or worst.grows
        fix = _fix(scene, names, key, grows, allow_large)
        if over_memory:
            problem = (f"{worst.name} needs about {size(need)} of memory ({worst.what}), more "
                       f"than {SAFE_RAM_SHARE:.0%} of this machine's {size(physical_memory())} "
                       "RAM: refused, also with --allow-large")
        else:
            problem = (f"the run would take about {duration(budget.seconds)} ({worst.name}: "
                       f"{worst.what}), more than the {duration(TIME_LIMIT)} limit")
            fix += ", or pass --allow-large to run it anyway"
        raise InputError(key, problem, fix, scene.source)
    if progress is not None and budget.seconds > PROGRESS_AFTER:
        progress(budget.line())
    return budget



