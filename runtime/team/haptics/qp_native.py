"""The allocator's C backend: OSQP's generated embedded solver (docs/models.md#allocator).

``make codegen`` exports the two-thimble allocation QP with OSQP's own code generator into
``generated/thimble_qp/`` (modeling/codegen/thimble_qp/files.py); setup.py compiles it with a
CPython extension, ``haptic_codegen.generated.native._thimble_qp``, that does one whole
:meth:`~haptic_codegen.runtime.team.haptics.allocator.Allocator.solve` in C: the argument checks,
the geometry's Hessian P = 2 (w_d I + lambda G^T G) (sent to OSQP and refactorised only when the
geometry changes), the closed-form shortcut, the warm-started ADMM, a polishing step (the
equality-constrained QP on ADMM's active set, solved exactly: OSQP's polishing is not part of
its embedded code), the limit check and the scaled fallback.

OSQP's generated workspace is one static object; every :class:`NativeQPBackend` keeps its own
state (geometry, P, tolerances, iterate) in C and reloads the workspace when another backend
used it last, so several allocators in one process stay independent (threads are serialised
by the GIL, which the extension holds).
"""

from __future__ import annotations

import importlib
import json
from importlib import resources
from types import ModuleType
from typing import Any

import numpy as np

from haptic_codegen.runtime.core.errors import (
    AllocatorError,
    ArgumentRangeError,
    InputShapeError,
    NativeLibraryError,
    NonFiniteInputError,
    StaleBuildError,
)

__all__ = ["NATIVE_THIMBLES", "NativeQPBackend", "load_thimble_qp"]

#: Thimble count of the generated QP (paper T: thumb and index).
NATIVE_THIMBLES = 2
#: ADMM tolerance of the screening pass (polishing on): ADMM stops there, the exact polishing
#: step finishes; only when polishing fails does ADMM continue to ``eps_abs``/``eps_rel``.
SCREENING_TOLERANCE = 1e-5
#: ADMM iterations between termination checks (OSQP's default 25; the problem is tiny).
SCREENING_CHECK_EVERY = 5
_ARGUMENTS = ("desired", "rotations", "contact_points")
_SHAPES = ((2, 3), (2, 3, 3), (2, 3))
_REBUILD = ("rebuild with `make install` (or `python setup.py build_ext --inplace`); after "
            "editing a model run `make codegen`")
_extension: ModuleType | None = None


def load_thimble_qp() -> ModuleType:
    """Import ``_thimble_qp`` and check it was compiled from ``generated/thimble_qp/``.

    Returns:
        The extension module.

    Raises:
        NativeLibraryError: the extension or ``generated/thimble_qp/MANIFEST.json`` is missing.
        StaleBuildError: the extension was compiled from other sources than the manifest's.
    """
    global _extension
    if _extension is not None:
        return _extension
    name = "haptic_codegen.generated.native._thimble_qp"
    try:
        extension = importlib.import_module(name)
        path = resources.files("haptic_codegen.generated") / "thimble_qp" / "MANIFEST.json"
        manifest = json.loads(path.read_text())
    except (ImportError, OSError, ValueError) as error:
        raise NativeLibraryError(f"the allocator's extension {name} or its manifest cannot be "
                                 f"loaded ({error}); {_REBUILD}") from error
    built = dict(item.split("=", 1) for item in str(getattr(extension, "SOURCES", "")).split(";")
                 if "=" in item)
    expected = {str(key): str(value) for key, value in manifest.get("sources", {}).items()}
    if built != expected:
        differing = sorted(key for key in set(built) | set(expected)
                           if built.get(key) != expected.get(key))
        raise StaleBuildError(f"{name} was not compiled from the sources "
                              f"generated/thimble_qp/MANIFEST.json describes (differing: "
                              f"{', '.join(differing[:6])}); {_REBUILD}")
    _extension = extension
    return extension


