"""Simulated KUKA LWR 4+ arms of the team: layout, joint servo, dynamics, wrench estimate, IK.

Each arm is the rigid-body model of the generated functions (docs/models.md#arms) mounted upright
at a
base pose (a position and a yaw about the world z axis, so that the generated gravity, along
-z of the base, is along -z of the world):

    M(q) qddot + c(q, qdot) + g(q) = tau + J^T(q) h_contact,

with h_contact = [f; t] (6,) the wrench [N; N m] that the environment applies at the flange,
in world components, and J the geometric flange Jacobian [linear; angular] rotated to world.

* Joint servo (the KUKA's position-controlled mode, paper T section V-A): a joint PD with
  gravity compensation, tau = K_p (q_ref - q) + K_d (qdot_ref - qdot) + g(q), with
  K_p = omega^2 m_j, K_d = 2 zeta omega m_j, m_j = M_jj(q_home): every joint gets the same
  bandwidth omega at the home posture. The torque is clipped to the torque limits (counted).
* Wrench estimate (paper T section V-A, "estimated from the internal torque sensors"):
  h_hat = J^{#T} (M qddot_m + c + g - tau_measured), tau_measured = tau + Gaussian noise, J^#
  the generated dynamically consistent inverse, qddot_m the joint acceleration of the model
  term (the team simulation passes the backward difference of the measured joint rates over
  the last control period, or None to neglect the term as a quasi-static estimate does).
  Feeding the servo's *reference* acceleration instead would close an algebraic loop of gain
  Lambda / m_desired, > 1 for the 10 kg desired inertia (two arms are ~15 kg along x): it
  diverges.
* Resolved-rate IK (closed-loop inverse kinematics on the reference joint vector):
  qdot_ref = J^+ (v_ref + k_ik e) + (I - J^+ J) k_posture (q_home - q_ref), J^+ the damped
  pseudo-inverse; q_ref is clipped to the joint limits (counted).

:func:`facing_pair` builds the default layout: two arms facing each other across the table,
bases 1.1 m apart along world x, the grasp 0.55 m in front of each base (module constants).

Rotations: :func:`rotation_from_vector` (Rodrigues) and :func:`rotation_vector` (its
inverse, the log map) of a rotation vector phi (3,) [rad], S(a) b = a x b
(docs/conventions.md#team).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

from haptic_codegen.generated.exceptions import ConfigurationError, DomainError, InputShapeError
from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.validation import require_above

__all__ = [
    "BASE_DISTANCE_M",
    "GRASP_HEIGHT_M",
    "HOME_JOINT_POSITIONS_RAD",
    "Arm",
    "ArmConfig",
    "IKConfig",
    "ServoConfig",
    "facing_pair",
    "pad_rotation",
    "rotation_from_vector",
    "rotation_vector",
    "skew",
    "spd_solve",
]

#: Distance between the two bases along world x [m] (the grasp is midway, 0.55 m in front).
BASE_DISTANCE_M = 1.1
#: Height of the grip axis above the bases' plane [m] (the box centre; table top 0.25 m).
GRASP_HEIGHT_M = 0.30
#: Home posture of both arms [rad]: elbow bent 89 deg, flange 0.55 m in front of the base,
#: 0.05 m to its right, at GRASP_HEIGHT_M, tool axis (flange z) along +y of the base, flange x
#: down. The IK keeps >= 27 deg to every joint limit over experiments (i)-(iii) (the box swept
#: +-0.18 m along the grip axis and 0.18 m up).
HOME_JOINT_POSITIONS_RAD = (-0.986, -1.504, 1.474, 1.549, 0.128, -1.018, -1.683)
_EYE3 = np.eye(3)


def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix S(a), S(a) b = a x b (docs/conventions.md#team).

    Args:
        a: Vector, shape (3,).

    Returns:
        S(a), shape (3, 3), skew-symmetric.
    """
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation_from_vector(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix exp(S(phi)) of a rotation vector (Rodrigues' formula).

    Args:
        phi: Rotation vector theta u, shape (3,) [rad].

    Returns:
        R, shape (3, 3), a rotation by |phi| about phi / |phi|.
    """
    theta = math.sqrt(float(phi @ phi))
    K = skew(phi)
    if theta < 1e-8:  # second-order series, exact to rounding below 1e-8 rad
        return _EYE3 + K + 0.5 * (K @ K)
    return _EYE3 + (math.sin(theta) / theta) * K + ((1.0 - math.cos(theta)) / theta**2) * (K @ K)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Rotation vector (log map) of a rotation matrix, the inverse of rotation_from_vector.

    Args:
        R: Rotation matrix, shape (3, 3).

    Returns:
        phi = theta u, shape (3,) [rad], theta in [0, pi].
    """
    vee = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    sine = math.sqrt(float(vee @ vee))
    cosine = 0.5 * (float(np.trace(R)) - 1.0)
    theta = math.atan2(sine, cosine)
    if sine < 1e-9:
        if cosine > 0.0:
            return vee  # theta ~ 0: phi ~ vee
        # theta ~ pi: the axis from the symmetric part, R + I = 2 u u^T
        column = np.argmax(np.diag(R))
        axis = (R[:, column] + _EYE3[:, column]) / math.sqrt(2.0 * (1.0 + R[column, column]))
        return theta * axis
    return (theta / sine) * vee


def spd_solve(A: np.ndarray, B: np.ndarray, name: str = "A") -> np.ndarray:
    """Solve A X = B for a symmetric positive definite A (LAPACK dposv, Cholesky).

    Four times faster than ``np.linalg.solve`` on the 6 x 6 and 7 x 7 systems of the loop.

    Args:
        A: SPD matrix, shape (n, n).
        B: Right-hand side, shape (n,) or (n, m).
        name: Name of A in the error message.

    Returns:
        X, shaped like B.

    Raises:
        DomainError: A is not positive definite (a singular inertia or Jacobian).
    """
    _, X, info = lapack.dposv(A, B)
    if info != 0:
        raise DomainError("spd_solve", {name: A.round(6).tolist()},
                          f"{name} is not positive definite (Cholesky pivot {info}); check the "
                          "inertial parameters or move away from the singularity")
    return X  # type: ignore[no-any-return]


def pad_rotation(tool_axis: np.ndarray) -> np.ndarray:
    """Flange orientation whose z axis (the pad normal) is ``tool_axis`` and x axis points down.

    Args:
        tool_axis: Horizontal unit vector, world components, shape (3,).

    Returns:
        R, shape (3, 3), columns [x; y; z] of the flange in world components.
    """
    z = np.asarray(tool_axis, dtype=float)
    x = np.array([0.0, 0.0, -1.0])
    return np.column_stack([x, np.cross(z, x), z])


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


@dataclass(frozen=True)
class IKConfig:
    """Resolved-rate inverse kinematics of the reference joint vector.

    Attributes:
        pose_gain_per_s: k_ik, gain of the pose error feedback [1/s].
        posture_gain_per_s: k_posture, null-space gain towards the home posture [1/s].
        damping: lambda of J^+ = J^T (J J^T + lambda^2 I)^-1 [m].
    """

    pose_gain_per_s: float = 100.0
    posture_gain_per_s: float = 1.0
    damping: float = 1e-4

    def __post_init__(self) -> None:
        """Reject non-positive gains, naming the field."""
        require_above("pose_gain_per_s", self.pose_gain_per_s)
        if not (math.isfinite(self.posture_gain_per_s) and self.posture_gain_per_s >= 0.0):
            raise ConfigurationError("posture_gain_per_s", self.posture_gain_per_s, ">= 0 1/s")
        require_above("damping", self.damping)


@dataclass(frozen=True)
class ArmConfig:
    """One upright arm.

    Attributes:
        base_position_m: Base origin in the world, (3,) [m].
        base_yaw_rad: Rotation of the base about world z [rad].
        home_joint_positions_rad: Home posture (IK seed and null-space target), (7,) [rad].
        servo: Joint servo.
        ik: Resolved-rate IK.
    """

    base_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_yaw_rad: float = 0.0
    home_joint_positions_rad: tuple[float, ...] = HOME_JOINT_POSITIONS_RAD
    servo: ServoConfig = field(default_factory=ServoConfig)
    ik: IKConfig = field(default_factory=IKConfig)

    def __post_init__(self) -> None:
        """Reject a home posture of the wrong length or outside the joint limits."""
        home = np.asarray(self.home_joint_positions_rad, dtype=float)
        if home.shape != (7,):
            raise InputShapeError("ArmConfig", "home_joint_positions_rad", home.shape, (7,))
        if np.any(np.abs(home) > lwr4.POSITION_LIMITS) or not np.all(np.isfinite(home)):
            raise ConfigurationError("home_joint_positions_rad", tuple(home),
                                     "finite angles within the joint limits (docs/models.md#arms)")
        if len(self.base_position_m) != 3:
            raise InputShapeError("ArmConfig", "base_position_m", (len(self.base_position_m),),
                                  (3,))


def facing_pair(servo: ServoConfig | None = None) -> tuple[ArmConfig, ArmConfig]:
    """The default team: two arms facing each other across the table along world x.

    Robot 1 at x = -BASE_DISTANCE_M / 2 (yaw 0) grips the box's -y face with its tool axis
    along +y; robot 2 at x = +BASE_DISTANCE_M / 2 (yaw pi) grips the +y face. The layout is
    symmetric under a half turn about the vertical through the box, so both arms share the
    home posture. The grip axis is world y, the axis of the paper's relative motion
    (experiment iii); the bases are not on that axis because experiment (i) sweeps the box
    0.36 m along it, which would fold one arm beyond its elbow limit.

    Args:
        servo: Joint servo of both arms (default ServoConfig()).

    Returns:
        The two arm configurations.
    """
    servo = servo or ServoConfig()
    half = 0.5 * BASE_DISTANCE_M
    return (ArmConfig((-half, 0.0, 0.0), 0.0, servo=servo),
            ArmConfig((half, 0.0, 0.0), math.pi, servo=servo))


class Arm:
    """Kinematics in world components, joint servo, forward dynamics and wrench estimate.

    Hot paths call the generated native functions only
    (:mod:`haptic_codegen.generated.native.lwr4`).
    """

    def __init__(self, config: ArmConfig) -> None:
        """Precompute the base rotation and the servo gains of ``config``."""
        self.config = config
        c, s = math.cos(config.base_yaw_rad), math.sin(config.base_yaw_rad)
        #: Base rotation R_b, (3, 3), and its twist form blockdiag(R_b, R_b), (6, 6).
        self.base_rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.base_twist_rotation = np.zeros((6, 6))
        self.base_twist_rotation[:3, :3] = self.base_twist_rotation[3:, 3:] = self.base_rotation
        self.base_position = np.array(config.base_position_m, dtype=float)
        self.home = np.array(config.home_joint_positions_rad, dtype=float)
        omega = 2.0 * math.pi * config.servo.bandwidth_hz
        inertia = np.diag(lwr4.mass_matrix(self.home)).copy()
        #: Servo gains K_p [N m/rad] and K_d [N m s/rad], (7,).
        self.stiffness = omega**2 * inertia
        self.damping = 2.0 * config.servo.damping_ratio * omega * inertia
        self.limits = lwr4.POSITION_LIMITS
        self.torque_limits = lwr4.TORQUE_LIMITS
        self._ik_damping = config.ik.damping**2 * np.eye(6)

    # kinematics --------------------------------------------------------------------------
    def flange_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flange position and orientation in the world.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            p, shape (3,) [m], and R, shape (3, 3), world components.
        """
        T = lwr4.forward_kinematics(q)
        return self.base_rotation @ T[:3, 3] + self.base_position, self.base_rotation @ T[:3, :3]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric flange Jacobian in world components, [v; omega] = J qdot.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            J, shape (6, 7) [m/rad | 1].
        """
        return self.base_twist_rotation @ lwr4.jacobian(q)

    def cartesian_inertia(self, q: np.ndarray) -> np.ndarray:
        """Flange Cartesian inertia Lambda = (J M^-1 J^T)^-1 in world components.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            Lambda, shape (6, 6) [kg | kg m | kg m^2].
        """
        Rb = self.base_twist_rotation
        return Rb @ lwr4.cartesian_inertia(q) @ Rb.T

    # servo and dynamics --------------------------------------------------------------------
    def servo_torque(self, q: np.ndarray, qdot: np.ndarray, q_ref: np.ndarray,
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

    def acceleration(self, q: np.ndarray, qdot: np.ndarray, tau: np.ndarray,
                     wrench: np.ndarray | None, J: np.ndarray | None = None) -> np.ndarray:
        """Forward dynamics qddot = M^-1 (tau + J^T h - c - g).

        Args:
            q: Joint angles, shape (7,) [rad].
            qdot: Joint rates, shape (7,) [rad/s].
            tau: Joint torques, shape (7,) [N m].
            wrench: h applied at the flange by the environment, world, shape (6,) [N | N m],
                or None for none.
            J: World Jacobian at q if already computed, shape (6, 7).

        Returns:
            qddot, shape (7,) [rad/s^2].
        """
        generalised = tau - lwr4.bias_forces(q, qdot)
        if wrench is not None:
            generalised += (self.jacobian(q) if J is None else J).T @ wrench
        return spd_solve(lwr4.mass_matrix(q), generalised, "M(q)")

    def estimate_wrench(self, q: np.ndarray, qdot: np.ndarray, tau_measured: np.ndarray,
                        qddot_model: np.ndarray | None = None) -> np.ndarray:
        """Flange wrench from the joint torques, h_hat = J^{#T} (M qddot_m + c + g - tau_measured).

        Args:
            q: Joint angles, shape (7,) [rad].
            qdot: Joint rates, shape (7,) [rad/s].
            tau_measured: Joint-torque sensor readings, shape (7,) [N m].
            qddot_model: Acceleration of the model term M qddot_m (e.g. the servo's reference
                acceleration), shape (7,) [rad/s^2], or None to neglect the inertial term.

        Returns:
            h_hat, the wrench on the flange by the environment, world, shape (6,) [N | N m]
            (exact for a static arm; in motion it errs by J^{#T} M (qddot - qddot_m)).
        """
        external = lwr4.bias_forces(q, qdot) - tau_measured
        if qddot_model is not None:
            external += lwr4.mass_matrix(q) @ qddot_model
        return self.base_twist_rotation @ (lwr4.dynamically_consistent_inverse(q).T @ external)

    def kinetic_energy(self, q: np.ndarray, qdot: np.ndarray) -> float:
        """T = 1/2 qdot^T M(q) qdot [J]."""
        return 0.5 * float(qdot @ lwr4.mass_matrix(q) @ qdot)

    # inverse kinematics --------------------------------------------------------------------
    def resolved_rate(self, q_ref: np.ndarray, position: np.ndarray, rotation: np.ndarray,
                      twist: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """One step of the resolved-rate IK towards a reference flange pose and twist.

        Args:
            q_ref: Current reference angles, shape (7,) [rad].
            position: Reference flange position at the end of the step, world, (3,) [m].
            rotation: Reference flange orientation at the end of the step, world, (3, 3).
            twist: Reference flange twist [v; omega], world, shape (6,) [m/s | rad/s].
            dt: Step [s].

        Returns:
            The next q_ref (7,) [rad], qdot_ref (7,) [rad/s] and whether a joint limit
            clipped it.
        """
        ik = self.config.ik
        p, R = self.flange_pose(q_ref)
        J = self.jacobian(q_ref)
        error = np.empty(6)
        error[:3] = position - p
        error[3:] = rotation_vector(rotation @ R.T)
        # J^+ = J^T (J J^T + lambda^2 I)^-1; the null-space projector uses the same J^+
        pseudo_inverse = spd_solve(J @ J.T + self._ik_damping, J, "J J^T").T
        qdot = pseudo_inverse @ (twist + ik.pose_gain_per_s * error)
        if ik.posture_gain_per_s > 0.0:
            posture = ik.posture_gain_per_s * (self.home - q_ref)
            qdot += posture - pseudo_inverse @ (J @ posture)
        q_next = q_ref + dt * qdot
        clipped = bool(np.any(np.abs(q_next) > self.limits))
        if clipped:
            q_next = np.clip(q_next, -self.limits, self.limits)
            qdot = (q_next - q_ref) / dt
        return q_next, qdot, clipped

    def inverse_kinematics(self, position: np.ndarray, rotation: np.ndarray,
                           seed: np.ndarray | None = None, iterations: int = 2000,
                           tolerance: float = 1e-7) -> np.ndarray:
        """Joint angles of a flange pose, by resolved-rate iterations from ``seed``.

        Args:
            position: Flange position, world, shape (3,) [m].
            rotation: Flange orientation, world, shape (3, 3).
            seed: Start (default the home posture), shape (7,) [rad].
            iterations: Largest number of iterations.
            tolerance: Stop when the pose error norm is below this [m | rad].

        Returns:
            q, shape (7,) [rad], within the joint limits.

        Raises:
            ConfigurationError: the pose is not reached (unreachable or beyond a limit).
        """
        q = self.home.copy() if seed is None else np.array(seed, dtype=float)
        zero = np.zeros(6)
        gain = self.config.ik.pose_gain_per_s
        for _ in range(iterations):
            q, _, _ = self.resolved_rate(q, position, rotation, zero, 0.5 / gain)
            p, R = self.flange_pose(q)
            error = math.hypot(float(np.linalg.norm(position - p)),
                               float(np.linalg.norm(rotation_vector(rotation @ R.T))))
            if error < tolerance:
                return q
        raise ConfigurationError(
            "flange pose", f"p = {np.round(position, 4).tolist()} m",
            f"a pose the arm at {self.base_position.tolist()} m reaches within its joint limits "
            f"(IK error {error:.2e} after {iterations} iterations); move the grasp or the base")
