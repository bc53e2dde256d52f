"""The wearable 3-DoF fingertip thimble: servos, cables and pad behind its wireless link.

See docs/models.md#operator, docs/hardware.md#safety.

Paper T section V-A (Fig. 6): three motors pull three cables attached to the vertices of a
platform under the finger pad, giving roll, pitch and displacement; an FSR 400 measures the
pad contact force; a Raspberry Pi links the devices wirelessly at 0.1 kHz.

Frames and the platform pose: :mod:`~haptic_codegen.runtime.team.haptics.platform_pose`.

Model of :class:`ThimbleDevice` (each piece configurable):

* link: commands travel over a
  :class:`~haptic_codegen.runtime.team.haptics.wireless_link.WirelessLink`
  (100 Hz slots, latency, jitter, seeded Bernoulli packet loss, scheduled outages); the
  device keeps the newest packet;
* safety (docs/hardware.md#safety): when no packet arrived for ``link_timeout_s`` (100 ms),
  the target becomes rest (the zero pose); counted once per loss episode; the next packet
  resumes;
* firmware: the received pose is saturated to the tilt and displacement range (counted);
* servos: position servos on the cable lengths l = cable_lengths(pose) with a slew limit
  |dl/dt| <= servo speed x spool radius (300 deg/s x 5 mm = 26.2 mm/s by default);
* actual pose: inverse_kinematics(actual lengths, previous pose) (8 Newton steps);
* pad: a spring of compliance k_t = 2 mm/N (paper T eq. 24, its [33]): normal contact force
  F_n = max(d - contact_offset, 0) / k_t; the rendered force in {t} is F_n u_t / u_t,z (the
  force along the platform normal whose normal part is F_n), so that the default mapping of
  :mod:`haptic_codegen.runtime.team.haptics.feedback_mapping` (tilt along the force, d = k_t F_z)
  renders the desired force exactly when nothing saturates;
* FSR 400 (:class:`~haptic_codegen.runtime.team.haptics.fsr.ForceSensingResistor`): open below
  ~0.2 N, conductance proportional to F^0.9 above (R ~ F^-0.9), +-10 % hysteresis between
  loading and unloading.

The sensor uplink is not modelled (read :attr:`ThimbleState.fsr` at the device; wrap it in a
second link if the experiment needs its delay).

ASSUMPTIONS (no values in the paper): spool radius, link latency 15 ms, loss 2 %, contact
offset 0 (the platform touches the pad at rest), the FSR's reference resistance and the
width of its hysteresis transition.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.native import thimble
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.validation import require
from haptic_codegen.runtime.team.haptics.fsr import ForceSensingResistor, FsrReading
from haptic_codegen.runtime.team.haptics.platform_pose import (
    DISPLACEMENT_RANGE,
    TILT_MAX,
    platform_push_direction,
    saturate_pose,
)
from haptic_codegen.runtime.team.haptics.wireless_link import WirelessLink, finite_time

__all__ = ["ThimbleDevice", "ThimbleDeviceConfig", "ThimbleState"]

#: Default geometry (r_base, r_platform, h0) [m], ASSUMED in
# :mod:`haptic_codegen.modeling.team.thimble.kinematics`.
_DEFAULT_GEOMETRY: tuple[float, float, float] = (
    float(thimble.DEFAULT_PARAMETERS[0]), float(thimble.DEFAULT_PARAMETERS[1]),
    float(thimble.DEFAULT_PARAMETERS[2]))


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
        return self.link.transmit(finite_time("ThimbleDevice.command", time_s), array)

    def step(self, time_s: float) -> ThimbleState:
        """Advance the device to ``time_s`` [s] (receive, watchdog, servos, pad, FSR).

        Raises:
            NonFiniteInputError: ``time_s`` not finite.
            ConfigurationError: ``time_s`` earlier than the previous step's.
        """
        time_s = finite_time("ThimbleDevice.step", time_s)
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
        return ThimbleState(time_s, snapshot(self._target_pose), snapshot(self._target_lengths),
                            snapshot(self._lengths), snapshot(self._pose), force,
                            snapshot(rendered), self.fsr.read(force), self._lost)

    def _set_target(self, pose: np.ndarray) -> None:
        self._target_pose = np.array(pose, dtype=np.float64)
        self._target_lengths = thimble.cable_lengths(self._target_pose, self._geometry)


