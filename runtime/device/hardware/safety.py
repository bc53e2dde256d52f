"""Safety supervision of a haptic device: watchdog, current monitor, guards and brake.

See docs/hardware.md#safety.

A haptic device pushes on a person, so every fault leaves it in the safe state and is
counted by kind. The safe state is zero motor current; outside the workspace (or near a
singular or unassemblable pose) it is a velocity brake that only dissipates energy. No fault
can reverse or enlarge the rendered force. The kinds (``FAULT_NAMES``):

* ``encoder_stale``, ``encoder_nonfinite``: a reading older than ``stale_periods`` control
  periods (unchanged, or invalid under a dropout), or NaN/inf; latch;
* ``encoder_glitch``: a step between two readings beyond what the device can move in a
  period at ``max_joint_speed_radps``; the sample is rejected (no force that tick), and a
  second implausible reading in a row latches;
* ``dac_stale``, ``dac_dropout``, ``dac_nonfinite`` and ``amplifier_*`` likewise: an output
  that was not updated, not acknowledged, or NaN; latch;
* ``current_tracking``: the measured motor current differs from the commanded one by more
  than ``current_tracking_tolerance_a`` (a DAC or amplifier glitch, clip or saturation);
  ``overcurrent``: it exceeds the continuous limit. The current monitor cuts the motor the
  same tick (the measured current never reaches the winding) and latches;
* ``force_sensor_stale``, ``force_sensor_dropout``, ``force_sensor_nonfinite``: counted and
  logged; tolerated (the DOBC does not use the Nano17), no latch;
* ``reference_nonfinite``: a NaN/inf F_ref from the application; latch;
* ``hand_force_limit``: the interaction force beyond ``hand_force_limit_n``; latch;
* ``workspace``: E outside the rectangle, or a transmission angle below
  ``min_transmission_deg``: no rendering, the velocity brake instead, resumes inside;
* ``chain_unassemblable``: the device reached a pose where the chain cannot be assembled;
  the run ends there and keeps its log;
* ``current_saturation``: the currents were scaled to the limit (information, not a fault).

A latched watchdog renders zero force until :meth:`Watchdog.reset`, after which the caller
re-initialises the observer (docs/hardware.md#safety: observer reset after a fault).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.faults import Sample
from haptic_codegen.runtime.core.validation import require, require_above

__all__ = ["DEVICES", "FAULT_NAMES", "NOT_LATCHING", "WORKSPACE_X_M", "WORKSPACE_Y_M",
           "SafetyConfig", "Watchdog"]

#: The rectangle where all three transmission angles stay >= 30 deg (docs/models.md#kinematics), x
#: and y [m].
WORKSPACE_X_M: tuple[float, float] = (-0.087, 0.062)
WORKSPACE_Y_M: tuple[float, float] = (0.039, 0.101)

#: Devices whose samples the watchdog checks for stale, dropout and non-finite values.
DEVICES: tuple[str, ...] = ("encoder", "dac", "amplifier", "force_sensor")
FAULT_NAMES: tuple[str, ...] = (
    *(f"{device}_{kind}" for device in DEVICES for kind in ("stale", "dropout", "nonfinite")),
    "encoder_glitch", "current_tracking", "overcurrent", "reference_nonfinite",
    "hand_force_limit", "workspace", "chain_unassemblable", "current_saturation",
)
#: The kinds that do not latch: tolerated, or handled while they last.
NOT_LATCHING: frozenset[str] = frozenset({
    "force_sensor_stale", "force_sensor_dropout", "force_sensor_nonfinite", "workspace",
    "current_saturation", "chain_unassemblable"})


@dataclass(frozen=True)
class SafetyConfig:
    """Limits of the safety supervision (docs/models.md#kinematics, docs/hardware.md#safety).

    Attributes:
        stale_periods: Readings older than this many control periods are stale.
        hand_force_limit_n: Largest admissible interaction force magnitude [N].
        workspace_x_m: (min, max) of the workspace rectangle in x [m] (docs/models.md#kinematics).
        workspace_y_m: (min, max) in y [m].
        min_transmission_deg: Smallest admissible transmission angle [deg].
        max_joint_speed_radps: Fastest plausible joint rate [rad/s]: a hand moves a link at a
            few rad/s (6 rad/s for a 20 mm, 3 Hz motion); an encoder step beyond this in one
            period is a glitch.
        current_tracking_tolerance_a: Largest admissible |measured - commanded| motor current
            [A]; the fault-free chain errs by half a DAC step (76 uA with the defaults); 10 mA
            is 0.16 mN m of torque, under 4 mN at the handle.
        brake_damping_nm_s_per_rad: Joint damping of the velocity brake [N m s/rad]; with
            ~4e-5 kg m^2 per joint it stops a coasting device in ~20 ms.
    """

    stale_periods: float = 2.0
    hand_force_limit_n: float = 5.0
    workspace_x_m: tuple[float, float] = WORKSPACE_X_M
    workspace_y_m: tuple[float, float] = WORKSPACE_Y_M
    min_transmission_deg: float = 20.0
    max_joint_speed_radps: float = 50.0
    current_tracking_tolerance_a: float = 0.01
    brake_damping_nm_s_per_rad: float = 2e-3

    def __post_init__(self) -> None:
        """Reject inconsistent limits, naming the field."""
        require("stale_periods", self.stale_periods, self.stale_periods >= 1.0, ">= 1")
        require("hand_force_limit_n", self.hand_force_limit_n, self.hand_force_limit_n > 0.0,
                "> 0 N")
        for name in ("workspace_x_m", "workspace_y_m"):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ConfigurationError(name, (low, high), "(min, max) with min < max, in m")
        require("min_transmission_deg", self.min_transmission_deg,
                0.0 <= self.min_transmission_deg < 90.0, "in [0, 90) deg")
        for name in ("max_joint_speed_radps", "current_tracking_tolerance_a"):
            require_above(name, getattr(self, name))
        require_above("brake_damping_nm_s_per_rad", self.brake_damping_nm_s_per_rad,
                      strict=False)


@dataclass
class Watchdog:
    """Counts faults and decides, each tick, whether force may be rendered.

    Attributes:
        config: The limits.
        period_s: Control period [s].
        counts_per_turn: Encoder counts per revolution (for the plausibility of a step).
        current_limit_a: Continuous motor current limit [A] (the current monitor's bound).
        counts: Fault name -> number of events (a latched fault counts once).
        first_seen_s: Fault name -> time of its first event [s].
        latched: The latching fault, or None.
        time_s: The current tick's time [s] (set by the loop each tick).
        readings_plausible: Whether this tick's encoder readings were fresh, finite and
            plausible, latched or not (an estimator may track the device through a latched
            drive fault on them).
        joints: Number of encoders (and drive channels) the watchdog supervises.
    """

    config: SafetyConfig
    period_s: float
    counts_per_turn: int = 100_000
    current_limit_a: float = 1.5
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FAULT_NAMES, 0))
    first_seen_s: dict[str, float] = field(default_factory=dict)
    latched: str | None = None
    time_s: float = 0.0
    readings_plausible: bool = False
    joints: int = 2
    _outside: bool = False
    _accepted: list[float | None] = field(default_factory=list)
    _rejected: list[bool] = field(default_factory=list)
    _ongoing: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        """Size the glitch history to the device's ``joints`` encoders."""
        if not (isinstance(self.joints, int) and self.joints >= 1):
            raise ConfigurationError("joints", self.joints, "the number of encoders, >= 1")
        self._accepted = [None] * self.joints
        self._rejected = [False] * self.joints

    def _count(self, name: str) -> None:
        self.counts[name] += 1
        self.first_seen_s.setdefault(name, self.time_s)

    def _latch(self, name: str) -> None:
        if self.latched is None:
            self.latched = name
            self._count(name)

    def _event(self, name: str, active: bool) -> None:
        """Count a non-latching condition once per episode (when it starts)."""
        if active and name not in self._ongoing:
            self._count(name)
        if active:
            self._ongoing.add(name)
        else:
            self._ongoing.discard(name)

    def _sample_fault(self, device: str, sample: Sample[float] | Sample[np.ndarray],
                      time_s: float) -> str | None:
        """The stale/dropout/non-finite fault of one sample, or None."""
        limit = self.config.stale_periods * self.period_s * (1 + 1e-9)
        if sample.valid and not np.all(np.isfinite(sample.value)):
            return f"{device}_nonfinite"
        if time_s - sample.time_s > limit:  # unchanged (stale) or missing (dropout)
            return f"{device}_{'stale' if sample.valid else 'dropout'}"
        return None

    def check_encoders(self, samples: tuple[Sample[float], ...], time_s: float) -> bool:
        """Check the encoder samples of this tick; return True when they may be used.

        A valid, finite reading that jumps from the last accepted one by more than the
        device can move in a period (``max_joint_speed_radps``) is rejected: no force this
        tick, counted as ``encoder_glitch``; a second rejection in a row latches.
        """
        fault = next((f for f in (self._sample_fault("encoder", s, time_s) for s in samples)
                      if f is not None), None)
        if fault is not None:
            self._latch(fault)
        step = (self.config.max_joint_speed_radps * self.period_s * self.counts_per_turn
                / (2 * math.pi) + 2.0)
        plausible = True
        for joint, sample in enumerate(samples):
            if not (sample.valid and math.isfinite(sample.value)):
                plausible = False
                continue
            accepted = self._accepted[joint]
            if accepted is not None and abs(sample.value - accepted) > step:
                plausible = False
                if self.latched is not None:
                    continue  # already safe; a latched fault is counted once
                self._count("encoder_glitch")  # each rejected sample
                if self._rejected[joint]:
                    self.latched = "encoder_glitch"  # the repeat latches
                self._rejected[joint] = True
            else:
                self._accepted[joint] = sample.value
                self._rejected[joint] = False
        self.readings_plausible = plausible and fault is None
        return self.latched is None and plausible

    def check_drive(self, dac: tuple[Sample[float], ...], amplifier: tuple[Sample[float], ...],
                    commanded_a: np.ndarray, time_s: float) -> bool:
        """The current monitor: True when the measured currents may drive the motors.

        Args:
            dac: This tick's DAC output samples, one per joint [V].
            amplifier: This tick's amplifier samples (the measured currents) [A].
            commanded_a: The currents the controller commanded, (2,) [A].
            time_s: The tick's time [s].

        Returns:
            False (and the fault latched) on a stale, unacknowledged or non-finite output, a
            measured current beyond the limit, or one that does not track the command.
        """
        for device, samples in (("dac", dac), ("amplifier", amplifier)):
            for sample in samples:
                fault = self._sample_fault(device, sample, time_s)
                if fault is not None:
                    self._latch(fault)
        measured = np.array([sample.value for sample in amplifier])
        if np.all(np.isfinite(measured)):
            if np.any(np.abs(measured) > self.current_limit_a * (1 + 1e-9)
                      + self.config.current_tracking_tolerance_a):
                self._latch("overcurrent")
            elif np.any(np.abs(measured - commanded_a) > self.config.current_tracking_tolerance_a):
                self._latch("current_tracking")
        return self.latched is None

    def check_force_sensor(self, sample: Sample[np.ndarray], time_s: float) -> None:
        """Count a stale, unacknowledged or non-finite force-sensor reading (tolerated)."""
        fault = self._sample_fault("force_sensor", sample, time_s)
        for kind in ("stale", "dropout", "nonfinite"):
            self._event(f"force_sensor_{kind}", fault == f"force_sensor_{kind}")

    def check_reference(self, force_reference: np.ndarray) -> bool:
        """True when F_ref (2,) [N] is finite; a NaN or inf one latches."""
        if not np.all(np.isfinite(force_reference)):
            self._latch("reference_nonfinite")
        return self.latched is None

    def check_workspace(self, position: np.ndarray | None, transmission: np.ndarray | None
                        ) -> bool:
        """True when E (2,) [m] is in the rectangle and no transmission angle is too small.

        ``None`` arguments (the kinematics had no finite solution) count as outside.
        """
        (x0, x1), (y0, y1) = self.config.workspace_x_m, self.config.workspace_y_m
        return self.check_inside(
            position is not None and transmission is not None
            and x0 <= position[0] <= x1 and y0 <= position[1] <= y1
            and float(np.rad2deg(transmission.min())) >= self.config.min_transmission_deg)

    def check_inside(self, inside: bool) -> bool:
        """Record whether the device is inside its workspace this tick; return ``inside``.

        The device-generic form of :meth:`check_workspace`: the caller decides (a box on the
        task coordinates, a conditioning bound); leaving the workspace counts one
        ``workspace`` episode.
        """
        if not inside and not self._outside:
            self._count("workspace")
        self._outside = not inside
        return inside

    def brake_currents(self, theta: np.ndarray, theta_previous: np.ndarray,
                       torque_constant_nm_per_a: float | np.ndarray) -> np.ndarray:
        """Currents (n,) [A] of the velocity brake: tau = -B thetadot, within the limit.

        ``torque_constant_nm_per_a``: one K_t [N m/A] for all motors, or one per joint (n,),
        the torque per ampere at the joint (times the gear ratio).

        thetadot is the finite difference of the last two accepted encoder angles; the torque
        opposes the joint motion, so it only removes kinetic energy.
        """
        rate = (theta - theta_previous) / self.period_s
        torque = -self.config.brake_damping_nm_s_per_rad * rate
        limit = self.current_limit_a
        return np.clip(torque / torque_constant_nm_per_a, -limit, limit)

    def check_hand_force(self, force: np.ndarray) -> None:
        """Latch when the interaction force (m,) [N] exceeds the limit (by magnitude)."""
        if not float(np.linalg.norm(force)) <= self.config.hand_force_limit_n:
            self._latch("hand_force_limit")

    def note_saturation(self, scale: float) -> None:
        """Count a tick whose currents were scaled to the limit."""
        if scale < 1.0:
            self._count("current_saturation")

    def note_unassemblable(self) -> None:
        """Record that the device reached a pose where the chain cannot be assembled."""
        self._count("chain_unassemblable")

    def reset(self) -> None:
        """Clear the latch and the glitch history (the caller re-initialises the observer)."""
        self.latched = None
        self._accepted = [None] * self.joints
        self._rejected = [False] * self.joints
