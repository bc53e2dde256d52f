"""Simulated marker-based motion capture (Qualisys-like).

See docs/models.md#operator, docs/hardware.md#safety.

Paper T (section V-A) tracks the operator with Qualisys: one marker on each thimble (thumb and
index fingertips) and four on the back of the hand, at 0.1 kHz. docs/models.md#operator asks
for 100 Hz, 6-10 ms latency, 0.1-0.3 mm noise and marker dropouts; docs/hardware.md#safety
for "motion-capture dropout -> hold, then stop commanding after a timeout".

:class:`MotionCapture` is driven by the simulation with the TRUE marker positions at any rate
(1 kHz typically) and models the signal chain of one camera system:

* capture: frame k is exposed at t_k = t_0 + k / rate (t_0 = the first call's time); its true
  positions are interpolated linearly between the two simulation samples around t_k;
* noise: i.i.d. Gaussian, ``noise_std_m`` per coordinate, from a seeded numpy Generator;
* dropouts: per marker, (a) random occlusions, a two-state Markov chain sampled per frame
  (onset probability rate dt per visible frame, end probability dt / duration per lost
  frame, both capped at 1), so that onsets arrive at ``dropout_rate_hz`` per second of
  visible time and last ``dropout_mean_duration_s`` on average (geometric, at least one
  frame), and (b) scheduled windows: the ``DROPOUT`` faults of
  a :class:`~haptic_codegen.runtime.core.faults.FaultSchedule` (``channel`` = marker index,
  None = all),
  active at the capture instant. A lost marker reads NaN with ``valid`` False;
* hand-back rigid body (``track_hand``, off by default): the four hand-back markers of paper
  T section V-A give the pose (p_b, R_b) of frame {b} (paper T Fig. 3), interpolated between
  simulation samples like the positions (the rotation along the geodesic), with noise
  ``noise_std_m`` on p_b and a rotation exp(S(n)) R_b, n ~ N(0, sigma^2 I) per axis,
  sigma = ``orientation_noise_std_rad``; the rigid body is not occluded (ASSUMED: four
  markers, a lost one is bridged by the other three). Its noise is drawn after the markers'
  so that a run without it draws the same numbers as before;
* latency: a delay line: frame k is delivered by the first call with time >= t_k + latency.
  The frame keeps its capture timestamp (as Qualisys reports it) and its delivery time. With a
  simulation step h, the delivery is late by less than h (call at >= 1 kHz for a 1 ms
  resolution).

Its dropout policy (hold, then stop commanding) is
:class:`~haptic_codegen.runtime.team.operator.dropout.HoldThenStop`.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.errors import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.faults import FaultKind, FaultSchedule
from haptic_codegen.runtime.core.validation import require
from haptic_codegen.runtime.team.rotations import rotation_from_vector, rotation_vector

__all__ = [
    "HAND_ORIENTATION_NOISE_STD_RAD",
    "HandPose",
    "MocapConfig",
    "MocapFrame",
    "MotionCapture",
]

_TIME_TOLERANCE_S = 1e-9  # [s] slack when comparing a call's time with a frame instant
#: Orientation noise of the hand-back rigid body [rad] (ASSUMED, docs/models.md#operator):
#: sigma_p / (rho sqrt(n / 2)) for n = 4 markers at rho = 50 mm from their centroid with
#: sigma_p = 0.2 mm, the least-squares attitude error of a rigid marker cluster.
HAND_ORIENTATION_NOISE_STD_RAD = 0.2e-3 / (0.05 * math.sqrt(2.0))


def _frozen(array: np.ndarray) -> np.ndarray:
    """``array`` made read-only (returned for chaining)."""
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class MocapConfig:
    """The simulated motion-capture system (docs/models.md#operator; paper T section V-A).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    marker_names: tuple[str, ...] = ("thumb", "index")  # thimble markers, paper T section V-A
    # [Hz] frame rate: "0.1 kHz", paper T section V-A; docs/models.md#operator
    rate_hz: float = 100.0
    latency_s: float = 0.008  # [s] capture-to-delivery delay; docs/models.md#operator: 6-10 ms
    noise_std_m: float = 0.0002  # [m] per coordinate; docs/models.md#operator: 0.1-0.3 mm
    dropout_rate_hz: float = 0.0  # [1/s] random dropout onsets per marker; 0 = none
    dropout_mean_duration_s: float = 0.05  # [s] mean random dropout length (ASSUMED)
    seed: int = 0  # seed of the noise and dropout generator
    track_hand: bool = False  # also track the hand-back rigid body's pose (paper T eq. 17)
    # [rad] per axis, the hand-back body's attitude noise (ASSUMED, module constant)
    orientation_noise_std_rad: float = HAND_ORIENTATION_NOISE_STD_RAD

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        names = self.marker_names
        if not (isinstance(names, tuple) and names and all(isinstance(n, str) for n in names)
                and len(set(names)) == len(names)):
            raise ConfigurationError("marker_names", names,
                                     "a non-empty tuple of distinct marker names (str)")
        require("rate_hz", self.rate_hz, self.rate_hz > 0.0, "> 0 Hz (Qualisys: 100 Hz)")
        require("latency_s", self.latency_s, 0.0 <= self.latency_s <= 1.0,
                 "in [0, 1] s (docs/models.md#operator: 6-10 ms)")
        require("noise_std_m", self.noise_std_m, self.noise_std_m >= 0.0,
                 ">= 0 m (docs/models.md#operator: 0.1-0.3 mm)")
        require("dropout_rate_hz", self.dropout_rate_hz, self.dropout_rate_hz >= 0.0,
                 ">= 0 onsets per second")
        require("dropout_mean_duration_s", self.dropout_mean_duration_s,
                 self.dropout_mean_duration_s > 0.0, "> 0 s")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigurationError("seed", self.seed, "an integer >= 0")
        require("orientation_noise_std_rad", self.orientation_noise_std_rad,
                0.0 <= self.orientation_noise_std_rad <= 0.1,
                "in [0, 0.1] rad (a rigid marker cluster: ~3 mrad)")

    @property
    def period_s(self) -> float:
        """Frame period 1 / rate_hz [s]."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, eq=False)
class HandPose:
    """The pose of the hand-back frame {b} (paper T Fig. 3), world (arrays read-only).

    Attributes:
        position: p_b (3,) [m].
        rotation: R_b (3, 3), the columns of {b} in world components.
    """

    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True, eq=False)
class MocapFrame:
    """One delivered motion-capture frame (arrays are read-only).

    Attributes:
        sequence: Frame number, 1 for the first captured frame, +1 per frame.
        time_s: Capture (exposure) instant t_k [s], the timestamp the system reports.
        delivered_s: Instant the frame reached the consumer [s], >= time_s + latency.
        positions: (markers, 3) measured positions, world frame [m]; NaN rows where invalid.
        valid: (markers,) bool, False for a marker lost in this frame.
        hand: The measured hand-back pose, or None (not tracked).
    """

    sequence: int
    time_s: float
    delivered_s: float
    positions: np.ndarray
    valid: np.ndarray
    hand: HandPose | None = None


class MotionCapture:
    """Qualisys-like motion capture: capture, noise, dropouts, latency (see the module doc).

    Args:
        config: The system; default 2 markers, 100 Hz, 8 ms, 0.2 mm, no random dropouts.
        schedule: Scheduled marker dropouts: ``FaultKind.DROPOUT`` faults whose ``channel`` is
            a marker index (None = every marker); None for no scheduled dropouts.

    Attributes:
        counts: Event counters: ``frames`` captured, ``marker_dropouts`` (a marker turning
            invalid, random or scheduled), ``random_dropouts`` (onsets of random occlusions),
            ``invalid_marker_samples`` (marker-frames lost).

    Raises:
        ConfigurationError: a fault of another kind than DROPOUT, or on a marker index the
            configuration does not have.
    """

    def __init__(self, config: MocapConfig | None = None,
                 schedule: FaultSchedule | None = None) -> None:
        self.config = config if config is not None else MocapConfig()
        self.schedule = schedule if schedule is not None else FaultSchedule()
        markers = len(self.config.marker_names)
        for index, fault in enumerate(self.schedule.faults):
            if fault.kind is not FaultKind.DROPOUT:
                raise ConfigurationError(f"faults[{index}].kind", fault.kind,
                                         "FaultKind.DROPOUT (the only motion-capture fault)")
            if fault.channel is not None and fault.channel >= markers:
                raise ConfigurationError(f"faults[{index}].channel", fault.channel,
                                         f"a marker index < {markers}, or None for all")
        self._rng = np.random.default_rng(self.config.seed)
        self.counts: dict[str, int] = dict.fromkeys(
            ("frames", "marker_dropouts", "random_dropouts", "invalid_marker_samples"), 0)
        self._start_s: float | None = None
        self._previous: tuple[float, np.ndarray] | None = None
        self._previous_hand: HandPose | None = None
        self._next_index = 0
        self._occluded = np.zeros(markers, dtype=bool)
        self._was_valid = np.ones(markers, dtype=bool)
        self._pending: deque[MocapFrame] = deque()

    @property
    def markers(self) -> int:
        """Number of markers."""
        return len(self.config.marker_names)

    def step(self, time_s: float, true_positions: np.ndarray,
             true_hand: HandPose | None = None) -> tuple[MocapFrame, ...]:
        """Advance to ``time_s`` with the true marker positions; return the delivered frames.

        Args:
            time_s: Simulation time [s], non-decreasing between calls.
            true_positions: (markers, 3) true positions at ``time_s``, world frame [m].
            true_hand: True hand-back pose at ``time_s`` (required when ``track_hand``,
                else ignored).

        Returns:
            The frames delivered at this call, oldest first (usually none or one).

        Raises:
            NonFiniteInputError: ``time_s`` or ``true_positions`` not finite.
            InputShapeError: ``true_positions`` not of shape (markers, 3).
            ConfigurationError: ``time_s`` earlier than the previous call's.
        """
        if not math.isfinite(time_s):
            raise NonFiniteInputError("MotionCapture.step", "time_s", time_s)
        truth = np.array(true_positions, dtype=np.float64)
        if truth.shape != (self.markers, 3):
            raise InputShapeError("MotionCapture.step", "true_positions", truth.shape,
                                  (self.markers, 3))
        if not np.all(np.isfinite(truth)):
            raise NonFiniteInputError("MotionCapture.step", "true_positions", truth)
        if self._previous is not None and time_s < self._previous[0]:
            raise ConfigurationError("time_s", time_s,
                                     f">= the previous call's time {self._previous[0]} s")
        hand = self._hand_argument(true_hand) if self.config.track_hand else None
        if self._start_s is None:
            self._start_s = time_s
        self._capture_due(self._start_s, time_s, truth, hand)
        self._previous = (time_s, truth)
        self._previous_hand = hand
        delivered = []
        while self._pending and self._pending[0].delivered_s <= time_s + _TIME_TOLERANCE_S:
            frame = self._pending.popleft()
            delivered.append(MocapFrame(frame.sequence, frame.time_s, time_s, frame.positions,
                                        frame.valid, frame.hand))
        return tuple(delivered)

    @staticmethod
    def _hand_argument(hand: HandPose | None) -> HandPose:
        """``hand`` checked: finite, p_b (3,), R_b (3, 3) orthonormal."""
        if hand is None:
            raise ConfigurationError("true_hand", None,
                                     "the hand-back pose (HandPose) when track_hand is set")
        position = np.array(hand.position, dtype=np.float64)
        rotation = np.array(hand.rotation, dtype=np.float64)
        for name, value, shape in (("position", position, (3,)), ("rotation", rotation, (3, 3))):
            if value.shape != shape:
                raise InputShapeError("MotionCapture.step", f"true_hand.{name}", value.shape,
                                      shape)
            if not np.all(np.isfinite(value)):
                raise NonFiniteInputError("MotionCapture.step", f"true_hand.{name}", value)
        if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9):
            raise ConfigurationError("true_hand.rotation", rotation.round(6).tolist(),
                                     "an orthonormal matrix (R^T R = I)")
        return HandPose(position, rotation)

    def _capture_due(self, start_s: float, time_s: float, truth: np.ndarray,
                     hand: HandPose | None) -> None:
        """Capture every frame whose instant t_k = start + k / rate <= ``time_s``."""
        while True:
            capture_s = start_s + self._next_index * self.config.period_s
            if capture_s > time_s + _TIME_TOLERANCE_S:
                return
            hand_now = hand
            if self._previous is None or time_s - self._previous[0] <= _TIME_TOLERANCE_S:
                position = truth
            else:
                before_s, before = self._previous
                weight = min(max((capture_s - before_s) / (time_s - before_s), 0.0), 1.0)
                position = before + weight * (truth - before)
                if hand is not None and self._previous_hand is not None:
                    old = self._previous_hand
                    turn = rotation_vector(hand.rotation @ old.rotation.T)
                    hand_now = HandPose(old.position + weight * (hand.position - old.position),
                                        rotation_from_vector(weight * turn) @ old.rotation)
            self._next_index += 1
            frame = self._measure(self._next_index, capture_s, position)
            if hand_now is not None:
                frame = MocapFrame(frame.sequence, frame.time_s, frame.delivered_s,
                                   frame.positions, frame.valid, self._measure_hand(hand_now))
            self._pending.append(frame)

    def _measure_hand(self, truth: HandPose) -> HandPose:
        """The hand-back pose with its noise (module docstring)."""
        config = self.config
        position = truth.position + self._rng.normal(0.0, config.noise_std_m, 3)
        tilt = self._rng.normal(0.0, config.orientation_noise_std_rad, 3)
        return HandPose(_frozen(position), _frozen(rotation_from_vector(tilt) @ truth.rotation))

    def _measure(self, sequence: int, capture_s: float, truth: np.ndarray) -> MocapFrame:
        """Noise and dropouts of one frame captured at ``capture_s`` [s]."""
        config = self.config
        period = config.period_s
        draws = self._rng.random(self.markers)
        start = min(config.dropout_rate_hz * period, 1.0)
        end = min(period / config.dropout_mean_duration_s, 1.0)
        onsets = ~self._occluded & (draws < start)
        self._occluded = np.where(self._occluded, draws >= end, onsets)
        self.counts["random_dropouts"] += int(np.count_nonzero(onsets))
        valid = ~self._occluded
        for fault in self.schedule.active(capture_s):
            valid[slice(None) if fault.channel is None else fault.channel] = False
        measured = truth + self._rng.normal(0.0, config.noise_std_m, truth.shape)
        measured[~valid] = np.nan
        self.counts["frames"] += 1
        self.counts["marker_dropouts"] += int(np.count_nonzero(self._was_valid & ~valid))
        self.counts["invalid_marker_samples"] += int(np.count_nonzero(~valid))
        self._was_valid = valid.copy()
        return MocapFrame(sequence, capture_s, capture_s + config.latency_s, _frozen(measured),
                          _frozen(valid))
