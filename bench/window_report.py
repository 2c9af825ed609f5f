# SPDX-License-Identifier: MIT
"""`make report`, section 2: the response error entries over chaotic and transient windows
and at the coarsest allowed steps (issue 16, G07 and G08), against converged references.

    .venv/bin/python bench/window_report.py [--quick]

Each case is a scene run through the response analysis, as `ancfpipe run` makes it (its
``error`` entry is what is scored). bench/report.py calls ``study`` and puts its rows in the
estimators' honesty table and its text in section 2; alone it prints them. Not a test.

- **Chaotic window** (G07): the paper's L-pipe (12 elements) at u = 5, d0 = 0.05,
  omega = 70.5, recorded 10..20, classified chaotic (the largest Lyapunov exponent). A
  window statistic (tip-X range, extremes, dominant frequency) is a random variable over
  realisations of the motion; its converged reference is the mean and standard deviation
  over an ensemble of RK4 realisations at dt = 2e-4 (perturb_tip (0, 0.001 (1 + PART k)),
  pointwise converged to 1e-8 before they part), far enough apart to be distinct samples.
  The entry's spread is scored against that standard deviation, and the value's distance
  from the ensemble mean against the spread.
- **Transient windows** (G05, G08): the 6-element L-pipe's growing flutter at u = 8,
  recorded 5..10, HHT at 8, 16 and 40 (the default) steps per period and genalpha at
  tolerance 1e-3, against RK4 at half its stability limit on the same sample times (HHT) or
  at dt = 1e-4 over the same window (genalpha, whose samples are interpolated).
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ancfpipe import analyses as an
from ancfpipe import timestep
from ancfpipe.scene import parse_scene

HONEST = 3.0
ARC_RADIUS = 0.21220659078919377  # the paper's L-pipe, total length 1
CHAOS = {"u": 5.0, "excitation": {"d0": 0.05, "omega": 70.5, "direction": "x"},
         "window": (10.0, 20.0), "perturb": 0.001}
TRANSIENT = {"u": 8.0, "window": (5.0, 10.0), "perturb": 0.001}
ENSEMBLE = 24  # RK4 realisations of the chaotic window (12 in --quick)
# Their perturbations differ by PART of the first: 1e-4 parted them only inside the window
# (24 gave the tip's min X a deviation of 0.00049, 8 parted by 0.15 gave 0.00115).
PART = 0.05
STATISTICS = ("tip-X range", "tip min X", "tip max X", "tip min Y", "tip max Y", "frequency")


def log(msg: str) -> None:
    """A progress line on stderr, with the time."""
    print(f"[windows {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def l_pipe(per: int, u: float, numerics: dict, response: dict,
           excitation: dict | None = None) -> dict:
    """The paper's L-pipe (beta = 0.5, Pi0 = 1e4), ``per`` elements per segment, as scene
    data with one response analysis."""
    third = 1.0 / 3.0
    data = {"title": "window study",
            "geometry": {"heading": -90.0, "segments": [
                {"kind": "straight", "length": third, "elements": per},
                {"kind": "arc", "radius": ARC_RADIUS, "angle": 90.0, "elements": per},
                {"kind": "straight", "length": third, "elements": per}]},
            "parameters": {"beta": 0.5, "Pi0": 1e4, "u": u},
            "numerics": numerics, "analysis": {"response": response}}
    if excitation:
        data["excitation"] = excitation
    return data


def response(data: dict) -> tuple[dict, float]:
    """The response summary of scene ``data`` (no plots) and its wall time."""
    scene = parse_scene(data, "window.toml")
    model = scene.model()
    an.preflight(scene, model)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ancfpipe-windows-") as tmp:
        summary = an.ANALYSES["response"](scene, model, scene.analyses["response"], Path(tmp),
                                          None, plot=False)[0]
    return summary, time.perf_counter() - t0


def statistics(s: dict) -> np.ndarray:
    """The window statistics of a response summary, in STATISTICS' order."""
    lo, hi = s["tip_min"], s["tip_max"]
    return np.array([hi[0] - lo[0], lo[0], hi[0], lo[1], hi[1], s["dominant_omega"]])


