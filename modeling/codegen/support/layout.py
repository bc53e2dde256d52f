"""Template of ``generated/_layout.py``: named layouts of flat vectors (Field, Layout).

``make codegen`` writes it (with a GENERATED header); ``make check-generated`` checks it;
a user device package gets a copy with its imports pointed at the package.
"""

from __future__ import annotations

__all__ = ["LAYOUT"]

LAYOUT = r'''
"""Named layouts of flat vectors (a support module; the layouts themselves are in ``layouts``).

The generated functions take and return flat float64 vectors (a controller state, a gains
vector, a parameter vector). A :class:`Layout` names their entries: each :class:`Field` has a
name, a size, an SI unit and a description. ``make codegen`` writes every registered layout to
``haptic_codegen.generated.layouts``; the runtime and the tests pack and unpack by name only,
so reordering a layout in ``modeling`` can never silently corrupt a caller. Imports no CasADi.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError

__all__ = ["Field", "Layout"]


@dataclass(frozen=True)
class Field:
    """One named entry (or block of ``size`` entries) of a vector.

    Attributes:
        name: Name, with the unit in it where it helps (``observer_gain_radps``).
        size: Number of entries (>= 1).
        unit: SI unit of the entries.
        description: One line: what the entries are, and their frame.
        minimum: Lower bound of every entry, or None for any finite value.
        strict: True when the bound is exclusive (> minimum), else inclusive (>=).
        at_most: Name of a size-1 field this one may not exceed (a centre of mass within
            its link), or None.
    """

    name: str
    size: int
    unit: str
    description: str
    minimum: float | None = None
    strict: bool = False
    at_most: str | None = None

    def expected(self) -> str:
        """The accepted range, for messages."""
        bound = "a finite value" if self.minimum is None else (
            f"a finite value {'>' if self.strict else '>='} {self.minimum:g} {self.unit}")
        limit = f", at most {self.at_most}" if self.at_most else ""
        return f"{bound}{limit} ({self.description})"


@dataclass(frozen=True)
class Layout:
    """The order and meaning of a flat vector's entries.

    Attributes:
        name: ``<system>.<vector>``, e.g. ``"pantograph.control_state"``.
        fields: The fields, in vector order.
    """

    name: str
    fields: tuple[Field, ...]

    def __post_init__(self) -> None:
        """Refuse duplicate names and empty fields."""
        names = [field.name for field in self.fields]
        if len(set(names)) != len(names) or any(field.size < 1 for field in self.fields):
            raise ConfigurationError(f"{self.name}.fields", names,
                                     "distinct names, each of size >= 1")

    @property
    def size(self) -> int:
        """Length of the vector."""
        return sum(field.size for field in self.fields)

    @property
    def names(self) -> tuple[str, ...]:
        """Field names, in vector order."""
        return tuple(field.name for field in self.fields)

    def __iter__(self) -> Iterator[Field]:
        """The fields, in vector order."""
        return iter(self.fields)

    def field(self, name: str) -> Field:
        """The field ``name``.

        Raises:
            KeyError: no such field (the message lists the layout's fields).
        """
        for field in self.fields:
            if field.name == name:
                return field
        raise KeyError(f"{self.name} has no field '{name}'; fields: {', '.join(self.names)}")

    def slices(self) -> dict[str, slice]:
        """Field name -> slice of the vector."""
        result, start = {}, 0
        for field in self.fields:
            result[field.name] = slice(start, start + field.size)
            start += field.size
        return result

    def slice(self, name: str) -> slice:
        """The slice of field ``name``."""
        self.field(name)
        return self.slices()[name]

    def index(self, name: str) -> int:
        """The index of a field of size 1."""
        part = self.slice(name)
        if part.stop - part.start != 1:
            raise KeyError(f"{self.name}.{name} has {part.stop - part.start} entries; use slice()")
        return part.start

    def get(self, vector: np.ndarray, name: str) -> np.ndarray | float:
        """Field ``name`` of ``vector``: a float for a size-1 field, else a view."""
        part = self.slice(name)
        values = self._checked(vector)[part]
        return float(values[0]) if part.stop - part.start == 1 else values

    def unpack(self, vector: np.ndarray) -> dict[str, np.ndarray | float]:
        """Every field of ``vector`` by name (floats for size-1 fields, copies otherwise)."""
        checked = self._checked(vector)
        return {name: (float(checked[part][0]) if part.stop - part.start == 1
                       else checked[part].copy()) for name, part in self.slices().items()}

    def pack(self, values: Mapping[str, object] | None = None, **named: object) -> np.ndarray:
        """A (size,) float64 vector from every field's value, by name.

        Args:
            values: Field name -> value (a float, or an array of the field's size).
            named: The same, as keywords (merged with ``values``).

        Raises:
            ConfigurationError: a field is missing, unknown, or of the wrong size.
        """
        given = {**(values or {}), **named}
        missing = [name for name in self.names if name not in given]
        unknown = sorted(set(given) - set(self.names))
        if missing or unknown:
            raise ConfigurationError(self.name, sorted(given),
                                     f"exactly the fields {list(self.names)} (missing "
                                     f"{missing}, unknown {unknown})")
        vector = np.empty(self.size)
        for name, part in self.slices().items():
            entries = np.asarray(given[name], dtype=np.float64).ravel()
            if entries.size != part.stop - part.start:
                raise ConfigurationError(f"{self.name}.{name}", given[name],
                                         f"{part.stop - part.start} entries")
            vector[part] = entries
        return vector

    def validate(self, vector: np.ndarray) -> None:
        """Refuse a vector with an entry outside its field's range, naming the field.

        Raises:
            InputShapeError: the vector has another length.
            ConfigurationError: an entry is not finite, below its field's minimum, or above
                the field named by ``at_most``; the message names the field and its range.
        """
        values = self.unpack(np.asarray(vector, dtype=np.float64))
        for field in self.fields:
            entries = np.atleast_1d(values[field.name])
            low = field.minimum
            bad = ~np.isfinite(entries)
            if low is not None:
                bad |= (entries <= low) if field.strict else (entries < low)
            if field.at_most is not None:
                bad |= entries > values[field.at_most]
            if np.any(bad):
                shown = values[field.name]
                raise ConfigurationError(field.name, shown, field.expected())

    def _checked(self, vector: np.ndarray) -> np.ndarray:
        array = np.asarray(vector)
        if array.shape != (self.size,):
            raise InputShapeError(self.name, "vector", array.shape, (self.size,))
        return array
'''[1:]
