# SPDX-License-Identifier: MIT
"""Classification of steady motions: synthetic signals of every class (fast), and the
paper's L-pipe at u = 5, d0 = 0.05, omega = 35 (period-2, docs/model.md,
"Period 2 in Fig. 8(c) and 10(b)") and 70.5 (slow)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from ancfpipe.classify import classify, commensurate, recurrence, spectral_lines, steady_motion
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.lyapunov import from_logs
from ancfpipe.model import Model, Parameters
from ancfpipe.statics import continuation
from ancfpipe.supports import Support

OMEGA, DT = 10.0, 2 * math.pi / 10.0 / 200  # 200 steps per forcing period
T = np.arange(200 * 300) * DT                  # 300 forcing periods
ZERO = from_logs(np.tile([0.01, -0.01], 50)[:, None], 1.0)       # 0 within a +-0 interval?
POSITIVE = from_logs(np.full((100, 1), 0.5), 1.0)
NEGATIVE = from_logs(np.full((100, 1), -0.5), 1.0)


def test_recurrence_and_lines():
    s = np.tile([1.0, 2.0, 3.0], 10)
    n, err = recurrence(s, 8, 1e-9)
    assert n == 3 and err[0] == 2.0 and err[2] == 0.0
    x = np.sin(2.5 * T) + 0.1 * np.sin(7.5 * T)
    lines = spectral_lines(x, DT)
    assert lines[0][0] == pytest.approx(2.5, abs=1e-3) and lines[0][1] == pytest.approx(1, 1e-2)
    assert lines[1][0] == pytest.approx(7.5, abs=1e-3)
    assert commensurate(lines[:2], OMEGA, 8, 2 * math.pi / T[-1]) == (True, [4, 4])  # 10 / 4
    assert not commensurate([(3.0, 1.0)], OMEGA, 8, 2 * math.pi / T[-1])[0]  # 10 * 3 / 10
    assert not commensurate([(3.0, 1.0), (3.0 * math.sqrt(2), 1.0)], OMEGA, 8, 1e-3)[0]


def test_every_class_from_synthetic_evidence():
    strobe = slice(0, None, 200)
    p1 = np.sin(OMEGA * T + 0.3)
    v = classify(p1[strobe], p1, DT, OMEGA, NEGATIVE)
    assert v["class"] == "period-1" and v["poincare"]["clusters"] == 1
    p3 = np.sin(OMEGA * T) + 0.5 * np.sin(OMEGA / 3 * T + 0.2)
    v = classify(p3[strobe], p3, DT, OMEGA, NEGATIVE)
    assert v["class"] == "period-3" and len(v["poincare"]["points"]) == 3
    assert v["spectrum"]["commensurate"]
    qp = np.sin(OMEGA * T) + 0.5 * np.sin(OMEGA / math.sqrt(5) * T)
    assert ZERO.sign(0) == 0
    v = classify(qp[strobe], qp, DT, OMEGA, ZERO)
    assert v["class"] == "quasi-periodic" and not v["spectrum"]["commensurate"]
    v = classify(qp[strobe], qp, DT, OMEGA, POSITIVE)
    assert v["class"] == "chaotic"
    v = classify(qp[strobe], qp, DT, OMEGA, NEGATIVE)
    assert v["class"] == "unresolved" and "longer transient" in v["reason"]
    v = classify(qp[strobe], qp, DT, OMEGA, None)  # two lines alone: no lattice evidence
    assert v["class"] == "unresolved" and "Lyapunov" in v["reason"]
    v = classify(p1[strobe], p1, DT, OMEGA, POSITIVE)
    assert v["class"] == "unresolved" and "transient chaos" in v["reason"]
    rest = np.full(T.size, 0.2)
    assert classify(rest[::200], rest, DT, None, NEGATIVE)["class"] == "static"
    # unforced limit cycle: the maxima are the section, the lowest line the base
    lc = np.sin(3.0 * T) + 0.2 * np.sin(6.0 * T)
    k = np.flatnonzero((lc[1:-1] > lc[:-2]) & (lc[1:-1] >= lc[2:])) + 1
    v = classify(lc[k], lc, DT, None, ZERO)
    assert v["class"] == "period-1" and v["spectrum"]["base"] == pytest.approx(3.0, abs=1e-3)


@pytest.mark.slow
def test_l_pipe_omega_35_is_period_2():
    """u = 5, d0 = 0.05, omega = 35 from the static state at rest, tau = 50 dropped and 30
    recorded: two stroboscopic points at tip X (relative) -1.0877 and -1.4475 (the
    independent NumPy implementation's, /work/shared MODEL.md row 14) within 1e-3, spectrum
    commensurate with a line at omega / 2, and a negative exponent."""
    m = Model(paper_l_pipe(4), (Support(0, "clamped"),),
              Parameters(u=5.0, beta=0.5, Pi0=1e4, d0=0.05, omega=35.0), flow=True, base=True)
    q = continuation(m, [5.0]).q[0][m.free]
    v, _ = steady_motion(m, np.r_[q, np.zeros(m.n_free)], 50.0, 30.0, 10.0)
    assert v["class"] == "period-2"
    pts = sorted(p[0] for p in v["poincare"]["points"])
    assert pts == pytest.approx([-1.4475, -1.0877], abs=1e-3)
    assert v["spectrum"]["commensurate"]
    assert min(abs(f - 17.5) for f, _ in v["spectrum"]["lines"]) < 0.2
    assert v["lyapunov"]["exponents"][0] + v["lyapunov"]["half_width"][0] < 0


def test_a_two_torus_is_recognised_from_its_lines_without_the_exponent():
    """Issue 18: lines at f1 (the forcing), f2, f1 - 2 f2 and 3 f2 with f2 / f1 = 1 / sqrt(7)
    fit the lattice m f1 + n f2 (|m| + |n| <= 3, within 0.1 resolutions: f2 fitted to 2e-3
    of the resolution here): quasi-periodic without the exponent; the bases and each
    line's (m, n) are the evidence. A broadband signal (integrated noise) fits no lattice:
    unresolved, asking for the exponent; a positive exponent still makes a torus chaotic."""
    f2 = OMEGA / math.sqrt(7)
    x = (np.sin(OMEGA * T) + 0.5 * np.sin(f2 * T) + 0.2 * np.sin((OMEGA - 2 * f2) * T)
         + 0.1 * np.sin(3 * f2 * T))
    v = classify(x[::200], x, DT, OMEGA, None)
    lat = v["spectrum"]["lattice"]
    assert v["class"] == "quasi-periodic" and lat["order"] == 3
    assert lat["bases"][0] == OMEGA
    assert abs(lat["bases"][1] - f2) < 1e-2 * v["spectrum"]["resolution"]
    assert sorted(map(tuple, lat["combinations"])) == [(0, 1), (0, 3), (1, -2), (1, 0)]
    assert classify(x[::200], x, DT, OMEGA, POSITIVE)["class"] == "chaotic"
    noise = np.cumsum(np.random.default_rng(0).standard_normal(T.size))
    noise -= np.convolve(noise, np.ones(500) / 500, "same")
    v = classify(noise[::200], noise, DT, OMEGA, None)
    assert v["class"] == "unresolved" and v["spectrum"]["lattice"].startswith("none")
    assert "Lyapunov" in v["reason"]


def test_a_torus_on_a_period_2_orbit_has_omega_over_2_for_its_first_base():
    """A torus born on a period-2 orbit (the Fig. 8(c) tori near omega = 74): lines at
    omega / 2, omega, 3 omega / 2 and the sidebands omega / 2 +- f2, omega - f2 (f2 / omega =
    1 / sqrt(41)): no lattice on omega, one on omega / 2 (``subharmonic`` 2), its chance of
    an accidental fit counted over both bases tried; quasi-periodic without the exponent,
    and unresolved on the sample sequence of a record too short to resolve the sidebands."""
    f2 = OMEGA / math.sqrt(41)
    x = (np.sin(OMEGA / 2 * T) + 0.6 * np.sin(OMEGA * T) + 0.3 * np.sin(1.5 * OMEGA * T)
         + 0.25 * np.sin((OMEGA / 2 - f2) * T) + 0.2 * np.sin((OMEGA / 2 + f2) * T)
         + 0.15 * np.sin((OMEGA - f2) * T) + 0.1 * np.sin(f2 * T))
    v = classify(x[::200], x, DT, OMEGA, None)
    lat = v["spectrum"]["lattice"]
    assert v["class"] == "quasi-periodic" and lat["subharmonic"] == 2, v["reason"]
    assert lat["bases"][0] == OMEGA / 2 and "(omega / 2)" in v["reason"]
    # f2 or omega / 2 - f2: either spans the same lattice with omega / 2
    assert min(abs(lat["bases"][1] - f2), abs(lat["bases"][1] - (OMEGA / 2 - f2))) < (
        0.05 * v["spectrum"]["resolution"])  # measured 0.011
    assert lat["chance"] <= 0.05
    assert any(m and n for m, n in lat["combinations"])  # sidebands, not two lone lines
    short = x[: 200 * 12]  # 12 forcing periods: the resolution is omega / 12 > f2 / 2
    assert classify(short[::200], short, DT, OMEGA, None)["class"] == "unresolved"


def test_a_continuum_beside_the_lattice_is_no_torus():
    """The lines of the period-2 torus above with a broadband part of 0.5 % of the power (a
    chaotic motion near the torus: the Fig. 8(c) motion at omega = 65.5 left 0.4 % of its
    power off its lattice, with an exponent of 0.56 +- 0.16): the lines still fit, but the
    power off the lattice exceeds LATTICE_OFF, so the class is unresolved, the reason
    naming it; the pure torus leaves under 1e-5 off its lattice."""
    from ancfpipe.classify import LATTICE_OFF, off_lattice

    f2 = OMEGA / math.sqrt(41)
    x = (np.sin(OMEGA / 2 * T) + 0.6 * np.sin(OMEGA * T) + 0.3 * np.sin(1.5 * OMEGA * T)
         + 0.25 * np.sin((OMEGA / 2 - f2) * T) + 0.2 * np.sin((OMEGA / 2 + f2) * T)
         + 0.15 * np.sin((OMEGA - f2) * T) + 0.1 * np.sin(f2 * T)
         + 0.05 * np.sin((1.5 * OMEGA + f2) * T))  # 8 lines: the strongest all on the lattice
    assert off_lattice(x, DT, (OMEGA / 2, f2))[0] < 1e-5  # measured 5.2e-6: leakage
    noise = np.random.default_rng(1).standard_normal(T.size)  # white: below every line
    noise *= math.sqrt(0.005 * x.var() / noise.var())
    v = classify((x + noise)[::200], x + noise, DT, OMEGA, None)
    assert v["class"] == "unresolved", v["reason"]
    assert "off their lattice" in v["spectrum"]["lattice"]
    assert off_lattice(x + noise, DT, (OMEGA / 2, f2))[0] > LATTICE_OFF


@pytest.mark.slow
def test_the_fig13_response_is_quasi_periodic_without_the_exponent(tmp_path):
    """Issue 18: u = 8, d0 = 0.01, omega = 41.5 (runtime/scenes/fig13_quasiperiodic.toml,
    record 100..200): the response is classified quasi-periodic from the record alone, the
    bases the forcing 41.5 and the flutter line 11.82 (the lines 23.65 = 2 f2, 35.47 = 3 f2,
    17.85 = f1 - 2 f2, 6.03 = f1 - 3 f2 ...), no exponent computed."""
    import ancfpipe
    from ancfpipe.scenes import __file__ as scenes_init

    text = (Path(scenes_init).parent / "fig13_quasiperiodic.toml").read_text()
    path = tmp_path / "fig13.toml"
    path.write_text(text.replace("t_end = 300.0", "t_end = 200.0"))
    c = ancfpipe.load(path).run().response.summary["classification"]
    assert c["class"] == "quasi-periodic" and "lyapunov" not in c, c["reason"]
    f1, f2 = c["spectrum"]["lattice"]["bases"]
    assert f1 == 41.5 and f2 == pytest.approx(11.82, abs=0.01)
    assert {2, 3} <= {abs(n) for _, n in c["spectrum"]["lattice"]["combinations"]}
