"""Fault injection for the simulated Pantograph hardware (docs/hardware.md#pantograph and #safety).

A :class:`FaultSchedule` lists :class:`Fault` windows; every simulated device owns a
:class:`SampleStream` that numbers its samples and applies the faults active at the instant of
each read or write. The watchdog of docs/hardware.md#safety then sees what it would see on the
bench:

* ``STALE``: the device returns its previous sample unchanged (value, ``time_s``, ``sequence``
  and ``valid``), so the data age grows and the sequence does not advance;
* ``DROPOUT``: no new sample; the previous one is returned with ``valid=False``;
* ``NAN``: the value is NaN;
* ``GLITCH``: ``magnitude`` (in the device's own units: counts, V, A, N m, N) is added;
* ``SATURATION``: the value is clipped to ``[-magnitude, +magnitude]``.

``STALE`` takes precedence over ``DROPOUT``, and both over the value faults, which are applied
in the order GLITCH (all of them, summed), SATURATION, NAN.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace
from enum import Enum
from typing import Generic, TypeVar, cast

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError, NonFiniteInputError

__all__ = ["Fault", "FaultKind", "FaultSchedule", "Sample", "SampleStream"]

V = TypeVar("V", float, np.ndarray)


class FaultKind(Enum):
    """The kinds of injected fault (semantics in the module docstring)."""

    STALE = "stale"
    NAN = "nan"
    DROPOUT = "dropout"
    GLITCH = "glitch"
    SATURATION = "saturation"


@dataclass(frozen=True)
class Fault:
    """One fault, active for ``start_s <= t < end_s``.

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    kind: FaultKind
    start_s: float  # [s] first instant of the window (inclusive)
    end_s: float  # [s] end of the window (exclusive); math.inf for a permanent fault
    magnitude: float = 0.0  # [device units] GLITCH offset; SATURATION clip level (>= 0)
    channel: int | None = None  # index into the device's value; None = every channel

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        if not isinstance(self.kind, FaultKind):
            raise ConfigurationError("kind", self.kind, "a FaultKind member")
        if not math.isfinite(self.start_s):
            raise ConfigurationError("start_s", self.start_s, "a finite time in s")
        if math.isnan(self.end_s) or self.end_s <= self.start_s:
            raise ConfigurationError("end_s", self.end_s, f"> start_s = {self.start_s} s")
        if not math.isfinite(self.magnitude):
            raise ConfigurationError("magnitude", self.magnitude, "a finite number")
        if self.kind is FaultKind.SATURATION and self.magnitude < 0.0:
            raise ConfigurationError(
                "magnitude", self.magnitude, ">= 0 (the clip level of a SATURATION fault)"
            )
        if self.channel is not None and (
            isinstance(self.channel, bool) or not isinstance(self.channel, int)
            or self.channel < 0
        ):
            raise ConfigurationError("channel", self.channel, "None or an integer >= 0")

    def is_active(self, time_s: float) -> bool:
        """Whether the fault is active at ``time_s`` [s]."""
        return self.start_s <= time_s < self.end_s


@dataclass(frozen=True, init=False)
class FaultSchedule:
    """The faults injected into one device (or shared by several).

    Args:
        faults: The faults, in any order; overlapping windows are allowed.
    """

    faults: tuple[Fault, ...]

    def __init__(self, faults: Iterable[Fault] = ()) -> None:
        items = tuple(faults)
        for index, fault in enumerate(items):
            if not isinstance(fault, Fault):
                raise ConfigurationError(f"faults[{index}]", fault, "a Fault")
        object.__setattr__(self, "faults", items)

    def active(self, time_s: float) -> list[Fault]:
        """The faults active at ``time_s`` [s], in schedule order."""
        return [fault for fault in self.faults if fault.is_active(time_s)]


@dataclass(frozen=True, eq=False)
class Sample(Generic[V]):
    """One reading (or one applied output) of a device.

    Compared by identity: a STALE read returns the very same object as the read before.
    A vector value is a read-only ``(channels,)`` float64 array.
    """

    value: V  # [device units] float, or (channels,) array; NaN under a NAN fault
    time_s: float  # [s] instant the value was taken; -inf before the first fresh sample
    sequence: int  # +1 on every fresh sample; 0 before the first one
    valid: bool = True  # False under DROPOUT (and before the first fresh sample)
    clipped: bool = False  # True when the device's own range limit clipped the value


