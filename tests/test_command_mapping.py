"""Command mapping, paper T eqs. 16-20 corrected.

See docs/conventions.md#team, docs/models.md#operator.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.team.haptics.virtual_object import (
    configuration_angular_velocity,
    minimum_enclosing_sphere,
    normals_from_positions,
    relative_translation_directions,
    virtual_object_twist,
)
from haptic_codegen.runtime.team.operator.command_mapping import (
    CommandMapping,
    CommandMappingConfig,
    TeamCommand,
)
from haptic_codegen.runtime.team.operator.dropout import HoldThenStop
from haptic_codegen.runtime.team.operator.mocap import MocapConfig, MotionCapture

PERIOD_S = 0.01  # [s] 100 Hz frames
NORMALS = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])  # robot 1 on +y, robot 2 on -y
#: no filter, no dead band, no rate limit: the bare paper T eqs. 16-20
BARE = CommandMappingConfig(velocity_filter_hz=0.0, translation_dead_band_m_s=0.0,
                            rotation_dead_band_rad_s=0.0, radius_dead_band_m_s=0.0,
                            translation_rate_limit_m_s2=1e9, rotation_rate_limit_rad_s2=1e9,
                            relative_rate_limit_m_s2=1e9)


def _brute_force_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Smallest enclosing sphere among the circumspheres of all affinely independent subsets
    of 1-4 points (the minimum enclosing sphere is one of them)."""
    best: tuple[np.ndarray, float] = (points[0], math.inf)
    for size in range(1, 5):
        for subset in combinations(range(len(points)), size):
            support = points[list(subset)]
            rows = support[1:] - support[0]
            if size > 1 and np.linalg.matrix_rank(rows, tol=1e-9) < size - 1:
                continue
            if size == 1:
                centre = support[0]
            else:
                weights = np.linalg.solve(rows @ rows.T, 0.5 * np.sum(rows * rows, axis=1))
                centre = support[0] + weights @ rows
            radius = float(np.linalg.norm(support[0] - centre))
            if np.all(np.linalg.norm(points - centre, axis=1) <= radius * (1 + 1e-9) + 1e-15):
                if radius < best[1]:
                    best = (centre, radius)
    return best


def _clouds() -> list[np.ndarray]:
    rng = np.random.default_rng(11)
    clouds = [rng.normal(0.0, 0.05, (n, 3)) for n in range(1, 10) for _ in range(6)]
    plane = rng.normal(0.0, 0.05, (7, 3))
    plane[:, 2] = 0.01  # coplanar
    line = np.outer(rng.uniform(-0.1, 0.1, 6), [1.0, 2.0, -0.5])  # collinear
    repeated = np.repeat(rng.normal(0.0, 0.05, (3, 3)), 2, axis=0)  # duplicates
    sphere = rng.normal(0.0, 1.0, (8, 3))
    sphere = 0.04 * sphere / np.linalg.norm(sphere, axis=1)[:, None]  # cospherical
    return [*clouds, plane, line, repeated, sphere]


def test_minimum_enclosing_sphere_equals_the_brute_force_one() -> None:
    for points in _clouds():
        centre, radius = minimum_enclosing_sphere(points)
        expected_centre, expected_radius = _brute_force_sphere(points)
        # rounding of the 3x3 circumcentre solves, points of size 0.1 m
        assert radius == pytest.approx(expected_radius, rel=1e-9, abs=1e-15)
        np.testing.assert_allclose(centre, expected_centre, atol=1e-9)
        assert np.all(np.linalg.norm(points - centre, axis=1) <= radius * (1 + 1e-12) + 1e-15)


def test_enclosing_sphere_of_two_fingertips_is_midpoint_and_half_distance() -> None:
    tips = np.array([[0.1, 0.03, 0.2], [0.12, -0.05, 0.21]])
    centre, radius = minimum_enclosing_sphere(tips)
    np.testing.assert_allclose(centre, tips.mean(axis=0), rtol=0, atol=1e-16)
    assert radius == pytest.approx(0.5 * np.linalg.norm(tips[0] - tips[1]), rel=1e-15)


def test_configuration_angular_velocity_recovers_a_rigid_rotation() -> None:
    rng = np.random.default_rng(12)
    points = rng.normal(0.0, 0.05, (5, 3))
    omega = np.array([0.3, -0.7, 0.2])
    velocity = np.array([0.01, 0.02, -0.03]) + np.cross(omega, points - points[0])
    np.testing.assert_allclose(configuration_angular_velocity(points, velocity), omega,
                               atol=1e-12)
    # two points: only the part of omega orthogonal to the line is observable
    pair = points[:2]
    line = (pair[0] - pair[1]) / np.linalg.norm(pair[0] - pair[1])
    estimate = configuration_angular_velocity(pair, velocity[:2])
    np.testing.assert_allclose(estimate, omega - (omega @ line) * line, atol=1e-12)
    assert configuration_angular_velocity(pair, velocity[:2], min_spread_m=1.0) @ line == 0.0


