"""The wireless link from the master to a thimble (paper T section V-A: a Raspberry Pi, 0.1 kHz).

See docs/hardware.md#safety.

Commands travel in fixed transmission slots (100 Hz), with latency, jitter, seeded Bernoulli
packet loss and scheduled outages; the receiver keeps the newest packet. ASSUMED (no values
in the paper): latency 15 ms, loss 2 %.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError, NonFiniteInputError
from haptic_codegen.runtime.core.faults import FaultKind, FaultSchedule
from haptic_codegen.runtime.core.validation import require

__all__ = ["LinkConfig", "Packet", "WirelessLink", "finite_time"]

T = TypeVar("T")


def finite_time(function: str, value: float) -> float:
    """``value`` [s] as a float, or NonFiniteInputError naming ``function``'s ``time_s``."""
    number = float(value)
    if not math.isfinite(number):
        raise NonFiniteInputError(function, "time_s", value)
    return number


@dataclass(frozen=True)
class LinkConfig:
    """The wireless link to a thimble (paper T section V-A: Raspberry Pi, 0.1 kHz).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    rate_hz: float = 100.0  # [Hz] packet slots, paper T section V-A ("0.1 kHz")
    latency_s: float = 0.015  # [s] one-way delay (ASSUMED; 10-20 ms typical for Wi-Fi)
    jitter_s: float = 0.0  # [s] extra uniform delay in [0, jitter_s] per packet
    loss_probability: float = 0.02  # [1] Bernoulli loss per packet (ASSUMED)
    seed: int = 0  # seed of the loss and jitter generator

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require("rate_hz", self.rate_hz, self.rate_hz > 0.0, "> 0 Hz (paper T: 100 Hz)")
        require("latency_s", self.latency_s, 0.0 <= self.latency_s <= 1.0, "in [0, 1] s")
        require("jitter_s", self.jitter_s, 0.0 <= self.jitter_s <= 1.0, "in [0, 1] s")
        require("loss_probability", self.loss_probability,
                 0.0 <= self.loss_probability < 1.0, "in [0, 1)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigurationError("seed", self.seed, "an integer >= 0")


@dataclass(frozen=True, eq=False)
class Packet(Generic[T]):
    """One packet: ``sequence`` (1, 2, ...), ``sent_s`` and ``arrival_s`` [s], ``payload``."""

    sequence: int
    sent_s: float
    arrival_s: float
    payload: T


class WirelessLink(Generic[T]):
    """A lossy, delayed link with fixed transmission slots.

    :meth:`transmit` may be called at any rate with the latest payload; a packet leaves only
    at the slots t_0 + k / rate_hz (t_0 = the first call), it is lost with probability
    ``loss_probability`` or when a ``DROPOUT`` fault of ``schedule`` is active at its sending
    instant (an outage), else it arrives latency (+ jitter) later. :meth:`receive` returns the
    newest arrived packet; older packets arriving after a newer one are discarded.

    Args:
        config: The link; default 100 Hz, 15 ms, 2 % loss.
        schedule: Outage windows (``FaultKind.DROPOUT``, ``channel`` None), or None.

    Attributes:
        counts: ``sent``, ``lost`` (random), ``outage`` (lost to a scheduled outage),
            ``delivered``, ``reordered`` (discarded as older than a delivered one).

    Raises:
        ConfigurationError: a fault of another kind than DROPOUT.
    """

    def __init__(self, config: LinkConfig | None = None,
                 schedule: FaultSchedule | None = None) -> None:
        self.config = config if config is not None else LinkConfig()
        self.schedule = schedule if schedule is not None else FaultSchedule()
        for index, fault in enumerate(self.schedule.faults):
            if fault.kind is not FaultKind.DROPOUT:
                raise ConfigurationError(f"faults[{index}].kind", fault.kind,
                                         "FaultKind.DROPOUT (a link outage)")
        self._rng = np.random.default_rng(self.config.seed)
        self._start_s: float | None = None
        self._slot = 0
        self._sequence = 0
        self._in_flight: deque[Packet[T]] = deque()
        self._newest = 0
        self.counts: dict[str, int] = dict.fromkeys(
            ("sent", "lost", "outage", "delivered", "reordered"), 0)

    def transmit(self, time_s: float, payload: T) -> bool:
        """Offer ``payload`` at ``time_s`` [s]; send it if a slot is due.

        Returns:
            True when a packet left (it may still be lost on the way).
        """
        time_s = finite_time("WirelessLink.transmit", time_s)
        if self._start_s is None:
            self._start_s = time_s
        slot_s = self._start_s + self._slot / self.config.rate_hz
        if time_s < slot_s - 1e-9:
            return False
        self._slot = math.floor((time_s - self._start_s) * self.config.rate_hz + 1e-9) + 1
        self._sequence += 1
        self.counts["sent"] += 1
        draws = self._rng.random(2)
        if self.schedule.active(time_s):
            self.counts["outage"] += 1
            return True
        if draws[0] < self.config.loss_probability:
            self.counts["lost"] += 1
            return True
        arrival = time_s + self.config.latency_s + draws[1] * self.config.jitter_s
        self._in_flight.append(Packet(self._sequence, time_s, arrival, payload))
        return True

    def receive(self, time_s: float) -> Packet[T] | None:
        """The newest packet arrived by ``time_s`` [s] and not yet received, or None."""
        time_s = finite_time("WirelessLink.receive", time_s)
        newest: Packet[T] | None = None
        remaining: deque[Packet[T]] = deque()
        for packet in self._in_flight:
            if packet.arrival_s > time_s + 1e-12:
                remaining.append(packet)
            elif packet.sequence < self._newest:
                self.counts["reordered"] += 1
            elif newest is None or packet.sequence > newest.sequence:
                if newest is not None:
                    self.counts["reordered"] += 1
                newest = packet
        self._in_flight = remaining
        if newest is not None:
            self._newest = newest.sequence
            self.counts["delivered"] += 1
        return newest
