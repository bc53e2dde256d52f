"""Validation of configuration values: the one set of checks every runtime dataclass uses.

Each check raises :class:`~haptic_codegen.runtime.core.errors.ConfigurationError` naming the
field, its value and what was expected; none uses ``assert`` (it vanishes under ``python -O``).
"""

from __future__ import annotations

import math

from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = ["require", "require_above", "require_int"]


def require(name: str, value: object, ok: bool, expected: str) -> None:
    """Refuse ``value`` unless it is a finite real number (not a bool) and ``ok`` holds.

    Args:
        name: Field name, as the user spells it (e.g. ``"observer_gain_radps"``).
        value: The value given.
        ok: The field's own condition, already evaluated (e.g. ``value > 0``).
        expected: What the field accepts, for the message (e.g. ``"> 0 rad/s"``).

    Raises:
        ConfigurationError: a bool, a non-number, NaN or inf, or ``ok`` false.
    """
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and ok):
        raise ConfigurationError(name, value, expected)


def require_above(name: str, value: object, minimum: float = 0.0, strict: bool = True) -> None:
    """Refuse ``value`` unless it is a finite number > ``minimum`` (>= if not ``strict``).

    Raises:
        ConfigurationError: naming ``name``.
    """
    finite = (not isinstance(value, bool) and isinstance(value, int | float)
              and math.isfinite(value))
    above = finite and (value > minimum if strict else value >= minimum)  # type: ignore[operator]
    require(name, value, bool(above), f"a finite value {'>' if strict else '>='} {minimum}")


def require_int(name: str, value: object, low: int, high: int) -> None:
    """Refuse ``value`` unless it is an int (not a bool) in [``low``, ``high``].

    Raises:
        ConfigurationError: naming ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigurationError(name, value, f"an integer in [{low}, {high}]")
