# SPDX-License-Identifier: MIT
"""Measuring the per-unit costs that ancfpipe.budget's constants hold (run by hand:
``python -m ancfpipe.budget_measure``; never during a run)."""

from __future__ import annotations

import math
import time
import tracemalloc
from collections.abc import Sequence

import numpy as np

from . import dynamics, eigen, statics, timestep
from .budget import OMEGA_4
from .errors import ComputationError
from .geometry import paper_l_pipe
from .model import Model, Parameters
from .stepping import Options
from .supports import Support


def measure(per_segment: Sequence[int] = (4, 16, 32, 48), repeat: int = 3) -> dict[str, float]:
    """Measure the per-unit costs on this machine (the L-pipe at u = 5 with 3 * per_segment
    elements; best of ``repeat`` runs); returns the module's constants by name and the rows.

    The machine is shared: run it when the load is low (timings grew up to 13-fold at load 8
    on 2 cores). HHT is taken from the sizes whose first steps converge (at 144 elements the
    compiled HHT Newton fails at the first step with this step size). The runs are
    dynamics.simulate's at a given step (no step choice): HHT with its modified Newton, as
    the analyses run it.
    """
    def best(fn, times: int = repeat) -> float:
        out = math.inf
        for _ in range(times):
            t0 = time.perf_counter()
            fn()
            out = min(out, time.perf_counter() - t0)
        return out

    def peak(fn, dense: float) -> float:
        tracemalloc.start()
        tracemalloc.reset_peak()
        fn()
        top = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return top / dense

    rows = []
    for per in per_segment:
        m = Model(paper_l_pipe(per), (Support(0, "clamped"),),
                  Parameters(u=5.0, beta=0.5, Pi0=1e4))
        n_el, n = m.pipe.n_elements, m.pipe.n_coords
        dense = 8.0 * n * n
        q = statics.continuation(m, [5.0]).q[0][m.free]
        K, _ = statics.tangent_and_scale(m, q)
        calls = [0]
        original = statics.tangent_and_scale

        def counted(*args):
            calls[0] += 1
            return original(*args)

        statics.tangent_and_scale = counted
        try:
            steps = statics.continuation(m, [5.0]).steps
        finally:
            statics.tangent_and_scale = original
        path_tangents = steps  # one solve each (statics._path_tangent)
        dt = timestep.choose_step(m, q).dt
        y0 = np.r_[q, np.zeros(m.n_free)]
        k_rk4, k_hht = 4000, 2000
        forced = Model(m.pipe, m.supports, Parameters(beta=0.5, Pi0=1e4, u=5.0, d0=0.01,
                                                      omega=17.5), flow=True, base=True)
        q_f = statics.continuation(forced, [5.0]).q[0][forced.free]
        y_f = np.r_[dynamics.tip_perturbation(forced, q_f, (0.0, 1e-3)), np.zeros(m.n_free)]
        dt_hht = 2 * np.pi / (40 * OMEGA_4)  # a forced sweep's step: 2 to 3 Newton iterations

        def hht(steps: int) -> None:
            dynamics.simulate(forced, y_f, steps * dt_hht,
                              Options(method="hht", dt=dt_hht, every=0.0))

        hht_ok = _runs(lambda: hht(10))
        rows.append({
            "n_el": n_el, "n": n,
            "tangent": best(lambda: statics.tangent_and_scale(m, q)),
            "lu": best(lambda: statics.factorise(K)),
            "eig": best(lambda: eigen.spectrum(m, q)),
            "modes": best(lambda: eigen.spectrum(m, q, with_modes=True), 1),
            "per_step": (calls[0] + path_tangents) / steps,
            "rk4": best(lambda: dynamics.simulate(m, y0, k_rk4 * dt,
                                                  Options(dt=dt, every=0.0))) / k_rk4,
            "hht": best(lambda: hht(k_hht)) / k_hht if hht_ok else math.nan,
            "hht_ok": hht_ok,
            "dense_newton": peak(lambda: statics.solve(m, m.q0[m.free]), dense),
            "dense_eig": peak(lambda: eigen.spectrum(m, q), dense),
            "dense_modes": peak(lambda: eigen.spectrum(m, q, with_modes=True), dense),
            "dense_stepping": peak(m.first_order, dense),
        })
    big = rows[-1]
    n2 = np.array([[r["n"] ** 2, r["n_el"]] for r in rows], float)
    a2, a_el = np.linalg.lstsq(n2, [r["tangent"] for r in rows], rcond=None)[0]
    return {
        "T_TANGENT_N2": float(a2), "T_TANGENT_EL": float(a_el),
        "T_LU_N3": big["lu"] / big["n"] ** 3,
        "TANGENTS_PER_STEP": float(np.mean([r["per_step"] for r in rows])),
        "T_EIG_N3": big["eig"] / big["n"] ** 3,
        "EIG_MODES": big["modes"] / big["eig"],
        "T_RK4_EL": big["rk4"] / big["n_el"],
        "T_HHT_EL": max((r["hht"] / r["n_el"] for r in rows if r["hht_ok"]), default=math.nan),
        "DENSE_NEWTON": big["dense_newton"], "DENSE_EIG": big["dense_eig"],
        "DENSE_MODES": big["dense_modes"] - big["dense_eig"],
        "DENSE_STEPPING": big["dense_stepping"],
        "rows": rows,
    }


def _runs(fn) -> bool:
    """Whether the run goes through (no ComputationError)."""
    try:
        fn()
    except ComputationError:
        return False
    return True


if __name__ == "__main__":  # python -m ancfpipe.budget_measure: the per-unit costs
    import pprint

    pprint.pprint(measure(), sort_dicts=False)
