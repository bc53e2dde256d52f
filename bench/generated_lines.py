"""Lines of the generated code per function and kernel, across the systems' files.

``python -m bench.generated_lines [--top N]`` reads the committed ``generated/c/<system>.c``
(each CasADi function opens with its signature comment ``/* name:(...)->(...) */``) and
``generated/<system>.py`` (each function or kernel is ``def _k_<name>(``) and prints, per
name, the files that hold a copy, the C and Python lines of one copy and the total over the
copies: where the lines of docs/benchmarks.md#composed-code-generation go. Not part of
``make bench`` (it times nothing).
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path

from haptic_codegen.modeling.codegen.driver import REPOSITORY

__all__ = ["function_lines", "main"]

_C_HEAD = re.compile(r"^/\* (\w+):\(")
_C_END = re.compile(r"^}\s*$")
_PY_HEAD = re.compile(r"^def _k_(\w+)\(")


def _c_lines(text: str) -> dict[str, int]:
    """Lines of each CasADi function of a generated C file, from its comment to its ``}``."""
    lines: dict[str, int] = {}
    name, start = None, 0
    for number, line in enumerate(text.splitlines()):
        head = _C_HEAD.match(line)
        if head and name is None:
            name, start = head.group(1), number
        elif name is not None and _C_END.match(line):
            lines[name] = lines.get(name, 0) + number - start + 1
            name = None
    return lines


def _python_lines(text: str) -> dict[str, int]:
    """Lines of each ``_k_<name>`` of a generated Python module, to the next top-level line."""
    lines: dict[str, int] = {}
    rows = text.splitlines()
    name, start = None, 0
    for number, line in enumerate([*rows, "END"]):
        if name is not None and line and not line[0].isspace() and not line.startswith(")"):
            lines[name] = number - start
            name = None
        head = _PY_HEAD.match(line)
        if head:
            name, start = head.group(1), number
    return lines


def function_lines(generated: Path) -> list[dict[str, object]]:
    """Rows (name, files, C lines per copy, Python lines per copy, total), largest first.

    Args:
        generated: A ``generated/`` folder.
    """
    copies: dict[str, list[tuple[str, int, int]]] = defaultdict(list)
    for source in sorted((generated / "c").glob("*.c")):
        module = generated / f"{source.stem}.py"
        if source.stem.endswith("_api") or not module.exists():
            continue
        python = _python_lines(module.read_text())
        for name, count in _c_lines(source.read_text()).items():
            copies[name].append((source.stem, count, python.get(name, 0)))
    rows = [{"name": name, "files": [system for system, _, _ in held],
             "c_lines": held[0][1], "python_lines": held[0][2],
             "total": sum(c + p for _, c, p in held)} for name, held in copies.items()]
    return sorted(rows, key=lambda row: -int(row["total"]))  # type: ignore[call-overload]


def main(argv: list[str] | None = None) -> list[dict[str, object]]:
    """Print the largest rows as a Markdown table; return every row."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=15, help="rows to print")
    parser.add_argument("--generated", type=Path, default=REPOSITORY / "generated")
    options = parser.parse_args(argv)
    rows = function_lines(options.generated)
    print("| function or kernel | files | C lines | Python lines | total over the copies |")
    print("|---|---|---:|---:|---:|")
    for row in rows[:options.top]:
        print(f"| `{row['name']}` | {', '.join(row['files'])} "  # type: ignore[arg-type]
              f"| {row['c_lines']:,} | {row['python_lines']:,} | {row['total']:,} |")
    return rows


if __name__ == "__main__":
    main()
