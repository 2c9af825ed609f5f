# SPDX-License-Identifier: MIT
"""The C contract: generated/ compiles cleanly, the build reaches all of it, and the compiled
module is the one generated/ describes.

The contract itself (header, Cython declarations, kernel tables) is generated from one table
in derive/emit_contract.py, and runtime/_core.pyx cimports it, so nothing here compares hand
copies; ``make check-generated`` (tests/derive/test_determinism.py) keeps it current.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import tomllib
from ancfpipe import _core

REPO = Path(__file__).resolve().parents[2]
GENERATED = REPO / "generated"
UNITY = "ancfpipe_kernels.c"


def manifest() -> dict:
    return json.loads((GENERATED / "MANIFEST.json").read_text(encoding="utf-8"))


def test_built_module_matches_the_committed_c():
    """The compiled core carries the hash of the generated C it was built from."""
    assert _core.derive_hash() == manifest()["inputs_sha256"][:16], (
        "ancfpipe._core was built from other generated C: rebuild (make build)")


def test_compiled_kernel_tables_are_the_manifest_tables():
    """Per variant, the compiled kernels (names) are those MANIFEST.json lists, each with a
    role, derivative and size of the contract; each (role, derivative) but a time load's names
    one kernel in the whole registry (what ``_core.kernel_name`` looks up)."""
    table = manifest()["variants"]
    wrt = set(_core.WRT) - {"param"} | {name for name, _, _ in _core.parameters()}
    assert sorted(_core.variant_names()) == sorted(table)
    for v in _core.variant_names():
        kernels = _core.kernel_table(v)
        assert sorted(k["name"] for k in kernels) == sorted(table[v]), v
        for k in kernels:
            assert k["role"] in _core.ROLES and k["size"] in (8, 64)
            assert (k["role"] == "time_load") == k["law"], (v, k["name"])
            assert k["wrt"] in wrt, (v, k["name"])
            if k["role"] != "time_load":
                assert _core.kernel_name(k["role"], k["wrt"]) == k["name"], (v, k["name"])
            assert "alias" not in k  # one name per kernel: the generated one


def test_the_build_compiles_every_generated_source_through_one_file():
    """pyproject.toml names the unity file and _core.pyx only; it includes every generated C
    file, so no list of generated sources is kept by hand."""
    ext = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    (module,) = ext["ext-modules"]
    assert module["sources"] == ["runtime/_core.pyx", f"generated/{UNITY}"]
    included = re.findall(r'#include "(\w+\.c)"', (GENERATED / UNITY).read_text())
    assert sorted(included) == sorted(p.name for p in GENERATED.glob("*.c") if p.name != UNITY)
    pyx = (REPO / "runtime" / "_core.pyx").read_text()
    assert "from ancfpipe_kernels cimport *" in pyx
    # the kernels' declarations are generated, never restated (the one extern block is the
    # loops' own row band helpers, runtime/_rows.h)
    assert re.findall(r'cdef extern from "([^"]+)"', pyx) == ["_rows.h"]


C_FILES = sorted(p.name for p in GENERATED.glob("*.c"))


@pytest.fixture(scope="module")
def compiled(tmp_path_factory) -> dict[str, tuple[int, str]]:
    """{file: (gcc return code, diagnostics)}, compiled two at a time."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not found")
    out = tmp_path_factory.mktemp("abi")
    result, running = {}, []
    for name in C_FILES:
        cmd = [gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", f"-I{GENERATED}", "-c",
               "-o", str(out / (name + ".o")), str(GENERATED / name)]
        running.append((name, subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                               stderr=subprocess.STDOUT, text=True)))
        if len(running) == 2:
            _finish(*running.pop(0), result)
    for name0, proc in running:
        _finish(name0, proc, result)
    return result


def _finish(name: str, proc: subprocess.Popen, result: dict) -> None:
    diagnostics, _ = proc.communicate(timeout=120)
    result[name] = (proc.returncode, diagnostics)


@pytest.mark.parametrize("name", C_FILES)
def test_generated_c_compiles_without_warnings(name, compiled):
    rc, diagnostics = compiled[name]
    warnings = sorted(set(re.findall(r"\[-W[^\]]+\]", diagnostics)))
    assert rc == 0 and not diagnostics.strip(), (
        f"gcc -std=c99 -Wall -Wextra -Werror -O1 {name}: {diagnostics.count('error:')} "
        f"diagnostic(s) {warnings}\n" + "\n".join(diagnostics.splitlines()[:6]))


@pytest.mark.derive
def test_parameter_table_is_the_derivation_table():
    pytest.importorskip("sympy")
    from ancfpipe.derive.params import PARAMS

    assert [(n, d) for n, d, _ in _core.parameters()] == [(p.name, p.default) for p in PARAMS]
    assert _core.NPARAM == len(PARAMS)
