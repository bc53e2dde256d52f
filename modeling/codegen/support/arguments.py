"""Template of ``generated/_arguments.py``: argument checks of the generated Python functions.

``make codegen`` writes it (with a GENERATED header); ``make check-generated`` checks it;
a user device package gets a copy with its imports pointed at the package.
"""

from __future__ import annotations

__all__ = ["ARGUMENTS"]

ARGUMENTS = r'''
"""Argument checks shared by the generated Python modules and the native loader.

Hand-written support code (not produced by ``make codegen``). Arrays are float64; matrices
are passed to the generated code in column-major (CasADi) order.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    DomainError,
    InputShapeError,
    InputTypeError,
    NonFiniteInputError,
    ParameterError,
)

__all__ = ["MAXIMUM_COUNT", "as_float_array", "check_count", "domain_error", "read_input",
           "read_sequence", "shape_output"]


def read_sequence(value: object, count: int, shape: tuple[int, ...], function: str,
                  argument: str) -> np.ndarray:
    """A per-step input of a ``*_scan`` function: C-contiguous float64 (count, *shape)."""
    expected = (count, *shape)
    array = as_float_array(value, expected, function, argument, False)
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, "an array with NaN or inf")
    return np.ascontiguousarray(array)


#: Largest count of a ``*_repeat`` or ``*_scan`` call (a 64-bit C ``long``); the compiled
#: forms pass their own, smaller bound where a count times a step's size would overflow.
MAXIMUM_COUNT = 2**63 - 1


def check_count(count: object, function: str, maximum: int = MAXIMUM_COUNT) -> int:
    """The count of a ``*_repeat`` or ``*_scan`` call, an integer in [1, ``maximum``].

    Raises:
        ArgumentRangeError: a bool, a non-integer, a count < 1, or one above ``maximum``
            (a count that would overflow the C types of the compiled form).
    """
    expected = f"an integer in [1, {maximum}]"
    if isinstance(count, bool) or not isinstance(count, int | np.integer):
        raise ArgumentRangeError(function, "count", count, expected)
    if not 1 <= count <= maximum:
        raise ArgumentRangeError(function, "count", count, expected)
    return int(count)


#: numpy dtype kinds read as real numbers: signed and unsigned integers, floats.
_REAL_KINDS = "iuf"


def as_float_array(value: object, shape: tuple[int, ...], function: str, argument: str,
                   parameters: bool) -> np.ndarray:
    """An argument as an aligned, native-order float64 array of ``shape``.

    Integers and floats of any width are converted; booleans, complex numbers (whose
    imaginary part would be dropped), strings, ``None`` and other objects are refused.

    Raises:
        InputTypeError: the value is not made of real numbers.
        InputShapeError: it has another shape (ParameterError for a parameter vector).
    """
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:  # ragged nesting
        raise InputTypeError(function, argument, value, "a ragged or unreadable sequence",
                             shape) from error
    if array.dtype.kind not in _REAL_KINDS:
        raise InputTypeError(function, argument, value, f"dtype {array.dtype}", shape)
    if array.shape != shape:
        error_type = ParameterError if parameters else InputShapeError
        raise error_type(function, argument, array.shape, shape)
    return np.require(array, dtype=np.float64, requirements="A")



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
    array = as_float_array(value, shape, function, argument, parameters)
    flat: list[float] = array.ravel(order="F").tolist()
    if not all(math.isfinite(entry) for entry in flat):
        raise NonFiniteInputError(function, argument, array)
    return flat


def domain_error(function: str, arguments: dict[str, object], hint: str) -> DomainError:
    """The DomainError of a finite input with no finite result."""
    shown = {name: np.asarray(value).tolist() for name, value in arguments.items()}
    return DomainError(function, shown, hint)


@overload
def shape_output(flat: list[float], shape: tuple[()], function: str,
                 arguments: dict[str, object], hint: str) -> float: ...
@overload
def shape_output(flat: list[float], shape: tuple[int, *tuple[int, ...]], function: str,
                 arguments: dict[str, object], hint: str) -> np.ndarray: ...
def shape_output(flat: list[float], shape: tuple[int, ...], function: str,
                 arguments: dict[str, object], hint: str) -> np.ndarray | float:
    """Turn a column-major list into the output array, refusing a non-finite result.

    A scalar port (shape ``()``) gives a Python float, every other shape an array: the
    overloads tell the type checker which, from the shape literal the generated code passes.
    """
    if not all(math.isfinite(entry) for entry in flat):
        raise domain_error(function, arguments, hint)
    if shape == ():
        return flat[0]
    return np.array(flat).reshape(shape, order="F")
'''[1:]
