"""One name for each thing, in the docs and the command line's help: a *method* (paper,
one-step, look-ahead) and a *build* (fixed friction, scheduled, friction-aware). The vehicle
files' variant keys (``variant = "backup"``, ``"bounded"``), the ``[backup]`` table, C symbols
and file paths keep their names: they are code, so in the docs only prose is checked (text
outside `code` spans and fenced blocks). In the sources (comments, docstrings, messages) the
retired names are written with a space or a hyphen, never as identifiers (``backup_spec``), so
the whole text of every source file is checked."""
from __future__ import annotations

import re

import pytest

from slipguard.cli import build_parser
from slipguard.vehicles.config import REPO_ROOT

DOCS = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]
# Every source the project ships or runs: code, templates, the generated C, vehicle files, the
# C harness, the examples, the Makefiles (this file holds the retired names as its examples).
SOURCE_DIRS = ("slipguard", "symbolic", "codegen", "bindings", "vehicles", "generated", "tests",
               "studies", "examples", ".ci")
SOURCE_SUFFIXES = {".py", ".toml", ".in", ".c", ".h", ".cdef", ".sh", ""}
SOURCES = sorted(p for d in SOURCE_DIRS for p in (REPO_ROOT / d).rglob("*")
                 if p.is_file() and p.suffix in SOURCE_SUFFIXES and "__pycache__" not in p.parts
                 and p.name != "test_vocabulary.py" and not p.name.startswith("."))
SOURCES += [REPO_ROOT / "Makefile", REPO_ROOT / "setup.py"]

# Retired names: what each was, for the reader of a failure.
RETIRED = {
    r"\bbackup[- ](set )?(filter|default|builds?|family|variant|barrier|pair|step)s?\b":
        "the look-ahead filter / build / barrier",
    r"\bone-step \(bounded\)": "the one-step filter",
    r"\bone-step fixed\b(?!-friction)": "the one-step filter (its fixed-friction build)",
    r"\bbounded filter\b": "the one-step filter",
    r"--filters?[ =][^\n]*\bbounded\b": "the campaign's one-step name, one-step",
}


def prose(text: str) -> str:
    """``text`` without fenced code blocks and inline code spans."""
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    return re.sub(r"`[^`\n]*`", "", text)


def help_texts() -> str:
    """Every help text of the command line, the subcommands' included."""
    parser = build_parser()
    texts = [parser.format_help()]
    for action in parser._subparsers._group_actions:  # argparse keeps subparsers here
        texts += [sub.format_help() for sub in action.choices.values()]
    return "\n".join(texts)


def retired_in(text: str) -> list[str]:
    return [f"{m.group(0)!r} (say: {why})" for pattern, why in RETIRED.items()
            for m in re.finditer(pattern, text, re.I)]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_docs_use_one_vocabulary(path):
    found = retired_in(prose(path.read_text()))
    assert not found, f"{path.name}: " + "; ".join(found)


def test_sources_use_one_vocabulary():
    assert len(SOURCES) > 100  # the glob found the tree
    found = [f"{p.relative_to(REPO_ROOT)}: {hit}" for p in SOURCES
             for hit in retired_in(p.read_text(errors="replace"))]
    assert not found, "; ".join(found)


def test_help_texts_use_one_vocabulary():
    found = retired_in(help_texts())
    assert not found, "; ".join(found)


def test_the_check_finds_a_retired_name():
    assert retired_in(prose("the backup filter keeps it; `variant = \"backup\"` stays"))
    assert not retired_in(prose("the look-ahead filter (`variant = \"backup\"`, `[backup]`)"))
    assert retired_in("slipguard campaign --filters driver,bounded")
