"""Argument checks shared by the generated Python modules and the native loader.

Hand-written support code (not produced by ``make codegen``). Arrays are float64; matrices
are passed to the generated code in column-major (CasADi) order.
"""

from __future__ import annotations

import math

import numpy as np

from generated.exceptions import (
    ArgumentRangeError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
    ParameterError,
)

__all__ = ["check_count", "domain_error", "read_input", "read_sequence", "shape_output",
           "store_input"]


def read_sequence(value: object, count: int, shape: tuple[int, ...], function: str,
                  argument: str) -> np.ndarray:
    """A per-step input of a ``*_scan`` function: C-contiguous float64 (count, *shape)."""
    expected = (count, *shape)
    array = _as_array(value, expected, function, argument, False)
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, "an array with NaN or inf")
    return np.ascontiguousarray(array)


def check_count(count: object, function: str) -> int:
    """The repeat count of a ``*_repeat`` function, an integer >= 1."""
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise ArgumentRangeError(function, "count", count, "an integer >= 1")
    return int(count)


def _as_array(value: object, shape: tuple[int, ...], function: str, argument: str,
              parameters: bool) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputShapeError(function, argument, (), shape) from error
    if array.shape != shape:
        error_type = ParameterError if parameters else InputShapeError
        raise error_type(function, argument, array.shape, shape)
    return array


def read_input(value: object, shape: tuple[int, ...], function: str, argument: str,
               parameters: bool) -> list[float]:
    """Validate an argument and flatten it in column-major order.

    Args:
        value: The argument (array-like).
        shape: Expected shape.
        function: Name of the called function, for the message.
        argument: Name of the argument, for the message.
        parameters: True for a model's parameter vector (raises ParameterError).

    Returns:
        The entries as Python floats, column-major.

    Raises:
        InputShapeError: wrong shape (ParameterError for a parameter vector).
        NonFiniteInputError: NaN or inf in the argument.
    """
    array = _as_array(value, shape, function, argument, parameters)
    flat: list[float] = array.ravel(order="F").tolist()
    if not all(math.isfinite(entry) for entry in flat):
        raise NonFiniteInputError(function, argument, array)
    return flat


def store_input(buffer: np.ndarray, value: object, shape: tuple[int, ...], function: str,
                argument: str, parameters: bool) -> None:
    """Copy a validated-shape argument into a preallocated (column-major) buffer view.

    Finiteness is checked by the native code itself, which reports it in its status.
    """
    try:
        if value.shape == shape:  # type: ignore[attr-defined]
            buffer[...] = value
            return
    except AttributeError:
        pass
    buffer[...] = _as_array(value, shape, function, argument, parameters)


def domain_error(function: str, arguments: dict[str, object], hint: str) -> DomainError:
    """The DomainError of a finite input with no finite result."""
    shown = {name: np.asarray(value).tolist() for name, value in arguments.items()}
    return DomainError(function, shown, hint)


def shape_output(flat: list[float], shape: tuple[int, ...], function: str,
                 arguments: dict[str, object], hint: str) -> np.ndarray | float:
    """Turn a column-major list into the output array, refusing a non-finite result."""
    if not all(math.isfinite(entry) for entry in flat):
        raise domain_error(function, arguments, hint)
    if shape == ():
        return flat[0]
    return np.array(flat).reshape(shape, order="F")
