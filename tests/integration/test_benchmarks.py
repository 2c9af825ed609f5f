# SPDX-License-Identifier: MIT
"""The runtime against the paper and classical results (tests/data/benchmarks.toml)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import cases
import numpy as np
import pytest
import tomllib
from ancfpipe import eigen, statics, units

REFS = tomllib.loads((Path(__file__).parent.parent / "data" / "benchmarks.toml").read_text())
BENCH = {b["id"]: b for b in REFS["benchmark"]}


@lru_cache(maxsize=None)
def critical(case: str, beta: float):
    model = {"straight_cantilever": cases.straight_cantilever, "l_pipe": cases.l_cantilever,
             "pinned_pinned": cases.pinned_pinned}[case](beta)
    u_max = {"straight_cantilever": 11.0, "l_pipe": 9.0, "pinned_pinned": 4.0}[case]
    return eigen.stability(model, u_max, u_step=0.25, tol=1e-4)


@pytest.mark.parametrize("bid", [k for k, b in BENCH.items() if b["quantity"] == "u_cr"])
def test_critical_velocity(bid):
    b = BENCH[bid]
    s = critical(b["case"], b["beta"])
    assert s.u_cr == pytest.approx(b["value"], rel=b["rtol"]), b["source"]
    assert s.kind == b["kind"]
    if "mode" in b:
        assert s.mode == b["mode"]


def test_pinned_pinned_never_flutters():
    """Holmes 1978: below u_cr all eigenvalues are neutral (gyroscopic, conservative)."""
    s = critical("pinned_pinned", 0.5)
    below = s.u < s.u_cr - 0.05
    assert np.all(np.abs(s.w[below].imag) < 1e-6 * np.maximum(1, np.abs(s.w[below])))


@lru_cache(maxsize=None)
def table1_hz():
    m = cases.table1()
    w = eigen.spectrum(m, m.q0[m.free]).w
    return units.omega_to_hz(w.real, cases.TABLE1, cases.TABLE1_L)


@pytest.mark.parametrize("bid", [k for k, b in BENCH.items() if b["case"] == "table1"])
def test_table1_empty_l_pipe(bid):
    b = BENCH[bid]
    assert table1_hz()[b["mode"] - 1] == pytest.approx(b["value"], rel=b["rtol"]), b["source"]


def test_table1_paper_modes_2_and_4_do_not_follow_from_the_planar_model():
    """Pins the documented discrepancy (docs/table1.md): 69.8 and 569.5 Hz are > 10% off."""
    hz = table1_hz()
    assert abs(hz[1] / 69.8 - 1) > 0.2 and abs(hz[3] / 569.5 - 1) > 0.1


def test_table1_mesh_converged():
    coarse = table1_hz()[:4]
    m = cases.table1(16, 8)
    fine = units.omega_to_hz(eigen.spectrum(m, m.q0[m.free]).w.real, cases.TABLE1,
                             cases.TABLE1_L)[:4]
    np.testing.assert_allclose(coarse, fine, rtol=2e-3)


@lru_cache(maxsize=None)
def l_pipe_u5():
    m = cases.l_cantilever(0.5, u=5.0, d0=1e-3, omega=1.0)
    q = statics.continuation(m, [5.0]).q[0][m.free]
    return m, q, eigen.spectrum(m, q)


@pytest.mark.parametrize("bid", [k for k, b in BENCH.items() if b["case"] == "l_pipe_u5"])
def test_fig8a_resonances_are_the_oscillatory_modes(bid):
    """At u = 5 mode 1 is overdamped (two imaginary w); modes 2-4 give Fig. 8(a)'s peaks."""
    b = BENCH[bid]
    _, _, s = l_pipe_u5()
    osc = s.w[s.w.real > 1e-6]
    assert np.sum(np.abs(s.w.real) <= 1e-6 * np.abs(s.w)) == 2  # the overdamped 1st mode
    assert abs(osc[b["mode"] - 2]) == pytest.approx(b["value"], rel=b["rtol"])


def test_fig8a_linear_frequency_response_peaks():
    """Peaks of |tip X| for X base excitation of the linearised model at u = 5 (d0 -> 0).

    This is what the small-amplitude bifurcation diagram of Fig. 8(a) samples. Modes 3 and 4
    peak within one of the paper's sweep steps (0.5) of 30 and 78.5; mode 2 is so damped
    (zeta = Im w / |w| = 0.44) that its broad peak sits at 16.4, 7% below 17.5.
    """
    from scipy.signal import find_peaks

    m, q, _ = l_pipe_u5()
    M, C, K = m.linearised(q)
    b = m.time_load()[m.free]
    ix = int(np.searchsorted(m.free, 4 * m.pipe.tip_node))
    om = np.arange(5.0, 100.0, 0.05)
    amp = np.array([abs(np.linalg.solve(K - w * w * M + 1j * w * C, b * w * w)[ix]) for w in om])
    peaks = om[find_peaks(amp)[0]]
    assert peaks.size == 3
    assert np.all(np.abs(peaks - [17.5, 30.0, 78.5]) <= [1.5, 0.5, 0.5]), peaks
