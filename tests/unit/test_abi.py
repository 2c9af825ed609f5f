# SPDX-License-Identifier: MIT
"""The C contract (FFCx style): runtime/_core.pyx declares generated/ancfpipe_kernels.h exactly.

Cython does not check a ``cdef extern`` block against the header: a slot declared in another
order would call the wrong kernel silently. These tests parse both sides, compile every
generated file with warnings as errors, and check the registry.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from ancfpipe import _core

REPO = Path(__file__).resolve().parents[2]
GENERATED = REPO / "generated"
HEADER = GENERATED / "ancfpipe_kernels.h"
PYX = REPO / "runtime" / "_core.pyx"
IDENT = r"[A-Za-z_]\w*"


def extern_block() -> list[str]:
    """Lines of the ``cdef extern from "ancfpipe_kernels.h"`` block of _core.pyx (indented)."""
    lines = PYX.read_text(encoding="utf-8").splitlines()
    start = next(i for i, s in enumerate(lines)
                 if s.startswith('cdef extern from "ancfpipe_kernels.h"'))
    block = []
    for s in lines[start + 1:]:
        if s.strip() and not s.startswith((" ", "\t")):
            break
        block.append(s)
    return block


def pyx_sub_block(head: str) -> list[str]:
    """The lines under one declaration of the extern block (deeper indentation than head)."""
    block = extern_block()
    i = next(k for k, s in enumerate(block) if s.strip().startswith(head))
    indent = len(block[i]) - len(block[i].lstrip())
    out = []
    for s in block[i + 1:]:
        if s.strip() and len(s) - len(s.lstrip()) <= indent:
            break
        if s.strip():
            out.append(s.strip())
    return out


def pyx_struct_fields(name: str) -> list[str]:
    fields = []
    for decl in pyx_sub_block(f"ctypedef struct {name}"):
        fields += _declarator_names(decl)
    return fields


def _declarator_names(decl: str) -> list[str]:
    """'const double *x' -> ['x']; 'int curved, flow, base' -> ['curved', 'flow', 'base']."""
    decl = decl.rstrip(";").strip()
    first, *rest = [part.strip() for part in decl.split(",")]
    return [re.findall(IDENT, first)[-1]] + [re.findall(IDENT, r)[-1] for r in rest]


def header_text() -> str:
    text = HEADER.read_text(encoding="utf-8")
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)  # drop comments


def header_struct_fields(name: str) -> list[str]:
    m = re.search(rf"typedef struct {name}\s*\{{(.*?)\}}\s*{name}\s*;", header_text(), re.S)
    assert m, f"no typedef struct {name} in the header"
    fields = []
    for decl in m.group(1).split(";"):
        if decl.strip():
            fields += _declarator_names(decl)
    return fields


def header_constants() -> list[str]:
    """Enum constants and #define'd integer constants of the header, in order."""
    text = header_text()
    out = []
    pattern = r"enum\s*\{(.*?)\}\s*;|#define[ \t]+(" + IDENT + r")[ \t]+\S+"
    for m in re.finditer(pattern, text, re.S):
        if m.group(1) is not None:
            out += [re.match(r"\s*(" + IDENT + ")", item).group(1)
                    for item in m.group(1).split(",") if item.strip()]
        else:
            out.append(m.group(2))
    return out


def test_variant_struct_slots_in_the_same_order():
    pyx, hdr = pyx_struct_fields("ap_variant"), header_struct_fields("ap_variant")
    assert pyx == hdr
    assert hdr[:4] == ["name", "curved", "flow", "base"] and hdr[-1] == "derive_hash"


def test_kernel_slots_are_the_runtime_kernel_list():
    """The function-pointer slots, _core.KERNELS and the pyx _slot() switch agree in order."""
    slots = header_struct_fields("ap_variant")[4:-1]
    assert tuple(slots) == tuple(_core.KERNELS)
    src = PYX.read_text(encoding="utf-8")
    switch = re.findall(r"if k == (\d+): return v\.(" + IDENT + ")", src)
    assert [int(i) for i, _ in switch] == list(range(len(slots)))
    assert [name for _, name in switch] == slots
    kern = re.search(r"^\s*ap_kernel \*(" + IDENT + r");", header_text(), re.M)
    assert kern is not None and kern.group(1) == slots[0]


def test_rule_struct_and_kernel_signature():
    assert pyx_struct_fields("ap_rule") == header_struct_fields("ap_rule") == ["n", "x", "w"]
    pyx = " ".join(s for s in extern_block() if s.strip())
    pyx_sig = re.search(r"ctypedef void ap_kernel\((.*?)\)", pyx, re.S).group(1)
    hdr_sig = re.search(r"typedef void ap_kernel\((.*?)\)", header_text(), re.S).group(1)

    def args(sig):  # (type words without restrict, name) per argument
        out = []
        for a in sig.split(","):
            words = [w for w in re.findall(IDENT + r"|\*", a) if w != "restrict"]
            out.append((" ".join(words[:-1]), words[-1]))
        return out

    assert args(pyx_sig) == args(hdr_sig)
    assert [name for _, name in args(hdr_sig)] == ["out", "q", "qd", "qdd", "ref", "p", "t", "rule"]


def test_enum_constants_agree():
    pyx = pyx_sub_block("enum:")
    hdr = header_constants()  # (the include guard has no value, so it is not listed)
    assert pyx == hdr
    assert _core.NPARAM == 7


@pytest.mark.derive
def test_parameter_slots_follow_the_parameter_table():
    pytest.importorskip("sympy")
    from ancfpipe.derive.params import PARAMS

    values = dict(re.findall(r"(AP_P_\w+)\s*=\s*(\d+)", header_text()))
    assert values == {prm.c_enum: str(i) for i, prm in enumerate(PARAMS)}
    assert _core.NPARAM == len(PARAMS)


def test_registry_lists_all_variants():
    names = _core.variant_names()
    assert len(names) == 8 == len(set(names))
    expected = {f"{c}_{f}_{b}" for c in ("straight", "curved") for f in ("noflow", "flow")
                for b in ("none", "base")}
    assert set(names) == expected
    reg = (GENERATED / "ap_registry.c").read_text(encoding="utf-8")
    assert re.findall(r"&ap_(\w+),", reg) == names
    assert re.findall(r"extern const ap_variant ap_(\w+);", header_text()) == names
    assert re.search(r"#define AP_NVARIANTS (\d+)", header_text()).group(1) == "8"


def test_available_kernels_are_the_manifest_kernels():
    """Non-NULL slots per variant = the kernels MANIFEST.json lists for that variant."""
    table = json.loads((GENERATED / "MANIFEST.json").read_text())["variants"]
    for v in _core.variant_names():
        assert {k for k in _core.KERNELS if _core.available(v, k)} == set(table[v]), v


@pytest.mark.derive
def test_variant_names_are_the_derivation_variants():
    pytest.importorskip("sympy")
    from ancfpipe.derive import lagrange

    assert _core.variant_names() == [v.name for v in lagrange.VARIANTS]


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
