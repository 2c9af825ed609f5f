# SPDX-License-Identifier: MIT
"""The progress bar's counts and ETA (progress.Bar), and the block executor of the sweeps
(pool.using / pool.current, taken by sweeps.run_sweep)."""

from __future__ import annotations

import concurrent.futures as cf
import io

import numpy as np
import pytest
from ancfpipe import pool as pools
from ancfpipe import progress
from ancfpipe.sweeps import run_sweep


class Clock:
    """A fake time.monotonic for the progress module."""

    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        """The current fake time (s)."""
        return self.t


@pytest.fixture
def clock(monkeypatch) -> Clock:
    c = Clock()
    monkeypatch.setattr(progress.time, "monotonic", c)
    return c


def test_weighted_eta_is_exact_when_time_follows_the_weights(clock):
    # 10 points whose cost falls as 1 / omega (a stroboscopic sweep's simulated time), run
    # one after another at 0.5 s per unit of cost: after k points the true remaining time is
    # 0.5 * (sum of the remaining costs), which the weighted ETA must give exactly
    omega = np.linspace(10.0, 80.0, 10)
    cost = 40.0 + 200.0 / omega
    bar = progress.bar("sweep", 10, cost)
    bar.start()
    assert bar.eta() is None  # nothing done in this run yet
    plain = []
    for k in range(10):
        clock.t += 0.5 * cost[k]
        bar.update(range(k + 1))
        truth = 0.5 * cost[k + 1:].sum()
        assert bar.eta() == pytest.approx(truth, rel=1e-12, abs=1e-12)
        plain.append(bar.elapsed() / (k + 1) * (9 - k))  # the unweighted rate's estimate
    # the plain rate misleads here: after 2 points it overestimates what is left
    assert plain[1] / (0.5 * cost[2:].sum()) > 1.1
    assert len(bar.done) == 10 and bar.rate() == pytest.approx(10 / (0.5 * cost.sum()))


def test_chunk_eta_is_exact_for_two_chunks_at_their_own_rates(clock):
    # two chunks on two workers, the second three times dearer per unit of weight (a
    # forced sweep's high omega: more Newton iterations per step); its points' weights grow.
    # Every point's finish time is known, so is the real remaining time at each of them
    w = np.array([1.0, 1.0, 2.0, 2.0, 3.0, 1.0, 1.5, 2.0, 2.5, 3.0])
    rate = {0: 0.2, 1: 0.6}
    chunks = [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]
    finish = {}
    for c, chunk in enumerate(chunks):
        t = 0.0
        for i in chunk:
            t += rate[c] * w[i]
            finish[i] = t
    end = max(finish.values())
    bar = progress.bar("sweep", 10, w)
    bar.start(chunks=chunks, workers=2)
    t0, pool_errors = clock.t, []
    for i in sorted(finish, key=finish.get):
        clock.t = t0 + finish[i]
        done = [j for j in finish if finish[j] <= finish[i]]
        bar.update(done)
        if all(set(c) & set(done) for c in chunks):  # (before: the other chunk's rate)
            assert bar.eta() == pytest.approx(end - finish[i], abs=1e-9)
        share = w[done].sum() / w.sum()
        if end > finish[i]:  # the one-pool estimate, for comparison
            pool_errors.append(finish[i] * (1 - share) / share / (end - finish[i]) - 1)
    assert max(abs(e) for e in pool_errors) > 0.3  # which the chunks avoid


def test_points_found_on_disk_are_done_but_not_in_the_rate(clock):
    bar = progress.bar("sweep", 8)
    bar.start(known=[0, 1, 2, 3])  # an earlier run's checkpoints
    clock.t += 3.0
    bar.update([0, 1, 2, 3, 4])  # one fresh point in 3 s
    assert bar.rate() == pytest.approx(1 / 3.0)
    assert bar.eta() == pytest.approx(3 * 3.0)  # three points left at 3 s each


