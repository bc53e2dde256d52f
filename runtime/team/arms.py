"""The simulated KUKA LWR 4+ arms of the team: their layout and the parts of one arm.

See docs/models.md#arms.

An :class:`Arm` is four parts, each in its own module:

* the plant (:mod:`~haptic_codegen.runtime.team.arm_plant`): the generated rigid-body model
  at its base pose, kinematics and forward dynamics in world components;
* the joint servo (:mod:`~haptic_codegen.runtime.team.joint_servo`): the KUKA's position
  mode as a joint PD with gravity compensation (paper T section V-A);
* the wrench estimator (:mod:`~haptic_codegen.runtime.team.wrench_estimator`): the flange
  wrench from the joint-torque sensors (paper T section V-A);
* the resolved-rate IK (:mod:`~haptic_codegen.runtime.team.resolved_rate_ik`) of the
  reference joint vector.

:func:`facing_pair` builds the default layout: two arms facing each other across the table,
bases 1.1 m apart along world x, the grasp 0.55 m in front of each base (module constants);
:func:`pad_rotation` is the flange orientation of a pad facing the box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.team.arm_plant import ArmPlant
from haptic_codegen.runtime.team.joint_servo import JointServo, ServoConfig
from haptic_codegen.runtime.team.resolved_rate_ik import IKConfig, ResolvedRateIK
from haptic_codegen.runtime.team.wrench_estimator import WrenchEstimator

__all__ = [
    "BASE_DISTANCE_M",
    "GRASP_HEIGHT_M",
    "HOME_JOINT_POSITIONS_RAD",
    "Arm",
    "ArmConfig",
    "facing_pair",
    "pad_rotation",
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
    """One arm of the team: its plant, joint servo, wrench estimator and resolved-rate IK.

    Args:
        config: The arm's base pose, home posture, servo and IK.

    Attributes:
        config: ``config``.
        home: Home posture q_home, (7,) [rad] (IK seed and null-space target).
        plant: Kinematics and dynamics in world components.
        servo: The joint servo, its gains tuned at ``home``.
        estimator: The flange wrench from the joint torques.
        ik: The resolved-rate IK of the reference joint vector.
    """

    def __init__(self, config: ArmConfig) -> None:
        self.config = config
        self.home = np.array(config.home_joint_positions_rad, dtype=float)
        self.plant = ArmPlant(config.base_position_m, config.base_yaw_rad)
        self.servo = JointServo(config.servo, self.home)
        self.estimator = WrenchEstimator(self.plant)
        self.ik = ResolvedRateIK(config.ik, self.plant, self.home)
