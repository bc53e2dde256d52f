"""Every module path and repository file path named in a docstring or a doc exists.

Scanned: the triple-quoted strings (docstrings, and the templates of generated text) of every
Python file under modeling/, generated/, runtime/, bench/ and setup.py, and the README and
docs/*.md. A dotted path ``haptic_codegen.x.y`` must name a module or package of the
repository (a CPython extension counts by its generated C source), and what follows the
module must be a name that module's source mentions. A repository path (``modeling/...``,
``generated/...``, ``runtime/...``, ``tests/...``, ``bench/...``, ``docs/...``) must be a file or
folder; a ``docs/*.md#anchor`` must be one of that page's headings. A placeholder (``<system>``,
``{name}``, ``*``) ends a path: what precedes it must exist.
"""

from __future__ import annotations

import re
import sys
from functools import cache
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPOSITORY / "docs"))
from check_links import anchors  # noqa: E402  (docs/check_links.py: the headings' anchors)

FOLDERS = ("modeling", "generated", "runtime")
STRING = re.compile(r'[rRbBuU]?("""|\'\'\')(.*?)\1', re.S)
DOTTED = re.compile(r"(?<![\w/.-])haptic_codegen(?:\.[A-Za-z_]\w*)+")
FILE = re.compile(r"(?<![\w./-])((?:modeling|generated|runtime|tests|bench|docs|requirements)"
                  r"/[\w./<>{}*#-]*)")
PLACEHOLDER = "<{*"
#: Files that a command writes (git-ignored), named as its output.
WRITTEN = {"bench/results.json": "make bench"}


def _python_files() -> list[Path]:
    files = [REPOSITORY / "setup.py"]
    for folder in (*FOLDERS, "bench"):
        files.extend(sorted((REPOSITORY / folder).rglob("*.py")))
    return [path for path in files if "build" not in path.relative_to(REPOSITORY).parts]


def _texts() -> list[tuple[str, str]]:
    """(where, text) of every scanned string and Markdown page."""
    texts = []
    for path in _python_files():
        source = path.read_text(encoding="utf-8")
        for match in STRING.finditer(source):
            line = source.count("\n", 0, match.start()) + 1
            texts.append((f"{path.relative_to(REPOSITORY)}:{line}", match.group(2)))
    for path in [REPOSITORY / "README.md", *sorted((REPOSITORY / "docs").glob("*.md"))]:
        texts.append((str(path.relative_to(REPOSITORY)), path.read_text(encoding="utf-8")))
    return texts


@cache
def _module_file(dotted: str) -> Path | None:
    """The source of ``haptic_codegen.<folder>...`` (a .py, a package, an extension's C)."""
    parts = dotted.split(".")[1:]
    if not parts or parts[0] not in FOLDERS:
        return None
    base = REPOSITORY.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    if parts[-1].startswith("_"):  # a compiled extension: its source generated/.../_<name>.c
        return next(iter(sorted((REPOSITORY / parts[0]).rglob(f"{parts[-1]}.c"))), None)
    return None


def _dotted_problem(dotted: str) -> str | None:
    parts = dotted.split(".")
    for end in range(len(parts), 1, -1):
        module = _module_file(".".join(parts[:end]))
        if module is None:
            continue
        rest = parts[end:]
        if rest and module.suffix == ".py":
            if not re.search(rf"\b{re.escape(rest[0])}\b", module.read_text(encoding="utf-8")):
                return f"{module.relative_to(REPOSITORY)} has no name {rest[0]!r}"
        return None
    return "no such module"


def _file_problem(reference: str) -> str | None:
    path, _, anchor = reference.partition("#")
    cut = min((path.index(mark) for mark in PLACEHOLDER if mark in path), default=None)
    if cut is not None:
        path, anchor = path[:cut].rsplit("/", 1)[0] + "/", ""
    path = path.rstrip(".,:;")
    if path in WRITTEN:
        return None
    target = REPOSITORY / path
    if not target.exists():
        return "no such file or folder"
    anchor = anchor.rstrip(".,:;)")
    if anchor and target.suffix == ".md" and anchor not in anchors(target):
        return f"no heading with the anchor #{anchor}"
    return None


def _references() -> list[tuple[str, str, str]]:
    """(where, kind, reference) of every path named in the scanned texts."""
    found = []
    for where, text in _texts():
        for match in DOTTED.finditer(text):
            dotted = match.group(0)
            if text[match.end():match.end() + 1] in PLACEHOLDER:  # a name being templated
                dotted = dotted.rsplit(".", 1)[0]
            found.append((where, "module", dotted))
        for match in FILE.finditer(text):
            found.append((where, "file", match.group(1)))
    return found


REFERENCES = _references()


def test_the_scan_finds_the_references() -> None:
    kinds = {kind for _, kind, _ in REFERENCES}
    assert kinds == {"module", "file"} and len(REFERENCES) > 500


@pytest.mark.parametrize("kind", ["module", "file"])
def test_every_named_path_exists(kind: str) -> None:
    check = _dotted_problem if kind == "module" else _file_problem
    problems = sorted({f"{where}: {reference}: {problem}"
                       for where, found, reference in REFERENCES if found == kind
                       for problem in [check(reference)] if problem})
    assert not problems, "\n".join(problems)
