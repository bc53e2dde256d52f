"""``make check-generated``: regenerate into a temporary folder and diff with ``generated/``.

Exits with status 1, listing the files, when a committed generated file is stale or missing,
or when ``generated/`` holds a generated-looking file that the registry no longer produces.
"""

from __future__ import annotations

import difflib
import sys
import tempfile
from pathlib import Path

from haptic_codegen.modeling.codegen.driver import (
    DEFAULT_OUTPUT,
    REPOSITORY,
    documentation_files,
    generate,
)

__all__ = ["main", "stale_files"]

def stale_files(committed: Path = DEFAULT_OUTPUT) -> list[str]:
    """Relative paths whose committed text differs from a fresh generation."""
    problems: list[str] = []
    with tempfile.TemporaryDirectory() as folder:
        fresh_root = Path(folder)
        fresh = {path.relative_to(fresh_root) for path in generate(fresh_root)}
        for relative in sorted(fresh):
            mine = committed / relative
            theirs = fresh_root / relative
            if not mine.exists():
                problems.append(f"{relative}: missing (run `make codegen` and commit)")
                continue
            if mine.read_text() != theirs.read_text():
                diff = difflib.unified_diff(
                    mine.read_text().splitlines(), theirs.read_text().splitlines(),
                    str(mine), "fresh", lineterm="", n=1,
                )
                excerpt = "\n".join(list(diff)[:12])
                problems.append(f"{relative}: stale (run `make codegen` and commit)\n{excerpt}")
        candidates = [*committed.glob("*.py"), *committed.glob("native/*.py"),
                      *committed.glob("native/*.c"), *committed.glob("c/*"),
                      *(path for path in committed.glob("thimble_qp/**/*") if path.is_file())]
        for path in sorted(candidates):
            relative = path.relative_to(committed)
            if relative not in fresh:
                problems.append(f"{relative}: no longer generated (delete it)")
    if committed == DEFAULT_OUTPUT:
        for path, text in documentation_files().items():
            if not path.exists() or path.read_text() != text:
                problems.append(f"{path.relative_to(REPOSITORY)}: stale or missing "
                                "(run `make codegen` and commit)")
    return problems


def main() -> None:
    """Command-line entry point."""
    problems = stale_files()
    for problem in problems:
        print(problem)
    if problems:
        sys.exit(1)
    print("generated/ is fresh")


if __name__ == "__main__":
    main()