def _drive(mapping: CommandMapping, tips: list[np.ndarray], normals: np.ndarray = NORMALS
           ) -> list[TeamCommand]:
    return [mapping.update(PERIOD_S * k, p, normals) for k, p in enumerate(tips)]


def test_rigid_translation_gives_zero_relative_and_the_scaled_cooperative_twist() -> None:
    velocity = np.array([0.03, -0.04, 0.05])  # [m/s], |v| = 70.7 mm/s
    start = np.array([[0.0, 0.04, 0.1], [0.01, -0.03, 0.12]])
    tips = [start + velocity * PERIOD_S * k for k in range(200)]
    config = CommandMappingConfig(translation_scale=2.0)
    commands = _drive(CommandMapping(config), tips)
    final = commands[-1]
    speed = float(np.linalg.norm(velocity))
    expected = 2.0 * (speed - config.translation_dead_band_m_s) * velocity / speed
    # 2 s of a 2 Hz first-order filter: exp(-2 pi 2 x 2) ~ 1e-11 left of the step
    np.testing.assert_allclose(final.cooperative_twist[:3], expected, rtol=1e-9)
    np.testing.assert_allclose(final.cooperative_twist[3:], 0.0, atol=1e-12)
    for command in commands:  # a rigid translation never changes the radius
        np.testing.assert_allclose(command.relative_twist, 0.0, atol=1e-12)
        assert abs(command.radius_rate_m_s) <= 1e-12


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_opening_the_fingers_commands_the_robots_apart(sign: float) -> None:
    rate = 0.02  # [m/s] each fingertip moves outwards: the radius grows at 20 mm/s
    tips = [np.array([[0.0, 0.04 + sign * rate * PERIOD_S * k, 0.1],
                      [0.0, -0.04 - sign * rate * PERIOD_S * k, 0.1]]) for k in range(200)]
    config = CommandMappingConfig(radius_scale=1.5)
    final = _drive(CommandMapping(config), tips)[-1]
    radius_rate = sign * (rate - config.radius_dead_band_m_s)
    assert final.radius_rate_m_s == pytest.approx(radius_rate, rel=1e-9)
    # paper T eq. 20: v_r^d = s_r rdot (n_1 - n_2) = 1.5 x 15 mm/s x (0, 2, 0)
    np.testing.assert_allclose(final.relative_twist,
                               [0.0, 2.0 * 1.5 * radius_rate, 0.0, 0.0, 0.0, 0.0], rtol=1e-9,
                               atol=1e-15)
    np.testing.assert_allclose(final.cooperative_twist, 0.0, atol=1e-12)
    assert (final.relative_twist[1] > 0.0) == (sign > 0.0)


def test_hand_motion_matches_eq_17_with_the_corrected_sign() -> None:
    # fingertips fixed in a hand moving with a constant twist v_b about the hand origin p_b
    hand_velocity, omega = np.array([0.02, 0.01, -0.03]), np.array([0.0, 0.0, 0.4])
    in_hand = np.array([[0.08, 0.04, -0.02], [0.09, -0.03, -0.02]])  # [m], hand frame

    def rotation(angle: float) -> np.ndarray:
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def hand(k: int) -> tuple[np.ndarray, np.ndarray]:
        time_s = PERIOD_S * k
        return hand_velocity * time_s, rotation(omega[2] * time_s)

    tips = [p + in_hand @ r.T for p, r in (hand(k) for k in range(60))]
    command = _drive(CommandMapping(BARE), tips)[-1]
    # the estimate is a central difference at the mid-frame instant
    _, turn = hand(59)
    _, previous_turn = hand(58)
    offset = 0.5 * (turn + previous_turn) @ in_hand.mean(axis=0)  # r_h,vo at the midpoint
    expected = virtual_object_twist(np.concatenate([hand_velocity, omega]), offset)
    # O((omega dt)^2) = 1.6e-5 relative error of the finite differences
    np.testing.assert_allclose(command.cooperative_twist[:3], expected[:3], rtol=1e-4)
    # the fingertip line lies in the x-y plane, so omega (about z) is fully observable
    np.testing.assert_allclose(command.cooperative_twist[3:], omega, rtol=1e-4, atol=1e-12)
    np.testing.assert_allclose(command.relative_twist, 0.0, atol=1e-12)
    # paper T eq. 17 as printed, S(r) instead of S^T(r), reverses the rotational contribution
    assert not np.allclose(hand_velocity + np.cross(offset, omega), expected[:3], rtol=1e-3)


