# SPDX-License-Identifier: MIT
"""Tests of ancfpipe.plots: every picture is a real, non-blank PNG, written atomically."""

import inspect
import re
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
from ancfpipe import plots, spectra

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _l_shape(n: int = 41, bend: float = 0.0) -> np.ndarray:
    """L-shaped axis: horizontal arm then vertical arm, tip bent sideways by ``bend``."""
    s = np.linspace(0.0, 1.0, n)
    x = np.where(s < 0.5, s, 0.5 + bend * (s - 0.5) ** 2)
    y = np.where(s < 0.5, 0.0, -(s - 0.5))
    return np.column_stack([x, y])


def _assert_png(path: Path) -> None:
    assert path.exists() and path.stat().st_size > 0
    assert path.read_bytes()[:8] == PNG_MAGIC
    image = mpimg.imread(path)
    assert image.ndim == 3 and float(np.std(image)) > 0.0


def _assert_no_tmp(folder: Path) -> None:
    leftovers = [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]
    assert leftovers == []


def _frequencies(n_u: int = 60) -> tuple[np.ndarray, np.ndarray]:
    u = np.linspace(0.0, 12.0, n_u)
    base = np.array([1.9, 6.0, 12.0, 20.0])
    w = base[None, :] + 0.1 * u[:, None] + 1j * (0.2 - 0.03 * u[:, None] * np.arange(1, 5))
    return u, w


def test_configurations(tmp_path):
    shapes = [_l_shape(bend=b) for b in (0.1, 0.3, 0.6)]
    out = plots.configurations(tmp_path / "c.png", shapes, ["u=1", "u=2", "u=3"], _l_shape())
    assert out == tmp_path / "c.png"
    _assert_png(out)
    out2 = plots.configurations(
        tmp_path / "c2.png", shapes, None, None, title="t", values=[1.0, 2.0, 3.0]
    )
    _assert_png(out2)
    _assert_no_tmp(tmp_path)


def test_argand_and_frequencies(tmp_path):
    u, w = _frequencies()
    _assert_png(plots.argand(tmp_path / "a.png", u, w, n_modes=4, u_marks=[0.0, 6.0, 12.0]))
    _assert_png(plots.frequencies_vs_u(tmp_path / "f.png", u, w, n_modes=3))
    _assert_no_tmp(tmp_path)


def test_argand_handles_nan_gaps(tmp_path):
    u, w = _frequencies()
    w[10:20, 1] = np.nan
    w[:, 3] = np.nan + 1j * np.nan
    out = plots.argand(tmp_path / "gap.png", u, w, u_marks=[2.0, 3.0, 5.0])
    _assert_png(out)
    _assert_png(plots.frequencies_vs_u(tmp_path / "gapf.png", u, w))


def test_mode_shapes(tmp_path):
    ref = _l_shape()
    s = np.linspace(0.0, 1.0, ref.shape[0])
    modes = [np.column_stack([np.sin(k * np.pi * s), np.cos(k * np.pi * s)]) for k in (1, 2, 3)]
    modes.append(modes[0] * np.exp(0.7j))
    out = plots.mode_shapes(tmp_path / "m.png", ref, modes, ["a", "b", "c", "d"], scale=0.1)
    _assert_png(out)
    _assert_png(plots.mode_shapes(tmp_path / "m5.png", ref, modes + modes[:1]))


def test_normalised_mode_max_one():
    mode = np.array([[0.0, 3.0], [4.0, 0.0], [0.0, 0.0]]) * (1 + 1j)
    shaped = plots._normalised_mode(mode)
    assert np.isrealobj(shaped)
    assert np.max(np.hypot(shaped[:, 0], shaped[:, 1])) == pytest.approx(1.0)


def test_bifurcation(tmp_path):
    values = np.linspace(0.0, 10.0, 50)
    rng = np.random.default_rng(0)
    samples = [rng.normal(v, 0.1 * v + 0.01, size=int(v) + 1) for v in values]
    samples[3] = np.empty(0)
    samples[4] = np.array([np.nan, 1.0])
    out = plots.bifurcation(tmp_path / "b.png", values, samples, title="Poincaré")
    _assert_png(out)


