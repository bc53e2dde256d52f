"""Feedback mapping, paper T eqs. 21-24 (docs/conventions.md#team, docs/models.md#operator)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    ConfigurationError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.team.haptics.feedback_config import (
    SCALE_HAND,
    FeedbackMappingConfig,
    FeedbackType,
    InternalShare,
    TiltMapping,
)
from haptic_codegen.runtime.team.haptics.feedback_mapping import (
    FeedbackMapping,
    literal_tilt_angles,
    thimble_rotations,
)

GRAVITY = 9.81  # [m/s^2]
OBJECT_MASS = 1.0  # [kg] the box of paper T section V-A
ROBOTS = np.array([[0.5, 0.15, 0.3], [0.5, -0.15, 0.3]])  # [m] robot 1 on +y
TIPS = np.array([[0.3, 0.04, 0.1], [0.3, -0.04, 0.1]])  # [m] thumb on +y, index on -y


def _held_box(grip_n: float) -> np.ndarray:
    """Wrenches the two robots apply to a held 1 kg box, gripping with ``grip_n`` each."""
    weight = OBJECT_MASS * GRAVITY / 2
    return np.array([0.0, -grip_n, weight, 0, 0, 0, 0.0, grip_n, weight, 0, 0, 0])


def _map(grip_n: float, tips: np.ndarray = TIPS, **fields: object):  # type: ignore[no-untyped-def]
    config = FeedbackMappingConfig(**fields)  # type: ignore[arg-type]
    return FeedbackMapping(config).update(_held_box(grip_n), ROBOTS, tips)


def test_paper_grasp_splits_into_weight_shear_and_grip_normal() -> None:
    command = _map(20.0, internal_share=InternalShare.LITERAL)
    assert command.grip_force_n == pytest.approx(20.0, rel=1e-12)
    np.testing.assert_allclose(command.cooperative_wrench, [0, 0, 9.81, 0, 0, 0], atol=1e-12)
    normal = SCALE_HAND * 20.0 / 2  # paper T eq. 23: s_h |f_r| / M_f = 1.5667 N per finger
    shear = SCALE_HAND * 9.81 / 2  # paper T eq. 22 with s_h: half the scaled weight, 0.7685 N
    # thimble frame of the thumb: z_t = +y (into its pad), x_t = world x, y_t = -world z
    np.testing.assert_allclose(command.thimble_forces, [[0, shear, normal], [0, -shear, normal]],
                               atol=1e-12)
    np.testing.assert_allclose(command.finger_forces[:, 2], -shear, rtol=1e-12)  # felt: down
    tilt = math.atan(shear / normal)  # 26.13 deg < 30 deg: not clamped
    assert math.degrees(tilt) == pytest.approx(26.13, abs=0.01)
    poses = command.platform_poses
    np.testing.assert_allclose(np.abs(poses[:, 0]), tilt, rtol=1e-12)
    np.testing.assert_allclose(poses[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(poses[:, 2], 0.002 * normal, rtol=1e-12)  # k_t F_z = 3.13 mm
    assert not command.tilt_limited.any()


def test_by_default_each_finger_feels_the_grip_its_own_pad_carries() -> None:
    """Paper T eq. 23 without its 1/M (docs/deviations.md): s_h |f_r| on every finger."""
    command = _map(20.0)
    normal, shear = SCALE_HAND * 20.0, SCALE_HAND * 9.81 / 2  # 3.133 N, 0.7685 N
    np.testing.assert_allclose(command.thimble_forces, [[0, shear, normal], [0, -shear, normal]],
                               atol=1e-12)
    tilt = math.atan(shear / normal)  # 13.78 deg
    np.testing.assert_allclose(np.abs(command.platform_poses[:, 0]), tilt, rtol=1e-12)
    np.testing.assert_allclose(command.platform_poses[:, 2], 0.002 * normal, rtol=1e-12)
    # DF now equals CF's cue at CF's threshold grip, and exceeds it above
    cue = _map(20.0, feedback_type=FeedbackType.CF)
    np.testing.assert_allclose(cue.thimble_forces, command.thimble_forces, atol=1e-12)
    literal = _map(20.0, internal_share=InternalShare.LITERAL)
    np.testing.assert_allclose(literal.thimble_forces[:, 2], normal / 2, rtol=1e-12)


def test_literal_eq_24_diverges_to_90_deg_while_the_default_stays_within_30() -> None:
    literal = _map(20.0, tilt_mapping=TiltMapping.LITERAL)
    np.testing.assert_allclose(np.abs(literal.paper_angles[:, 1]), math.pi / 2, rtol=1e-15)
    np.testing.assert_allclose(np.abs(literal.platform_poses[:, 0]), math.pi / 2, rtol=1e-15)
    # near the paper's grasp: the hand rolled by gamma about x gives the pads a normal share
    # of the weight ~ sin(gamma); the literal tilt is 90 deg - gamma, the default <= 30 deg
    for gamma_deg in (10.0, 1.0, 0.1):
        gamma = math.radians(gamma_deg)
        turn = np.array([[1, 0, 0], [0, math.cos(gamma), -math.sin(gamma)],
                         [0, math.sin(gamma), math.cos(gamma)]])
        tips = (TIPS - TIPS.mean(axis=0)) @ turn.T + TIPS.mean(axis=0)
        for grip in (5.0, 20.0, 30.0):
            literal = _map(grip, tips, tilt_mapping=TiltMapping.LITERAL)
            tilt = np.max(np.abs(literal.paper_angles), axis=1)
            np.testing.assert_allclose(np.degrees(tilt), 90.0 - gamma_deg, rtol=1e-9)
            default = _map(grip, tips)
            poses = default.platform_poses
            tilts = np.arccos(np.cos(poses[:, 0]) * np.cos(poses[:, 1]))
            assert np.all(tilts <= math.radians(30.0) * (1 + 1e-12))


def test_default_tilt_is_clamped_at_30_deg_below_the_slip_grip() -> None:
    # slip starts at ~9 N (docs/models.md#arms); printed 1/M: shear 0.77 N > normal 0.71 N
    command = _map(9.0, internal_share=InternalShare.LITERAL)
    assert math.degrees(math.atan(9.81 / 9.0)) == pytest.approx(47.46, abs=0.01)
    np.testing.assert_allclose(np.abs(command.platform_poses[:, 0]), math.radians(30.0),
                               rtol=1e-12)
    assert command.tilt_limited.all()
    # the clamp keeps the azimuth: the tilt stays a pure roll, towards the shear
    np.testing.assert_allclose(command.platform_poses[:, 1], 0.0, atol=1e-15)


@pytest.mark.parametrize(("kind", "level"), [(FeedbackType.CF, 20.0), (FeedbackType.BF, 7.0)])
def test_cue_feedback_switches_a_fixed_level_at_its_threshold(kind: FeedbackType,
                                                               level: float) -> None:
    below = _map(level - 0.01, feedback_type=kind, include_external=False)
    at = _map(level, feedback_type=kind, include_external=False)
    above = _map(3.0 * level, feedback_type=kind, include_external=False)
    assert not below.cue_active and at.cue_active and above.cue_active
    np.testing.assert_allclose(below.thimble_forces, 0.0, atol=1e-15)
    # s_h 20 N = 3.133 N (CF), s_h 7 N = 1.097 N (BF) on every finger, whatever the grip
    for command in (at, above):
        np.testing.assert_allclose(command.thimble_forces[:, 2], SCALE_HAND * level, rtol=1e-12)
        np.testing.assert_allclose(command.thimble_forces[:, :2], 0.0, atol=1e-12)
        np.testing.assert_allclose(command.platform_poses[:, 2], 0.002 * SCALE_HAND * level,
                                   rtol=1e-12)
    np.testing.assert_allclose(below.platform_poses, 0.0, atol=1e-15)  # rest


def test_no_feedback_renders_nothing() -> None:
    command = _map(25.0, feedback_type=FeedbackType.NF)
    np.testing.assert_array_equal(command.thimble_forces, 0.0)
    np.testing.assert_array_equal(command.platform_poses, 0.0)
    assert command.grip_force_n == pytest.approx(25.0) and not command.cue_active


def test_dynamic_feedback_without_external_part_is_the_papers_study_rendering() -> None:
    command = _map(12.0, include_external=False, internal_share=InternalShare.LITERAL)
    np.testing.assert_allclose(command.thimble_forces[:, 2], SCALE_HAND * 12.0 / 2, rtol=1e-12)
    per_pad = _map(12.0, include_external=False)
    np.testing.assert_allclose(per_pad.thimble_forces[:, 2], SCALE_HAND * 12.0, rtol=1e-12)
    np.testing.assert_allclose(command.platform_poses[:, :2], 0.0, atol=1e-15)


@pytest.mark.parametrize("grasp_model", ["wrench", "force"])
def test_external_forces_reproduce_the_scaled_cooperative_wrench(grasp_model: str) -> None:
    rng = np.random.default_rng(21)
    tips = TIPS + rng.normal(0.0, 0.01, (2, 3))
    line = (tips[0] - tips[1]) / np.linalg.norm(tips[0] - tips[1])
    mapping = FeedbackMapping(FeedbackMappingConfig(grasp_model=grasp_model))  # type: ignore[arg-type]
    for _ in range(5):
        wrench = rng.normal(0.0, 5.0, 12)
        command = mapping.update(wrench, ROBOTS, tips)
        applied = -np.einsum("mij,mj->mi", thimble_rotations(tips), command.external_forces)
        arms = tips - tips.mean(axis=0)
        force, torque = command.cooperative_wrench[:3], command.cooperative_wrench[3:]
        # paper T eq. 22 with s_h: the fingertips apply s_h f_c to the virtual object
        np.testing.assert_allclose(applied.sum(axis=0), SCALE_HAND * force, atol=1e-12)
        if grasp_model == "force":  # and s_h t_c, less its part about the fingertip line
            torque_off_line = torque - (torque @ line) * line
            np.testing.assert_allclose(np.cross(arms, applied).sum(axis=0),
                                       SCALE_HAND * torque_off_line, atol=1e-12)


def test_internal_force_lies_along_the_line_between_the_fingertips() -> None:
    rng = np.random.default_rng(22)
    for _ in range(5):
        tips = rng.normal(0.0, 0.05, (2, 3))
        command = FeedbackMapping(FeedbackMappingConfig(
            include_external=False, internal_share=InternalShare.LITERAL)).update(
            _held_box(15.0), ROBOTS, tips)
        line = (tips[0] - tips[1]) / np.linalg.norm(tips[0] - tips[1])
        expected = SCALE_HAND * 15.0 / 2 * np.array([line, -line])  # outwards = into the pads
        np.testing.assert_allclose(command.finger_forces, expected, atol=1e-12)


def test_reaction_wrench_convention_and_weighted_inertia() -> None:
    on_robot = FeedbackMapping(FeedbackMappingConfig(wrenches_act_on="robot")).update(
        -_held_box(20.0), ROBOTS, TIPS)
    np.testing.assert_allclose(on_robot.thimble_forces, _map(20.0).thimble_forces, atol=1e-12)
    # equal robot inertias: the weighted relative projection gives the same grip force
    inertia = np.kron(np.eye(2), np.diag([8.0, 8.0, 8.0, 0.3, 0.3, 0.3]))
    weighted = FeedbackMapping().update(_held_box(20.0), ROBOTS, TIPS, inertia=inertia)
    assert weighted.grip_force_n == pytest.approx(20.0, rel=1e-12)
    with pytest.raises(DomainError):
        FeedbackMapping().update(_held_box(20.0), ROBOTS, TIPS, inertia=-np.eye(12))


def test_three_robots_take_the_strongest_relative_force() -> None:
    angles = np.radians([0.0, 120.0, 240.0])
    robots = np.column_stack([0.3 * np.cos(angles), 0.3 * np.sin(angles), np.full(3, 0.3)])
    inward = -(robots - robots.mean(axis=0)) / np.linalg.norm(robots - robots.mean(axis=0),
                                                              axis=1)[:, None]
    wrench = np.concatenate([np.concatenate([10.0 * n, np.zeros(3)]) for n in inward])
    command = FeedbackMapping(FeedbackMappingConfig(robots=3)).update(wrench, robots, TIPS)
    assert command.relative_wrench.shape == (12,)
    np.testing.assert_allclose(command.cooperative_wrench, 0.0, atol=1e-12)  # pure squeeze
    pairs = np.linalg.norm(command.relative_wrench.reshape(2, 6)[:, :3], axis=1)
    assert command.grip_force_n == pytest.approx(float(np.max(pairs)), rel=1e-15)


def test_literal_angles_of_the_printed_formula() -> None:
    assert literal_tilt_angles(np.array([1.0, -1.0, 0.0])) == (math.pi / 2, -math.pi / 2)
    assert literal_tilt_angles(np.array([0.0, 0.0, 0.0])) == (0.0, 0.0)
    alpha, beta = literal_tilt_angles(np.array([1.0, 2.0, 2.0]))
    assert (alpha, beta) == (pytest.approx(math.atan(0.5)), pytest.approx(math.pi / 4))


# ------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(("field", "value"), [
    ("feedback_type", "DF"), ("tilt_mapping", "literal"), ("robots", 4),
    ("force_scale", 0.0), ("compliance_m_per_n", -0.002), ("include_external", 1),
    ("grasp_model", "point"), ("wrenches_act_on", "hand"), ("constant_cue_n", 0.0),
    ("tilt_max_rad", math.pi / 2), ("displacement_range_m", (0.008, 0.0)),
    ("along_finger", (0.0, 0.0, 0.0)), ("internal_share", "literal"), ("backend", "c"),
])
def test_bad_configuration_is_rejected_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'"):
        FeedbackMappingConfig(**{field: value})  # type: ignore[arg-type]


def test_bad_update_arguments_raise_typed_errors_naming_them() -> None:
    mapping = FeedbackMapping()
    box = _held_box(20.0)
    with pytest.raises(InputShapeError, match="'robot_wrenches'"):
        mapping.update(box[:6], ROBOTS, TIPS)
    with pytest.raises(NonFiniteInputError, match="'robot_wrenches'"):
        mapping.update(np.full(12, np.nan), ROBOTS, TIPS)
    with pytest.raises(InputShapeError, match="'robot_positions'"):
        mapping.update(box, ROBOTS[:1], TIPS)
    with pytest.raises(InputShapeError, match="'fingertips'"):
        mapping.update(box, ROBOTS, TIPS[:1])
    with pytest.raises(InputShapeError, match="'rotations'"):
        mapping.update(box, ROBOTS, TIPS, rotations=np.eye(3))
    with pytest.raises(ArgumentRangeError, match="'rotations'"):
        mapping.update(box, ROBOTS, TIPS, rotations=np.stack([np.eye(3), -np.eye(3)]))
    with pytest.raises(InputShapeError, match="'inertia'"):
        mapping.update(box, ROBOTS, TIPS, inertia=np.eye(6))
    with pytest.raises(ArgumentRangeError, match="'fingertips'"):
        thimble_rotations(np.zeros((2, 3)))
    with pytest.raises(ArgumentRangeError, match="'along_finger'"):
        thimble_rotations(TIPS, (0.0, 1.0, 0.0))
