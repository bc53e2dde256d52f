"""Loader of the compiled generated C (hand-written; not produced by ``make codegen``).

``make install`` (or ``python -m generated.native.build``) compiles ``generated/c/<s>*.c``
into ``generated/build/lib<s>.so``. :func:`load_library` opens it with ctypes and refuses a
library whose stamp differs from the module's and the manifest's, so that a stale build can
never evaluate a model other than the one the Python side describes. Imports no CasADi.
"""

from __future__ import annotations

import ctypes
import json
import os
from functools import cache
from pathlib import Path

import numpy as np

from generated._arguments import domain_error
from generated.exceptions import (
    ArgumentRangeError,
    HapticCodegenError,
    NativeLibraryError,
    NonFiniteInputError,
    StaleBuildError,
)

__all__ = [
    "STATUS_KERNEL_FAILED",
    "STATUS_NONFINITE_OUTPUT",
    "buffer_view",
    "build_directory",
    "library_path",
    "load_library",
    "manifest",
    "raise_for_status",
]

GENERATED_DIRECTORY = Path(__file__).resolve().parent.parent
STATUS_NONFINITE_OUTPUT = 1 << 20  # HC_STATUS_NONFINITE_OUTPUT of <s>_api.h
STATUS_KERNEL_FAILED = 1 << 21  # HC_STATUS_KERNEL_FAILED of <s>_api.h
STATUS_BAD_COUNT = 1 << 22  # HC_STATUS_BAD_COUNT of <s>_api.h
_FIX = "run `make install` (or `make codegen`, which rebuilds the library)"


def build_directory() -> Path:
    """Folder of the compiled libraries: $HAPTIC_CODEGEN_BUILD_DIR or generated/build."""
    override = os.environ.get("HAPTIC_CODEGEN_BUILD_DIR")
    return Path(override) if override else GENERATED_DIRECTORY / "build"


def library_path(system: str) -> Path:
    """Path of the compiled library of ``system``."""
    return build_directory() / f"lib{system}.so"


@cache
def manifest() -> dict[str, object]:
    """The parsed ``generated/MANIFEST.json``."""
    path = GENERATED_DIRECTORY / "MANIFEST.json"
    try:
        parsed: dict[str, object] = json.loads(path.read_text())
    except FileNotFoundError as error:
        raise NativeLibraryError(f"{path} is missing; run `make codegen`") from error
    return parsed


def load_library(system: str, stamp: str) -> ctypes.PyDLL:
    """Open the compiled library of ``system`` and check its stamp.

    Args:
        system: System name, e.g. ``"pantograph"``.
        stamp: Stamp of the generated binding module that asks.

    Returns:
        The loaded library.

    Raises:
        NativeLibraryError: the library is missing or cannot be opened.
        StaleBuildError: the library, the module and the manifest disagree on the stamp.
    """
    path = library_path(system)
    if not path.exists():
        raise NativeLibraryError(f"no compiled library {path}; {_FIX}")
    try:
        # PyDLL keeps the GIL: the kernels take well under a microsecond, less than the cost
        # of releasing and re-acquiring it.
        library = ctypes.PyDLL(str(path))
    except OSError as error:
        raise NativeLibraryError(f"cannot load {path} ({error}); {_FIX}") from error
    stamp_function = getattr(library, f"hc_{system}_stamp")
    stamp_function.restype = ctypes.c_char_p
    built = stamp_function().decode()
    systems = manifest().get("systems", {})
    expected = systems.get(system, {}).get("stamp") if isinstance(systems, dict) else None
    if not (built == stamp == expected):
        raise StaleBuildError(
            f"{path} has stamp {built}, generated.native.{system} has {stamp} and "
            f"MANIFEST.json has {expected}: the build is stale; {_FIX}"
        )
    return library


def buffer_view(shape: tuple[int, ...]) -> np.ndarray:
    """A zeroed float64 buffer of ``shape`` in column-major memory (CasADi's layout)."""
    return np.zeros(shape, dtype=np.float64, order="F")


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
