# SPDX-License-Identifier: MIT
"""What a steady motion is, with the evidence: Poincare samples, spectrum and exponent.

Classes: "static" (an equilibrium: no motion left), "period-n" (n distinct Poincare points
recurring every n samples, n <= max_period; counted in forcing periods when forced, in
oscillations of the limit cycle otherwise), "quasi-periodic" (no recurrence, incommensurate
spectral lines, and a largest exponent zero within its interval or, without the exponent,
every line a combination m f1 + n f2 of two incommensurate bases: ``lattice``, a 2-torus),
"chaotic" (no recurrence,
largest exponent positive beyond its interval) and "unresolved" (the evidence disagrees or
is missing; the verdict says what would resolve it).

Poincare section: the stroboscopic samples once per forcing period (forced), or the
successive maxima of the recorded coordinate (unforced). A recurrence of period n: every
sample within ``recur`` of the sample n later, ``recur`` relative to the signal's
peak-to-peak (default 1e-3: a cluster spread under 0.1 % of the motion). Spectral lines:
peaks of the Hann-windowed spectrum of the recorded coordinate above 1e-3 of the largest,
frequencies in rad per unit time refined by parabolic interpolation (resolution
2 pi / record length; a clean line comes out within about 0.02 of it: the forcing line of
the L-pipe runs within 0.002 of omega over tau = 50); commensurate: every line within
LINE_TOL resolutions of a multiple of omega / q for one q <= max_period (forced), of the
lowest line (unforced). Two resolutions would be too loose: at u = 8, d0 = 0.01,
omega = 41.5 the flutter line 11.825 lies 0.032 from 2 x 41.5 / 7.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .dynamics import simulate
from .model import Model
from .spectra import STATIC_AMPLITUDE, hann_power, maxima, on_period, spectral_lines
from .stepping import Options, Run
from .timestep import steps_covering, steps_in

if TYPE_CHECKING:
    from .lyapunov import Exponents

LINE_TOL = 0.1  # a line is a multiple of a base within this fraction of the resolution
LATTICE_ORDER = 6  # the largest |m| + |n| of a line m f1 + n f2 of a 2-torus' spectrum
LATTICE_CHANCE = 0.05  # the largest chance of an accidental fit for which a lattice counts
LATTICE_SUBHARMONICS = 4  # a forced torus' first base is omega / q for some q up to this
#: The most of the spectrum's power (DC left out) a torus leaves more than LATTICE_LOBE bins
#: from every point of its lattice: of the Fig. 8(c) strobe sequences (200 samples), the
#: torus at omega = 74 left 9e-6 (exponent 0.004 +- 0.057), the one at 73 1.3e-3 (so it stays
#: unresolved), the chaotic motion at 65.5 4e-3 (exponent 0.56 +- 0.16).
LATTICE_OFF = 1e-3
LATTICE_LOBE = 2.5  # bins: the Hann window's main lobe is 2 bins either side of a line
LATTICE_COVER = 0.7  # a lattice whose lobes cover more of the bins tells no line from a continuum
LATTICE_LINES = 8  # the lines tested for a lattice: the strongest (weaker ones beside a strong
#                   line come out shifted by its leakage, 0.1-0.2 resolutions at fig. 13)
RENORMS = 12  # the fewest re-orthonormalisations that leave 10 batch means after the first
#              tenth is dropped (lyapunov.from_logs)


def renorm_interval(model: Model, duration: float) -> float:
    """The exponent's re-orthonormalisation interval: the forcing period (0.05 unforced,
    lyapunov.lyapunov's defaults), shortened only when ``duration`` would hold fewer than
    RENORMS of them (a long forcing period, e.g. omega = 0.5 with duration 20, would
    otherwise leave too few for the batches)."""
    forced = bool(model.base and model.params.d0 != 0.0)
    base = 2 * math.pi / model.params.omega if forced else 0.05
    return min(base, duration / RENORMS)


def recurrence(samples: np.ndarray, max_period: int, tol: float) -> tuple[int | None, list]:
    """Smallest n <= max_period with |s[i + n] - s[i]| <= tol for every i, and the
    recurrence error max |s[i + n] - s[i]| for n = 1..max_period."""
    s = np.asarray(samples, float).reshape(len(samples), -1)
    errors = []
    for n in range(1, max_period + 1):
        if s.shape[0] < 2 * n + 1:
            errors.append(math.inf)
            continue
        errors.append(float(np.abs(s[n:] - s[:-n]).max()))
    found = next((n for n, e in enumerate(errors, 1) if e <= tol), None)
    return found, errors


def commensurate(lines: list[tuple[float, float]], base: float, max_den: int,
                 resolution: float) -> tuple[bool, list]:
    """Whether every line is a multiple of base / q (q <= max_den, the same q for all),
    within LINE_TOL resolutions; returns (verdict, [q or None per line])."""
    best = None
    for q in range(1, max_den + 1):
        unit = base / q
        ok = all(abs(f / unit - round(f / unit)) * unit <= LINE_TOL * resolution
                 and round(f / unit) > 0
                 for f, _ in lines)
        if ok:
            best = q
            break
    return best is not None, [best] * len(lines) if best else [None] * len(lines)


def _near_multiple(f: float, unit: float, tol: float) -> bool:
    k = round(f / unit)
    return k > 0 and abs(f - k * unit) <= tol


def lattice(lines: list[tuple[float, float]], base: float, resolution: float,
            max_den: int, order: int = LATTICE_ORDER, bound: float = LATTICE_CHANCE
            ) -> dict | None:
    """Two incommensurate base frequencies of which every line is an integer combination:
    the spectrum of a 2-torus (quasi-periodic motion), recognised without the exponent.

    f1 = ``base`` (the forcing frequency, or the lowest line unforced); f2 is tried from each
    line c off the harmonics of f1 as |c - m0 f1| (the line itself, or a first-order
    sideband of f1: f2 is seen in the spectrum, not inferred from a higher combination,
    which would fit a few lines by chance), then fitted by least squares over every line's
    combination (m, n), |m| + |n| <= order, the nearest.
    It fits when every line lies within LINE_TOL resolutions of |m f1 + n f2|, at least one
    line needs f2, and f2 / f1 is no ratio p / q with q <= max_den within that tolerance
    (then the lines would be commensurate: a periodic motion). Among fits, the one of least
    order, then least residual. It counts only when an accidental fit is unlikely: the
    chance that the lines beyond f1 and f2's own line land on the lattice by accident, over
    every f2 tried, is at most ``bound`` (LATTICE_CHANCE; two lines alone, or three in a
    coarse record, fit anything: the exponent must decide there).

    Returns:
        None, or {"bases": [f1, f2], "combinations": [[m, n] per line], "order",
        "residual": the largest |f - |m f1 + n f2|| in resolutions, "chance" of an
        accidental fit}.
    """
    tol = LINE_TOL * resolution
    freqs = np.array([f for f, _ in lines], float)
    if freqs.size < 2 or not base:
        return None
    combos = [(m, n) for n in range(0, order + 1) for m in range(-order, order + 1)
              if abs(m) + n <= order and (m, n) != (0, 0)]
    tried, best = set(), None
    for c in freqs:
        if _near_multiple(c, base, tol):
            continue
        for m0 in range(-order + 1, order):
            f2 = abs(c - m0 * base)
            key = round(f2 / tol)
            if f2 <= tol or key in tried:
                continue
            tried.add(key)
            if any(_near_multiple(f2, base / q, tol) for q in range(1, max_den + 1)):
                continue  # commensurate with f1: not a torus
            fit = _lattice_fit(freqs, base, f2, combos, tol)
            if fit is not None and (best is None or (fit["order"], fit["residual"])
                                    < (best["order"], best["residual"])):
                best = fit
    if best is None:
        return None
    # the chance that the lines fit by accident: each line beyond f1's harmonics and the
    # one f2 was read from lands within tol of one of the lattice's points below the top line
    # with probability p = 2 tol (points) / top; over every f2 tried
    f1, f2 = best["bases"]
    top = float(freqs.max()) + tol
    points = {round(abs(m * f1 + n * f2) / tol) for m, n in combos
              if 0 < abs(m * f1 + n * f2) <= top}
    p = min(1.0, 2 * tol * len(points) / top)
    checked = sum(1 for m, n in best["combinations"] if n != 0) - 1
    best["chance"] = float(len(tried) * p ** max(checked, 0))
    return best if best["chance"] <= bound else None


def forced_lattice(lines: list[tuple[float, float]], omega: float, resolution: float,
                   max_den: int) -> dict | None:
    """``lattice`` with f1 = omega / q for the first q = 1 .. LATTICE_SUBHARMONICS that fits:
    a torus born on a period-q orbit (a Neimark-Sacker bifurcation after period doublings)
    has omega / q, not omega, for its first base (its lines: omega / 2, its multiples and
    their sidebands m omega / 2 + n f2). The chance of an accidental fit counts every q tried
    (their sum, at most LATTICE_CHANCE); the fit records its ``subharmonic`` q."""
    for q in range(1, LATTICE_SUBHARMONICS + 1):
        fit = lattice(lines, omega / q, resolution, max_den, bound=LATTICE_CHANCE / q)
        if fit is not None:
            return {**fit, "chance": fit["chance"] * q, "subharmonic": q}
    return None


def off_lattice(x: np.ndarray, dt: float, bases: Sequence[float],
                order: int = LATTICE_ORDER) -> tuple[float, float]:
    """(the fraction of x's Hann power spectrum, DC left out, farther than LATTICE_LOBE bins
    from every |m f1 + n f2| with |n| <= order, the fraction of the bins that far): a
    2-torus has all its power on its lattice, a chaotic motion a continuum beside its lines."""
    omega, power = hann_power(x, dt)
    power[0] = 0.0
    f1, f2 = (float(b) for b in bases)
    width = LATTICE_LOBE * (omega[1] - omega[0])
    near = np.zeros(omega.size, bool)
    for n in range(-order, order + 1):
        m = np.arange(math.floor((-omega[-1] - n * f2) / f1) - 1,
                      math.ceil((omega[-1] - n * f2) / f1) + 2)
        for f in np.abs(m * f1 + n * f2):
            if f <= omega[-1] + width:
                lo, hi = np.searchsorted(omega, [f - width, f + width])
                near[lo:hi] = True
    total = float(power.sum())
    off = float(power[~near].sum() / total) if total > 0 else 0.0
    return off, float(1.0 - near.mean())


def _lattice_fit(freqs: np.ndarray, f1: float, f2: float, combos, tol: float) -> dict | None:
    """Assign each line its nearest |m f1 + n f2|, refit f2 (twice), check the residuals."""
    for _ in range(3):
        mn = []
        for f in freqs:
            errs = [abs(f - abs(m * f1 + n * f2)) for m, n in combos]
            k = int(np.argmin(errs))
            m, n = combos[k]
            s = 1.0 if m * f1 + n * f2 >= 0 else -1.0  # |m f1 + n f2| = s (m f1 + n f2)
            mn.append((s * m, s * n))
        n_ = np.array([n for _, n in mn], float)
        if not n_.any():
            return None
        m_ = np.array([m for m, _ in mn], float)
        f2 = float(n_ @ (freqs - m_ * f1) / (n_ @ n_))  # least squares in f2
    fitted = np.abs(m_ * f1 + n_ * f2)
    residual = float(np.abs(freqs - fitted).max())
    if residual > tol:
        return None
    return {"bases": [float(f1), f2], "combinations": [[int(m), int(n)] for m, n in mn],
            "order": int(max(abs(m) + abs(n) for m, n in mn)),
            "residual": residual / (tol / LINE_TOL)}


def classify(samples: np.ndarray, signal: np.ndarray, dt: float, omega: float | None,
             exponent: Exponents | None = None, max_period: int = 8,
             recur: float = 1e-3, scale: float | None = None) -> dict:
    """Class of a steady motion and its evidence (JSON-ready).

    Args:
        samples: Poincare samples (N,) or (N, d), N >= 2 max_period + 1 for period-n tests.
        signal: the recorded coordinate at uniform steps dt (for the spectrum and the
            amplitude).
        dt: the step of ``signal`` (dimensionless time).
        omega: forcing frequency, None for an unforced system.
        exponent: the largest Lyapunov exponent with its interval (lyapunov.lyapunov).
        max_period: the longest period tested (in forcing periods, or maxima).
        recur: the recurrence tolerance, relative to the peak-to-peak.
        scale: the motion's peak-to-peak when ``signal`` is not the motion itself (e.g. the
            sample sequence, classify_samples): the tolerances are relative to it, and the
            lines are taken only if the signal varies by more than the recurrence tolerance.
    """
    x = np.asarray(signal, float)
    p2p = float(x.max() - x.min()) if scale is None else float(scale)
    evidence: dict = {"peak_to_peak": p2p}
    s = np.asarray(samples, float)
    res = 2 * math.pi / (x.size * dt)
    floor = STATIC_AMPLITUDE if scale is None else recur * max(p2p, STATIC_AMPLITUDE)
    lines = spectral_lines(x, dt) if float(x.max() - x.min()) > floor else []
    base = omega if omega else (min(f for f, _ in lines) if lines else None)
    comm, _ = commensurate(lines, base, max_period, res) if lines else (True, [])
    evidence["spectrum"] = {"lines": [[f, a] for f, a in lines], "resolution": res,
                            "base": base, "commensurate": comm}
    torus = None
    if lines and not comm:  # the lines of a 2-torus: a lattice of two bases (more lines)
        many = spectral_lines(x, dt, count=LATTICE_LINES)
        torus = (forced_lattice(many, base, res, max_period) if omega else
                 lattice(many, base, res, max_period))
        if torus is not None:  # its lines fit: is all of the power on the lattice?
            off, free = off_lattice(x, dt, torus["bases"])
            torus.update(off_lattice=off, free_bins=free)
            if off > LATTICE_OFF or free < 1.0 - LATTICE_COVER:
                why = (f"{off:.2g} of the power lies off their lattice (more than "
                       f"{LATTICE_OFF:g}: a continuum beside the lines, as of chaos)"
                       if off > LATTICE_OFF else f"their lattice's lobes cover {1 - free:.2g} "
                       f"of the bins (more than {LATTICE_COVER:g}: no test of a continuum)")
                evidence["spectrum"]["lattice"] = (
                    f"none: the lines fit the bases {torus['bases'][0]:.4g} and "
                    f"{torus['bases'][1]:.4g}, but {why}")
                torus = None
        evidence["spectrum"].setdefault("lattice", torus if torus is not None else
                                        "none: the lines are no lattice of two bases")
    n, errors = recurrence(s, max_period, recur * max(p2p, STATIC_AMPLITUDE))
    points = [] if n is None else s.reshape(len(s), -1)[-n:].tolist()
    spread = None if n is None else errors[n - 1]
    evidence["poincare"] = {"samples": int(len(s)), "clusters": n, "spread": spread,
                            "points": points, "recurrence_error": errors,
                            "tolerance": recur * max(p2p, STATIC_AMPLITUDE)}
    sign = None
    if exponent is not None:
        evidence["lyapunov"] = exponent.to_dict()
        sign = exponent.sign(0)
    if omega is None and p2p <= STATIC_AMPLITUDE:
        return {"class": "static", "reason": f"peak-to-peak {p2p:.2g} <= {STATIC_AMPLITUDE}",
                **evidence}
    if n is not None:
        if sign == 1:
            return {"class": "unresolved", "reason": f"the samples recur with period {n} "
                    "but the largest exponent is positive: the record may sit in a window of "
                    "transient chaos; run a longer transient", **evidence}
        unit = "forcing periods" if omega else "oscillations"
        return {"class": f"period-{n}", "period": n, "reason": f"{n} Poincare cluster(s) of "
                f"spread {spread:.2g} ({unit})", **evidence}
    if sign == 1:
        return {"class": "chaotic", "reason": "no recurrence up to period "
                f"{max_period}; largest exponent {exponent.largest:.3g} +- "
                f"{exponent.half_width[0]:.2g} > 0", **evidence}
    if sign == 0 and not comm:
        return {"class": "quasi-periodic", "reason": "no recurrence, incommensurate lines "
                f"{', '.join(f'{f:.4g}' for f, _ in lines[:3])} and a zero largest exponent "
                f"({exponent.largest:.3g} +- {exponent.half_width[0]:.2g})", **evidence}
    if sign is None and torus is not None and len(s) >= 2 * max_period + 1:
        f1, f2 = torus["bases"]
        return {"class": "quasi-periodic", "reason": "no recurrence up to period "
                f"{max_period}; every spectral line is a combination m f1 + n f2 of the "
                f"incommensurate bases {f1:.4g}"
                + (f" (omega / {torus['subharmonic']})" if torus.get("subharmonic", 1) > 1
                   else "") + f" and {f2:.4g} (|m| + |n| <= {torus['order']}, "
                f"within {torus['residual']:.2g} resolutions): a 2-torus, without the "
                "exponent", **evidence}
    if sign is None and len(s) < 2 * max_period + 1:
        hint = (f"{len(s)} samples are too few to test a recurrence up to period {max_period} "
                f"(that needs {2 * max_period + 1}): record more samples")
    elif sign is None:
        hint = "compute the largest Lyapunov exponent"
    elif sign == -1:
        hint = ("the exponent is negative but the samples do not recur: run a longer "
                "transient (or raise max_period)")
    else:
        hint = ("zero exponent with commensurate lines: a period above max_period or a "
                "slow drift; raise max_period or record longer")
    return {"class": "unresolved", "reason": hint, **evidence}


def classify_samples(samples: np.ndarray, omega: float, periods: int, scale: float,
                     exponent: Exponents | None = None, max_period: int = 8,
                     recur: float = 1e-3) -> dict:
    """Class of a forced motion from its stroboscopic samples alone (a sweep point).

    ``samples``: once every ``periods`` forcing periods; ``scale``: the motion's tip
    peak-to-peak (of a short record; the recurrence tolerance is ``recur`` of it). The
    spectrum is that of the sample sequence (spacing ``periods`` 2 pi / omega): every line of
    a period-n motion then sits on a multiple of omega / (n periods), aliased into
    [0, omega / (2 periods)], so the commensurability test is the same as for a record;
    resolution omega / (periods N) for N samples. Periods are counted in samples, times
    ``periods`` in the class (period-n means n ``periods``-period strides).
    """
    s = np.asarray(samples, float)
    base = omega / periods
    verdict = classify(s, s, 2 * math.pi / base, base, exponent, max_period, recur, scale)
    if periods > 1 and verdict.get("period"):
        n = verdict["period"] * periods
        verdict.update({"class": f"period-{n}", "period": n})
        verdict["reason"] += f" (sampled every {periods} forcing periods)"
    verdict["spectrum"]["of"] = "the sample sequence"
    return verdict


def steady_motion(model: Model, y0: np.ndarray, transient: float, record: float,
                  lyapunov_time: float, t0: float = 0.0, coordinate: int = 0,
                  max_period: int = 8, recur: float = 1e-3) -> tuple[dict, Run]:
    """Run, sample and classify the steady motion from y0 at t0 (the sweep's start).

    Forced: whole forcing periods covering ``transient`` are dropped, then ``record`` is
    kept with the tip sampled at every step (the step divides the period) and
    stroboscopically once a period; unforced: the maxima of the tip coordinate are the
    section. Then the largest exponent over ``lyapunov_time`` from the final state.
    ``coordinate``: 0 tip X, 1 tip Y (relative to the reference tip in the evidence).
    """
    forced = bool(model.base and model.params.d0 != 0.0)
    omega = model.params.omega if forced else None
    period = 2 * math.pi / omega if forced else None
    t_skip = t0 + (steps_covering(transient, period) * period if forced else transient)
    r = simulate(model, y0, t_skip + record, Options(record_from=t_skip, period=period), t0=t0)
    ref = model.tip(model.q0)
    x = r.tip[:, coordinate] - ref[coordinate]
    dt = r.step.dt
    if forced:
        per = steps_in(period, dt)
        samples = x[::per]
    else:
        k = maxima(x)
        samples = x[k] if k.size else x[-1:]
    from .lyapunov import lyapunov  # lazy: scipy.stats

    est, _, _ = lyapunov(model, r.y, lyapunov_time, t0=r.t_final, step=r.step,
                         renorm=renorm_interval(model, lyapunov_time))
    verdict = classify(samples, x, dt, omega, est, max_period, recur)
    verdict["run"] = {"t0": t0, "transient_end": t_skip, "record": record, "dt": dt,
                      "lyapunov_time": lyapunov_time,
                      "coordinate": "tip " + "XY"[coordinate] + " - reference"}
    return verdict, r


def classify_response(model: Model, t: np.ndarray, x: np.ndarray, y_final: np.ndarray,
                      t_final: float, lyapunov_time: float | None = None,
                      max_period: int = 8, recur: float = 1e-3) -> dict:
    """Class of a recorded response (analyses.response) with its evidence.

    ``t``, ``x``: the uniform record of one tip coordinate (relative to the reference tip).
    Section: the samples on whole forcing periods (spectra.on_period; the record's spacing
    divides the period) when forced, the maxima (spectra.maxima) otherwise. With
    ``lyapunov_time`` the largest exponent over that time from the final state
    ``y_final`` at ``t_final`` (lyapunov.lyapunov: RK4 with the exact tangent, its step),
    and the time it took in ``evidence["lyapunov"]["wall_time"]`` (s).
    """
    from .lyapunov import lyapunov  # lazy: scipy.stats, only for an exponent

    x = np.asarray(x, float)
    forced = bool(model.base and model.params.d0 != 0.0)
    omega = model.params.omega if forced else None
    if x.size < 4:
        return {"class": "unresolved", "reason": f"only {x.size} samples recorded; record "
                "longer (a smaller record_from or a larger t_end)"}
    dt = float(t[1] - t[0])
    if forced:
        per = 2 * math.pi / omega / dt
        if abs(per - round(per)) > 1e-6 * per:
            return {"class": "unresolved", "reason": f"the record spacing {dt:.4g} does not "
                    "divide the forcing period: no Poincare section; leave dt and "
                    "output_every to the runtime"}
        samples = x[on_period(t, dt, int(round(per)))]
    else:
        k = maxima(x)
        samples = x[k] if k.size else x[-1:]
    exponent = None
    spent = None
    if lyapunov_time:
        start = time.perf_counter()
        exponent, _, _ = lyapunov(model, y_final, lyapunov_time, t0=t_final,
                                  renorm=renorm_interval(model, lyapunov_time))
        spent = time.perf_counter() - start
    verdict = classify(samples, x, dt, omega, exponent, max_period, recur)
    if spent is not None:
        verdict["lyapunov"]["wall_time"] = spent
    return verdict
