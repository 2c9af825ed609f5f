# SPDX-License-Identifier: MIT
"""The dynamics pictures: a classified bifurcation diagram, Poincare maps, exponent
convergence and a folding branch, each a real PNG with the legend entries it promises."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from ancfpipe import plot_common, plots, plots_dynamics

matplotlib.use("Agg")


@pytest.fixture
def captured(monkeypatch):
    """The figure of each plot before it is saved (legend texts, line styles)."""
    figures = []
    save = plot_common._save

    def keep(fig, path, dpi):
        figures.append(fig)
        return save(fig, path, dpi)

    monkeypatch.setattr(plots, "_save", keep)
    monkeypatch.setattr(plots_dynamics, "_save", keep)
    return figures


def _legend(fig) -> list[str]:
    return [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_classified_bifurcation_has_one_colour_per_class(tmp_path, captured):
    values = np.array([1.0, 2.0, 3.0, 4.0])
    samples = [np.array([0.1]), np.array([0.2, 0.3]), np.array([0.1]),
               np.random.default_rng(0).normal(size=20)]
    classes = ["period-1", "period-2", "period-1", "chaotic"]
    plots.bifurcation(tmp_path / "b.png", values, samples, classes=classes)
    assert (tmp_path / "b.png").stat().st_size > 0
    assert _legend(captured[-1]) == ["period-1 (2)", "period-2 (1)", "chaotic (1)"]
    colours = {line.get_label(): line.get_color() for line in captured[-1].axes[0].lines}
    assert colours["chaotic (1)"] == plots.class_colour("chaotic") == "tab:red"
    assert len(set(colours.values())) == 3
    with pytest.raises(ValueError, match="one entry per value"):
        plots.bifurcation(tmp_path / "c.png", values, samples, classes=classes[:2])


def test_branch_folds_and_marks_each_kind_once(tmp_path, captured):
    """A branch that turns back in the parameter: drawn in arclength order (the x data
    goes back), dashed between the folds, one legend entry per bifurcation kind."""
    s = np.linspace(0.0, 1.0, 21)
    p = 1.0 + 0.3 * np.sin(3 * s)  # up, then back
    amp = s
    stable = (s < 0.4) | (s > 0.8)
    bifs = [{"kind": "fold", "value": 1.3, "amplitude": 0.52},
            {"kind": "fold", "value": 1.2, "amplitude": 0.8},
            {"kind": "period-doubling", "value": 1.1, "amplitude": 0.95}]
    plots_dynamics.branch(tmp_path / "br.png", p, amp, stable, bifs, xlabel="omega")
    fig = captured[-1]
    assert _legend(fig) == ["stable", "unstable", "fold", "period-doubling"]
    styles = [line.get_linestyle() for line in fig.axes[0].lines[:20]]
    assert styles.count("--") == int(np.count_nonzero(~stable[:-1] | ~stable[1:]))


def test_poincare_and_exponent_convergence(tmp_path, captured):
    plots_dynamics.poincare(tmp_path / "p.png", [np.array([1.0, 2.0]), np.array([0.5])],
                            [np.array([0.0, 1.0]), np.array([2.0])], ["a", "b"])
    assert _legend(captured[-1]) == ["a", "b"]
    t = np.linspace(1.0, 10.0, 50)
    plots_dynamics.exponent_convergence(tmp_path / "e.png", [(t, 1.0 / t, 0.1, 0.05)],
                                        ["periodic"])
    assert _legend(captured[-1]) == ["periodic: 0.1 +- 0.05"]
    for name in ("p.png", "e.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
