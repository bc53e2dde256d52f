"""Simulated hardware of the Pantograph haptic interface (paper P section IV-A).

See docs/hardware.md#pantograph.

Each device has the interface of its driver (``read`` for a sensor, ``write`` for an actuator)
and returns a :class:`~haptic_codegen.runtime.core.faults.Sample`; each is configured by a
frozen,
validated dataclass and takes an optional
:class:`~haptic_codegen.runtime.core.faults.FaultSchedule`.
The signal chain of one joint is DAC (V) -> linear current amplifier (A) -> Maxon RE 25 (N m);
the encoders read the joint angles and the Nano17 the force at the handle point E. The
operator's hand and its trajectories are in :mod:`haptic_codegen.runtime.device.hardware.hand`.

Everything is SI at the interfaces: V, A, N m, rad, m, N, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from haptic_codegen.runtime.core.checks import finite
from haptic_codegen.runtime.core.errors import (
    ConfigurationError,
)
from haptic_codegen.runtime.core.faults import FaultSchedule, Sample, SampleStream
from haptic_codegen.runtime.core.validation import require, require_int

__all__ = [
    "CurrentAmplifier",
    "CurrentAmplifierConfig",
    "Dac",
    "DacConfig",
    "Encoder",
    "EncoderConfig",
    "Motor",
    "MotorConfig",
    "counts_to_angle",
]


class _ScalarDevice:
    """Shared plumbing of the one-channel devices: the sample stream and its accessors."""

    def __init__(self, schedule: FaultSchedule | None) -> None:
        self._stream: SampleStream[float] = SampleStream(schedule, channels=1)

    @property
    def last_sample(self) -> Sample[float] | None:
        """The latest sample the device returned, or None."""
        return self._stream.last

    def reset(self) -> None:
        """Forget the previous sample (the next fresh one has sequence 1)."""
        self._stream.reset()


# ---------------------------------------------------------------------------------- encoder


@dataclass(frozen=True)
class EncoderConfig:
    """Incremental optical encoder of one joint (MicroE, TABLE I of paper P).

    See docs/hardware.md#pantograph.
    """

    counts_per_revolution: int = 100_000  # [counts/rev] MicroE, TABLE I of paper P
    # x4 quadrature decoding: 4 x counts_per_revolution (docs/hardware.md#pantograph)
    quadrature_x4: bool = False
    offset_rad: float = 0.0  # [rad] joint angle at which the counter reads 0 (index/homing)

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require_int("counts_per_revolution", self.counts_per_revolution, 1, 2**31 - 1)
        if not isinstance(self.quadrature_x4, bool):
            raise ConfigurationError("quadrature_x4", self.quadrature_x4, "True or False")
        require("offset_rad", self.offset_rad, True, "a finite angle in rad")

    @property
    def counts_per_turn(self) -> int:
        """Decoded counts per revolution: 4 x counts_per_revolution under x4 quadrature."""
        return self.counts_per_revolution * (4 if self.quadrature_x4 else 1)


def counts_to_angle(counts: float, config: EncoderConfig) -> float:
    """Joint angle at the centre of the count's interval, so |error| <= half a count.

    theta = offset + (counts + 1/2) 2 pi / N, the inverse of :meth:`Encoder.counts`.

    Args:
        counts: Counter value [counts] (a float, as in :attr:`Sample.value`; NaN -> NaN).
        config: The encoder's configuration (N = ``config.counts_per_turn``).

    Returns:
        The joint angle [rad].
    """
    return config.offset_rad + (counts + 0.5) * 2.0 * math.pi / config.counts_per_turn


class Encoder(_ScalarDevice):
    """One joint encoder read through the DS3001 interface (paper P section IV-A).

    Args:
        config: The encoder; default 100 000 CPR without quadrature.
        schedule: Faults injected into the reading [counts], or None.
    """

    def __init__(self, config: EncoderConfig | None = None,
                 schedule: FaultSchedule | None = None) -> None:
        self.config = config if config is not None else EncoderConfig()
        super().__init__(schedule)

    def counts(self, angle_rad: float) -> int:
        """Fault-free counter value floor((theta - offset) / (2 pi) N) [counts].

        Args:
            angle_rad: True joint angle theta [rad] (multi-turn: the counter does not wrap).
        """
        angle = finite("Encoder.counts", "angle_rad", angle_rad) - self.config.offset_rad
        return math.floor(angle / (2.0 * math.pi) * self.config.counts_per_turn)

    def read(self, angle_rad: float, time_s: float) -> Sample[float]:
        """Read the counter at ``time_s`` [s] for the true joint angle ``angle_rad`` [rad].

        Returns:
            A sample whose value is the counter [counts], as a float so a NAN fault can be
            represented; convert it with :func:`counts_to_angle`.
        """
        return self._stream.publish(float(self.counts(angle_rad)), time_s)


# -------------------------------------------------------------------------------------- DAC


@dataclass(frozen=True)
class DacConfig:
    """Digital-to-analog converter channel (dSPACE DS2102, paper P IV-A; docs/hardware.md)."""

    bits: int = 16  # [bit] DS2102 resolution, docs/hardware.md#pantograph
    # [V] output range +-full_scale_v, DS2102 via docs/hardware.md#pantograph
    full_scale_v: float = 10.0

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require_int("bits", self.bits, 1, 32)
        require("full_scale_v", self.full_scale_v, self.full_scale_v > 0.0, "> 0 V")

    @property
    def step_v(self) -> float:
        """Quantisation step 2 full_scale / 2^bits [V] (20/65536 V for the DS2102)."""
        return 2.0 * self.full_scale_v / 2**self.bits


class Dac(_ScalarDevice):
    """One DAC output channel: two's-complement codes -2^(bits-1) .. 2^(bits-1) - 1.

    Args:
        config: The converter; default 16 bit, +-10 V.
        schedule: Faults injected into the output [V], or None.
    """

    def __init__(self, config: DacConfig | None = None,
                 schedule: FaultSchedule | None = None) -> None:
        self.config = config if config is not None else DacConfig()
        super().__init__(schedule)

    def quantise(self, volts: float) -> tuple[float, bool]:
        """Fault-free output: the nearest code, clipped to the code range.

        Args:
            volts: Commanded voltage [V].

        Returns:
            (output voltage [V], whether the command was clipped to the code range).

        Raises:
            NonFiniteInputError: ``volts`` is NaN or infinite (a controller bug).
        """
        command = finite("Dac.write", "volts", volts)
        half = 2 ** (self.config.bits - 1)
        code = round(command / self.config.step_v)
        clipped_code = min(max(code, -half), half - 1)
        return clipped_code * self.config.step_v, clipped_code != code

    def write(self, volts: float, time_s: float) -> Sample[float]:
        """Write ``volts`` [V] at ``time_s`` [s].

        Returns:
            The output that reaches the amplifier [V]; ``clipped`` reports the range clip.
            Under STALE or DROPOUT the output holds the previous value.
        """
        output, clipped = self.quantise(volts)
        return self._stream.publish(output, time_s, clipped)


# -------------------------------------------------------------------------------- amplifier


@dataclass(frozen=True)
class CurrentAmplifierConfig:
    """Linear current amplifier I = alpha V (Quanser LCA, paper P IV-A; docs/hardware.md)."""

    gain_a_per_v: float = 0.5  # [A/V] alpha, "e.g. 0.5 A/V" in docs/hardware.md#pantograph
    # [A] continuous current limit of the Maxon RE 25, docs/hardware.md#pantograph
    current_limit_a: float = 1.5

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require("gain_a_per_v", self.gain_a_per_v, self.gain_a_per_v > 0.0, "> 0 A/V")
        require("current_limit_a", self.current_limit_a, self.current_limit_a > 0.0, "> 0 A")


class CurrentAmplifier(_ScalarDevice):
    """One amplifier channel: I = clip(alpha V, -I_max, I_max).

    A NaN input (only an injected DAC fault produces one) propagates as a NaN current.

    Args:
        config: The amplifier; default alpha = 0.5 A/V, I_max = 1.5 A.
        schedule: Faults injected into the output current [A], or None.
    """

    def __init__(self, config: CurrentAmplifierConfig | None = None,
                 schedule: FaultSchedule | None = None) -> None:
        self.config = config if config is not None else CurrentAmplifierConfig()
        super().__init__(schedule)

    def current(self, volts: float) -> tuple[float, bool]:
        """Fault-free output current.

        Args:
            volts: Input voltage V [V].

        Returns:
            (current I [A], whether the current limit clipped it).
        """
        demanded = self.config.gain_a_per_v * float(volts)
        limit = self.config.current_limit_a
        return min(max(demanded, -limit), limit), abs(demanded) > limit

    def write(self, volts: float, time_s: float) -> Sample[float]:
        """Apply the input voltage ``volts`` [V] at ``time_s`` [s]; the sample is in A."""
        current, clipped = self.current(volts)
        return self._stream.publish(current, time_s, clipped)


# ------------------------------------------------------------------------------------ motor


@dataclass(frozen=True)
class MotorConfig:
    """Maxon RE 25 and its joint friction (TABLE I of paper P via docs/hardware.md#pantograph).

    Kt x I_cont = 24.15 mN m, the datasheet's nominal torque to 0.2 %.
    """

    # [N m/A] Maxon RE 25 datasheet via docs/hardware.md#pantograph
    torque_constant_nm_per_a: float = 16.1e-3
    # [N m] RE 25 datasheet via docs/hardware.md#pantograph (stated only)
    nominal_torque_nm: float = 24.2e-3
    # [A] RE 25 continuous limit, docs/hardware.md#pantograph (stated only)
    continuous_current_a: float = 1.5
    # [kg m^2] 9.11 g cm^2, RE 25 datasheet via docs/hardware.md#pantograph. Stated only: the
    # dynamics model
    # already holds it (parameter I_motor), so Motor does not add it.
    rotor_inertia_kg_m2: float = 9.11e-7
    # [N m s/rad] b, docs/hardware.md#pantograph "default 0"
    viscous_friction_nm_s_per_rad: float = 0.0
    coulomb_friction_nm: float = 0.0  # [N m] tau_c, docs/hardware.md#pantograph "default 0"
    friction_velocity_scale_rad_s: float = 1e-2  # [rad/s] w_eps of tanh(w / w_eps)

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        for name in ("torque_constant_nm_per_a", "nominal_torque_nm", "continuous_current_a",
                     "friction_velocity_scale_rad_s"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "> 0 (SI units)")
        for name in ("rotor_inertia_kg_m2", "viscous_friction_nm_s_per_rad",
                     "coulomb_friction_nm"):
            value = getattr(self, name)
            require(name, value, value >= 0.0, ">= 0 (SI units)")


class Motor(_ScalarDevice):
    """One Maxon RE 25 on its joint: tau = Kt I, plus a joint friction model.

    Args:
        config: The motor and friction; default RE 25 without friction.
        schedule: Faults injected into the produced torque [N m], or None.
    """

    def __init__(self, config: MotorConfig | None = None,
                 schedule: FaultSchedule | None = None) -> None:
        self.config = config if config is not None else MotorConfig()
        super().__init__(schedule)

    def torque(self, current_a: float) -> float:
        """Electromagnetic torque tau = Kt I [N m] for the winding current ``current_a`` [A]."""
        return self.config.torque_constant_nm_per_a * float(current_a)

    def friction_torque(self, joint_velocity_rad_s: float) -> float:
        """Torque the friction applies to the joint, opposing its motion [N m].

        tau_f = -(b w + tau_c tanh(w / w_eps)) (smooth Coulomb transition,
        docs/hardware.md#pantograph).

        Args:
            joint_velocity_rad_s: Joint velocity w [rad/s].
        """
        w, c = float(joint_velocity_rad_s), self.config
        return -(c.viscous_friction_nm_s_per_rad * w
                 + c.coulomb_friction_nm * math.tanh(w / c.friction_velocity_scale_rad_s))

    def write(self, current_a: float, time_s: float) -> Sample[float]:
        """Drive the winding with ``current_a`` [A] at ``time_s`` [s]; the sample is Kt I [N m].

        Friction is not included (it depends on the joint velocity at every integration
        stage): add :meth:`friction_torque` in the plant's derivative.
        """
        return self._stream.publish(self.torque(current_a), time_s)

