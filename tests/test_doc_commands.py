"""Every `dfem` command shown in README.md and in the code blocks of docs/*.md exists: its
subcommand is one of `dfem --help`'s and each of its options is one that subcommand
parses. A renamed option or command then fails here instead of in a reader's terminal."""

import argparse
import re
import shlex
from pathlib import Path

import pytest

from dfem.cli import _parser

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.M | re.S)
#: a command line: `dfem SUB ...` or `.venv/bin/dfem SUB ...` at the start of a line
COMMAND = re.compile(r"^\s*(?:\$\s*)?(?:\S*/)?dfem\s+(\S+)(.*)$")


def _subparsers() -> dict:
    p = _parser()
    sp = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return sp.choices


def commands(text: str) -> list[tuple[str, list[str]]]:
    """(subcommand, options) of each dfem command line in the fenced code blocks of
    ``text``; backslash continuations are joined, comments dropped."""
    out = []
    for block in FENCE.findall(text):
        joined = re.sub(r"\\\n", " ", block)
        for line in joined.splitlines():
            m = COMMAND.match(line)
            if not m:
                continue
            try:
                words = shlex.split(m.group(2), comments=True)
            except ValueError:  # an unbalanced quote in prose-like text: read the words
                words = m.group(2).split("#")[0].split()
            opts = [w.split("=")[0] for w in words if w.startswith("--")]
            out.append((m.group(1), opts))
    return out


def _cases():
    for page in PAGES:
        for i, (sub, opts) in enumerate(commands(page.read_text())):
            yield pytest.param(sub, opts, id=f"{page.relative_to(ROOT)}-{i}-{sub}")


def problems(sub: str, opts: list[str]) -> list[str]:
    """What is wrong with ``dfem SUB OPTS`` (empty when the parser knows them all)."""
    subs = _subparsers()
    if sub not in subs:
        return [f"dfem {sub}: no such command (dfem --help lists {sorted(subs)})"]
    known = subs[sub]._option_string_actions
    return [f"dfem {sub}: unknown option {o}" for o in opts if o not in known]


def test_the_reader_finds_commands():
    # the scanner reads continuations and comments: a planted command of each kind
    text = "```sh\n.venv/bin/dfem run a.toml -o out \\\n    --set x=1  # a comment --nothing\n```\n"
    assert commands(text) == [("run", ["--set"])]
    assert commands("```\ndfem paper -o d --only ucs\n```\n") == [("paper", ["--only"])]
    assert len(list(_cases())) > 20  # README and docs show many commands
    # and the check fails on a planted command or option
    assert problems("run", ["--set", "--sett"]) == ["dfem run: unknown option --sett"]
    assert problems("runn", [])


@pytest.mark.parametrize("sub, opts", list(_cases()))
def test_documented_command_exists(sub, opts):
    assert problems(sub, opts) == []
