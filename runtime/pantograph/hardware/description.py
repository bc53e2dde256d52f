"""The hardware of a Pantograph as its estimator needs it: motors, gears, encoders, tick rate.

See docs/hardware.md#pantograph (the devices) and docs/models.md#estimator (what the EKF's
covariances are derived from). A bench integrator fills one :class:`PantographHardware` from
the datasheets of the real parts; the simulation derives it from its device configurations
(:meth:`haptic_codegen.runtime.pantograph.simulation.SimulationConfig.hardware_description`).

Joint quantities: the generated ticks work on the joint angles theta and the joint torques.
With a gear of ratio N between motor and joint (N = 1 for the direct-drive Pantograph of
paper P, "Disturbance Observer Based Control Approach for Collaborative Robotics at Small
Scales", section IV-A), the joint torque per ampere is N K_t and, with the encoder on the
motor shaft, one encoder count is 2 pi / (N counts) of joint angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.layouts import PANTOGRAPH_ESTIMATOR_GAINS as GAINS
from haptic_codegen.generated.layouts import PANTOGRAPH_ESTIMATOR_GAINS_PASSIVE as GAINS_PASSIVE
from haptic_codegen.runtime.core.validation import require_above, require_int

__all__ = ["PantographHardware"]


@dataclass(frozen=True)
class PantographHardware:
    """The hardware of one Pantograph (SI units; defaults: paper P's bench, TABLE I).

    Attributes:
        torque_constant_nm_per_a: K_t of each motor [N m/A] (Maxon RE 25: 16.1 mN m/A).
        gear_ratio: N, motor turns per joint turn [1]; 1 for direct drive.
        counts_per_turn: Decoded encoder counts per motor revolution [counts] (100 000 for
            the MicroE without quadrature, 400 000 with x4 decoding).
        rate_hz: Control tick rate [Hz].
        current_limit_a: Largest current the controller commands, by magnitude [A].
        current_resolution_a: Delta_I, one DAC code through the amplifier [A] (16-bit DAC of
            +-10 V through 0.5 A/V: 20 / 65536 x 0.5 = 153 uA).

    Raises:
        ConfigurationError: a non-positive or non-finite field (named, with its range).
    """

    torque_constant_nm_per_a: float = 16.1e-3
    gear_ratio: float = 1.0
    counts_per_turn: int = 100_000
    rate_hz: float = 1000.0
    current_limit_a: float = 1.5
    current_resolution_a: float = 0.5 * 20.0 / 2**16

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        for name in ("torque_constant_nm_per_a", "gear_ratio", "rate_hz", "current_limit_a",
                     "current_resolution_a"):
            require_above(name, getattr(self, name))
        require_int("counts_per_turn", self.counts_per_turn, 1, 2**31 - 1)

    @property
    def period_s(self) -> float:
        """Control period T = 1 / rate [s]."""
        return 1.0 / self.rate_hz

    @property
    def joint_torque_constant_nm_per_a(self) -> float:
        """N K_t, joint torque per motor ampere [N m/A]."""
        return self.gear_ratio * self.torque_constant_nm_per_a

    @property
    def encoder_step_rad(self) -> float:
        """One count in joint angle, delta = 2 pi / (N counts_per_turn) [rad]."""
        return 2.0 * math.pi / (self.gear_ratio * self.counts_per_turn)

    def gains_layout(self, passive: bool) -> Layout:
        """The Pantograph's estimator gains layout (``_PASSIVE`` with the passivity layer)."""
        return GAINS_PASSIVE if passive else GAINS
