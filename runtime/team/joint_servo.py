"""The joint servo of one arm: the KUKA's position-controlled mode, approximated.

See docs/models.md#arms.

Paper T section V-A runs the arms in position mode; here a joint PD with gravity
compensation,

    tau = K_p (q_ref - q) + K_d (qdot_ref - qdot) + g(q),

with K_p = omega^2 m_j, K_d = 2 zeta omega m_j, m_j = M_jj(q_home): every joint gets the same
bandwidth omega at the home posture. The torque is clipped to the torque limits (counted by
the caller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.validation import require_above

__all__ = ["JointServo", "ServoConfig"]


@dataclass(frozen=True)
class ServoConfig:
    """Joint servo of an arm (the KUKA's position mode, approximated).

    Attributes:
        bandwidth_hz: Natural frequency omega / (2 pi) of every joint at home [Hz].
        damping_ratio: zeta of every joint at home [1].
        torque_noise_std_nm: Standard deviation of the joint-torque sensor noise [N m].
    """

    bandwidth_hz: float = 12.0
    damping_ratio: float = 1.0
    torque_noise_std_nm: float = 0.02

    def __post_init__(self) -> None:
        """Reject non-positive gains or a negative noise, naming the field."""
        require_above("bandwidth_hz", self.bandwidth_hz)
        require_above("damping_ratio", self.damping_ratio)
        if not (math.isfinite(self.torque_noise_std_nm) and self.torque_noise_std_nm >= 0.0):
            raise ConfigurationError("torque_noise_std_nm", self.torque_noise_std_nm, ">= 0 N m")


class JointServo:
    """Joint PD with gravity compensation (module docstring), gains tuned at ``home``.

    Args:
        config: Bandwidth, damping ratio (and the torque-sensor noise the simulation reads).
        home: Home posture q_home, (7,) [rad], where the gains give the bandwidth.
    """

    def __init__(self, config: ServoConfig, home: np.ndarray) -> None:
        self.config = config
        omega = 2.0 * math.pi * config.bandwidth_hz
        inertia = np.diag(lwr4.mass_matrix(home)).copy()
        #: Servo gains K_p [N m/rad] and K_d [N m s/rad], (7,).
        self.stiffness = omega**2 * inertia
        self.damping = 2.0 * config.damping_ratio * omega * inertia
        #: Joint torque limits (7,) [N m] (symmetric).
        self.torque_limits = lwr4.TORQUE_LIMITS

    def torque(self, q: np.ndarray, qdot: np.ndarray, q_ref: np.ndarray,
               qdot_ref: np.ndarray) -> tuple[np.ndarray, bool]:
        """Joint PD with gravity compensation, clipped to the torque limits.

        Args:
            q: Joint angles, shape (7,) [rad].
            qdot: Joint rates, shape (7,) [rad/s].
            q_ref: Reference angles, shape (7,) [rad].
            qdot_ref: Reference rates, shape (7,) [rad/s].

        Returns:
            tau, shape (7,) [N m], and whether any joint was clipped.
        """
        tau = (self.stiffness * (q_ref - q) + self.damping * (qdot_ref - qdot)
               + lwr4.gravity_torques(q))
        limits = self.torque_limits
        clipped = bool(np.any(np.abs(tau) > limits))
        if clipped:
            tau = np.clip(tau, -limits, limits)
        return tau, clipped