class NativeQPBackend:
    """One allocator's state in the generated C solver (module docstring).

    Args:
        f_max_n: Pad force limit [N].
        tan_tilt: tan(tilt_max) [dimensionless].
        distance_weight: w_d [1/N^2].
        wrench_weight: lambda [1/N^2].
        settings: ``eps_abs``, ``eps_rel``, ``max_iter`` and ``polishing`` (OSQP's names).
        exact_when_within_limits: Return F* itself when it is within the limits.

    Attributes:
        name: ``"native"``.
        polish_failures: QP solves whose polishing was not accepted (ADMM-accurate answer).
    """

    name = "native"

    def __init__(self, f_max_n: float, tan_tilt: float, distance_weight: float,
                 wrench_weight: float, settings: dict[str, Any],
                 exact_when_within_limits: bool) -> None:
        self._module = load_thimble_qp()
        self._state = self._module.new_state(
            float(f_max_n), float(tan_tilt), float(distance_weight), float(wrench_weight),
            float(settings["eps_abs"]), float(settings["eps_rel"]), int(settings["max_iter"]),
            bool(settings["polishing"]), bool(exact_when_within_limits), SCREENING_TOLERANCE,
            SCREENING_CHECK_EVERY)
        self._solve = self._module.solve
        self.polish_failures = 0

    def solve(self, desired: object, rotations: object, contact_points: object
              ) -> tuple[np.ndarray, str, int, bool, bool, float]:
        """One allocation in C.

        Args:
            desired: F* (2, 3) [N], thimble frames.
            rotations: R_i (2, 3, 3), thimble frames to the hand frame.
            contact_points: p_i (2, 3) [m], hand frame.

        Returns:
            (forces (2, 3) [N], status, iterations, used_fallback, closed_form,
            net-wrench error [N; N m]).

        Raises:
            InputShapeError: a wrong shape (or not numbers).
            NonFiniteInputError: NaN or inf in an argument.
            ArgumentRangeError: a rotation that is not proper (|R^T R - I| > 1e-6, det <= 0).
            AllocatorError: OSQP's workspace refused an update (error code in the message).
        """
        result = self._solve(self._state, desired, rotations, contact_points)
        code = result[0]
        if code == 0:
            _, forces, status, iterations, fallback, closed_form, polished, error = result
            if not (closed_form or polished or fallback):
                self.polish_failures += 1
            return forces, status, iterations, fallback, closed_form, error
        self._raise(code, result[1], (desired, rotations, contact_points))
        raise AssertionError("unreachable")  # pragma: no cover

    @staticmethod
    def _raise(code: int, detail: float, values: tuple[object, ...]) -> None:
        function = "Allocator.solve"
        if code in (1, 2):
            argument, value = _ARGUMENTS[int(detail)], values[int(detail)]
            if code == 1:
                raise InputShapeError(function, argument, _shape_of(value), _SHAPES[int(detail)])
            raise NonFiniteInputError(function, argument, np.asarray(value, float).tolist())
        if code == 3:
            raise ArgumentRangeError(
                function, "rotations", f"max |R^T R - I| = {detail:.2e} (or det R <= 0)",
                "proper rotation matrices (R^T R = I within 1e-06, det R = +1); "
                "re-orthonormalise the thimble poses")
        raise AllocatorError(f"OSQP's generated workspace refused an update (OSQP error "
                             f"{int(detail)}); report it with the allocator configuration")

    def wrench_matrix(self) -> np.ndarray:
        """G (6, 6) of the last geometry [1; m] (zeros before the first solve)."""
        matrix: np.ndarray = self._module.wrench_matrix(self._state)
        return matrix


def _shape_of(value: object) -> tuple[int, ...]:
    """The shape ``value`` has as a float array (() if it is not one)."""
    try:
        return tuple(np.asarray(value, dtype=float).shape)
    except (TypeError, ValueError):
        return ()
