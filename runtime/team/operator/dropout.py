"""The operator-side dropout policy of docs/hardware.md#safety: hold, then stop commanding.

See docs/models.md#operator, docs/hardware.md#safety.

:class:`HoldThenStop` holds a lost marker's last valid position (from the frames of
:class:`~haptic_codegen.runtime.team.operator.mocap.MotionCapture`); once any marker's held
value is older than ``timeout_s`` (100 ms by default) it reports "stop commanding" until every
marker is valid again. It counts the events.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.errors import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.validation import require
from haptic_codegen.runtime.team.operator.mocap import (
    _TIME_TOLERANCE_S,
    HandPose,
    MocapFrame,
    _frozen,
)

# ------------------------------------------------------------------------ hold-then-stop

__all__ = ["HeldFrame", "HoldConfig", "HoldThenStop"]


@dataclass(frozen=True)
class HoldConfig:
    """The dropout policy of docs/hardware.md#safety ("hold, then stop commanding after a timeout").

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    # [s] age of a held marker beyond which commanding stops (docs/hardware.md#safety)
    timeout_s: float = 0.1

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require("timeout_s", self.timeout_s, self.timeout_s > 0.0, "> 0 s (e.g. 0.1 s)")


@dataclass(frozen=True, eq=False)
class HeldFrame:
    """The policy's view of the operator after the latest frame (arrays are read-only).

    Attributes:
        time_s: Capture instant of the latest frame [s] (-inf before the first).
        positions: (markers, 3) last valid position of each marker, world [m]; NaN for a
            marker never seen.
        fresh: Every marker is valid in the latest frame (the command mapping may
            differentiate it).
        held: (markers,) bool, the marker's position is held from an earlier frame.
        age_s: (markers,) evaluation time minus the capture time of each position [s]
            (inf for a marker never seen).
        commanding: Every marker seen and no age beyond the timeout: the operator may
            command the team. False = "stop commanding" (docs/hardware.md#safety).
        hand: The latest measured hand-back pose, or None (not tracked).
    """

    time_s: float
    positions: np.ndarray
    fresh: bool
    held: np.ndarray
    age_s: np.ndarray
    commanding: bool
    hand: HandPose | None = None


class HoldThenStop:
    """Hold the last valid marker positions on dropout; stop commanding after a timeout.

    Args:
        markers: Number of markers (all are required for commanding).
        config: The timeout; default 100 ms.

    Attributes:
        counts: ``holds`` (episodes in which some marker is held; one per episode),
            ``held_frames`` (frames with a held marker), ``stops`` (commanding -> stopped
            transitions, the docs/hardware.md#safety fault), ``resumes`` (stopped -> commanding
            after a stop).

    Raises:
        ConfigurationError: ``markers`` not an integer >= 1.
    """

    def __init__(self, markers: int, config: HoldConfig | None = None) -> None:
        if isinstance(markers, bool) or not isinstance(markers, int) or markers < 1:
            raise ConfigurationError("markers", markers, "an integer >= 1")
        self.config = config if config is not None else HoldConfig()
        self._positions = np.full((markers, 3), np.nan)
        self._seen_s = np.full(markers, -math.inf)  # capture time of each held position
        self._frame_s = -math.inf
        self._fresh = False
        self._held = np.zeros(markers, dtype=bool)
        self._commanding = False
        self._ever_commanded = False
        self._hand: HandPose | None = None
        self.counts: dict[str, int] = dict.fromkeys(("holds", "held_frames", "stops",
                                                     "resumes"), 0)

    @property
    def commanding(self) -> bool:
        """The latest decision (False before the first complete frame)."""
        return self._commanding

    def update(self, frame: MocapFrame) -> HeldFrame:
        """Take a delivered frame and decide at its delivery time.

        Args:
            frame: The frame, with ``markers`` rows.

        Returns:
            The held positions and the decision at ``frame.delivered_s``.

        Raises:
            InputShapeError: the frame has another number of markers.
        """
        markers = len(self._seen_s)
        if frame.positions.shape != (markers, 3) or frame.valid.shape != (markers,):
            raise InputShapeError("HoldThenStop.update", "frame", frame.positions.shape,
                                  (markers, 3))
        valid = np.asarray(frame.valid, dtype=bool)
        self._positions[valid] = frame.positions[valid]
        self._seen_s[valid] = frame.time_s
        was_held = bool(self._held.any())
        self._held = ~valid & np.isfinite(self._seen_s)
        if self._held.any():
            self.counts["held_frames"] += 1
            if not was_held:
                self.counts["holds"] += 1
        self._frame_s = frame.time_s
        self._fresh = bool(valid.all())
        if frame.hand is not None:
            self._hand = frame.hand
        return self._decide(frame.delivered_s)

    def poll(self, time_s: float) -> HeldFrame:
        """Re-evaluate the timeout at ``time_s`` [s] without a new frame (frames stopped)."""
        if not math.isfinite(time_s):
            raise NonFiniteInputError("HoldThenStop.poll", "time_s", time_s)
        self._fresh = False
        return self._decide(time_s)

    def _decide(self, now_s: float) -> HeldFrame:
        age = now_s - self._seen_s
        commanding = bool(np.all(np.isfinite(age)) and np.max(age) <= self.config.timeout_s
                          + _TIME_TOLERANCE_S)
        if self._commanding and not commanding:
            self.counts["stops"] += 1
        elif commanding and not self._commanding and self._ever_commanded:
            self.counts["resumes"] += 1
        self._commanding = commanding
        self._ever_commanded |= commanding
        return HeldFrame(self._frame_s, _frozen(self._positions.copy()), self._fresh,
                         _frozen(self._held.copy()), _frozen(age), commanding, self._hand)
