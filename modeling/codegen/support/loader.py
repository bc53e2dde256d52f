"""Template of ``generated/native/_support.py``: the native extensions' loader and argument hooks.

``make codegen`` writes it (with a GENERATED header); ``make check-generated`` checks it;
a user device package gets a copy with its imports pointed at the package.
"""

from __future__ import annotations

__all__ = ["LOADER"]

LOADER = r'''
"""Loader and slow paths of the compiled extensions (written by ``make codegen`` from a template).

``pip install`` (or ``make install``) compiles ``generated/c/<s>*.c`` and
``generated/native/_<s>.c`` into the extension ``haptic_codegen.generated.native._<s>``, with
the SHA-256 of every compiled file built in. :func:`load_extension` imports it and refuses
one whose digests differ from ``MANIFEST.json``, so a build can never evaluate a model other
than the one the Python side describes. The extensions call back into :func:`coerce`,
:func:`read_sequence`, :func:`check_count` and :func:`raise_for_status` for arguments that
are not already float64 arrays of the right shape and for errors: never on the fast path.
Imports no CasADi.
"""

from __future__ import annotations

import hashlib
import importlib
import json
from functools import cache
from importlib import resources
from pathlib import Path
from types import ModuleType

import numpy as np

from haptic_codegen.generated._arguments import (
    as_float_array,
    check_count,
    domain_error,
    read_sequence,
)
from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    HapticCodegenError,
    NativeLibraryError,
    NonFiniteInputError,
    OutputArrayError,
    StaleBuildError,
)

__all__ = [
    "STATUS_BAD_COUNT",
    "STATUS_KERNEL_FAILED",
    "STATUS_NONFINITE_OUTPUT",
    "check_count",
    "coerce",
    "load_extension",
    "manifest",
    "out_error",
    "raise_for_status",
    "read_sequence",
]

STATUS_NONFINITE_OUTPUT = 1 << 20  # HC_STATUS_NONFINITE_OUTPUT of <s>_api.h
STATUS_KERNEL_FAILED = 1 << 21  # HC_STATUS_KERNEL_FAILED of <s>_api.h
STATUS_BAD_COUNT = 1 << 22  # HC_STATUS_BAD_COUNT of <s>_api.h

_REBUILD = ("rebuild the extensions: `make install` in a checkout, or reinstall the package "
            "(`pip install --force-reinstall haptic-codegen`)")
_REGENERATE = ("regenerate the sources with `make codegen` (it rebuilds what changed; "
               "`make check-generated` shows the edit)")


def _generated_folder() -> Path:
    return Path(str(resources.files("haptic_codegen.generated")))


@cache
def manifest() -> dict[str, object]:
    """The parsed ``MANIFEST.json`` of the installed generated package.

    Raises:
        NativeLibraryError: it is missing or is not a manifest written by ``make codegen``.
    """
    path = _generated_folder() / "MANIFEST.json"
    try:
        parsed = json.loads(path.read_text())
    except FileNotFoundError as error:
        raise NativeLibraryError(f"{path} is missing; {_REGENERATE}") from error
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise NativeLibraryError(f"{path} cannot be read as JSON ({error}); {_REGENERATE}"
                                 ) from error
    systems = parsed.get("systems") if isinstance(parsed, dict) else None
    if not isinstance(systems, dict) or not all(
            isinstance(entry, dict) and isinstance(entry.get("sources"), dict)
            for entry in systems.values()):
        raise NativeLibraryError(f"{path} is not a manifest of `make codegen` (no 'systems' "
                                 f"with per-file 'sources' digests); {_REGENERATE}")
    return parsed


def _parse_sources(compiled: str) -> dict[str, str]:
    pairs = (item.partition("=") for item in compiled.split(";") if item)
    return {name: digest for name, _, digest in pairs}


def _explain(system: str, built: dict[str, str], expected: dict[str, str]) -> str:
    """One line per differing file, saying whether the file or the build is off."""
    folder = _generated_folder()
    lines = []
    for name in sorted(set(built) | set(expected)):
        if built.get(name) == expected.get(name):
            continue
        on_disk = folder / name
        if name not in expected:
            lines.append(f"  {name}: compiled in, but MANIFEST.json lists no such file")
        elif name not in built:
            lines.append(f"  {name}: listed in MANIFEST.json, not compiled into the extension")
        else:
            lines.append(f"  {name}: compiled from sha256 {built[name][:12]}..., MANIFEST.json "
                         f"has {expected[name][:12]}...")
        if on_disk.exists() and name in expected:
            current = hashlib.sha256(on_disk.read_bytes()).hexdigest()
            if current != expected[name]:
                lines.append(f"    the file on disk differs from MANIFEST.json too (edited by "
                             f"hand?): {_REGENERATE}")
    return "\n".join(lines)


def load_extension(system: str) -> ModuleType:
    """Import the compiled extension of ``system`` and check that it is the manifest's build.

    Args:
        system: System name, e.g. ``"pantograph"``.

    Returns:
        The extension module ``haptic_codegen.generated.native._<system>``.

    Raises:
        NativeLibraryError: the extension is missing or cannot be imported, or the manifest
            is missing or invalid.
        StaleBuildError: the extension was compiled from other sources than the manifest's
            (a stale build, or a generated file edited by hand).
    """
    name = f"haptic_codegen.generated.native._{system}"
    try:
        extension = importlib.import_module(name)
    except ImportError as error:
        raise NativeLibraryError(f"the compiled extension {name} cannot be imported ({error}); "
                                 f"{_REBUILD}") from error
    systems = manifest()["systems"]
    entry = systems.get(system) if isinstance(systems, dict) else None
    if not isinstance(entry, dict):
        raise NativeLibraryError(f"MANIFEST.json has no system '{system}'; {_REGENERATE}")
    built_system = getattr(extension, "SYSTEM", None)
    if built_system != system:
        raise StaleBuildError(f"{name} is the extension of system {built_system!r}, not "
                              f"{system!r}; {_REBUILD}")
    built = _parse_sources(str(getattr(extension, "SOURCES", "")))
    expected = {str(key): str(value) for key, value in entry["sources"].items()}
    if built != expected:
        raise StaleBuildError(
            f"{name} was not compiled from the sources MANIFEST.json describes:\n"
            f"{_explain(system, built, expected)}\nIf the generated files are as `make codegen` "
            f"wrote them, {_REBUILD}")
    return extension


def coerce(value: object, shape: tuple[int, ...], function: str, argument: str,
           parameters: bool) -> object:
    """An argument that is not a float64 ndarray of ``shape``, as one (or the typed error).

    Called by the extensions on their slow path only (lists, other dtypes, wrong shapes).
    """
    return as_float_array(value, shape, function, argument, parameters)


def raise_for_status(status: int, function: str, names: tuple[str, ...],
                     values: tuple[object, ...], hint: str) -> None:
    """Raise the typed error that a non-zero status word of the C API stands for."""
    if status == STATUS_NONFINITE_OUTPUT:
        raise domain_error(function, dict(zip(names, values, strict=True)), hint)
    if status == STATUS_BAD_COUNT:
        raise ArgumentRangeError(function, "count", None, "an integer >= 1")
    if status == STATUS_KERNEL_FAILED:
        raise HapticCodegenError(f"{function}: the generated kernel reported a failure")
    for index, name in enumerate(names):
        if status & (1 << index):
            raise NonFiniteInputError(function, name, np.asarray(values[index]))
    raise HapticCodegenError(f"{function}: unknown status {status}")


def out_error(function: str, problem: str, index: int, value: object,
              shapes: tuple[tuple[int, ...], ...], detail: str) -> None:
    """Raise the OutputArrayError of a refused ``out=`` (called by the extensions' check)."""
    array = value if isinstance(value, np.ndarray) else None
    shape = array.shape if array is not None else ()
    expected = shapes[index] if index >= 0 else shapes
    order = ", order='F'" if len(expected) == 2 else ""
    fix = (f"pass a writeable float64 array of shape {expected} (np.empty({expected}{order}), "
           f"or np.empty_like of the result of a call without out=)")
    if problem == "count":
        found = (f"has {len(value)} entries" if isinstance(value, tuple)
                 else f"is a {type(value).__name__}")
        every = ", ".join(f"np.empty({s}{', order=' + repr('F') if len(s) == 2 else ''})"
                          for s in shapes)
        arrays = "one float64 array" if len(shapes) == 1 else f"{len(shapes)} float64 arrays"
        message = (f"{found}, expected a tuple of {arrays}, one per output "
                   f"of shapes {', '.join(str(s) for s in shapes)}; pass out=({every},)")
        raise OutputArrayError(function, "out", shape, shapes, problem, message)
    messages = {
        "array": f"is a {type(value).__name__}, not a numpy array; {fix}",
        "dtype": (f"has dtype {array.dtype if array is not None else '?'} (native byte order "
                  f"float64 needed); {fix}"),
        "shape": f"has shape {shape}, expected {expected}; {fix}",
        "layout": (f"is not {'Fortran' if len(expected) == 2 else 'C'}-contiguous and aligned "
                   f"(strides {array.strides if array is not None else '?'}), the layout "
                   f"the call writes; {fix}"),
        "readonly": f"is read-only; {fix}",
        "alias": (f"shares memory with the input '{detail}' (the outputs must not overlap the "
                  f"inputs); {fix}"),
        "overlap": f"shares memory with {detail} (every output needs its own array); {fix}",
    }
    raise OutputArrayError(function, f"out[{index}]", shape, expected, problem,
                           messages[problem])
'''[1:]