def spreads(e: dict, s: dict) -> np.ndarray:
    """The error entry's numbers for the statistics, absolute (the range's and the
    frequency's are relative in the entry)."""
    rng = s["tip_max"][0] - s["tip_min"][0]
    f = e["frequency"] * s["dominant_omega"] if isinstance(e["frequency"], float) else math.nan
    return np.array([e["tip_x_range"] * rng, e["tip_min"][0], e["tip_max"][0],
                     e["tip_min"][1], e["tip_max"][1], f])


@dataclass
class Study:
    """The rows for the honesty table (report.estimator_table's: quantity, setting, estimate,
    true, wall, note) and the section's text."""

    rows: list = field(default_factory=list)
    text: str = ""


def _fmt(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3g}"


def _verdict(ratio: float) -> str:
    return "yes" if 1 / HONEST <= ratio <= HONEST else "**no**"


def chaotic(quick: bool) -> tuple[list, str]:
    """G07: the spread of a chaotic window's statistics against an ensemble's deviation."""
    c = CHAOS
    t0, t1 = c["window"]
    n = ENSEMBLE // 2 if quick else ENSEMBLE
    values = []
    start = time.perf_counter()
    for k in range(n):
        log(f"chaotic window: RK4 realisation {k + 1} of {n}")
        s, _ = response(l_pipe(4, c["u"], {"dt": 2e-4}, {
            "t_end": t1, "record_from": t0,
            "perturb_tip": [0.0, c["perturb"] * (1.0 + PART * k)]}, c["excitation"]))
        values.append(statistics(s))
    ens_wall = time.perf_counter() - start
    values = np.array(values)
    mean, sigma = values.mean(axis=0), values.std(axis=0, ddof=1)
    lyap = {"lyapunov": True, "lyapunov_time": 30.0}  # long enough to classify it chaotic
    base = {"t_end": t1, "record_from": t0, "perturb_tip": [0.0, c["perturb"]], **lyap}
    settings = [("genalpha, tolerance 1e-3", {"integrator": "genalpha", "tolerance": 1e-3}),
                ("genalpha, tolerance 1e-5", {"integrator": "genalpha", "tolerance": 1e-5}),
                ("HHT a=-0.05, default step", {"integrator": "hht"}),
                ("RK4, default step, dt_half", {"error_estimate": True})]
    if quick:
        settings = settings[:1] + settings[2:3]
    rows, lines = [], []
    for label, numerics in settings:
        log(f"chaotic window: {label}")
        s, wall = response(l_pipe(4, c["u"], numerics, base, c["excitation"]))
        entries = [(label, s["error"])]
        if isinstance(s["error"].get("dt_half"), dict):
            entries = [(label.replace(", dt_half", ""), s["error"]),
                       (label, s["error"]["dt_half"])]
        cls = s["classification"]["class"]
        for name_, entry in entries:
            if entry.get("kind") == "spread":
                given = entry
            elif isinstance(entry.get("spread"), dict):  # beside the errors: not classified
                given, name_ = entry["spread"], f"{name_} (classified {cls}: spread beside)"
            else:
                lines.append([name_, cls, "no spread given: " + str(entry.get("note"))]
                             + [""] * 6)
                continue
            est, val = spreads(given, s), statistics(s)
            for j, name in enumerate(STATISTICS):
                rows.append((f"chaotic window {t0:g}..{t1:g}: {name} (spread)", name_,
                             float(est[j]), float(sigma[j]), wall, "spread"))
                off = abs(val[j] - mean[j])
                lines.append([name_, name, _fmt(val[j]), f"{mean[j]:.5g} +- {sigma[j]:.2g}",
                              _fmt(est[j]), _fmt(est[j] / sigma[j]),
                              _verdict(est[j] / sigma[j]), _fmt(off),
                              "yes" if off <= HONEST * est[j] else "**no**"])
    verdict = _verdicts(rows)
    head = ["integrator", "statistic", "value", f"{n} RK4 realisations: mean +- std",
            "spread given", "spread / std", "within 3x", "|value - mean|",
            "|value - mean| <= 3 spread"]
    text = f"""
**Chaotic window** (issue 16, G07): the L-pipe (12 elements) at u = {c['u']:g}, d0 =
{c['excitation']['d0']:g}, omega = {c['excitation']['omega']:g}, recorded {t0:g}..{t1:g},
classified chaotic by its largest Lyapunov exponent. A statistic over a chaotic window (the
tip-X range, the extremes, the dominant frequency) differs from realisation to realisation;
its converged reference is its mean and standard deviation over {n} RK4 realisations at
dt = 2e-4 (perturb_tip (0, {c['perturb']:g} (1 + {PART:g} k)), k = 0..{n - 1}; {ens_wall:.0f} s:
realisations 1e-4 apart had not parted enough: 24 of them gave the tip's min X a deviation of
0.00049, 8 that were 0.15 apart 0.00115),
and the response's `error` gives, for a chaotic window, their spread
(window_stats.window_spread, labelled `kind` = "spread"): the root mean square of the
statistic's standard deviation over the runs made for the estimate and of the gap between
the two largest of {8} sub-window extremes. Scored: the spread against the ensemble's
standard deviation (honest within a factor 3), and the value's distance from the ensemble
mean against 3 spreads.

{_table(head, lines)}

{verdict}
"""
    return rows, text


