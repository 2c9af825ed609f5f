# SPDX-License-Identifier: MIT
"""python -m ancfpipe.derive [-o DIR] [--check]: regenerate (or verify) generated/."""

from __future__ import annotations

import argparse
import difflib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import sympy as sp

from . import emit_c, emit_contract, emit_md, emit_points, lagrange, manifest

REPO = Path(__file__).resolve().parent.parent


def render() -> dict[str, str]:
    """All generated files by name, as text (deterministic)."""
    ban = manifest.banner()
    files: dict[str, str] = {"ancfpipe_kernels.h": emit_contract.header(ban),
                             "ancfpipe_kernels.pxd": emit_contract.pxd(ban),
                             "ap_registry.c": emit_contract.registry(ban)}
    counts: dict[str, dict] = {}
    table: dict[str, dict] = {}
    for curved in (False, True):
        ref = emit_c.reference_name(curved)
        text, lowered = emit_c.shared_file(curved, ban)
        files[f"ap_{ref}_shared.c"] = text
        counts[f"{ref} (shared)"] = {k.name: {"outputs": k.outputs, "ops_before": k.ops_before,
                                              "ops_after": k.ops_after} for k in lowered}
    for v in lagrange.VARIANTS:
        text, lowered, slots = emit_c.variant_file(v, ban, manifest.inputs_hash()[:16])
        table[v.name] = dict(sorted(slots.items()))
        files[f"ap_{v.name}.c"] = text
        counts[v.name] = {k.name: {"outputs": k.outputs, "ops_before": k.ops_before,
                                   "ops_after": k.ops_after} for k in lowered}
    text, lowered, point_table = emit_points.points_file(ban, manifest.inputs_hash()[:16])
    files[emit_points.FILE] = text
    for name, ks in lowered.items():
        counts[name] = {k.name: {"outputs": k.outputs, "ops_before": k.ops_before,
                                 "ops_after": k.ops_after} for k in ks}
    files["ancfpipe_kernels.c"] = emit_contract.unity(ban, [n for n in files if n.endswith(".c")])
    files["DERIVATION.md"] = emit_md.derivation_md(ban, counts, table)
    files["MANIFEST.json"] = manifest.manifest(files, counts, table, point_table)
    return {name: _normalise(text) for name, text in files.items()}


def _normalise(text: str) -> str:
    lines = [line.rstrip() for line in text.replace("\r\n", "\n").split("\n")]
    return "\n".join(lines).rstrip("\n") + "\n"


def write(outdir: Path, files: dict[str, str]) -> list[str]:
    """Write only the files whose content differs (atomic rename). Returns the names written."""
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in files.items():
        path = outdir / name
        if path.exists() and path.read_text(encoding="utf-8") == text:
            continue
        fd, tmp = tempfile.mkstemp(dir=outdir, prefix=f".{name}.")
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
        written.append(name)
    for stale in outdir.glob("ap_*.c"):
        if stale.name not in files:
            stale.unlink()
            written.append(stale.name)
    return written


def version_mismatch(outdir: Path) -> str | None:
    """Why ``outdir`` cannot be compared here: its MANIFEST.json names another SymPy or Python
    than this one (both enter the output, so a comparison would show a false difference)."""
    man_path = outdir / "MANIFEST.json"
    if not man_path.exists():
        return None
    man = json.loads(man_path.read_text(encoding="utf-8"))
    made = (man.get("sympy"), man.get("python"))
    here = (sp.__version__, manifest.python_version())
    if made == here:
        return None
    return (f"check-generated: {outdir} was made with sympy {made[0]} on Python {made[1]}, this "
            f"is sympy {here[0]} on Python {here[1]}; use the pinned sympy (pip install -e "
            f".[derive]) and Python {made[1]}, or regenerate with `make generate` and commit it")


def check(outdir: Path) -> int:
    """Derive and compare with the files in ``outdir`` (``make check-generated``): 0 if they
    are equal, 1 (with a diff) if not, 2 without deriving on a SymPy or Python version
    mismatch (version_mismatch)."""
    why = version_mismatch(outdir)
    if why:
        print(why, file=sys.stderr)
        return 2
    files = render()
    bad = 0
    for name, text in files.items():
        path = outdir / name
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        if old != text:
            bad += 1
            diff = difflib.unified_diff(old.splitlines(), text.splitlines(), f"{outdir}/{name}",
                                        f"regenerated/{name}", lineterm="", n=1)
            print("\n".join(list(diff)[:40]), file=sys.stderr)
    extra = sorted(p.name for p in outdir.glob("*") if p.is_file() and p.name not in files)
    for name in extra:
        bad += 1
        print(f"check-generated: {outdir}/{name} is not produced by the derivation",
              file=sys.stderr)
    if bad:
        print(f"check-generated: {bad} file(s) differ; run `make generate` and commit generated/",
              file=sys.stderr)
        return 1
    print(f"check-generated: {len(files)} files in {outdir} match the derivation")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Command-line entry."""
    ap = argparse.ArgumentParser(prog="python -m ancfpipe.derive", description=__doc__)
    ap.add_argument("-o", "--outdir", type=Path, default=REPO / "generated")
    ap.add_argument("--check", action="store_true", help="verify instead of writing")
    args = ap.parse_args(argv)
    if args.check:
        return check(args.outdir)
    t0 = time.perf_counter()
    files = render()
    dt = time.perf_counter() - t0
    written = write(args.outdir, files)
    print(f"derive: {len(files)} files in {dt:.1f} s; rewrote {len(written)}: "
          f"{', '.join(written) or 'none'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