@pytest.mark.slow
def test_still_hand_under_marker_noise_commands_nothing_through_the_dead_band() -> None:
    mocap = MotionCapture(MocapConfig(noise_std_m=0.0002, seed=13))
    mapping = CommandMapping()
    still = np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]])
    commands = [mapping.update(f.time_s, f.positions, NORMALS)
                for k in range(3001) for f in mocap.step(0.01 * k, still)]
    cooperative = np.array([c.cooperative_twist for c in commands[50:]])
    relative = np.array([c.relative_twist for c in commands[50:]])
    moving = np.any(cooperative != 0.0, axis=1) | np.any(relative != 0.0, axis=1)
    # dead bands at about the 99th percentile of the filtered noise: 1.3 % of the frames
    # move (measured; 1.1-1.4 % over seeds 1-3), by at most 1.1 mm/s and 3.7 mm/s
    assert np.mean(moving) < 0.03
    assert np.max(np.abs(cooperative[:, :3])) < 0.002  # [m/s] residue above the band
    assert np.max(np.abs(relative)) < 0.006  # [m/s] (2 x the radius residue)


def test_rate_limit_bounds_the_change_per_frame() -> None:
    config = CommandMappingConfig(velocity_filter_hz=0.0, translation_dead_band_m_s=0.0,
                                  translation_rate_limit_m_s2=0.5)
    mapping = CommandMapping(config)
    step = np.array([0.3, 0.0, 0.0])  # [m/s] a sudden hand motion
    tips = [np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]]) + step * PERIOD_S * max(k - 5, 0)
            for k in range(100)]
    speeds = np.array([c.cooperative_twist[0] for c in _drive(mapping, tips)])
    assert np.max(np.diff(speeds)) <= 0.5 * PERIOD_S * (1 + 1e-12)  # 5 mm/s per frame
    # the motion starts at frame 6: 60 steps of 5 mm/s (0.3 m/s at 0.5 m/s^2: 0.6 s)
    assert int(np.argmax(speeds >= 0.3 - 1e-12)) == 6 + 59
    assert mapping.counts["rate_limited"] == 59  # frames 6-64; frame 65 lands exactly


def test_stop_zeros_the_twists_and_restarts_the_differentiation() -> None:
    mapping = CommandMapping(BARE)
    velocity = np.array([0.0, 0.0, 0.05])
    base = np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]])
    for k in range(10):
        moving = mapping.update(PERIOD_S * k, base + velocity * PERIOD_S * k, NORMALS)
    np.testing.assert_allclose(moving.cooperative_twist[:3], velocity, rtol=1e-9)
    stopped = mapping.update(0.10, base + velocity * 0.10, NORMALS, commanding=False)
    assert not stopped.commanding
    np.testing.assert_array_equal(stopped.cooperative_twist, 0.0)
    # after the stop the hand jumped 5 cm: the first fresh frame is a new baseline, no spike
    first = mapping.update(0.50, base + 0.05, NORMALS)
    np.testing.assert_array_equal(first.cooperative_twist, 0.0)
    second = mapping.update(0.51, base + 0.05 + velocity * PERIOD_S, NORMALS)
    np.testing.assert_allclose(second.cooperative_twist[:3], velocity, rtol=1e-9)
    assert mapping.counts["stops"] == 1


def test_held_frames_command_zero_and_the_gap_is_differentiated_over_its_length() -> None:
    mapping = CommandMapping(BARE)
    velocity = np.array([0.04, 0.0, 0.0])
    base = np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]])
    mapping.update(0.0, base, NORMALS)
    mapping.update(0.01, base + velocity * 0.01, NORMALS)
    held = mapping.update(0.02, base + velocity * 0.01, NORMALS, fresh=False)
    np.testing.assert_array_equal(held.cooperative_twist, 0.0)
    back = mapping.update(0.05, base + velocity * 0.05, NORMALS)
    np.testing.assert_allclose(back.cooperative_twist[:3], velocity, rtol=1e-9)  # 4 cm/s
    assert mapping.counts["held_frames"] == 1


