r"""Position-based impedance of the cooperative and relative subtasks (eq. 15 of paper T).

Each subtask s (cooperative c, or relative r of a robot pair) follows the desired error
dynamics of paper T eq. 15 with the signs of docs/conventions.md#team,

.. math::

    M_s (\dot v_s - \dot v_s^d) + D_s (v_s - v_s^d) + h^K_s(x_s, x_s^d) = h^m_s,

M_s = blockdiag(m I_3, I I_3), D_s = blockdiag(d_t I_3, d_r I_3) (TABLE I), h^K the stiffness
wrench: k (p - p^d) for the translation and Caccavale's quaternion torque
2 E^T(eta, eps) kappa eps, E = eta I - S(eps) (docs/models.md#arms) for the orientation error (eta,
eps)
of x_s relative to x_s^d. h^m_s is the measured subtask wrench of paper T eq. 14, [h_c; h_r] =
P_s^T h.

Position-based (admittance) form: the controller integrates the error e = x_s - x_s^d of a
*compliant reference* x_s from the measured wrench and outputs the reference twist
v_s = v_s^d + edot, which the team's projection (paper T eq. 11) and the arms' IK and joint servos
track. v_s^d and its rate drop out of the error dynamics, so vdot^d (docs/conventions.md#team: "keep
vdot_r^d") is honoured exactly.

Discretisation: for the translation the error dynamics are linear, M ë + D ė + K e = h,
and are propagated EXACTLY over a period with h held (zero-order hold, matrix exponential).
For the orientation the error is the rotation vector phi (the quaternion is exp(phi / 2)),
propagated by the same exact map of I phi'' + d_r phi' + kappa phi = t + (kappa phi - t^K),
the bracket (the quaternion torque's departure from kappa phi, O(|phi|^3)) held over the step.

Desired inertias (not given in paper T; docs/models.md#arms): m = 10 kg and I = 0.2 kg m^2. Every
subtask is then overdamped, d^2 > 4 m k: 200^2 = 40000 > 20000 (cooperative), 300^2 = 90000 >
20000 (relative) and 5^2 = 25 > 4 x 0.2 x 15 = 12 (rotation); the slowest poles are
-2.93 rad/s (cooperative), -1.77 rad/s (relative) and -3.49 rad/s (rotation), none faster
than -28.2 rad/s, far below the 1 kHz controller's Nyquist rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from haptic_codegen.runtime.core.errors import ConfigurationError, InputShapeError
from haptic_codegen.runtime.team.rotations import skew

__all__ = [
    "COOPERATIVE_GAINS",
    "RELATIVE_GAINS",
    "ImpedanceGains",
    "SubtaskImpedance",
    "quaternion_error_torque",
    "quaternion_from_rotation_vector",
    "second_order_step_response",
]


@dataclass(frozen=True)
class ImpedanceGains:
    """Desired inertia, damping and stiffness of one subtask (eq. 15, TABLE I of paper T).

    Attributes:
        inertia_kg: m, translational desired inertia [kg] (not in the paper; 10 kg chosen).
        rotational_inertia_kgm2: I, rotational desired inertia [kg m^2] (0.2 chosen).
        damping_n_s_per_m: d_t [N s/m] (TABLE I: 200 cooperative, 300 relative).
        rotational_damping_nms_per_rad: d_r [N m s/rad] (TABLE I: 5).
        stiffness_n_per_m: k [N/m] (TABLE I: 500).
        rotational_stiffness_nm_per_rad: kappa [N m/rad] (TABLE I: 15).
    """

    damping_n_s_per_m: float
    inertia_kg: float = 10.0
    rotational_inertia_kgm2: float = 0.2
    rotational_damping_nms_per_rad: float = 5.0
    stiffness_n_per_m: float = 500.0
    rotational_stiffness_nm_per_rad: float = 15.0

    def __post_init__(self) -> None:
        """Reject non-positive inertias and damping or negative stiffness, naming the field."""
        for name in ("damping_n_s_per_m", "inertia_kg", "rotational_inertia_kgm2",
                     "rotational_damping_nms_per_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite value > 0")
        for name in ("stiffness_n_per_m", "rotational_stiffness_nm_per_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(name, value, "a finite value >= 0")

    @property
    def overdamped(self) -> bool:
        """Whether d^2 > 4 m k for the translation and the rotation."""
        return (self.damping_n_s_per_m**2 > 4 * self.inertia_kg * self.stiffness_n_per_m
                and self.rotational_damping_nms_per_rad**2
                > 4 * self.rotational_inertia_kgm2 * self.rotational_stiffness_nm_per_rad)


#: TABLE I of paper T, cooperative behaviour (desired inertias chosen, module docstring).
COOPERATIVE_GAINS = ImpedanceGains(damping_n_s_per_m=200.0)
#: TABLE I of paper T, relative behaviour.
RELATIVE_GAINS = ImpedanceGains(damping_n_s_per_m=300.0)


def quaternion_from_rotation_vector(phi: np.ndarray) -> tuple[float, np.ndarray]:
    """Unit quaternion (eta, eps) of the rotation exp(S(phi)).

    Args:
        phi: Rotation vector theta u, shape (3,) [rad].

    Returns:
        eta = cos(theta / 2) [1] and eps = sin(theta / 2) u, shape (3,).
    """
    theta = math.sqrt(float(phi @ phi))
    if theta < 1e-12:
        return 1.0, 0.5 * phi
    return math.cos(0.5 * theta), (math.sin(0.5 * theta) / theta) * phi


def quaternion_error_torque(eta: float, eps: np.ndarray, stiffness: float | np.ndarray
                            ) -> np.ndarray:
    """Caccavale's rotational stiffness torque 2 E^T(eta, eps) K eps, E = eta I - S(eps).

    The torque of the h^K term of paper T eq. 15 (docs/models.md#arms) for the orientation error
    (eta, eps) of
    the actual frame relative to the desired one: for an error of theta about a unit axis u
    and K = kappa I it is kappa sin(theta) u (the gradient of the potential
    2 kappa |eps|^2 = kappa (1 - cos theta)), pushing the error back when it sits on the
    left-hand side of paper T eq. 15.

    Args:
        eta: Scalar part of the error quaternion [1].
        eps: Vector part, shape (3,) [1].
        stiffness: kappa [N m/rad], a scalar or a symmetric (3, 3) matrix.

    Returns:
        The torque, shape (3,) [N m], in the components of eps.
    """
    eps = np.asarray(eps, dtype=float)
    if eps.shape != (3,):
        raise InputShapeError("quaternion_error_torque", "eps", eps.shape, (3,))
    K = np.asarray(stiffness, dtype=float)
    spring = K * eps if K.ndim == 0 else K @ eps
    E = eta * np.eye(3) - skew(eps)
    return 2.0 * (E.T @ spring)


def second_order_step_response(time_s: np.ndarray, inertia: float, damping: float,
                               stiffness: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Analytic response of m ë + d ė + k e = h, e(0) = ė(0) = 0, to a step h.

    Args:
        time_s: Times t >= 0, shape (n,) [s].
        inertia: m > 0.
        damping: d with d^2 > 4 m k (overdamped).
        stiffness: k > 0.
        step: h.

    Returns:
        e(t) and ė(t), shapes (n,) (units of h / k and h / (k s)).
    """
    root = math.sqrt(damping**2 - 4.0 * inertia * stiffness)
    s1, s2 = (-damping + root) / (2 * inertia), (-damping - root) / (2 * inertia)
    final = step / stiffness
    e = final * (1.0 - (s2 * np.exp(s1 * time_s) - s1 * np.exp(s2 * time_s)) / (s2 - s1))
    edot = final * (s1 * s2 / (s2 - s1)) * (np.exp(s2 * time_s) - np.exp(s1 * time_s))
    return e, edot


def _zero_order_hold(inertia: float, damping: float, stiffness: float, dt: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation [e; ė]+ = Phi [e; ė] + Gamma h of m ë + d ė + k e = h."""
    augmented = np.zeros((3, 3))
    augmented[0, 1] = 1.0
    augmented[1, 0], augmented[1, 1], augmented[1, 2] = -stiffness / inertia, \
        -damping / inertia, 1.0 / inertia
    exponential = scipy.linalg.expm(augmented * dt)
    return exponential[:2, :2].copy(), exponential[:2, 2].copy()


class SubtaskImpedance:
    """The compliant reference of one 6-DoF subtask (module docstring), in one frame.

    The frame is the caller's: wrenches in and twists out are in the same components (world
    for the cooperative subtask; the reference frame of the pair's first robot for a relative
    subtask, in which a held grasp does not turn with a cooperative rotation).

    Attributes:
        position_error: e_p = p - p^d, shape (3,) [m].
        velocity_error: ė_p = v - v^d, shape (3,) [m/s].
        rotation_error: phi, rotation vector of the orientation relative to the desired one,
            shape (3,) [rad].
        angular_velocity_error: omega - omega^d, shape (3,) [rad/s].
    """

    def __init__(self, gains: ImpedanceGains, period_s: float) -> None:
        """Precompute the exact one-period maps of ``gains`` for the period ``period_s``."""
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ConfigurationError("period_s", period_s, "a finite period > 0 s")
        self.gains, self.period_s = gains, period_s
        self._translation = _zero_order_hold(gains.inertia_kg, gains.damping_n_s_per_m,
                                             gains.stiffness_n_per_m, period_s)
        self._rotation = _zero_order_hold(gains.rotational_inertia_kgm2,
                                          gains.rotational_damping_nms_per_rad,
                                          gains.rotational_stiffness_nm_per_rad, period_s)
        self.position_error = np.zeros(3)
        self.velocity_error = np.zeros(3)
        self.rotation_error = np.zeros(3)
        self.angular_velocity_error = np.zeros(3)

    def set_equilibrium(self, wrench: np.ndarray) -> None:
        """Start at rest at the static equilibrium h^K = h of a constant wrench.

        Args:
            wrench: Expected steady subtask wrench [f; t], shape (6,) [N | N m].
        """
        gains = self.gains
        self.position_error = np.asarray(wrench[:3], dtype=float) / gains.stiffness_n_per_m
        torque = np.asarray(wrench[3:], dtype=float)
        magnitude = math.sqrt(float(torque @ torque))
        kappa = gains.rotational_stiffness_nm_per_rad
        if magnitude >= kappa:
            raise ConfigurationError("wrench", tuple(wrench), f"a torque below kappa = {kappa} "
                                     "N m, the largest the orientation spring holds")
        # kappa sin(theta) u = t
        self.rotation_error = (math.asin(magnitude / kappa) / magnitude * torque
                               if magnitude > 0.0 else np.zeros(3))
        self.velocity_error = np.zeros(3)
        self.angular_velocity_error = np.zeros(3)

    def stiffness_wrench(self) -> np.ndarray:
        """h^K of the current error: [k e_p; 2 E^T kappa eps], shape (6,) [N | N m]."""
        eta, eps = quaternion_from_rotation_vector(self.rotation_error)
        wrench = np.empty(6)
        wrench[:3] = self.gains.stiffness_n_per_m * self.position_error
        wrench[3:] = quaternion_error_torque(eta, eps, self.gains.rotational_stiffness_nm_per_rad)
        return wrench

    def step(self, wrench: np.ndarray) -> np.ndarray:
        """Advance the error dynamics one period under the measured subtask wrench.

        Args:
            wrench: h^m_s [f; t], shape (6,) [N | N m], held over the period.

        Returns:
            The twist deviation v_s - v_s^d at the end of the period, shape (6,)
            [m/s | rad/s]; add v_s^d for the reference twist.
        """
        Phi, Gamma = self._translation
        e, edot = self.position_error, self.velocity_error
        self.position_error = Phi[0, 0] * e + Phi[0, 1] * edot + Gamma[0] * wrench[:3]
        self.velocity_error = Phi[1, 0] * e + Phi[1, 1] * edot + Gamma[1] * wrench[:3]
        Phi, Gamma = self._rotation
        phi, phidot = self.rotation_error, self.angular_velocity_error
        # kappa phi - 2 E^T kappa eps = kappa (1 - sin(theta) / theta) phi for an isotropic
        # kappa (2 E^T eps = 2 eta eps = sin(theta) u): the quaternion torque in closed form
        theta = math.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
        shortfall = 1.0 - math.sin(theta) / theta if theta > 1e-4 else theta * theta / 6.0
        torque = wrench[3:] + (self.gains.rotational_stiffness_nm_per_rad * shortfall) * phi
        self.rotation_error = Phi[0, 0] * phi + Phi[0, 1] * phidot + Gamma[0] * torque
        self.angular_velocity_error = Phi[1, 0] * phi + Phi[1, 1] * phidot + Gamma[1] * torque
        deviation = np.empty(6)
        deviation[:3] = self.velocity_error
        deviation[3:] = self.angular_velocity_error
        return deviation