def test_plain_lines_off_a_terminal_every_interval_and_one_at_the_end(clock):
    stream = io.StringIO()  # no terminal: plain lines
    with progress.showing(stream, interval=5.0):
        bar = progress.bar("bifurcation", 4)
        bar.start()
        for k in range(4):
            clock.t += 2.0
            bar.update(range(k + 1))
        bar.close()
    lines = stream.getvalue().splitlines()
    # the start (t = 0), the first update past 5 s (t = 6), the close (t = 8)
    assert [line.split(",")[0] for line in lines] == [
        "bifurcation: 0/4 points (0 %)", "bifurcation: 3/4 points (75 %)",
        "bifurcation: 4/4 points (100 %)"]
    assert lines[1].endswith("0:06 elapsed, ETA 0:02")


def test_nothing_drawn_outside_a_showing_block(clock, capsys):
    bar = progress.bar("sweep", 3)
    bar.start()
    clock.t += 1.0
    bar.update([0])
    bar.close()
    assert capsys.readouterr().err == "" and bar.eta() == pytest.approx(2.0)


def test_continuation_advances_by_its_parameter(clock):
    bar = progress.bar("limit cycle", 50)
    bar.start()
    clock.t += 10.0
    bar.advance(0.25, points=6)  # a quarter of the way in u after 10 s
    assert bar.eta() == pytest.approx(30.0) and len(bar.done) == 6
    assert bar.text().startswith("limit cycle: 6 points (25 % of the way), ")


def _square(value, warm):
    return np.array([value * value]), None


class Counting(cf.ThreadPoolExecutor):
    """A thread pool that counts the chunks submitted to it."""

    def __init__(self) -> None:
        super().__init__(max_workers=3)
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs):
        """Count, then submit as the thread pool does."""
        self.submitted += 1
        return super().submit(fn, *args, **kwargs)


def test_run_sweep_uses_the_block_executor(tmp_path):
    values = np.arange(9.0)
    with Counting() as ex:
        assert pools.current() is None
        with pools.using(ex):
            assert pools.current() is ex and pools.available() == 3
            result = run_sweep(values, _square, checkpoint_dir=tmp_path / "a")
        assert pools.current() is None  # restored on leaving
        assert ex.submitted == 3  # one chunk per slot (_max_workers)
    assert [float(s[0]) for s in result.samples] == [v * v for v in values]


def test_a_failed_chunk_calls_the_executors_end(tmp_path):
    ended = []

    def fail(value, warm):
        raise ArithmeticError("no")

    with Counting() as ex:
        ex.end = lambda: ended.append(True)
        with pools.using(ex), pytest.raises(ArithmeticError):
            run_sweep(np.arange(6.0), fail, checkpoint_dir=tmp_path / "b")
    assert ended == [True]


def test_step_cost_counts_the_time_steps_of_each_value():
    # the paper's L-pipe (one element per segment), forced; HHT at 40 steps per period of
    # max(|w_4|, 2 omega): above omega = |w_4| / 2 exactly 80 steps per forcing period, so
    # a value costs (whole periods covering the transient + samples + the 2-period tail) x 80
    from ancfpipe import statics
    from ancfpipe.analyses.sweep_point import step_cost
    from ancfpipe.defaults import Numerics
    from ancfpipe.geometry import paper_l_pipe
    from ancfpipe.model import Model, Parameters
    from ancfpipe.scene_types import BifurcationAnalysis
    from ancfpipe.supports import Support

    model = Model(paper_l_pipe(1), (Support(0, "clamped"),),
                  Parameters(beta=0.5, Pi0=1e4, u=5.0, d0=0.05, omega=10.0), flow=True,
                  base=True)
    q_eq = statics.equilibrium(model, u=5.0)[model.free]
    a = BifurcationAnalysis("omega", 400.0, 800.0, 400.0, samples=5, t_transient=1.0,
                            sampling="stroboscopic")
    values = a.values()
    steps = step_cost(model, a, Numerics(integrator="hht"), q_eq, values)
    periods = np.ceil(1.0 * values / (2 * np.pi) - 1e-9)
    assert np.array_equal(steps, (periods + 5 + 2) * 80)
    assert step_cost(model, BifurcationAnalysis("u", 1.0, 2.0, 1.0, sampling="peaks"),
                     Numerics(), q_eq, np.array([1.0, 2.0])) is None
