"""The wearable 3-DoF fingertip thimble: servos, cables, FSR 400, wireless link.

See docs/models.md#operator, docs/hardware.md#safety.

Paper T section V-A (Fig. 6): three motors pull three cables attached to the vertices of a
platform under the finger pad, giving roll, pitch and displacement; an FSR 400 measures the
pad contact force; a Raspberry Pi links the devices wirelessly at 0.1 kHz.

Frames. The kinematics (``haptic_codegen.generated.native.thimble``,
:mod:`haptic_codegen.modeling.thimble`) use the base
frame {b}: z from the base (nail side) through the finger towards the platform, x along the
finger; pose x = (roll, pitch, displacement), platform orientation R = R_y(pitch) R_x(roll),
displacement > 0 pulls the platform into the pad. Forces are given in the thimble frame {t}
of docs/models.md#allocator (at the FSR, point H of Fig. 6), z pushing INTO the pad: {t} is {b}
turned by pi
about x (x_t = x_b, y_t = -y_b, z_t = -z_b). The platform pushes the pad along
-R z_b, in {t}

    u_t(roll, pitch) = (-sin(pitch) cos(roll), -sin(roll), cos(roll) cos(pitch)),

and its tilt from z_t is acos(cos(roll) cos(pitch)) (:data:`TILT_MAX` = 30 deg).

Model of :class:`ThimbleDevice` (each piece configurable):

* link: commands travel over a :class:`WirelessLink` (100 Hz slots, latency, jitter, seeded
  Bernoulli packet loss, scheduled outages); the device keeps the newest packet;
* safety (docs/hardware.md#safety): when no packet arrived for ``link_timeout_s`` (100 ms), the
target becomes
  rest (the zero pose); counted once per loss episode; the next packet resumes;
* firmware: the received pose is saturated to the tilt and displacement range (counted);
* servos: position servos on the cable lengths l = cable_lengths(pose) with a slew limit
  |dl/dt| <= servo speed x spool radius (300 deg/s x 5 mm = 26.2 mm/s by default);
* actual pose: inverse_kinematics(actual lengths, previous pose) (8 Newton steps);
* pad: a spring of compliance k_t = 2 mm/N (paper T eq. 24, its [33]): normal contact force
  F_n = max(d - contact_offset, 0) / k_t; the rendered force in {t} is F_n u_t / u_t,z (the
  force along the platform normal whose normal part is F_n), so that the default mapping of
  :mod:`haptic_codegen.runtime.team.feedback_mapping` (tilt along the force, d = k_t F_z) renders
  the desired
  force exactly when nothing saturates;
* FSR 400 (:class:`ForceSensingResistor`): open below ~0.2 N, conductance proportional to
  F^0.9 above (R ~ F^-0.9), +-10 % hysteresis between loading and unloading.

The sensor uplink is not modelled (read :attr:`ThimbleState.fsr` at the device; wrap it in a
second :class:`WirelessLink` if the experiment needs its delay).

ASSUMPTIONS (no values in the paper): spool radius, link latency 15 ms, loss 2 %, contact
offset 0 (the platform touches the pad at rest), the FSR's reference resistance and the
width of its hysteresis transition.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from haptic_codegen.generated.exceptions import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.generated.native import thimble
from haptic_codegen.runtime.core.faults import FaultKind, FaultSchedule
from haptic_codegen.runtime.core.validation import require

__all__ = [
    "DISPLACEMENT_RANGE",
    "TILT_MAX",
    "ForceSensingResistor",
    "FsrConfig",
    "FsrReading",
    "LinkConfig",
    "Packet",
    "ThimbleDevice",
    "ThimbleDeviceConfig",
    "ThimbleState",
    "WirelessLink",
    "platform_push_direction",
    "pose_from_push_direction",
    "saturate_pose",
]

#: Largest platform tilt [rad] (30 deg, docs/models.md#operator;
#: ``haptic_codegen.generated.native.thimble.TILT_MAX``).
TILT_MAX: float = float(thimble.TILT_MAX[0])
#: Displacement range [m] (0 to 8 mm,
#: ``haptic_codegen.generated.native.thimble.DISPLACEMENT_RANGE``).
DISPLACEMENT_RANGE: tuple[float, float] = (float(thimble.DISPLACEMENT_RANGE[0]),
                                           float(thimble.DISPLACEMENT_RANGE[1]))

#: Default geometry (r_base, r_platform, h0) [m], ASSUMED in :mod:`haptic_codegen.modeling.thimble`.
_DEFAULT_GEOMETRY: tuple[float, float, float] = (
    float(thimble.DEFAULT_PARAMETERS[0]), float(thimble.DEFAULT_PARAMETERS[1]),
    float(thimble.DEFAULT_PARAMETERS[2]))

T = TypeVar("T")


def _vector(function: str, argument: str, value: object, size: int) -> np.ndarray:
    """``value`` as a finite (size,) float64 array, or InputShapeError / NonFiniteInputError."""
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputShapeError(function, argument, (), (size,)) from error
    if array.shape != (size,):
        raise InputShapeError(function, argument, array.shape, (size,))
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array)
    return array


def _time(function: str, value: float) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise NonFiniteInputError(function, "time_s", value)
    return number


# ------------------------------------------------------------------------ pose conventions


def platform_push_direction(roll: float, pitch: float) -> np.ndarray:
    """Unit direction u_t in which the tilted platform pushes the pad, thimble frame {t}.

    u_t = (-sin(pitch) cos(roll), -sin(roll), cos(roll) cos(pitch)) (module docstring).

    Args:
        roll: Platform roll about x_b [rad].
        pitch: Platform pitch about y_b [rad].

    Returns:
        (3,) unit vector in {t}.
    """
    return np.array([-math.sin(pitch) * math.cos(roll), -math.sin(roll),
                     math.cos(roll) * math.cos(pitch)])


def pose_from_push_direction(direction: np.ndarray) -> tuple[float, float]:
    """(roll, pitch) [rad] whose push direction u_t is ``direction`` (the inverse of the above).

    roll = asin(-u_y), pitch = atan2(-u_x, u_z) for the normalised u; exact for any unit u
    with u_z > 0 (tilt < 90 deg).

    Args:
        direction: (3,) non-zero vector in {t} (normalised here).

    Returns:
        (roll, pitch) [rad].
    """
    u = np.asarray(direction, dtype=np.float64)
    u = u / float(np.linalg.norm(u))
    return math.asin(max(-1.0, min(1.0, -float(u[1])))), math.atan2(-float(u[0]), float(u[2]))


def saturate_pose(pose: np.ndarray, tilt_max: float = TILT_MAX,
                  displacement_range: tuple[float, float] = DISPLACEMENT_RANGE
                  ) -> tuple[np.ndarray, bool]:
    """Saturate a platform pose to the device's range, keeping the tilt's azimuth.

    A tilt beyond ``tilt_max`` is brought back to it along the same push-direction azimuth
    (u_t is rotated towards z_t); the displacement is clipped to ``displacement_range``.

    Args:
        pose: (3,) (roll [rad], pitch [rad], displacement [m]).
        tilt_max: Largest tilt [rad].
        displacement_range: (min, max) displacement [m].

    Returns:
        The saturated pose (3,) and whether anything was changed.
    """
    roll, pitch, displacement = (float(v) for v in pose)
    saturated = False
    direction = platform_push_direction(roll, pitch)
    tilt = math.acos(max(-1.0, min(1.0, float(direction[2]))))
    if tilt > tilt_max * (1.0 + 1e-12):
        shear = math.hypot(direction[0], direction[1])
        if shear > 0.0:  # else a flipped platform (tilt 180 deg): back to untilted
            direction = np.array([direction[0] / shear * math.sin(tilt_max),
                                  direction[1] / shear * math.sin(tilt_max),
                                  math.cos(tilt_max)])
        roll, pitch = pose_from_push_direction(direction if shear > 0.0 else np.eye(3)[2])
        saturated = True
    low, high = displacement_range
    if not low <= displacement <= high:
        displacement = min(max(displacement, low), high)
        saturated = True
    return np.array([roll, pitch, displacement]), saturated


# ------------------------------------------------------------------------ wireless link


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
        time_s = _time("WirelessLink.transmit", time_s)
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
        time_s = _time("WirelessLink.receive", time_s)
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


# ------------------------------------------------------------------------ FSR 400


@dataclass(frozen=True)
class FsrConfig:
    """The FSR 400 contact sensor at point H (paper T Fig. 6; docs/models.md#operator).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    # [N] actuation force: open circuit below (docs/models.md#operator: ~0.2 N)
    threshold_n: float = 0.2
    exponent: float = 0.9  # [1] conductance ~ F^exponent, R ~ F^-0.9 (FSR 400 curve)
    reference_force_n: float = 1.0  # [N] F_ref of the power law
    reference_resistance_ohm: float = 10e3  # [ohm] R at F_ref (ASSUMED, datasheet order)
    # [1] loading reads (1 - h), unloading (1 + h) x nominal (docs/models.md#operator)
    hysteresis: float = 0.10
    hysteresis_width_n: float = 0.2  # [N] force reversal that switches branch fully (ASSUMED)

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require("threshold_n", self.threshold_n, self.threshold_n >= 0.0, ">= 0 N")
        require("exponent", self.exponent, self.exponent > 0.0, "> 0")
        require("reference_force_n", self.reference_force_n, self.reference_force_n > 0.0,
                 "> 0 N")
        require("reference_resistance_ohm", self.reference_resistance_ohm,
                 self.reference_resistance_ohm > 0.0, "> 0 ohm")
        require("hysteresis", self.hysteresis, 0.0 <= self.hysteresis < 1.0, "in [0, 1)")
        require("hysteresis_width_n", self.hysteresis_width_n, self.hysteresis_width_n > 0.0,
                 "> 0 N")


@dataclass(frozen=True)
class FsrReading:
    """One FSR reading.

    Attributes:
        resistance_ohm: Sensor resistance [ohm] (inf when open, below the threshold).
        conductance_s: 1 / resistance [S] (0 when open).
        force_estimate_n: Force from the nominal (hysteresis-free) calibration [N].
        in_contact: Whether the sensor conducts (force above the threshold).
    """

    resistance_ohm: float
    conductance_s: float
    force_estimate_n: float
    in_contact: bool


class ForceSensingResistor:
    """FSR 400: dead band, power law, rate-independent hysteresis.

    G(F) = (1 + h s) G_ref (F / F_ref)^exponent for F >= threshold, else 0, with the branch
    state s in [-1, 1] moved by the force path: s <- clip(s - dF / width, -1, 1), so that a
    loading ramp reads (1 - h) and an unloading ramp (1 + h) times the nominal conductance,
    with a continuous transition over ``hysteresis_width_n`` after each reversal. The force
    estimate inverts the nominal law (what a calibrated driver reports).

    Args:
        config: The sensor; default FSR 400 figures of docs/models.md#operator.
    """

    def __init__(self, config: FsrConfig | None = None) -> None:
        self.config = config if config is not None else FsrConfig()
        self.reset()

    def reset(self) -> None:
        """Unloaded sensor on the loading branch."""
        self._force = 0.0
        self._branch = -1.0

    def read(self, force_n: float) -> FsrReading:
        """Reading for the true normal force ``force_n`` [N] on the sensor (>= 0; < 0 -> 0).

        Raises:
            NonFiniteInputError: ``force_n`` is NaN or infinite.
        """
        force = float(force_n)
        if not math.isfinite(force):
            raise NonFiniteInputError("ForceSensingResistor.read", "force_n", force_n)
        force = max(force, 0.0)
        config = self.config
        self._branch = min(max(self._branch - (force - self._force) / config.hysteresis_width_n,
                               -1.0), 1.0)
        self._force = force
        if force < config.threshold_n or force == 0.0:
            return FsrReading(math.inf, 0.0, 0.0, False)
        nominal = (force / config.reference_force_n) ** config.exponent / (
            config.reference_resistance_ohm)
        conductance = (1.0 + config.hysteresis * self._branch) * nominal
        estimate = config.reference_force_n * (
            conductance * config.reference_resistance_ohm) ** (1.0 / config.exponent)
        return FsrReading(1.0 / conductance, conductance, estimate, True)


# ------------------------------------------------------------------------ device


@dataclass(frozen=True)
class ThimbleDeviceConfig:
    """The thimble's servos, pad and safety (docs/models.md#operator, docs/hardware.md#safety).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    geometry: tuple[float, float, float] = _DEFAULT_GEOMETRY  # [m] r_base, r_platform, h0
    servo_speed_deg_s: float = 300.0  # [deg/s] no-load servo speed (brief: e.g. 300 deg/s)
    spool_radius_m: float = 0.005  # [m] cable spool radius (ASSUMED)
    pad_compliance_m_per_n: float = 0.002  # [m/N] k_t, paper T eq. 24 (its [33])
    contact_offset_m: float = 0.0  # [m] displacement at first pad contact (ASSUMED 0)
    link_timeout_s: float = 0.1  # [s] no packet for longer -> rest (docs/hardware.md#safety)
    tilt_max_rad: float = TILT_MAX  # [rad] 30 deg, docs/models.md#operator
    displacement_range_m: tuple[float, float] = DISPLACEMENT_RANGE  # [m] 0-8 mm (assumed)

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        geometry = self.geometry
        if not (isinstance(geometry, tuple) and len(geometry) == 3):
            raise ConfigurationError("geometry", geometry, "(r_base, r_platform, h0) in m")
        for name, value in zip(thimble.PARAMETER_NAMES, geometry, strict=True):
            require(f"geometry.{name}", value, value > 0.0, "a length > 0 m")
        require("servo_speed_deg_s", self.servo_speed_deg_s, self.servo_speed_deg_s > 0.0,
                 "> 0 deg/s")
        require("spool_radius_m", self.spool_radius_m, self.spool_radius_m > 0.0, "> 0 m")
        require("pad_compliance_m_per_n", self.pad_compliance_m_per_n,
                 self.pad_compliance_m_per_n > 0.0, "> 0 m/N (paper T: 2 mm/N)")
        require("contact_offset_m", self.contact_offset_m, self.contact_offset_m >= 0.0,
                 ">= 0 m")
        require("link_timeout_s", self.link_timeout_s, self.link_timeout_s > 0.0, "> 0 s")
        require("tilt_max_rad", self.tilt_max_rad, 0.0 < self.tilt_max_rad <= TILT_MAX,
                 f"in (0, {TILT_MAX:.4f}] rad (the kinematics are valid within 30 deg)")
        low, high = self.displacement_range_m
        if not DISPLACEMENT_RANGE[0] <= low < high <= DISPLACEMENT_RANGE[1]:
            raise ConfigurationError("displacement_range_m", self.displacement_range_m,
                                     f"(min, max) within {DISPLACEMENT_RANGE} m, min < max")

    @property
    def cable_rate_m_s(self) -> float:
        """Largest cable-length rate: servo speed x spool radius [m/s]."""
        return math.radians(self.servo_speed_deg_s) * self.spool_radius_m


@dataclass(frozen=True, eq=False)
class ThimbleState:
    """The device after one :meth:`ThimbleDevice.step` (arrays are read-only).

    Attributes:
        time_s: Time of the step [s].
        target_pose: (3,) pose the servos drive to: the saturated received command, or rest
            during a link loss [rad, rad, m].
        target_lengths: (3,) cable lengths of the target [m].
        cable_lengths: (3,) actual cable lengths [m].
        pose: (3,) actual platform pose from the actual lengths [rad, rad, m].
        contact_force_n: Normal pad force F_n [N].
        rendered_force: (3,) force on the pad in {t} [N].
        fsr: The FSR reading of F_n.
        link_lost: Whether the link timeout is active (target = rest).
    """

    time_s: float
    target_pose: np.ndarray
    target_lengths: np.ndarray
    cable_lengths: np.ndarray
    pose: np.ndarray
    contact_force_n: float
    rendered_force: np.ndarray
    fsr: FsrReading
    link_lost: bool


class ThimbleDevice:
    """One wearable thimble behind its wireless link (see the module docstring).

    The master calls :meth:`command` (any rate; the link sends at 100 Hz), the simulation
    calls :meth:`step` at the device's servo rate (e.g. 1 kHz).

    Args:
        config: Servos, pad and safety.
        link: The command link (a default :class:`WirelessLink` if None).
        fsr: The contact sensor (a default :class:`ForceSensingResistor` if None).

    Attributes:
        counts: ``link_loss`` (docs/hardware.md#safety fault: episodes of the timeout),
            ``command_saturated``
            (received commands saturated by the firmware), ``packets`` (received).
    """

    def __init__(self, config: ThimbleDeviceConfig | None = None,
                 link: WirelessLink[np.ndarray] | None = None,
                 fsr: ForceSensingResistor | None = None) -> None:
        self.config = config if config is not None else ThimbleDeviceConfig()
        self.link: WirelessLink[np.ndarray] = link if link is not None else WirelessLink()
        self.fsr = fsr if fsr is not None else ForceSensingResistor()
        self._geometry = np.array(self.config.geometry, dtype=np.float64)
        self._rest_lengths = thimble.cable_lengths(np.zeros(3), self._geometry)
        self.counts: dict[str, int] = dict.fromkeys(("link_loss", "command_saturated",
                                                     "packets"), 0)
        self._lengths = self._rest_lengths.copy()
        self._pose = np.zeros(3)
        self._target_pose = np.zeros(3)
        self._target_lengths = self._rest_lengths.copy()
        self._received_pose = np.zeros(3)
        self._last_packet_s = -math.inf
        self._time_s: float | None = None
        self._lost = False

    def command(self, time_s: float, pose: np.ndarray) -> bool:
        """Send a platform pose command over the link.

        Args:
            time_s: Master time [s].
            pose: (3,) (roll [rad], pitch [rad], displacement [m]) in the kinematics'
                convention (module docstring); saturated by the device on receipt.

        Returns:
            Whether a packet left in this call (a link slot was due).

        Raises:
            InputShapeError: ``pose`` not of shape (3,).
            NonFiniteInputError: ``pose`` or ``time_s`` not finite.
        """
        array = _vector("ThimbleDevice.command", "pose", pose, 3)
        array.flags.writeable = False
        return self.link.transmit(_time("ThimbleDevice.command", time_s), array)

    def step(self, time_s: float) -> ThimbleState:
        """Advance the device to ``time_s`` [s] (receive, watchdog, servos, pad, FSR).

        Raises:
            NonFiniteInputError: ``time_s`` not finite.
            ConfigurationError: ``time_s`` earlier than the previous step's.
        """
        time_s = _time("ThimbleDevice.step", time_s)
        if self._time_s is not None and time_s < self._time_s:
            raise ConfigurationError("time_s", time_s,
                                     f">= the previous step's time {self._time_s} s")
        dt = 0.0 if self._time_s is None else time_s - self._time_s
        self._time_s = time_s
        config = self.config
        packet = self.link.receive(time_s)
        if packet is not None:
            self.counts["packets"] += 1
            self._last_packet_s = time_s
            self._received_pose, saturated = saturate_pose(
                packet.payload, config.tilt_max_rad, config.displacement_range_m)
            self.counts["command_saturated"] += int(saturated)
            self._lost = False
            self._set_target(self._received_pose)
        elif (math.isfinite(self._last_packet_s) and not self._lost
              and time_s - self._last_packet_s > config.link_timeout_s):
            self._lost = True
            self.counts["link_loss"] += 1
            self._set_target(np.zeros(3))
        step = config.cable_rate_m_s * dt
        self._lengths = self._lengths + np.clip(self._target_lengths - self._lengths, -step, step)
        self._pose, _ = thimble.inverse_kinematics(self._lengths, self._pose, self._geometry)
        force = max(float(self._pose[2]) - config.contact_offset_m, 0.0) / (
            config.pad_compliance_m_per_n)
        direction = platform_push_direction(float(self._pose[0]), float(self._pose[1]))
        rendered = force * direction / float(direction[2])
        return ThimbleState(time_s, _frozen(self._target_pose), _frozen(self._target_lengths),
                            _frozen(self._lengths), _frozen(self._pose), force,
                            _frozen(rendered), self.fsr.read(force), self._lost)

    def _set_target(self, pose: np.ndarray) -> None:
        self._target_pose = np.array(pose, dtype=np.float64)
        self._target_lengths = thimble.cable_lengths(self._target_pose, self._geometry)


def _frozen(array: np.ndarray) -> np.ndarray:
    copy = np.array(array, dtype=np.float64)
    copy.flags.writeable = False
    return copy
