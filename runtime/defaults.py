# SPDX-License-Identifier: MIT
"""Every numerical default, in one table (dimensionless unless said).

scene.py ([numerics] keys), statics, eigen, dynamics and the analyses take their defaults
from here; docs/scenes.md (Numerics) documents them once.

HHT_ALPHA: -0.05. The compiled HHT loop (_core.FirstOrder.hht) has no default of its own and
always receives this value from dynamics.simulate; -0.05 is what every shipped scene and pinned
result uses (numerics.hht_alpha has always defaulted to it). It damps the highest (axial, Pi0)
modes (h omega -> inf) to a spectral radius (1 + alpha) / (1 - alpha) = 0.905 per step, enough
to keep the unresolved axial modes quiet, while damping the resolved bending motion less than
-0.1 would (0.82 at infinity); changing it would move the pinned HHT results.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Gauss points per element (5 is converged: the mass integrand is degree 6, exact from 4).
GAUSS_POINTS = 5
#: Relative Newton tolerance of the statics (statics module docstring: max |r| <= tol * s).
NEWTON_TOL = 1e-10
#: Largest step in u of the static continuation (docs/model.md row 10).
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
#: HHT steps per period of the fastest resolved motion.
STEPS_PER_PERIOD = 40
#: RK4 step as a fraction of its stability limit when no dt is given.
RK4_SAFETY = 0.8
#: Stability scan: the bracket width in u to which u_cr is refined (its grid step is U_STEP).
STABILITY_TOL = 1e-4
#: Make the expensive error estimates (second mesh, half step) by default: no (they double
#: the cost or more); numerics.error_estimate / ancfpipe run --error-estimate switch them on.
ERROR_ESTIMATE = False
#: Initial tip displacement of the bifurcation sweeps (the paper's 0.001 along Y, sec. 3.3).
SWEEP_PERTURBATION = (0.0, 0.001)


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
            the last two run in integrators.integrate.
        hht_alpha: HHT numerical damping parameter in [-1/3, 0].
        steps_per_period: HHT steps per period of the fastest resolved motion.
        rho_inf: generalized-alpha spectral radius at infinity in [0, 1].
        tolerance: relative error wanted for the reported response quantities (adaptive
            steps in integrators.integrate), or None for a fixed step.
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