def test_dropout_through_hold_then_stop_stops_and_resumes_without_a_spike() -> None:
    schedule = FaultSchedule([Fault(FaultKind.DROPOUT, 1.0, 1.3, channel=0)])
    mocap, policy = MotionCapture(MocapConfig(seed=14), schedule), HoldThenStop(2)
    mapping = CommandMapping()
    velocity = np.array([0.05, 0.0, 0.0])  # [m/s] the hand keeps moving during the dropout
    base = np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]])
    commands = [mapping.follow(policy.update(frame), NORMALS)
                for k in range(2001) for frame in mocap.step(0.001 * k, base + velocity * k
                                                             * 0.001)]
    stamps = np.array([c.time_s for c in commands])
    speed = np.array([c.cooperative_twist[0] for c in commands])
    stopped = stamps[[not c.commanding for c in commands]]
    # last valid thumb at 0.99 s; judged 8 ms after capture: stopped from 1.09 s to 1.29 s
    np.testing.assert_allclose([stopped[0], stopped[-1]], [1.09, 1.29], atol=1e-9)
    assert np.all(speed[(stamps >= 1.09 - 1e-9) & (stamps < 1.3 - 1e-9)] == 0.0)
    held = (stamps > 0.995) & (stamps < 1.085)  # held frames: the command ramps down
    assert np.all(np.diff(speed[held]) <= 1e-12)
    # no spike on resume: never above the hand's speed (the filter only lags, the rate
    # limit of 0.5 m/s^2 caps the ramp), and back to 50 - 6 mm/s (dead band) by 2 s
    assert np.max(speed) <= 0.05
    assert np.max(np.diff(speed)) <= 0.5 * 0.01 * (1 + 1e-12)
    assert speed[-1] == pytest.approx(0.044, abs=0.002)  # marker noise through the filter
    assert mapping.counts["stops"] == policy.counts["stops"] == 1


def test_three_robots_get_two_relative_blocks() -> None:
    normals = normals_from_positions(np.array([[0.3, 0.0, 0.0], [-0.15, 0.26, 0.0],
                                               [-0.15, -0.26, 0.0]]))
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-15)
    mapping = CommandMapping(CommandMappingConfig(robots=3, velocity_filter_hz=0.0,
                                                  radius_dead_band_m_s=0.0,
                                                  relative_rate_limit_m_s2=1e9))
    tips = [np.array([[0.0, 0.04 + 0.01 * PERIOD_S * k, 0.1],
                      [0.0, -0.04 - 0.01 * PERIOD_S * k, 0.1]]) for k in range(3)]
    command = _drive(mapping, tips, normals)[-1]
    assert command.relative_twist.shape == (12,)
    directions = relative_translation_directions(normals).reshape(2, 3)
    np.testing.assert_allclose(command.relative_twist.reshape(2, 6)[:, :3], 0.01 * directions,
                               rtol=1e-9)


# ------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(("field", "value"), [
    ("robots", 1), ("translation_scale", 0.0), ("radius_scale", math.inf),
    ("velocity_filter_hz", -1.0), ("rotation_dead_band_rad_s", -0.1),
    ("relative_rate_limit_m_s2", 0.0), ("min_fingertip_spread_m", math.nan),
])
def test_bad_configuration_is_rejected_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'"):
        CommandMappingConfig(**{field: value})  # type: ignore[arg-type]


def test_bad_update_arguments_raise_typed_errors_naming_them() -> None:
    mapping = CommandMapping()
    tips = np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]])
    with pytest.raises(InputShapeError, match="'fingertips'"):
        mapping.update(0.0, tips[:1], NORMALS)
    with pytest.raises(InputShapeError, match="'fingertips'"):
        mapping.update(0.0, np.zeros((2, 2)), NORMALS)
    with pytest.raises(NonFiniteInputError, match="'fingertips'"):
        mapping.update(0.0, np.full((2, 3), np.nan), NORMALS)
    with pytest.raises(InputShapeError, match="'normals'"):
        mapping.update(0.0, tips, np.zeros((3, 3)))
    with pytest.raises(ArgumentRangeError, match="'normals'"):
        mapping.update(0.0, tips, np.zeros((2, 3)))
    with pytest.raises(NonFiniteInputError, match="'time_s'"):
        mapping.update(math.nan, tips, NORMALS)
    mapping.update(1.0, tips, NORMALS)
    with pytest.raises(ArgumentRangeError, match="'time_s'"):
        mapping.update(1.0, tips, NORMALS)
    with pytest.raises(InputShapeError, match="'points'"):
        minimum_enclosing_sphere(np.zeros((0, 3)))
    with pytest.raises(InputShapeError, match="'points'"):
        minimum_enclosing_sphere([[0.0, 1.0], [1.0]])  # type: ignore[arg-type]
    with pytest.raises(InputShapeError, match="'hand_twist'"):
        virtual_object_twist(np.zeros(3), np.zeros(3))
    with pytest.raises(ArgumentRangeError, match="'robot_positions'"):
        normals_from_positions(np.zeros((2, 3)))
    with pytest.raises(InputShapeError, match="'velocities'"):
        configuration_angular_velocity(tips, np.zeros((3, 3)))
