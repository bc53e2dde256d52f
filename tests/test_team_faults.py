"""Robot-team faults that end a run safely: a NaN joint angle, a diverging servo.

Both are detected the tick they occur, counted by kind, stop the run in the safe state
and keep the log up to that tick (docs/hardware.md#safety). The allocator's forced solver
failures fall back within the device limits.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.fault_campaign import team as campaign
from haptic_codegen.runtime.team.control.arms import facing_pair
from haptic_codegen.runtime.team.control.joint_servo import ServoConfig
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig, simulate


@pytest.mark.slow
def test_a_nan_joint_angle_stops_the_run_safely_with_its_log() -> None:
    schedule = FaultSchedule([Fault(FaultKind.NAN, 0.2, math.inf, channel=5)])
    result = simulate(TeamSimulationConfig(duration_s=0.4, joint_encoder_faults=schedule))
    assert result.stopped_early and result.stop_cause == "joint_encoder_nonfinite"
    assert result.fault_counts["joint_encoder_nonfinite"] == 1
    assert result.fault_counts["diverged"] == 0
    assert result.log.rows == 200  # every tick before the fault


def test_a_diverging_servo_is_detected_and_counted() -> None:
    """A 1 MHz joint servo (the bandwidth a CLI user could type) makes the joints run away."""
    arms = tuple(replace(arm, servo=ServoConfig(bandwidth_hz=1e6)) for arm in facing_pair())
    result = simulate(TeamSimulationConfig(duration_s=0.4, arms=arms))
    assert result.stop_cause == "servo_divergence"
    assert result.fault_counts["servo_divergence"] == 1


def test_a_stable_servo_is_not_flagged() -> None:
    result = simulate(TeamSimulationConfig(duration_s=0.2))
    assert not result.stopped_early and result.fault_counts["servo_divergence"] == 0


def test_forced_solver_failures_fall_back_within_the_limits() -> None:
    row = campaign.run_case(campaign.TeamCase("allocator", "SOLVER_ERROR", 30, "solves"))
    assert row["counted"] == "allocator_fallbacks=30"
    assert row["outcome"] == "scaled fallback within the device limits"


@pytest.mark.parametrize("iterations", [1, 3])
def test_the_c_allocator_at_its_iteration_limit_falls_back_within_the_limits(
        iterations: int) -> None:
    row = campaign.run_case(campaign.TeamCase("allocator", "ITERATION_LIMIT", iterations,
                                              "iterations"))
    fallbacks = int(str(row["counted"]).removeprefix("allocator_fallbacks="))
    assert fallbacks > 150  # of 200 solves; the rest are within the limits (closed form)
    assert row["outcome"] == "scaled fallback within the device limits"
