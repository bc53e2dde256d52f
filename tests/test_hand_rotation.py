"""The hand's rotation in the command (paper T eqs. 16-17) and the rotated pick-and-place.

See docs/models.md#operator and docs/experiments.md#rotated-pick-and-place.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.runtime.team.experiments.pick_and_place import pick_and_place
from haptic_codegen.runtime.team.experiments.teleoperation import REFERENCE_SUBJECT
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.haptics.virtual_object import virtual_object_twist
from haptic_codegen.runtime.team.operator.command_mapping import (
    CommandMapping,
    CommandMappingConfig,
)
from haptic_codegen.runtime.team.operator.dropout import HoldThenStop
from haptic_codegen.runtime.team.operator.human import Operator, Phase
from haptic_codegen.runtime.team.operator.mocap import (
    HAND_ORIENTATION_NOISE_STD_RAD,
    HandPose,
    MocapConfig,
    MotionCapture,
)
from haptic_codegen.runtime.team.operator.subject import OperatorConfig
from haptic_codegen.runtime.team.rotations import rotation_from_vector, rotation_vector

PERIOD_S = 0.01  # [s] 100 Hz frames
NORMALS = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
CENTRE = np.array([0.0, 0.0, 0.3])
#: no filter, no dead band, no rate limit: the bare paper T eqs. 16-20
BARE = CommandMappingConfig(velocity_filter_hz=0.0, translation_dead_band_m_s=0.0,
                            rotation_dead_band_rad_s=0.0, radius_dead_band_m_s=0.0,
                            hand_rotation_dead_band_rad_s=0.0,
                            translation_rate_limit_m_s2=1e9, rotation_rate_limit_rad_s2=1e9,
                            relative_rate_limit_m_s2=1e9)


def _grasp(rotation: np.ndarray, centre: np.ndarray = CENTRE) -> np.ndarray:
    """Thumb and index 80 mm apart along the hand's y axis about ``centre`` (2, 3) [m]."""
    half = rotation @ np.array([0.0, 0.04, 0.0])
    return np.stack([centre - half, centre + half])


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                                  (0.6, 0.0, 0.8)])
def test_pure_hand_rotation_commands_a_pure_cooperative_rotation(
        axis: tuple[float, float, float]) -> None:
    """The hand turns about the virtual object's centre at 0.4 rad/s: v_c^d = [0; omega_b],
    v_r^d = 0 (paper T eq. 16: the object turns with the hand), the roll about the
    fingertip line (axis y) included, which two fingertip markers alone cannot see."""
    omega = 0.4 * np.array(axis)
    mapping = CommandMapping(BARE)
    for k in range(30):
        rotation = rotation_from_vector(omega * k * PERIOD_S)
        command = mapping.update(k * PERIOD_S, _grasp(rotation), NORMALS,
                                 hand_rotation=rotation)
        if k > 0:
            np.testing.assert_allclose(command.cooperative_twist[:3], 0.0, atol=1e-12)
            np.testing.assert_allclose(command.cooperative_twist[3:], omega, atol=1e-12)
            np.testing.assert_allclose(command.relative_twist, 0.0, atol=1e-12)


def test_hand_twist_maps_through_eq_17_to_the_virtual_object() -> None:
    """A hand turning about its back (not the object): the object's centre swings on
    omega_b x r_h,vo, as eq. 17 with S^T(r_h,vo) gives."""
    omega = np.array([0.0, 0.0, 0.5])
    hand_back = np.array([-0.04, 0.0, 0.35])
    offset = CENTRE - hand_back  # r_h,vo at t = 0, world
    mapping = CommandMapping(BARE)
    for k in range(3):
        rotation = rotation_from_vector(omega * k * PERIOD_S)
        centre = hand_back + rotation @ offset
        command = mapping.update(k * PERIOD_S, _grasp(rotation, centre), NORMALS,
                                 hand_rotation=rotation)
    # midpoint of the last frame interval: the rate of a chord of the circle
    half = rotation_from_vector(omega * 1.5 * PERIOD_S)
    expected = virtual_object_twist(np.concatenate([np.zeros(3), omega]), half @ offset)
    chord = 2.0 * math.sin(0.5 * 0.5 * PERIOD_S) / (0.5 * PERIOD_S)  # |chord| / arc
    np.testing.assert_allclose(command.cooperative_twist[:3], chord * expected[:3], atol=1e-12)
    np.testing.assert_allclose(command.cooperative_twist[3:], omega, atol=1e-12)


def test_still_hand_under_orientation_noise_commands_no_rotation() -> None:
    """The hand-back dead band holds a still hand under the mocap's orientation noise."""
    rng = np.random.default_rng(7)
    mapping = CommandMapping()
    rotations = []
    for k in range(3000):
        noise = rotation_from_vector(rng.normal(0.0, HAND_ORIENTATION_NOISE_STD_RAD, 3))
        rotations.append(np.linalg.norm(mapping.update(
            k * PERIOD_S, _grasp(np.eye(3)), NORMALS, hand_rotation=noise).cooperative_twist[3:]))
    # the dead band is the 99th percentile of the filtered rate: rare, small leaks
    assert np.mean(np.array(rotations) > 0.0) < 0.02
    assert max(rotations) < 0.05


