# SPDX-License-Identifier: MIT
"""``ancfpipe run --no-plots`` and lazy imports: the same results without PNGs or matplotlib."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from test_cli import BIFURCATION, SCENE, run, write_scene

#: Runs ancfpipe's main in a fresh interpreter, then prints the heavy modules it imported.
PROBE = """
import sys
from ancfpipe.cli import main
rc = main(sys.argv[1:])
heavy = sorted(m for m in sys.modules if m.split(".")[0] == "matplotlib")
print(rc, len(heavy), file=sys.stderr)
"""


def test_no_plots_writes_the_same_results_without_pngs_or_matplotlib(tmp_path):
    scene = write_scene(tmp_path, SCENE + BIFURCATION)
    with_plots, without = tmp_path / "plots", tmp_path / "no_plots"
    proc = run("run", os.fspath(scene), "-o", os.fspath(with_plots), "--json", "-q")
    assert proc.returncode == 0, proc.stderr
    reference = json.loads(proc.stdout)
    probe = subprocess.run([sys.executable, "-c", PROBE, "run", os.fspath(scene), "-o",
                            os.fspath(without), "--json", "--no-plots", "-q"],
                           capture_output=True, text=True, timeout=300)
    assert probe.stderr.split() == ["0", "0"], probe.stderr  # exit 0, no matplotlib module
    summary = json.loads(probe.stdout)
    assert summary["plots"] is False and reference["plots"] is True
    assert not [f for f in summary["files"] if f.endswith(".png")]
    assert not list(without.glob("*.png"))
    assert [f for f in reference["files"] if f.endswith(".png")]  # the default still plots
    # every number of every analysis is the same as with plots (deterministic, same process
    # layout); only the folder named by the bifurcation's checkpoints and the wall times of
    # the error estimates differ
    for name, result in reference["analyses"].items():
        other = _untimed(summary["analyses"][name])
        if "checkpoints" in result:
            other["checkpoints"] = result["checkpoints"]
        assert other == _untimed(result), name


def _untimed(value):
    """``value`` without the ``wall_time`` entries of nested dicts (error estimates)."""
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items() if not k.endswith("wall_time")}
    return value


def test_import_of_the_command_line_loads_no_matplotlib_nor_scipy():
    code = ("import sys, ancfpipe.cli; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'matplotlib', 'scipy'}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