def _verdicts(rows: list) -> str:
    """One sentence on the spread rows: how many within the factor, and the others."""
    ratios = [(r[0].split(": ")[-1], r[1], r[2] / r[3]) for r in rows]
    good = [x for x in ratios if 1 / HONEST <= x[2] <= HONEST]
    rng = [x for x in ratios if x[0].startswith("tip-X range")]
    rng_ok = [x for x in rng if 1 / HONEST <= x[2] <= HONEST]
    over = [x for x in ratios if x[2] > HONEST]
    under = [x for x in ratios if x[2] < 1 / HONEST]
    text = (f"Spreads within a factor 3 of the ensemble's standard deviation: tip-X range "
            f"{len(rng_ok)} of {len(rng)}, all statistics {len(good)} of {len(ratios)}.")
    if over:
        worst = max(over, key=lambda x: x[2])
        text += (f" Over it (the safe side): {len(over)}, at most {worst[2]:.2g} times "
                 f"({worst[0]}, {worst[1]}): the gap between the two largest sub-window "
                 "extremes is a single spacing, and a hard bound (the tip's min X, spread "
                 "5e-4) has far smaller spacings between realisations than within one.")
    if under:
        worst = min(under, key=lambda x: x[2])
        text += (f" Under it: {len(under)}, at least {worst[2]:.2g} times ({worst[0]}, "
                 f"{worst[1]}).")
    return text


def _table(head, rows) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _same_samples_reference(data: dict, s: dict) -> dict:
    """RK4 at half its stability limit (or less) dividing the response's step, recorded on
    the same sample times."""
    scene = parse_scene({**data, "numerics": {}}, "ref.toml")
    model = scene.model()
    a = scene.analyses["response"]
    q = an.common.equilibrium(scene, model, a.u, None)[model.free]
    limit = timestep.choose_step(model, q, None, u=a.u).dt_max
    k = math.ceil(s["dt"] / (0.5 * limit))
    resp = {**data["analysis"]["response"], "t_end": s["window"][1] + 0.5 * s["dt"],
            "dt": s["dt"] / k, "output_every": k}
    ref, _ = response({**data, "numerics": {}, "analysis": {"response": resp}})
    assert abs(ref["window"][0] - s["window"][0]) < 1e-9, (ref["window"], s["window"])
    return ref