class SampleStream(Generic[V]):
    """Sequence numbering and fault application for the samples of one device.

    Args:
        schedule: The injected faults, or None for a fault-free device.
        channels: Number of channels of the device's value (1 for a float value). Each
            fault's ``channel`` must be below it.

    Raises:
        ConfigurationError: a fault addresses a channel the device does not have.
    """

    def __init__(self, schedule: FaultSchedule | None, channels: int = 1) -> None:
        self.schedule = schedule if schedule is not None else FaultSchedule()
        for index, fault in enumerate(self.schedule.faults):
            if fault.channel is not None and fault.channel >= channels:
                raise ConfigurationError(
                    f"faults[{index}].channel", fault.channel,
                    f"a channel index < {channels} (this device has {channels} channel(s))",
                )
        self._last: Sample[V] | None = None

    @property
    def last(self) -> Sample[V] | None:
        """The sample returned by the latest :meth:`publish`, or None before the first."""
        return self._last

    def reset(self) -> None:
        """Forget the previous sample (the next fresh one has ``sequence`` 1)."""
        self._last = None

    def publish(self, value: V, time_s: float, clipped: bool = False) -> Sample[V]:
        """Turn a fresh device value into the sample a driver would get at ``time_s``.

        Args:
            value: The fault-free value [device units]: a float, or a (channels,) array.
            time_s: Instant of the read or write [s].
            clipped: Whether the device's own range limit clipped ``value``.

        Returns:
            The sample after the faults active at ``time_s`` (see the module docstring).

        Raises:
            NonFiniteInputError: ``time_s`` is NaN or infinite (it would blind a watchdog).
        """
        if not math.isfinite(time_s):
            raise NonFiniteInputError("SampleStream.publish", "time_s", time_s)
        if not self.schedule.faults:  # fast path of a fault-free device (the hot loop)
            sequence = 1 if self._last is None else self._last.sequence + 1
            fresh = value if isinstance(value, float) else self._like(
                value, np.array(value, dtype=np.float64, ndmin=1))
            self._last = Sample(fresh, time_s, sequence, True, clipped)
            return self._last
        kinds = {fault.kind for fault in self.schedule.active(time_s)}
        if kinds & {FaultKind.STALE, FaultKind.DROPOUT}:
            previous = self._last if self._last is not None else self._no_data(value)
            if FaultKind.STALE not in kinds:
                previous = replace(previous, valid=False)
            self._last = previous
            return previous
        sequence = 1 if self._last is None else self._last.sequence + 1
        self._last = Sample(self._faulted(value, time_s), time_s, sequence, True, clipped)
        return self._last

    def _faulted(self, value: V, time_s: float) -> V:
        """``value`` after the GLITCH, SATURATION and NAN faults active at ``time_s``."""
        array = np.array(value, dtype=np.float64, ndmin=1)
        active = self.schedule.active(time_s)
        for kind in (FaultKind.GLITCH, FaultKind.SATURATION, FaultKind.NAN):
            for fault in (f for f in active if f.kind is kind):
                where = slice(None) if fault.channel is None else fault.channel
                if kind is FaultKind.GLITCH:
                    array[where] += fault.magnitude
                elif kind is FaultKind.SATURATION:
                    array[where] = np.clip(array[where], -fault.magnitude, fault.magnitude)
                else:
                    array[where] = np.nan
        return self._like(value, array)

    def _no_data(self, value: V) -> Sample[V]:
        """The invalid sample returned before the first fresh one (NaN, age infinite)."""
        array = np.full(np.shape(value) or (1,), np.nan)
        return Sample(self._like(value, array), -math.inf, 0, False)

    @staticmethod
    def _like(template: V, array: np.ndarray) -> V:
        """``array`` as a float if ``template`` is a float, else as a read-only array."""
        if isinstance(template, float):
            return cast(V, float(array[0]))
        array.flags.writeable = False
        return cast(V, array)
