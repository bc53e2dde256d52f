"""Argument checks of the simulated devices: finite scalars and finite vectors."""

from __future__ import annotations

import math

import numpy as np

from haptic_codegen.runtime.core.errors import InputShapeError, NonFiniteInputError

__all__ = ["finite", "vector", "vector2"]


def finite(function: str, argument: str, value: float) -> float:
    """``value`` as a float; raise NonFiniteInputError if it is NaN or infinite."""
    number = float(value)
    if not math.isfinite(number):
        raise NonFiniteInputError(function, argument, value)
    return number


def vector(function: str, argument: str, value: object, size: int | None = None) -> np.ndarray:
    """``value`` as a finite 1-D float64 array of ``size`` entries (any size when None).

    Raises:
        InputShapeError: not 1-D, or not ``size`` entries.
        NonFiniteInputError: a NaN or infinite entry.
    """
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 1 or (size is not None and array.shape != (size,)):
        raise InputShapeError(function, argument, array.shape,
                              (size,) if size is not None else ("n",))
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array)
    return array


def vector2(function: str, argument: str, value: object) -> np.ndarray:
    """``value`` as a finite (2,) float64 array, or InputShapeError / NonFiniteInputError."""
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (2,):
        raise InputShapeError(function, argument, array.shape, (2,))
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array)
    return array
