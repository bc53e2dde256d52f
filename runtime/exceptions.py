"""The runtime's errors: the package hierarchy of :mod:`generated.exceptions`, re-exported."""

from generated.exceptions import (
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
