"""Check the local links of Markdown files: every relative target exists, every anchor too.

``make docs`` runs it on the README, the changelog and ``docs/``; there is no network, so
links with a scheme (``https:``, ``mailto:``) are not followed. An anchor is checked
against the headings of the target file, slugged as GitHub renders them (lower case,
punctuation dropped, spaces to hyphens, ``-1``, ``-2`` for repeats). Links inside code
blocks and code spans are not links and are skipped.

Usage: ``python docs/check_links.py PATH...`` (files or folders of ``*.md``); exits with
status 1 and one line per broken link, or prints how many links it checked.
"""

from __future__ import annotations

import re
import sys
from functools import cache
from pathlib import Path

LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(([^()\s]+(?:\([^()\s]*\))?[^()\s]*)\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
CODE_SPAN = re.compile(r"`+[^`]*`+")
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def _prose_lines(text: str, spans: bool = False) -> list[tuple[int, str]]:
    """(line number, line) outside fenced code blocks, code spans blanked unless ``spans``."""
    lines, fenced = [], False
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
            continue
        if not fenced:
            lines.append((number, line if spans else CODE_SPAN.sub("", line)))
    return lines


def slug(heading: str) -> str:
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links keep their text
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


@cache
def anchors(path: Path) -> frozenset[str]:
    """Every heading anchor of a Markdown file."""
    seen: dict[str, int] = {}
    found = set()
    for _, line in _prose_lines(path.read_text(encoding="utf-8"), spans=True):
        match = HEADING.match(line)
        if not match:
            continue
        base = slug(match.group(2))
        count = seen.get(base, 0)
        seen[base] = count + 1
        found.add(base if count == 0 else f"{base}-{count}")
    return frozenset(found)


def broken_links(path: Path) -> tuple[int, list[str]]:
    """(links checked, a message per broken one) of one Markdown file."""
    checked, problems = 0, []
    for number, line in _prose_lines(path.read_text(encoding="utf-8")):
        for match in LINK.finditer(line):
            target = match.group(1)
            if SCHEME.match(target):
                continue
            checked += 1
            name, _, anchor = target.partition("#")
            destination = (path.parent / name).resolve() if name else path.resolve()
            where = f"{path}:{number}: {target}"
            if not destination.exists():
                problems.append(f"{where}: no such file or folder")
            elif anchor and destination.suffix == ".md" and anchor not in anchors(destination):
                problems.append(f"{where}: no heading with the anchor #{anchor}")
    return checked, problems


def main(arguments: list[str]) -> int:
    """Check every Markdown file named or under a named folder; 1 if a link is broken."""
    files: list[Path] = []
    for argument in arguments:
        path = Path(argument)
        files.extend(sorted(path.rglob("*.md")) if path.is_dir() else [path])
    total, problems = 0, []
    for file in files:
        checked, found = broken_links(file)
        total += checked
        problems.extend(found)
    for problem in problems:
        print(problem)
    if problems:
        print(f"{len(problems)} broken of {total} local links in {len(files)} files")
        return 1
    print(f"{total} local links in {len(files)} files: all resolve")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