def transient(quick: bool) -> tuple[list, str]:
    """G08 (and G05): the growing transient at the coarsest allowed steps."""
    c = TRANSIENT
    t0, t1 = c["window"]
    resp = {"t_end": t1, "record_from": t0, "perturb_tip": [0.0, c["perturb"]]}
    rows, lines = [], []
    names = ("tip-X range", "tip min X", "tip min Y", "tip max X", "tip max Y")
    for spp in ((8, 40) if quick else (8, 16, 40)):
        label = f"HHT a=-0.05, {spp} steps per period"
        log(f"transient window: {label}")
        data = l_pipe(2, c["u"], {"integrator": "hht", "steps_per_period": spp}, resp)
        s, wall = response(data)
        ref = _same_samples_reference(data, s)
        e = s["error"]
        rng, rref = (x["tip_max"][0] - x["tip_min"][0] for x in (s, ref))
        true = [abs(rng - rref) / rref, abs(s["tip_min"][0] - ref["tip_min"][0]),
                abs(s["tip_min"][1] - ref["tip_min"][1]),
                abs(s["tip_max"][0] - ref["tip_max"][0]),
                abs(s["tip_max"][1] - ref["tip_max"][1])]
        est = [e["tip_x_range"], e["tip_min"][0], e["tip_min"][1], e["tip_max"][0],
               e["tip_max"][1]]
        how = "step halving" if "step halving" in e["how"] else "runs at 2 dt and 4 dt"
        for name, x, y in zip(names, est, true):
            unit = " (rel)" if name == "tip-X range" else ""
            rows.append((f"transient window {t0:g}..{t1:g}: {name}{unit}",
                         f"{label}, dt = {s['dt']:.3g}", float(x), float(y), wall, how))
            lines.append([label, how, name + unit, _fmt(x), _fmt(y), _fmt(x / y),
                          _verdict(x / y)])
    log("transient window: genalpha, tolerance 1e-3")
    data = l_pipe(2, c["u"], {"integrator": "genalpha", "tolerance": 1e-3}, resp)
    s, wall = response(data)
    fine = {**resp, "t_end": s["window"][1] + 1e-4, "record_from": s["window"][0], "dt": 1e-4}
    ref, _ = response({**data, "numerics": {}, "analysis": {"response": fine}})
    rng, rref = (x["tip_max"][0] - x["tip_min"][0] for x in (s, ref))
    true_range = abs(rng - rref) / rref
    e = s["error"]
    rows.append((f"transient window {t0:g}..{t1:g}: tip-X range (rel)",
                 "genalpha, tolerance 1e-3", float(e["tip_x_range"]), true_range, wall,
                 "tolerance met" if e.get("tolerance_met") else "tolerance NOT met"))
    lines.append(["genalpha, tolerance 1e-3",
                  "its own two runs (" + ("met" if e.get("tolerance_met") else "NOT met") + ")",
                  "tip-X range (rel)", _fmt(e["tip_x_range"]), _fmt(true_range),
                  _fmt(e["tip_x_range"] / true_range), _verdict(e["tip_x_range"] / true_range)])
    head = ["integrator", "estimate by", "quantity", "estimated error", "true error", "ratio",
            "within 3x"]
    text = f"""
**Transient window at the coarsest allowed steps** (issue 16, G08, and G05's tolerance): the
6-element L-pipe's growing flutter at u = {c['u']:g} from perturb_tip (0, {c['perturb']:g}),
recorded {t0:g}..{t1:g} (classified unresolved: no recurrence yet). HHT against RK4 at half
its stability limit on the same sample times; genalpha against RK4 at dt = 1e-4 over the
same window (its samples are interpolated). At the coarsest steps the always-on estimate
halves the step (the runs at 2 dt and 4 dt drift more than {0.25:g} rad in phase by the end:
accuracy.PHASE_LIMIT); at the default step it doubles it.

{_table(head, lines)}
"""
    return rows, text


def study(quick: bool = False) -> Study:
    """Both parts: the rows for the honesty table and the section's text."""
    rows_c, text_c = chaotic(quick)
    rows_t, text_t = transient(quick)
    head = """
### Windows: chaotic, transient, and the coarsest allowed steps

The rows above marked "window" come from these runs (bench/window_report.py), each the
response analysis as `ancfpipe run` makes it, its `error` entry scored.
"""
    return Study(rows_c + rows_t, head + text_c + text_t)


if __name__ == "__main__":
    out = study("--quick" in sys.argv)
    for r in out.rows:
        print(r)
    print(out.text)
