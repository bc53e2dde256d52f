"""The joint servo of one arm: the KUKA's joint position control, two laws.

See docs/models.md#arms.

Paper T section V-A runs the arms with "local position controllers on the joint level". The
servo law is data (:class:`ServoConfig`), so that a generated controller tick can follow it:

``law = "pd"`` (the default, unchanged): a joint PD with gravity compensation,

    tau = K_p (q_ref - q) + K_d (qdot_ref - qdot) + g(q),

with K_p = omega^2 m_j, K_d = 2 zeta omega m_j, m_j = M_jj(q_home): every joint gets the same
bandwidth omega at the home posture.

``law = "lwr_joint_impedance"``: the LWR 4+'s joint impedance controller as the KUKA Fast
Research Interface (FRI) documents it (Schreiber, Stemmer, Bischoff, "The Fast Research
Interface for the KUKA Lightweight Robot", ICRA 2010 workshop; the law of Albu-Schaeffer,
Ott, Hirzinger, "A unified passivity-based control framework for position, torque and
impedance control of flexible joint robots", IJRR 26(1), 2007),

    tau = K_j (q_ref - q) + D_j (qdot_ref - qdot) + f_dynamics(q, qdot, qddot_ref),

with a joint stiffness K_j [N m/rad] per joint, capped at K_max = (2 pi f_max)^2 M_jj(q_home)
(``max_joint_frequency_hz``; see below), the damping D_j = 2 xi sqrt(K_j M_jj(q))
from the FRI's normalised damping xi (the diagonal of the double-diagonalisation design of
Albu-Schaeffer et al.), and the dynamics model f_dynamics = M(q) qddot_ref + c(q, qdot) +
g(q), qddot_ref the backward difference of qdot_ref over the period. The servo then keeps
ONE internal state per arm: the previous qdot_ref (zero at the start). ASSUMPTIONS (the
paper and the FRI give no more): the joint is rigid (the LWR's torque-controlled flexible
joint at 3 kHz is taken as an ideal torque source behind this law), the law runs at the
1 kHz control rate with the torque held over the period, the stiffness and damping are those
of :data:`LWR_JOINT_STIFFNESS_NM_PER_RAD` and ``damping_ratio`` (docs/models.md#arms).
The cap: the rigid link-side model has no motor inertia, so the wrist joint 7 (M_77 = 2e-4
kg m^2 at home) with 1000 N m/rad would ring at sqrt(K / M_77) = 2236 rad/s, omega T = 2.2
with the 1 ms torque hold, beyond the discrete stability bound (the run stops as a servo
divergence after 11 ticks, docs/models.md#arms); the cap keeps omega T <= 2 pi f_max T (0.5
at 80 Hz) and binds on joint 7 only (50 N m/rad).

The torque is clipped to the torque limits (counted by the caller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.validation import require_above

__all__ = ["LWR_JOINT_STIFFNESS_NM_PER_RAD", "SERVO_LAWS", "JointServo", "ServoConfig"]

#: The servo laws (module docstring).
SERVO_LAWS = ("pd", "lwr_joint_impedance")
#: Joint stiffness K_j of the LWR joint-impedance law [N m/rad] (ASSUMED, docs/models.md#arms):
#: the "stiff" joint setting of FRI joint-impedance programs, 1000 N m/rad on every axis.
LWR_JOINT_STIFFNESS_NM_PER_RAD = (1000.0,) * 7


@dataclass(frozen=True)
class ServoConfig:
    """Joint servo of an arm (the KUKA's joint position control; module docstring).

    Attributes:
        bandwidth_hz: ``pd``: natural frequency omega / (2 pi) of every joint at home [Hz].
        damping_ratio: ``pd``: zeta of every joint at home; ``lwr_joint_impedance``: the
            FRI's normalised damping xi [1] (the FRI's default is 0.7).
        torque_noise_std_nm: Standard deviation of the joint-torque sensor noise [N m].
        law: ``"pd"`` or ``"lwr_joint_impedance"``.
        stiffness_nm_per_rad: ``lwr_joint_impedance``: K_j per joint, (7,) [N m/rad].
        max_joint_frequency_hz: ``lwr_joint_impedance``: f_max of the stiffness cap [Hz].
    """

    bandwidth_hz: float = 12.0
    damping_ratio: float = 1.0
    torque_noise_std_nm: float = 0.02
    law: str = "pd"
    stiffness_nm_per_rad: tuple[float, ...] = LWR_JOINT_STIFFNESS_NM_PER_RAD
    max_joint_frequency_hz: float = 80.0

    def __post_init__(self) -> None:
        """Reject non-positive gains, a negative noise or an unknown law, naming the field."""
        require_above("bandwidth_hz", self.bandwidth_hz)
        require_above("damping_ratio", self.damping_ratio)
        require_above("max_joint_frequency_hz", self.max_joint_frequency_hz)
        if not (math.isfinite(self.torque_noise_std_nm) and self.torque_noise_std_nm >= 0.0):
            raise ConfigurationError("torque_noise_std_nm", self.torque_noise_std_nm, ">= 0 N m")
        if self.law not in SERVO_LAWS:
            raise ConfigurationError("law", self.law, f"one of {SERVO_LAWS}")
        stiffness = np.asarray(self.stiffness_nm_per_rad, dtype=float)
        if stiffness.shape != (7,) or not np.all(np.isfinite(stiffness)) or np.any(
                stiffness <= 0.0):
            raise ConfigurationError("stiffness_nm_per_rad", self.stiffness_nm_per_rad,
                                     "7 finite joint stiffnesses > 0 N m/rad")


class JointServo:
    """The servo law of ``config.law`` (module docstring).

    Args:
        config: The law and its gains (and the torque-sensor noise the simulation reads).
        home: Home posture q_home, (7,) [rad], where the ``pd`` gains give the bandwidth.
        period_s: Control period [s] (the backward difference of qdot_ref).
    """

    def __init__(self, config: ServoConfig, home: np.ndarray, period_s: float = 1e-3) -> None:
        self.config = config
        omega = 2.0 * math.pi * config.bandwidth_hz
        inertia = np.diag(lwr4.mass_matrix(home)).copy()
        #: Servo gains K_p [N m/rad] and K_d [N m s/rad] of the ``pd`` law, (7,).
        self.stiffness = omega**2 * inertia
        self.damping = 2.0 * config.damping_ratio * omega * inertia
        #: Joint torque limits (7,) [N m] (symmetric).
        self.torque_limits = lwr4.TORQUE_LIMITS
        self.period_s = period_s
        cap = (2.0 * math.pi * config.max_joint_frequency_hz) ** 2 * inertia
        #: K_j of the ``lwr_joint_impedance`` law after the cap, (7,) [N m/rad].
        self.joint_stiffness = np.minimum(np.array(config.stiffness_nm_per_rad, dtype=float),
                                          cap)
        #: ``lwr_joint_impedance``: qdot_ref of the previous call (7,) [rad/s], the state.
        self.previous_rate_reference = np.zeros(7)

    def torque(self, q: np.ndarray, qdot: np.ndarray, q_ref: np.ndarray,
               qdot_ref: np.ndarray) -> tuple[np.ndarray, bool]:
        """The servo torque of the configured law, clipped to the torque limits.

        Args:
            q: Joint angles, shape (7,) [rad].
            qdot: Joint rates, shape (7,) [rad/s].
            q_ref: Reference angles, shape (7,) [rad].
            qdot_ref: Reference rates, shape (7,) [rad/s].

        Returns:
            tau, shape (7,) [N m], and whether any joint was clipped.
        """
        if self.config.law == "pd":
            tau = (self.stiffness * (q_ref - q) + self.damping * (qdot_ref - qdot)
                   + lwr4.gravity_torques(q))
        else:
            tau = self._joint_impedance(q, qdot, q_ref, qdot_ref)
        limits = self.torque_limits
        clipped = bool(np.any(np.abs(tau) > limits))
        if clipped:
            tau = np.clip(tau, -limits, limits)
        return tau, clipped

    def _joint_impedance(self, q: np.ndarray, qdot: np.ndarray, q_ref: np.ndarray,
                         qdot_ref: np.ndarray) -> np.ndarray:
        """K_j (q_ref - q) + D_j (qdot_ref - qdot) + M qddot_ref + c + g (module docstring)."""
        mass = lwr4.mass_matrix(q)
        stiffness = self.joint_stiffness
        damping = 2.0 * self.config.damping_ratio * np.sqrt(stiffness * np.diag(mass))
        acceleration = (qdot_ref - self.previous_rate_reference) / self.period_s
        self.previous_rate_reference = np.array(qdot_ref, dtype=float)
        return (stiffness * (q_ref - q) + damping * (qdot_ref - qdot) + mass @ acceleration
                + lwr4.bias_forces(q, qdot))
