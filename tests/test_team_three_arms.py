"""The team of N = 3 robots: grasp geometry, projections in the closed loop, the carry.

See docs/experiments.md#three-arm-carry and docs/conventions.md#team.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.runtime.team.control.arms import TRIO_BOX_SIZE_M, ArmConfig, carrying_trio
from haptic_codegen.runtime.team.control.joint_servo import ServoConfig
from haptic_codegen.runtime.team.experiments import three_arm
from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig
from haptic_codegen.runtime.team.simulation import (
    TeamSimulation,
    TeamSimulationConfig,
    simulate,
)

GRIP_N = 24.0
TRIO_BOX = BoxConfig(mass_kg=1.5, size_m=TRIO_BOX_SIZE_M)


def _held(duration_s: float, **changes: object) -> TeamSimulationConfig:
    config = TeamSimulationConfig(duration_s=duration_s, arms=carrying_trio(), box=TRIO_BOX,
                                  box_position_m=(0.0, 0.0, 0.305), pad_gap_m=-GRIP_N / 2.0e4,
                                  grip_force_n=GRIP_N, held=True, settle_s=0.3)
    return replace(config, **changes)  # type: ignore[arg-type]


def test_trio_grasp_balances_and_every_arm_reaches_its_pad() -> None:
    arms = carrying_trio()
    forces = sum(arm.grip_fraction * np.array(arm.grasp_axis) for arm in arms)
    np.testing.assert_allclose(forces, 0.0, atol=1e-15)  # the pad forces cancel along y
    moments = sum(np.cross(np.array(arm.grasp_offset_m), arm.grip_fraction
                           * np.array(arm.grasp_axis)) for arm in arms)
    np.testing.assert_allclose(moments, 0.0, atol=1e-15)  # and about the box centre
    simulation = TeamSimulation(_held(0.1))
    half = 0.5 * TRIO_BOX_SIZE_M[1]
    expected = np.array([[-0.1, -half, 0.305], [0.0, half, 0.305], [0.1, -half, 0.305]])
    # each pad pressed in by its share of the grip: 0.6 mm for 12 N, 1.2 mm for 24 N
    expected[:, 1] += np.array([0.5, -1.0, 0.5]) * GRIP_N / 2.0e4
    np.testing.assert_allclose(simulation.flange_positions(), expected, atol=1e-6)
    assert len(simulation.relatives) == 2


@pytest.mark.slow
def test_held_trio_box_keeps_its_grip_and_does_not_drop() -> None:
    run = simulate(_held(0.4))
    assert not run.stopped_early
    assert run.fault_counts["object_drop"] == 0
    pads = run.log["pad_normal_force"][-100:].mean(axis=0)
    np.testing.assert_allclose(pads, [12.0, 24.0, 12.0], rtol=0.1)
    box = run.log["box_position"]
    assert float(np.max(np.abs(box - box[0]))) < 2e-3  # held within 2 mm


@pytest.mark.slow
def test_three_arm_cooperative_command_has_no_relative_reference() -> None:
    """J_sr P_sc = 0 for N = 3: the cooperative reference moves no pair (command level)."""
    def command(time: float) -> tuple[np.ndarray, np.ndarray]:
        v_c = np.array([0.02, 0.03, 0.04, 0.0, 0.0, 0.1]) * math.sin(2.0 * math.pi * time)
        return v_c, np.zeros(12)

    run = simulate(_held(0.2, command=command, wrench_feedback=False))
    log = run.log
    assert log["cooperative_reference_relative_velocity"].shape[1] == 6  # two pairs
    assert np.max(np.abs(log["cooperative_reference_relative_velocity"])) <= 1e-9
    assert np.max(np.abs(log["cooperative_reference_relative_angular_velocity"])) <= 1e-9
    # J_sr P_sr = I: the composed team twist carries exactly the relative reference
    np.testing.assert_allclose(log["reference_relative_velocity"],
                               log["relative_velocity_reference"], rtol=0, atol=1e-12)


def test_three_arm_command_of_the_two_arm_shape_is_refused() -> None:
    def two_arm_command(_: float) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(6), np.zeros(6)

    with pytest.raises(InputShapeError, match="command"):
        simulate(_held(0.01, command=two_arm_command, settle_s=0.0))


def test_team_sizes_without_generated_functions_are_refused() -> None:
    arms = carrying_trio()
    with pytest.raises(ConfigurationError, match="arms"):
        TeamSimulationConfig(duration_s=1.0, arms=(*arms, arms[0]))
    with pytest.raises(ConfigurationError, match="grasp_axis"):
        ArmConfig(grasp_axis=(0.0, 0.0, 1.0))
    with pytest.raises(ConfigurationError, match="grip_fraction"):
        ArmConfig(grip_fraction=0.0)


def test_carry_profile_integrates_to_the_commanded_displacement() -> None:
    profile = three_arm.carry_profile(lift_m=0.05, carry_m=0.1)
    dt = 1e-3
    displacement = sum(profile(k * dt)[0][:3] for k in range(6500)) * dt
    np.testing.assert_allclose(displacement, [0.1, 0.0, 0.0], atol=1e-9)
    lifted = sum(profile(k * dt)[0][2] for k in range(2000)) * dt
    assert lifted == pytest.approx(0.05, abs=1e-9)


@pytest.mark.slow
def test_three_arm_carry_moves_the_box_where_commanded(tmp_path: object) -> None:
    base = TeamSimulationConfig(duration_s=1.0,
                                arms=carrying_trio(ServoConfig(torque_noise_std_nm=0.0)))
    result = three_arm.three_arm_carry(base, duration_s=6.0)
    summary = result.summary
    assert summary["stopped_early"] is False
    assert summary["object_drop"] == 0 and summary["joint_limit"] == 0
    np.testing.assert_allclose(summary["box_displacement_m"], [0.1, 0.0, 0.0], atol=3e-3)
    assert summary["box_lift_m"] == pytest.approx(0.05, abs=3e-3)
    assert min(summary["joint_limit_margin_min_deg"]) > 10.0  # type: ignore[type-var]
    assert min(summary["pad_normal_force_min_N"]) > 10.0  # type: ignore[type-var]
    with pytest.raises(ConfigurationError, match="duration_s"):
        three_arm.three_arm_carry(base, duration_s=5.0)
