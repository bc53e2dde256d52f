"""Command-line conventions: validated options, flags that apply, output folders.

Every ``haptic-codegen`` command validates its options at parse time with their range and
unit, so a bad value exits with status 2 and one line ``--flag: message (expected ...)``,
never a traceback; an unexpected internal error still shows its traceback. A configuration
error found later (a relation between two options) is reported the same way under the flag
that set the field. Options given to an experiment they do not apply to are refused. An
output folder must be new or empty, or hold the same command's earlier output and be
reused with ``--overwrite``; files of an earlier, different run are never left beside new
ones.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = [
    "MARKER",
    "explicit_flags",
    "fail",
    "number",
    "prepare_output",
    "reject_inapplicable",
    "report_configuration_error",
    "text",
]

#: The file that records which command wrote an output folder.
MARKER = ".haptic-codegen-output.json"


def _range(minimum: float | None, maximum: float | None, strict: bool, unit: str,
           integer: bool = False) -> str:
    def shown(bound: float) -> str:
        return str(int(bound)) if integer else f"{bound:g}"

    parts = []
    if minimum is not None:
        parts.append(f"{'>' if strict else '>='} {shown(minimum)}")
    if maximum is not None:
        parts.append(f"<= {shown(maximum)}")
    return " and ".join(parts) + (f" {unit}" if unit else "") if parts else f"a number [{unit}]"


def number(unit: str, minimum: float | None = None, maximum: float | None = None,
           strict: bool = True, integer: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` reading a finite number in a range (an int if ``integer``).

    Args:
        unit: SI unit, for the message (``"Hz"``, ``"s"``; ``""`` for a count).
        minimum: Lower bound, or None.
        maximum: Upper bound (inclusive), or None.
        strict: The lower bound is exclusive.
        integer: Read an integer.
    """
    expected = ("an integer " if integer else "") + _range(minimum, maximum, strict, unit,
                                                           integer)

    def read(value: str) -> float:
        try:
            parsed: float = int(value) if integer else float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{value!r} is not a number (expected {expected})"
                                             ) from None
        if not math.isfinite(parsed):
            raise argparse.ArgumentTypeError(f"{value} is not finite (expected {expected})")
        low_fails = minimum is not None and (parsed <= minimum if strict else parsed < minimum)
        if low_fails or (maximum is not None and parsed > maximum):
            raise argparse.ArgumentTypeError(f"{value} is out of range (expected {expected})")
        return parsed

    read.__name__ = "number"
    return read


def text(value: str) -> str:
    """An argparse ``type`` refusing the empty string (``--out ''``)."""
    if not value.strip():
        raise argparse.ArgumentTypeError("is empty (expected a path)")
    return value


def fail(parser: argparse.ArgumentParser, flag: str, message: str) -> None:
    """Exit with status 2 and ``--flag: message`` (argparse's usage line first)."""
    parser.error(f"{flag}: {message}")


def explicit_flags(parser: argparse.ArgumentParser, argv: Sequence[str]) -> set[str]:
    """The destinations of the options written on the command line ``argv``."""
    written = {token.split("=", 1)[0] for token in argv if token.startswith("-")}
    return {action.dest for action in parser._actions
            if any(option in written for option in action.option_strings)}


def reject_inapplicable(parser: argparse.ArgumentParser, given: Iterable[str],
                        applicable: Iterable[str], what: str,
                        flags: Mapping[str, str]) -> None:
    """Refuse options (by destination) that ``what`` does not use, naming the flag."""
    unused = sorted(set(given) - set(applicable))
    if unused:
        names = ", ".join(flags.get(dest, dest) for dest in unused)
        fail(parser, flags.get(unused[0], unused[0]),
             f"does not apply to {what} (options given that it ignores: {names})")


def report_configuration_error(parser: argparse.ArgumentParser, error: ConfigurationError,
                               flags: Mapping[str, str]) -> None:
    """Report a configuration error under the flag that set the field, or re-raise it."""
    flag = flags.get(error.field)
    if flag is None:
        raise error
    fail(parser, flag, f"{error.value} is not accepted (expected {error.expected})")


def _listing(folder: Path) -> list[str]:
    return sorted(path.relative_to(folder).as_posix() for path in folder.rglob("*")
                  if path.is_file() and path.name != MARKER)


def prepare_output(parser: argparse.ArgumentParser, folder: Path, command: str,
                   overwrite: bool, flag: str = "--out") -> Path:
    """Make ``folder`` ready for the output of ``command``.

    A new or empty folder is used as is. A folder holding the output of the same
    ``command`` (its marker file says so) is emptied of that output when ``overwrite``;
    anything else (another command's output, foreign files) is refused. Unwritable or
    impossible paths are refused with one line.

    Returns:
        The folder (created).
    """
    if folder.exists() and not folder.is_dir():
        fail(parser, flag, f"{folder} is a file, not a folder (expected a new or empty folder)")
    if folder.is_dir():
        marker = folder / MARKER
        contents = [path for path in folder.iterdir() if path.name != MARKER]
        if contents:
            previous = _read_marker(marker)
            if previous != command:
                owner = f"the output of '{previous}'" if previous else "files not written by us"
                fail(parser, flag, f"{folder} holds {owner} (expected a new or empty folder, "
                                   f"or this command's earlier output with --overwrite)")
            if not overwrite:
                fail(parser, flag, f"{folder} holds an earlier '{command}' output (pass "
                                   "--overwrite to replace it, or choose a new folder)")
            for path in contents:
                shutil.rmtree(path) if path.is_dir() else path.unlink()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not os.access(folder, os.W_OK):
            raise PermissionError(folder)
        (folder / MARKER).write_text(json.dumps({"command": command}) + "\n")
    except OSError as error:
        fail(parser, flag, f"{folder} cannot be written ({error.strerror or error}); choose a "
                           "writable folder")
    return folder


def _read_marker(marker: Path) -> str | None:
    try:
        value = json.loads(marker.read_text()).get("command")
    except (OSError, ValueError, AttributeError):
        return None
    return value if isinstance(value, str) else None
