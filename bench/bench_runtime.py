# SPDX-License-Identifier: MIT
"""Benchmark: the compiled right-hand side, RK4 and HHT steps against a NumPy baseline.

    .venv/bin/python bench/bench_runtime.py

The baseline evaluates the same generated expressions with a vectorised NumPy ``lambdify``
over all elements and quadrature points, scatters with ``np.add.at``, and solves with the
Cholesky factor of M: what a careful pure-Python implementation does. Both run in this
process on the paper's 12-element L-pipe at u = 8; times are process CPU time (robust on a
shared machine; equal to wall time on an idle one). Prints Markdown. Not a test.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ancfpipe import dynamics, statics, timestep  # noqa: E402
from ancfpipe.geometry import paper_l_pipe  # noqa: E402
from ancfpipe.model import Model, Parameters  # noqa: E402
from ancfpipe.stepping import Options  # noqa: E402
from ancfpipe.supports import Support  # noqa: E402
from bench_kernels import best_us, machine  # noqa: E402


def numpy_rk4_step(f, y: np.ndarray, h: float) -> np.ndarray:
    """One classical RK4 step of y' = f(y) in NumPy (the baseline of the compiled loop)."""
    k1 = f(y)
    k2 = f(y + 0.5 * h * k1)
    k3 = f(y + 0.5 * h * k2)
    k4 = f(y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def numpy_rhs(model: Model):
    """y' = f(y) with the elastic force from a vectorised lambdify of the same expressions."""
    import sympy as sp
    from ancfpipe.derive import kinematics as kin
    from ancfpipe.derive import lagrange, shape
    from ancfpipe.derive.params import PARAMS

    shapes = {s: f for s, f in zip(kin.N, shape.hermite())}
    shapes |= {s: f for s, f in zip(kin.dN, shape.hermite_dx(1))}
    shapes |= {s: f for s, f in zip(kin.ddN, shape.hermite_dx(2))}
    points = dict(lagrange.POINT_DEFINITIONS + lagrange.REFERENCE_DEFINITIONS)
    subs = {s: e.xreplace(shapes) for s, e in points.items()} | shapes
    funcs = {}
    for curved in (False, True):
        v = lagrange.Variant(curved=curved, flow=True, base=False)
        k = next(k for k in lagrange.kernels(v) if k.name == "potential_force")
        expr = list(k.interior.xreplace(subs))
        funcs[curved] = sp.lambdify([kin.q, kin.q0, shape.l, [p.symbol for p in PARAMS],
                                     shape.xi], expr, "numpy", cse=True)
    x, w = np.polynomial.legendre.leggauss(5)
    x, w = (x + 1) / 2, w / 2
    refs = model.pipe.element_reference()
    dofs = model.pipe.element_dofs()
    groups = [(c, np.flatnonzero(model.pipe.curved == c)) for c in (False, True)]
    p = model.params.vector()
    f = model.free
    M = model.mass()[np.ix_(f, f)]
    cho = sla.cho_factor(M)
    C = model.nonconservative_damping()[np.ix_(f, f)]
    K = model.nonconservative_stiffness()
    load = K[np.ix_(f, model.dofmap.fixed)] @ model.dofmap.fixed_values
    K = K[np.ix_(f, f)]
    qfull = model.q0.copy()
    n = f.size

    def rhs(y):
        qfull[f] = y[:n]
        fel = np.zeros(model.pipe.n_coords)
        for curved, els in groups:
            if not els.size:
                continue
            qe = qfull[dofs[els]].T[:, :, None]  # (8, n_el, 1)
            re = refs[els].T[:, :, None]
            vals = funcs[curved](qe, re[:8], re[8], p, x)  # 8 x (n_el, n_gp)
            contrib = np.array([np.broadcast_to(v, (els.size, x.size)) for v in vals])
            np.add.at(fel, dofs[els].T, (contrib * (w * refs[els, 8:9])).sum(-1))
        rhs_a = -(fel[f] + load + K @ y[:n] + C @ y[n:])
        return np.r_[y[n:], sla.cho_solve(cho, rhs_a)]

    return rhs


def main() -> int:
    """Time the right-hand side, RK4 and HHT steps, compiled and baseline, and print them."""
    model = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
                  flow=True)
    q = statics.continuation(model, [8.0]).q[0][model.free]
    model = model.at(u=8.0)  # the state is the u = 8 equilibrium's
    y = np.r_[dynamics.tip_perturbation(model, q, (0.0, 1e-2)), np.zeros(model.n_free)]
    compiled = model.first_order()
    baseline = numpy_rhs(model)
    err = np.abs(compiled(0.0, y) - baseline(y)).max() / np.abs(baseline(y)).max()
    rk = timestep.choose_step(model, y[:model.n_free])
    hh = timestep.choose_step(model, y[:model.n_free], integrator="hht")

    t_rhs_c = best_us(lambda: compiled(0.0, y))
    t_rhs_np = best_us(lambda: baseline(y))
    steps = 20000
    t0 = time.process_time()
    dynamics.simulate(model, y, steps * rk.dt, Options(step=rk, every=100 * rk.dt))
    t_rk4 = (time.process_time() - t0) / steps * 1e6
    steps_h = 4000
    t0 = time.process_time()
    # full Newton (a factorisation per iteration), as docs/speed.md's row was measured
    res = dynamics.simulate(model, y, steps_h * hh.dt, Options(
        method="hht", step=hh, every=100 * hh.dt, newton="full"))
    t_hht = (time.process_time() - t0) / steps_h * 1e6
    its = res.newton / steps_h

    t_np_rk4 = best_us(lambda: numpy_rk4_step(baseline, y, rk.dt), repeat=3)
    per_unit = {"NumPy RK4": t_np_rk4 / rk.dt, "compiled RK4": t_rk4 / rk.dt,
                "compiled HHT": t_hht / hh.dt}
    print(f"# ancfpipe runtime benchmark\n\nmachine: {machine()}\n")
    print(f"12-element L-pipe, u = 8, {model.n_free} free coordinates; compiled and NumPy "
          f"right-hand sides agree to {err:.1e} (relative).\n")
    print("| quantity | NumPy baseline | compiled | ratio |\n|---|---|---|---|")
    print(f"| right-hand side (force, linear terms, M solve), us | {t_rhs_np:.1f} | "
          f"{t_rhs_c:.2f} (incl. Python call) | {t_rhs_np / t_rhs_c:.0f}x |")
    print(f"| one RK4 step, us | {t_np_rk4:.1f} | {t_rk4:.2f} | {t_np_rk4 / t_rk4:.0f}x |")
    print(f"| one HHT step (dt = {hh.dt:.2g}, {its:.1f} Newton iterations), us | - | "
          f"{t_hht:.2f} | - |")
    print("\n| integrator | step | CPU time per unit of dimensionless time, s |\n|---|---|---|")
    for name, us in per_unit.items():
        dt = hh.dt if "HHT" in name else rk.dt
        print(f"| {name} | {dt:.3g} | {us * 1e-6:.3g} |")
    print("\nHHT vs compiled RK4 per unit time: "
          f"{per_unit['compiled RK4'] / per_unit['compiled HHT']:.1f}x;"
          f" compiled RK4 vs NumPy RK4: {per_unit['NumPy RK4'] / per_unit['compiled RK4']:.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