def test_oscillating_shapes(tmp_path):
    static = _l_shape(bend=0.2)
    snaps = [_l_shape(bend=0.2 + 0.02 * np.sin(p)) for p in np.linspace(0, 2 * np.pi, 12)]
    out = plots.oscillating_shapes(tmp_path / "o.png", _l_shape(), static, snaps, magnify=5.0)
    _assert_png(out)


def test_response_autonomous_and_forced(tmp_path):
    t = np.arange(0.0, 100.0, 0.01)
    x = 0.1 * np.sin(3.0 * t) + 0.02 * np.sin(7.0 * t)
    _assert_png(plots.response(tmp_path / "r1.png", t, x, y=0.5 * x, title="autonomous"))
    k = np.arange(0, t.size, 209)
    poincare = np.column_stack([x[k], np.gradient(x, t)[k]])
    out = plots.response(tmp_path / "r2.png", t, x, xdot=np.gradient(x, t), poincare=poincare)
    _assert_png(out)
    _assert_no_tmp(tmp_path)


def test_response_constant_signal(tmp_path):
    t = np.linspace(0.0, 10.0, 200)
    _assert_png(plots.response(tmp_path / "flat.png", t, np.full(t.size, 0.3)))


def test_dominant_frequency_accuracy():
    t = np.arange(0.0, 200.0 + 1e-9, 0.01)
    omega = 7.3
    x = 0.4 + np.sin(omega * t + 0.3)
    assert spectra.dominant_frequency(t, x) == pytest.approx(omega, rel=5e-3)
    y = np.sin(2.1 * t) + 0.3 * np.sin(9.0 * t)
    assert spectra.dominant_frequency(t, y) == pytest.approx(2.1, rel=5e-3)


def test_dominant_frequency_rejects_nonuniform_time():
    t = np.sort(np.random.default_rng(1).uniform(0.0, 10.0, 500))
    with pytest.raises(ValueError):
        spectra.dominant_frequency(t, np.sin(t))
    with pytest.raises(ValueError):
        spectra.dominant_frequency(np.linspace(0, 1, 10), np.zeros(9))


def test_dominant_frequency_constant_is_nan():
    t = np.linspace(0.0, 1.0, 64)
    assert np.isnan(spectra.dominant_frequency(t, np.ones(64)))


def test_gallery_index(tmp_path):
    entries = [("Argand", "a.png", "Fig. 5b analogue"), ("Mode shapes", "my figs/m.png", "")]
    out = plots.gallery_index(tmp_path / "gallery" / "index.md", entries)
    text = out.read_text(encoding="utf-8")
    assert "## Argand" in text and "![Argand](a.png)" in text and "Fig. 5b analogue" in text
    assert "(<my figs/m.png>)" in text
    _assert_no_tmp(out.parent)


def test_atomic_write_overwrites_and_cleans_up(tmp_path):
    target = tmp_path / "x.png"
    target.write_bytes(b"old")
    plots.bifurcation(target, np.array([1.0]), [np.array([2.0])])
    assert target.read_bytes()[:8] == PNG_MAGIC
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


def test_failed_write_leaves_no_file(tmp_path, monkeypatch):
    def broken_replace(_src, _dst):
        raise OSError("disk full")

    monkeypatch.setattr(plots.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        plots.bifurcation(tmp_path / "y.png", np.array([1.0]), [np.array([2.0])])
    assert list(tmp_path.iterdir()) == []


def test_picture_functions_describe_every_argument_but_path_and_dpi():
    """The module docstring of plots describes path and dpi once; each picture function's
    docstring describes each of its other arguments (an Args entry or a ``name``): ruff's D417
    for the two modules whose Args leave path and dpi out."""
    pictures = [getattr(plots, name) for name in plots.__all__]
    pictures = [f for f in pictures if {"path", "dpi"} <= set(inspect.signature(f).parameters)]
    assert {f.__name__ for f in pictures} == {"configurations", "mode_shapes", "argand",
                                              "oscillating_shapes", "frequencies_vs_u",
                                              "bifurcation", "response"}
    assert "``path``" in plots.__doc__ and "``dpi``" in plots.__doc__
    for f in pictures:
        doc = inspect.getdoc(f)
        missing = [name for name in inspect.signature(f).parameters
                   if name not in ("path", "dpi")
                   and not re.search(rf"^\s*{name}( \(.*\))?:|``{name}``", doc, re.M)]
        assert not missing, f"{f.__name__}'s docstring does not describe {missing}"