@pytest.mark.slow
def test_mocap_orientation_noise_has_the_configured_spread() -> None:
    sigma = 2e-3
    mocap = MotionCapture(MocapConfig(track_hand=True, orientation_noise_std_rad=sigma,
                                      latency_s=0.0, seed=4))
    truth = HandPose(np.array([0.1, 0.0, 0.4]), rotation_from_vector(np.array([0.2, 0.0, 0.5])))
    errors = []
    for k in range(8000):
        for frame in mocap.step(k * PERIOD_S, _grasp(np.eye(3)), truth):
            assert frame.hand is not None
            errors.append(rotation_vector(frame.hand.rotation @ truth.rotation.T))
    spread = np.std(np.array(errors), axis=0)
    np.testing.assert_allclose(spread, sigma, rtol=0.03)
    hold = HoldThenStop(2)
    view = hold.update(frame)
    assert view.hand is frame.hand  # the policy passes the hand pose on


def test_mocap_interpolates_the_hand_rotation_between_samples() -> None:
    mocap = MotionCapture(MocapConfig(track_hand=True, orientation_noise_std_rad=0.0,
                                      noise_std_m=0.0, latency_s=0.0, rate_hz=100.0))
    tips = _grasp(np.eye(3))
    mocap.step(0.0, tips, HandPose(np.zeros(3), np.eye(3)))
    turn = np.array([0.0, 0.0, 0.3])
    frames = mocap.step(0.015, tips, HandPose(np.zeros(3), rotation_from_vector(turn)))
    assert len(frames) == 1 and frames[0].hand is not None  # the frame at 10 ms
    np.testing.assert_allclose(rotation_vector(frames[0].hand.rotation), turn * 10 / 15,
                               atol=1e-12)


def test_bad_hand_arguments_raise_typed_errors() -> None:
    mocap = MotionCapture(MocapConfig(track_hand=True))
    with pytest.raises(ConfigurationError, match="true_hand"):
        mocap.step(0.0, _grasp(np.eye(3)))
    with pytest.raises(ConfigurationError, match="orthonormal"):
        mocap.step(0.0, _grasp(np.eye(3)), HandPose(np.zeros(3), 2.0 * np.eye(3)))
    with pytest.raises(InputShapeError, match="hand_rotation"):
        CommandMapping().update(0.0, _grasp(np.eye(3)), NORMALS, hand_rotation=np.eye(2))
    with pytest.raises(ConfigurationError, match="orientation_noise_std_rad"):
        MocapConfig(orientation_noise_std_rad=-1.0)
    with pytest.raises(ConfigurationError, match="place_yaw_rad"):
        OperatorConfig(place_yaw_rad=3.0)


@pytest.mark.slow
def test_operator_turns_the_hand_and_fingertips_during_the_transport() -> None:
    yaw = math.radians(30.0)
    operator = Operator(REFERENCE_SUBJECT, FeedbackType.DF, 0, 3,
                        OperatorConfig(place_yaw_rad=yaw))
    straight = Operator(REFERENCE_SUBJECT, FeedbackType.DF, 0, 3)
    for k in range(12000):
        felt = 2.0 if k > 1000 else 0.0
        tips = operator.step(k * 1e-3, felt)
        reference = straight.step(k * 1e-3, felt)
        if operator.phase < Phase.TRANSPORT:
            np.testing.assert_array_equal(tips, reference)  # unchanged before the turn
    assert operator.phase is Phase.DONE
    assert operator.yaw_rad == pytest.approx(yaw, abs=1e-12)
    line = tips[1] - tips[0]
    assert math.atan2(-line[0], line[1]) == pytest.approx(yaw, abs=1e-9)
    np.testing.assert_allclose(operator.hand.rotation, rotation_from_vector(
        np.array([0.0, 0.0, yaw])), atol=1e-12)


@pytest.mark.slow
def test_rotated_pick_and_place_places_the_box_turned() -> None:
    """The operator turns the hand 30 deg: the box is placed turned the same way, by the
    commanded rotation (the dead band and rate limit of the mapping take the rest)."""
    yaw = math.radians(30.0)
    result = pick_and_place(feedback="DF", place_yaw_rad=yaw)
    summary, log = result.summary, result.logs["pick_and_place"]
    assert summary["object_drop"] == 0 and summary["stopped_early"] is False
    turned = float(summary["box_yaw_final_rad"])  # type: ignore[arg-type]
    assert 0.5 * yaw < turned < yaw
    # the box turned by what the team was commanded: the integral of omega_c,z^d
    commanded = float(np.sum(log["coop_angular_velocity_desired"][:, 2]) * 1e-3)
    assert turned == pytest.approx(commanded, abs=0.02)
    assert log["hand_yaw"][-1] == pytest.approx(yaw, abs=1e-12)
