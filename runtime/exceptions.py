"""The runtime's errors: the package's one hierarchy (``generated.exceptions``), re-exported."""

from haptic_codegen.generated.exceptions import (
    CodegenError,
    ConfigurationError,
    DomainError,
    HapticCodegenError,
    InputShapeError,
    NativeLibraryError,
    NonFiniteInputError,
    ParameterError,
    StaleBuildError,
)

__all__ = [
    "CodegenError",
    "ConfigurationError",
    "DomainError",
    "HapticCodegenError",
    "InputShapeError",
    "NativeLibraryError",
    "NonFiniteInputError",
    "ParameterError",
    "StaleBuildError",
]
