"""The named layouts of the team's fused control tick: its controller state and its gains.

See docs/models.md#team-loop. ``make codegen`` writes them to
``haptic_codegen.generated.layouts`` as ``TEAM_LOOP_N2_CONTROLLER_STATE``,
``TEAM_LOOP_N2_GAINS`` (and ``N3``); the runtime packs and unpacks by name.
"""

from __future__ import annotations

from haptic_codegen.generated._layout import Field, Layout
from haptic_codegen.modeling.lwr4.model import DH
from haptic_codegen.modeling.team.model import check_robot_count

__all__ = ["IMPEDANCE_STATE", "JOINTS", "controller_state_layout", "gains_layout"]

JOINTS = DH.dof  # 7 joints of the LWR 4+
IMPEDANCE_STATE = 12  # [position error, velocity error, rotation vector, angular velocity error]
_IMPEDANCE = IMPEDANCE_STATE


def controller_state_layout(robots: int) -> Layout:
    """The controller state of N robots (layout ``team_loop.n{N}_controller_state``)."""
    n = check_robot_count(robots)
    return Layout(f"team_loop.n{n}_controller_state", (
        Field("qdot_previous", JOINTS * n, "rad/s", "joint rates of the last tick, arm-major"),
        Field("p_ref", 3 * n, "m", "reference flange positions, world, arm-major"),
        Field("R_ref", 9 * n, "1", "reference flange orientations, world, row-major per arm"),
        Field("q_ref", JOINTS * n, "rad", "joint references of the IK, arm-major"),
        Field("cooperative", _IMPEDANCE, "m | m/s | rad | rad/s",
              "cooperative impedance error [e_p, edot_p, phi, phidot], world"),
        Field("relative", _IMPEDANCE * (n - 1), "m | m/s | rad | rad/s",
              "relative impedance errors of pairs (i, i+1), frame of reference flange i"),
    ))


def gains_layout(robots: int) -> Layout:
    """The gains and settings of N robots (layout ``team_loop.n{N}_gains``)."""
    n = check_robot_count(robots)
    zoh = "ZOH map [Phi00, Phi01, Phi10, Phi11, Gamma0, Gamma1]"
    return Layout(f"team_loop.n{n}_gains", (
        Field("base_position_m", 3 * n, "m", "arm base origins, world"),
        Field("base_yaw_rad", n, "rad", "arm base rotations about world z"),
        Field("servo_stiffness", JOINTS * n, "N m/rad", "joint servo K_p", minimum=0.0),
        Field("servo_damping", JOINTS * n, "N m s/rad", "joint servo K_d", minimum=0.0),
        Field("torque_noise_std_nm", n, "N m", "joint-torque sensor noise sigma", minimum=0.0),
        Field("ik_pose_gain_per_s", n, "1/s", "k_ik", minimum=0.0, strict=True),
        Field("ik_posture_gain_per_s", n, "1/s", "k_posture", minimum=0.0),
        Field("ik_damping", n, "m", "lambda of the damped pseudo-inverse", minimum=0.0,
              strict=True),
        Field("home_rad", JOINTS * n, "rad", "home postures (null-space targets)"),
        Field("cooperative_translation", 6, "SI", "cooperative translational " + zoh),
        Field("cooperative_rotation", 6, "SI", "cooperative rotational " + zoh),
        Field("cooperative_kappa", 1, "N m/rad", "cooperative rotational stiffness",
              minimum=0.0),
        Field("relative_translation", 6, "SI", "relative translational " + zoh),
        Field("relative_rotation", 6, "SI", "relative rotational " + zoh),
        Field("relative_kappa", 1, "N m/rad", "relative rotational stiffness", minimum=0.0),
        Field("period_s", 1, "s", "control period dt", minimum=0.0, strict=True),
        Field("wrench_feedback", 1, "1", "1: feed the measured wrenches to the impedances"),
        Field("acceleration_compensation", 1, "1", "1: M qddot_m in the wrench estimate"),
    ))
