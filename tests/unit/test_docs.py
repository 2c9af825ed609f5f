# SPDX-License-Identifier: MIT
"""Citations of docs/model.md name its sections, never its former table rows.

docs/model.md is one section per point, each under a stable heading; code, tests and the other
docs cite a point as ``docs/model.md, "Stiffness and the RK4 step"`` (several as
``docs/model.md, "A" and "B"`` or ``"A", "B"``). These tests hold every such name to a
heading of docs/model.md, and its table of contents to its headings.
"""

from __future__ import annotations

import re
from pathlib import Path

THIS = Path(__file__).resolve()
ROOT = THIS.parents[2]
MODEL = ROOT / "docs" / "model.md"
#: where citations live (this file, which shows the form, aside); generated/ holds none
CITING = ("runtime", "derive", "tests", "bench", "docs", "README.md")
SUFFIXES = {".py", ".pyx", ".pxi", ".pxd", ".h", ".c", ".md", ".toml", ".txt", ".cfg"}

# 'docs/model.md,' then one or more quoted names joined by ',' or 'and'; a Python comment's
# '#' may stand between lines
_SEP = r"\s*(?:#\s*)?"
_NAME = r'"([^"\n]+)"'
CITATION = re.compile(rf"docs/model\.md,{_SEP}({_NAME}(?:{_SEP}(?:,|and){_SEP}{_NAME})*)")
ROW = re.compile(r"model\.md\W{0,3}rows?\b")


def headings() -> list[str]:
    """Every heading of docs/model.md (outside code blocks), without its #s."""
    text = re.sub(r"^```.*?^```", "", MODEL.read_text(encoding="utf-8"), flags=re.M | re.S)
    return [m.group(1).strip() for m in re.finditer(r"^#{1,6} (.+)$", text, flags=re.M)]


def citing_files() -> list[Path]:
    """The text files of the source tree that may cite docs/model.md."""
    out = []
    for name in CITING:
        path = ROOT / name
        found = [path] if path.is_file() else sorted(path.rglob("*"))
        out += [p for p in found if p.is_file() and p.suffix in SUFFIXES and p != THIS
                and "__pycache__" not in p.parts and not p.name.startswith(".")]
    return out


def citations() -> list[tuple[str, int, str]]:
    """(file, line, name) of every section named in a docs/model.md citation."""
    out = []
    for path in citing_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for m in CITATION.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            for name in re.findall(_NAME, m.group(1)):
                out.append((str(path.relative_to(ROOT)), line, name))
    return out


def test_the_model_page_has_unique_headings():
    names = headings()
    assert len(names) > 30
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)


def test_every_citation_names_a_section_of_the_model_page():
    known = set(headings())
    found = citations()
    assert len(found) >= 20, found  # the scan sees the citations (24 at the rewrite)
    unknown = [f"{f}:{line}: {name!r}" for f, line, name in found if name not in known]
    assert not unknown, "docs/model.md has no such heading:\n" + "\n".join(unknown)


def test_every_mention_with_a_comma_is_a_well_formed_citation():
    """'docs/model.md,' is always followed by a quoted section name (a typo fails here)."""
    bad = []
    for path in citing_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        cited = {m.start() for m in CITATION.finditer(text)}
        for m in re.finditer(r"docs/model\.md,", text):
            if m.start() not in cited:
                line = text.count("\n", 0, m.start()) + 1
                bad.append(f"{path.relative_to(ROOT)}:{line}")
    assert not bad, bad


def test_no_citation_by_row_number_remains():
    rows = []
    for path in citing_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for n, line in enumerate(text.splitlines(), 1):
            if ROW.search(line):
                rows.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not rows, "cite docs/model.md by section name:\n" + "\n".join(rows)


def test_the_table_of_contents_links_every_section():
    """Each entry of 'Contents' links a heading by its GitHub anchor, and every heading below
    it has an entry."""
    text = MODEL.read_text(encoding="utf-8")
    toc = text.split("## Contents", 1)[1].split("\n## ", 1)[0]
    links = re.findall(r"\[([^\]]+)\]\(#([^)]+)\)", toc)

    def anchor(title: str) -> str:
        return re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")

    assert all(anchor(title) == target for title, target in links), links
    below = headings()[headings().index("Contents") + 1:]
    assert [title for title, _ in links] == below
