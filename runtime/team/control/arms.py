"""The simulated KUKA LWR 4+ arms of the team: their layout and the parts of one arm.

See docs/models.md#arms.

An :class:`Arm` is four parts, each in its own module:

* the plant (:mod:`~haptic_codegen.runtime.team.plant.arm`): the generated rigid-body model
  at its base pose, kinematics and forward dynamics in world components;
* the joint servo (:mod:`~haptic_codegen.runtime.team.control.joint_servo`): the KUKA's position
  mode as a joint PD with gravity compensation (paper T section V-A);
* the wrench estimator (:mod:`~haptic_codegen.runtime.team.control.wrench_estimator`): the flange
  wrench from the joint-torque sensors (paper T section V-A);
* the resolved-rate IK (:mod:`~haptic_codegen.runtime.team.control.resolved_rate_ik`) of the
  reference joint vector.

:func:`facing_pair` builds the default layout: two arms facing each other across the table,
bases 1.1 m apart along world x, the grasp 0.55 m in front of each base (module constants);
:func:`carrying_trio` a team of three (two pads on one face of a long box, one on the other);
:func:`pad_rotation` is the flange orientation of a pad facing the box. Each
:class:`ArmConfig` carries its grasp: the face its pad presses on (``grasp_axis``), where on
the face (``grasp_offset_m``) and its share of the grip (``grip_fraction``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.errors import ConfigurationError, InputShapeError
from haptic_codegen.runtime.team.control.joint_servo import JointServo, ServoConfig
from haptic_codegen.runtime.team.control.resolved_rate_ik import IKConfig, ResolvedRateIK
from haptic_codegen.runtime.team.control.wrench_estimator import WrenchEstimator
from haptic_codegen.runtime.team.plant.arm import ArmPlant

__all__ = [
    "BASE_DISTANCE_M",
    "GRASP_HEIGHT_M",
    "HOME_JOINT_POSITIONS_RAD",
    "MIRRORED_HOME_JOINT_POSITIONS_RAD",
    "TRIO_BOX_SIZE_M",
    "Arm",
    "ArmConfig",
    "carrying_trio",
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
#: The home posture mirrored in the base's xz plane (joints 1, 3, 5, 7 negated): flange 0.55 m
#: in front, 0.05 m to the LEFT of the base, tool axis along -y of the base.
MIRRORED_HOME_JOINT_POSITIONS_RAD = (0.986, -1.504, -1.474, 1.549, -0.128, -1.018, 1.683)
#: Edge lengths of the long box of :func:`carrying_trio` [m] (x: along the two pads' face).
TRIO_BOX_SIZE_M = (0.3, 0.1, 0.1)
#: Posture of :func:`carrying_trio`'s third arm at its grasp (the IK seed and its null-space
#: target) [rad]: reaching 0.6 m straight ahead, tool axis forward; >= 20 deg to every limit
#: at the grasp.
_REACHING_HOME_RAD = (-0.834, -1.645, 1.611, 1.698, -0.026, 0.862, -1.635)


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
        grasp_axis: Tool axis of the pad at the grasp, world, (3,) [1]: the inward normal
            of the box face the pad presses on (a unit vector along a box axis; the box
            starts level and unturned).
        grasp_offset_m: Offset of the pad centre from the centre of that face, world,
            (3,) [m], tangential to the face.
        grip_fraction: The pad's share of the grip force [1]: its initial normal force is
            ``grip_fraction`` x TeamSimulationConfig.grip_force_n (1 for both arms of a
            facing pair; 1/2 for each of two pads that face one opposite pad).
    """

    base_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_yaw_rad: float = 0.0
    home_joint_positions_rad: tuple[float, ...] = HOME_JOINT_POSITIONS_RAD
    servo: ServoConfig = field(default_factory=ServoConfig)
    ik: IKConfig = field(default_factory=IKConfig)
    grasp_axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    grasp_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    grip_fraction: float = 1.0

    def __post_init__(self) -> None:
        """Reject a home posture of the wrong length or outside the joint limits."""
        home = np.asarray(self.home_joint_positions_rad, dtype=float)
        if home.shape != (7,):
            raise InputShapeError("ArmConfig", "home_joint_positions_rad", home.shape, (7,))
        if np.any(np.abs(home) > lwr4.POSITION_LIMITS) or not np.all(np.isfinite(home)):
            raise ConfigurationError("home_joint_positions_rad", tuple(home),
                                     "finite angles within the joint limits (docs/models.md#arms)")
        for name in ("base_position_m", "grasp_axis", "grasp_offset_m"):
            value = getattr(self, name)
            if len(value) != 3:
                raise InputShapeError("ArmConfig", name, (len(value),), (3,))
        axis = np.asarray(self.grasp_axis, dtype=float)
        if not (np.all(np.isfinite(axis)) and abs(float(np.linalg.norm(axis)) - 1.0) < 1e-9
                and abs(axis[2]) < 1e-9):
            raise ConfigurationError("grasp_axis", self.grasp_axis,
                                     "a horizontal unit vector (the pad normal, world)")
        if not (math.isfinite(self.grip_fraction) and self.grip_fraction > 0.0):
            raise ConfigurationError("grip_fraction", self.grip_fraction, "a finite share > 0")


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
    return (ArmConfig((-half, 0.0, 0.0), 0.0, servo=servo, grasp_axis=(0.0, 1.0, 0.0)),
            ArmConfig((half, 0.0, 0.0), math.pi, servo=servo, grasp_axis=(0.0, -1.0, 0.0)))


def carrying_trio(servo: ServoConfig | None = None) -> tuple[ArmConfig, ArmConfig, ArmConfig]:
    """Three arms holding the long box of :data:`TRIO_BOX_SIZE_M` (N = 3).

    Robots 1 and 3 press on the box's -y face at x = -0.1 m and x = +0.1 m, each with half
    the grip; robot 2 presses on the +y face at x = 0 with the whole grip, so the three pad
    forces balance (f_1 + f_3 = -f_2 along y, and about z by symmetry). Robot 1 stands where
    it stands in :func:`facing_pair`, shifted 0.1 m to -x (home posture); robot 3 is its
    mirror image across x = 0 (base yaw pi, :data:`MIRRORED_HOME_JOINT_POSITIONS_RAD`);
    robot 2 reaches from the +y side, its base 0.6 m beyond the grasp (yaw -pi/2, a straight
    reaching posture). The grip axis is world y for every pair, as in the facing pair.

    Args:
        servo: Joint servo of the three arms (default ServoConfig()).

    Returns:
        The three arm configurations, in the order of the relative pairs (1, 2), (2, 3).
    """
    servo = servo or ServoConfig()
    x = 0.5 * BASE_DISTANCE_M + 0.1
    half_width = 0.5 * TRIO_BOX_SIZE_M[1]
    return (ArmConfig((-x, 0.0, 0.0), 0.0, servo=servo, grasp_axis=(0.0, 1.0, 0.0),
                      grasp_offset_m=(-0.1, 0.0, 0.0), grip_fraction=0.5),
            ArmConfig((0.0, half_width + 0.6, 0.0), -0.5 * math.pi, _REACHING_HOME_RAD,
                      servo=servo, grasp_axis=(0.0, -1.0, 0.0)),
            ArmConfig((x, 0.0, 0.0), math.pi, MIRRORED_HOME_JOINT_POSITIONS_RAD, servo=servo,
                      grasp_axis=(0.0, 1.0, 0.0), grasp_offset_m=(0.1, 0.0, 0.0),
                      grip_fraction=0.5))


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
