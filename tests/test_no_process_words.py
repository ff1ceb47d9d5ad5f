"""No words about how the work on dfem was organised in its docs, tests, benchmarks or code.

A reader cannot look up a numbered period of the development, a numbered work item or a
dated notice: a page states what dfem does now, and a comment or tolerance explains itself
by its reason. History belongs in CHANGELOG.md, which is not scanned here except for the
word for such periods. (The planted examples below are assembled from pieces, so that this
file itself does not hold them.)

The scanner is :func:`process_words`; the tests below run it on the repository's files and
on planted strings, so a broken pattern fails here too.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: (name, pattern, where it applies: "all" or "docs" = Markdown pages and README files)
PATTERNS = [
    # a numbered period of the development (the word followed by a number or a range)
    ("numbered session", re.compile(r"\bsessions?\s+\d+", re.I), "all"),
    # the word itself in prose ("this session", "earlier sessions"); in code it also names
    # gmsh's own session object (gmsh_session), so it is checked in the pages only
    ("session", re.compile(r"\bsessions?\b", re.I), "docs"),
    # a reference to the project's own tracker: the word followed by a number, in
    # parentheses, with "#", in the plural, or with a possessive
    ("issue number", re.compile(r"\bissues?\s+#?\d+", re.I), "all"),
    # an ISO date (year-month-day), in parentheses or after "on" / "until"
    ("ISO date", re.compile(r"\b20\d\d-\d\d-\d\d\b"), "all"),
    # a period number used as a time: "since 17", "before 19" (not "since 0.3 MPa")
    ("period number", re.compile(r"\b(?:since|before|until|after) (?:session )?1\d\b(?![.,:]?\d)"
                                 r"(?!\s*(?:%|mm|um|MPa|s\b|x\b|zones|seeds|cycles|blocks))",
                                 re.I), "all"),
]

#: (relative path, exact text that may stay, why). Keep it small: each entry is a reason.
ALLOWLIST: list[tuple[str, str, str]] = []


def scanned_files() -> list[Path]:
    """The files whose text must carry no process words."""
    files = [ROOT / "README.md", ROOT / "benchmarks" / "README.md"]
    files += sorted((ROOT / "docs").glob("*.md"))
    for folder in ("tests", "benchmarks", "dfem"):
        files += sorted((ROOT / folder).rglob("*.py"))
    return [f for f in files if f.is_file()]


def process_words(text: str, *, docs: bool) -> list[tuple[int, str, str]]:
    """Every (line number, pattern name, matched text) of a process word in ``text``.

    ``docs`` also applies the patterns meant for prose pages only.
    """
    hits = []
    for name, pattern, where in PATTERNS:
        if where == "docs" and not docs:
            continue
        # on the whole text, so that "issue\n4" broken across a line is found too
        for m in pattern.finditer(text):
            hits.append((text.count("\n", 0, m.start()) + 1, name, m.group(0)))
    return sorted(hits)


def _allowed(rel: str, line: str) -> bool:
    return any(rel == path and text in line for path, text, _why in ALLOWLIST)


W, I = "ses" + "sion", "iss" + "ue"  # the words, assembled (see the module docstring)
DATE = "-".join(["2026", "12", "21"])


def test_scanner_finds_planted_words():
    planted = [
        f"measured in {W} 20", f"Contacts ({I} 4)", f"{I} 8, item 2", f"{I} #3",
        f"The zone pass vectorised ({DATE})", f"until {DATE} 22:21", "since 17,",
        "before 19 the example", f"earlier {W}s wrote", f"{I}s 5 and 8",
        f"over {I}\n4's target",
    ]
    for s in planted:
        assert process_words(s, docs=True), s
    # the prose-only word is not flagged in code, where gmsh's session object lives
    assert not process_words("gmsh = gmsh_session()", docs=False)
    assert process_words(f"a gmsh {W} here", docs=True)


def test_scanner_leaves_ordinary_text():
    for s in ["the issue here is the damping", "since 0.3 MPa", "before 12 mm of shear",
              "after 15 % of the peak", "since 2.5 mm zones", "commit 9458ce5",
              "GitHub issue threads of numba", "version 0.4.0", "seed 17",
              "until 17:39, so"]:
        assert not process_words(s, docs=True), s


def test_scanner_reports_the_line():
    hits = process_words(f"first line\nsecond, {W} 22\n", docs=True)
    assert (2, "numbered session", f"{W} 22") in hits


@pytest.mark.parametrize("path", scanned_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_process_words(path):
    rel = str(path.relative_to(ROOT))
    if rel == "tests/test_no_process_words.py":  # this file plants the words on purpose
        return
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    hits = [(n, name, s) for n, name, s in process_words(text, docs=path.suffix == ".md")
            if not _allowed(rel, lines[n - 1])]
    assert not hits, f"{rel}: " + "; ".join(f"line {n}: {s!r} ({name})" for n, name, s in hits)


def test_changelog_has_no_session():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert not re.search(r"\bsessions?\b", text, re.I)
