"""The runtime's one exception hierarchy: the package's errors plus the runtime's own.

The base classes live in :mod:`haptic_codegen.generated.exceptions` (the one module every part
imports without CasADi); this module re-exports them and adds the errors only the runtime
raises. One import path per class: runtime code (and bench/) imports every error from here,
never from ``generated.exceptions`` (tests/test_architecture.py checks it); the modelling side
and the generated code import them from ``generated.exceptions``. Every message names the
value, what was expected and how to fix it.
"""

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    CodegenError,
    ConfigurationError,
    DomainError,
    HapticCodegenError,
    InputShapeError,
    InputTypeError,
    NativeLibraryError,
    NonFiniteInputError,
    OutputArrayError,
    ParameterError,
    StaleBuildError,
)

__all__ = [
    "AllocatorError",
    "ArgumentRangeError",
    "CodegenError",
    "ConfigurationError",
    "DomainError",
    "HapticCodegenError",
    "InputShapeError",
    "InputTypeError",
    "NativeLibraryError",
    "NonFiniteInputError",
    "OutputArrayError",
    "ParameterError",
    "StaleBuildError",
    "StudyDesignError",
]


class AllocatorError(HapticCodegenError, RuntimeError):
    """The QP backend could not be set up (not raised for a failed solve: that falls back)."""


class StudyDesignError(ArgumentRangeError):
    """The trials do not form a between-subjects design (e.g. a subject in two groups)."""
