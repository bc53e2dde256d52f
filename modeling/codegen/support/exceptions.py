"""Template of ``generated/exceptions.py``: the exception hierarchy of every part.

``make codegen`` writes it (with a GENERATED header); ``make check-generated`` checks it;
a user device package gets a copy with its imports pointed at the package.
"""

from __future__ import annotations

__all__ = ["EXCEPTIONS"]

EXCEPTIONS = r'''
"""The package's one exception hierarchy (written by ``make codegen`` from a template).

It lives in ``generated`` because this is the one package that every other part imports
without importing CasADi: the generated Python, the native loader, ``modeling`` and
``runtime`` all raise these. Every message names the value, what was expected and how to
fix it. ``haptic_codegen.runtime.core.errors`` re-exports them and adds the runtime's own.
"""

from __future__ import annotations

__all__ = [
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
]


#: A shape as an error message shows it: dimensions, a dimension given by name or rule (e.g.
#: ``"n"``, ``"ticks >= 1"``), or the shapes of the arrays of a composite argument.
_Shape = tuple[int | str | tuple[int, ...], ...]


def _plain(value: object, quoted: bool = False) -> str:
    """``value`` as a message shows it: numpy scalars and arrays as plain Python numbers.

    ``str`` of a tuple shows the ``repr`` of its items, and numpy 2 writes ``np.float64(0.5)``
    for a float64 scalar; here every numpy value becomes the Python value of ``tolist()``
    (``0.5``, ``[0.5, 1.0]``), in containers too, without importing numpy. Strings are quoted
    inside containers (as ``str`` of a tuple does) and, with ``quoted``, at the top level.
    """
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
        value = value.tolist()
    if type(value) is tuple:
        items = [_plain(item, quoted=True) for item in value]
        return f"({items[0]},)" if len(items) == 1 else f"({', '.join(items)})"
    if type(value) is list:
        return f"[{', '.join(_plain(item, quoted=True) for item in value)}]"
    if type(value) is dict:
        entries = (f"{_plain(key, quoted=True)}: {_plain(item, quoted=True)}"
                   for key, item in value.items())
        return f"{{{', '.join(entries)}}}"
    return repr(value) if quoted else str(value)


class HapticCodegenError(Exception):
    """Base class of every error raised by haptic-codegen."""


class InputShapeError(HapticCodegenError, ValueError):
    """An argument has the wrong shape or cannot be read as a float64 array.

    Attributes:
        argument: Name of the offending argument.
        shape: The shape that was received.
        expected: The shape that was expected.
    """

    def __init__(
        self, function: str, argument: str, shape: _Shape, expected: _Shape
    ) -> None:
        self.argument, self.shape, self.expected = argument, shape, expected
        super().__init__(
            f"{function}: argument '{argument}' has shape {shape}, expected {expected}; "
            f"pass a float64 array of shape {expected}"
        )


class InputTypeError(InputShapeError, TypeError):
    """An argument is not made of real numbers (bool, complex, string, None, object).

    Attributes:
        argument: Name of the offending argument.
        value: The value received.
        expected: The shape that was expected.
    """

    def __init__(self, function: str, argument: str, value: object, found: str,
                 expected: tuple[int, ...]) -> None:
        self.argument, self.value, self.expected = argument, value, expected
        self.shape = ()
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        HapticCodegenError.__init__(
            self,
            f"{function}: argument '{argument}' = {shown} ({type(value).__name__}, {found}) is "
            f"not real numbers; pass a float64 array of shape {expected} (booleans, complex "
            f"numbers, strings and None are refused: convert explicitly, e.g. "
            f"np.asarray(x, dtype=float), if that is what you mean)"
        )


class OutputArrayError(InputShapeError):
    """An ``out=`` of a native call is not arrays the call can write its results into.

    Attributes:
        argument: ``"out"`` or ``"out[i]"``, the offending entry.
        shape: The shape that was received (``()`` if the entry is not an array).
        expected: The shape of each output, in order.
        problem: What is wrong: ``count``, ``array``, ``dtype``, ``shape``, ``layout``,
            ``readonly``, ``alias`` (shares memory with an input) or ``overlap`` (with another
            output).
    """

    def __init__(self, function: str, argument: str, shape: _Shape, expected: _Shape,
                 problem: str, message: str) -> None:
        self.argument, self.shape, self.expected = argument, shape, expected
        self.problem = problem
        HapticCodegenError.__init__(self, f"{function}: {argument} {message}")


class ParameterError(InputShapeError):
    """A parameter vector has the wrong length (a special case of a wrong shape)."""


class ArgumentRangeError(HapticCodegenError, ValueError):
    """A scalar argument is outside its allowed range.

    Attributes:
        argument: Name of the offending argument.
        value: Its value.
    """

    def __init__(self, function: str, argument: str, value: object, expected: str) -> None:
        self.argument, self.value = argument, value
        super().__init__(f"{function}: argument '{argument}' = {_plain(value, quoted=True)}, "
                         f"expected {expected}")


class NonFiniteInputError(HapticCodegenError, ValueError):
    """An argument holds NaN or infinity.

    Attributes:
        argument: Name of the offending argument.
    """

    def __init__(self, function: str, argument: str, value: object) -> None:
        self.argument = argument
        super().__init__(
            f"{function}: argument '{argument}' = {value} holds NaN or inf; expected finite "
            f"values (check the sensor or the upstream computation that produced it)"
        )


class DomainError(HapticCodegenError, ValueError):
    """The inputs are finite but outside the model's domain (the result would be NaN or inf).

    Attributes:
        arguments: The inputs, by name.
    """

    def __init__(self, function: str, arguments: dict[str, object], hint: str) -> None:
        self.arguments = arguments
        shown = ", ".join(f"{name}={_brief(value)}" for name, value in arguments.items())
        super().__init__(f"{function}: no finite result for {shown}: {hint}")


def _brief(value: object, limit: int = 240) -> str:
    """A value as written, cut at ``limit`` characters.

    A scan's per-step tables are long; the whole value stays in ``DomainError.arguments``.
    """
    text = str(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


class ConfigurationError(HapticCodegenError, ValueError):
    """A configuration value is out of its physical range.

    Attributes:
        field: Name of the offending field.
        value: Its value.
        expected: What the field accepts.
    """

    def __init__(self, field: str, value: object, expected: str) -> None:
        self.field, self.value, self.expected = field, value, expected
        super().__init__(f"configuration field '{field}' = {_plain(value)}: expected {expected}")


class NativeLibraryError(HapticCodegenError, RuntimeError):
    """The compiled library of the generated C is missing or cannot be loaded."""


class StaleBuildError(NativeLibraryError):
    """The compiled library was built from other generated sources than the manifest's."""


class CodegenError(HapticCodegenError, RuntimeError):
    """The code generator met a graph it cannot export."""
'''[1:]
