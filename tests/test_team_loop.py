"""The generated team control tick and closed loop against the numpy reference.

See docs/models.md#team-loop (issue 12 items 1 and 3).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from helpers import assert_close, assert_forms_agree

from haptic_codegen.generated import layouts
from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.native import team_loop
from haptic_codegen.modeling.registry import casadi_functions
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.team.control.arms import carrying_trio, facing_pair
from haptic_codegen.runtime.team.control.joint_servo import ServoConfig
from haptic_codegen.runtime.team.experiments import autonomous
from haptic_codegen.runtime.team.experiments.three_arm import TRIO_BOX_MASS_KG, TRIO_BOX_SIZE_M
from haptic_codegen.runtime.team.fused_loop import FusedLoop, scan_closed_loop, step_closed_loop
from haptic_codegen.runtime.team.generated_loop import (
    controller_gains,
    controller_state,
    load_controller_state,
)
from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig
from haptic_codegen.runtime.team.simulation import (
    SafeStopError,
    TeamSimulation,
    TeamSimulationConfig,
    simulate,
)
from haptic_codegen.runtime.team.team_log import new_team_log, record_tick

TRIO_BOX = BoxConfig(mass_kg=TRIO_BOX_MASS_KG, size_m=TRIO_BOX_SIZE_M)
TICK_FIELDS = ("subtask_twist", "flange_wrenches", "cooperative_wrench", "relative_wrench",
               "reference_cooperative", "reference_relative", "flange_offset",
               "reference_relative_velocity", "cooperative_reference_relative_twist",
               "joint_positions", "joint_torques")


def _motion(time: float) -> tuple[np.ndarray, np.ndarray]:
    """A translation and a rotation of the team with a squeeze: every term of the tick."""
    wave = math.sin(2 * math.pi * time)
    v_c = np.array([0.02, 0.03, 0.04, 0.05, -0.04, 0.1]) * wave
    v_r = np.array([0.0, 0.002, 0.0, 0.0, 0.0, 0.0]) * wave
    return v_c, v_r


def _held_config() -> TeamSimulationConfig:
    """The box held at the experiments' grip, moved and turned by :func:`_motion`."""
    base = autonomous._held(None, 1.0, _motion, 0.0)
    return replace(base, settle_s=0.0)


@pytest.mark.slow
def test_generated_tick_equals_the_numpy_tick_over_1000_ticks() -> None:
    config = _held_config()
    reference = TeamSimulation(replace(config, backend="numpy"))
    generated = TeamSimulation(replace(config, backend="generated"))
    worst = dict.fromkeys(TICK_FIELDS, 0.0)
    start, travel = reference.p_ref[0].copy(), 0.0
    for k in range(1000):
        expected, actual = reference.tick(k * 1e-3), generated.tick(k * 1e-3)
        for name in TICK_FIELDS:
            a, b = np.asarray(getattr(actual, name)), np.asarray(getattr(expected, name))
            worst[name] = max(worst[name], float(np.max(np.abs(a - b))))
        assert actual.grip_force_n == pytest.approx(expected.grip_force_n, abs=1e-9)
        assert dict(actual.fault_counts) == dict(expected.fault_counts)
        travel = max(travel, float(np.linalg.norm(reference.p_ref[0] - start)))
    assert all(error <= 1e-9 for error in worst.values()), worst
    # the run moved and squeezed: the check is not of a resting state
    assert travel > 5e-3
    assert expected.grip_force_n > 5.0
    assert generated.fused is not None and reference.fused is None
    load_controller_state(generated, generated.fused.state[-controller_state(generated).size:])
    np.testing.assert_allclose(np.concatenate(generated.q_ref), np.concatenate(reference.q_ref),
                               rtol=0, atol=1e-9)
    assert reference.box is not None and generated.box is not None
    np.testing.assert_allclose(generated.box.position, reference.box.position, atol=1e-9)


@pytest.mark.slow
def test_fused_loop_without_box_or_table_equals_the_numpy_tick() -> None:
    config = TeamSimulationConfig(duration_s=1.0, box=None, table=None, command=_motion,
                                  wrench_feedback=False, acceleration_compensation=False,
                                  backend="numpy")
    reference = TeamSimulation(config)
    fused = TeamSimulation(replace(config, backend="generated"))
    for k in range(300):
        expected, actual = reference.tick(k * 1e-3), fused.tick(k * 1e-3)
        assert actual.contact is None and actual.box_position is None
        for name in TICK_FIELDS:
            np.testing.assert_allclose(getattr(actual, name), getattr(expected, name),
                                       rtol=0, atol=1e-9, err_msg=name)
    assert float(np.max(np.abs(expected.reference_cooperative))) > 0.01


def _ticked_log(config: TeamSimulationConfig) -> tuple[RunLog, dict[str, int]]:
    """The log of ``config`` written tick by tick through TeamSimulation.tick, as simulate()
    writes the numpy path's (the generated per-tick path that the teleoperation loop runs)."""
    simulation = TeamSimulation(config)
    settle = round(config.settle_s / config.control_period_s)
    ticks = round(config.duration_s / config.control_period_s)
    log = new_team_log(ticks, len(config.arms))
    for k in range(settle + ticks):
        tick = simulation.tick((k - settle) * config.control_period_s)
        if k >= settle:
            record_tick(log, k - settle, tick)
    return log, simulation.counts


@pytest.mark.parametrize("robots", [2, 3])
def test_the_generated_run_is_bit_identical_to_the_generated_tick_by_tick(robots: int) -> None:
    config = replace(_held_config(), duration_s=0.4, settle_s=0.1)
    if robots == 3:
        config = replace(config, arms=carrying_trio(), box=TRIO_BOX,
                         command=lambda t: (_motion(t)[0], np.zeros(12)),
                         pad_gap_m=-24.0 / 2e4, grip_force_n=24.0)
    run = simulate(config)
    log, counts = _ticked_log(config)
    assert run.fault_counts == counts
    assert sorted(run.log.names()) == sorted(log.names())
    for name in log.names():
        np.testing.assert_array_equal(run.log[name], log[name], err_msg=name)
    assert run.log.metadata["backend"] == "generated"
    assert run.real_time_factor > 0.0 and run.simulated_s == pytest.approx(0.5)
    # and the generated run follows the numpy reference
    reference = simulate(replace(config, backend="numpy"))
    for name in ("coop_velocity", "relative_velocity", "grip_force_estimate", "joint_positions",
                 "box_position", "pad_normal_force"):
        scale = max(1.0, float(np.abs(reference.log[name]).max()))
        assert np.abs(run.log[name] - reference.log[name]).max() <= 1e-9 * scale, name


def test_a_diverging_servo_stops_the_generated_run_as_the_tick_does() -> None:
    # a violent command drives the joints past max_joint_speed_radps: a safe stop
    config = replace(_held_config(), duration_s=0.3, max_joint_speed_radps=0.5,
                     command=lambda t: (np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]), np.zeros(6)))
    run = simulate(config)
    assert run.stop_cause == "servo_divergence" and run.stopped_early
    simulation = TeamSimulation(config)
    with pytest.raises(SafeStopError, match="servo_divergence"):
        for k in range(300):
            simulation.tick(k * 1e-3)
    assert len(run.log["time"]) == k
    simulation.counts["servo_divergence"] += 1
    assert run.fault_counts == simulation.counts


@pytest.mark.parametrize(("changes", "field"), [
    ({"arms": facing_pair(ServoConfig(law="lwr_joint_impedance"))}, "arms[0].servo.law"),
    ({"plant_step_s": 2.5e-4}, "plant_step_s"),
    ({"backend": "rk4"}, "backend"),
])
def test_what_the_generated_backend_cannot_run_is_refused_naming_the_field(
        changes: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigurationError) as error:
        TeamSimulationConfig(duration_s=1.0, **changes)  # type: ignore[arg-type]
    assert error.value.field == field
    if field != "backend":
        assert "backend='numpy'" in str(error.value)
        TeamSimulationConfig(duration_s=1.0, backend="numpy", **changes)  # type: ignore[arg-type]


def test_state_packing_round_trips() -> None:
    simulation = TeamSimulation(_held_config())
    state = controller_state(simulation)
    assert state.shape == (layouts.TEAM_LOOP_N2_CONTROLLER_STATE.size,)
    load_controller_state(simulation, state + 0.0)
    np.testing.assert_array_equal(controller_state(simulation), state)
    gains = layouts.TEAM_LOOP_N2_GAINS.unpack(controller_gains(simulation))
    np.testing.assert_array_equal(gains["servo_stiffness"][:7], simulation.arms[0].servo.stiffness)
    assert gains["period_s"] == simulation.period


class _Draws:
    """Stands in for a simulation's rng: returns the given standard-normal rows in turn."""

    def __init__(self, rows: np.ndarray) -> None:
        self.rows, self.k = rows, 0

    def normal(self, *_: object) -> np.ndarray:
        self.k += 1
        return self.rows[self.k - 1].reshape(2, 7)


def _run_inputs(config: TeamSimulationConfig, ticks: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    noise = np.random.default_rng(7).normal(0.0, 1.0, (ticks, 14))
    commands = [config.command(k * config.control_period_s) for k in range(ticks)]
    return noise, np.array([c for c, _ in commands]), np.array([r for _, r in commands])


def test_closed_loop_scan_is_bit_identical_to_the_object_by_object_loop_over_2_s() -> None:
    simulation = TeamSimulation(_held_config())
    noise, cooperative, relative = _run_inputs(simulation.config, 2000)
    final_scan, outputs_scan = scan_closed_loop(simulation, noise, cooperative, relative)
    final_step, outputs_step = step_closed_loop(simulation, noise, cooperative, relative)
    np.testing.assert_array_equal(final_scan, final_step)
    assert len(outputs_scan) == len(outputs_step) == 13
    for scanned, stepped in zip(outputs_scan, outputs_step, strict=True):
        np.testing.assert_array_equal(scanned, np.reshape(stepped, scanned.shape))
    # the box was carried and squeezed, never dropped; the arms stayed servoed
    box = layouts.TEAM_PLANT_N2_STATE.unpack(final_scan[:layouts.TEAM_PLANT_N2_STATE.size])
    assert box["drops"] == 0.0
    assert float(np.min(outputs_scan[1][:, 0])) > 5.0  # pad 1 normal force [N]
    assert float(np.max(np.abs(outputs_scan[6]))) > 0.01  # reference cooperative twist
    assert float(np.max(outputs_scan[0])) < 5.0  # max |qdot| [rad/s]


@pytest.mark.slow
def test_closed_loop_equals_the_numpy_simulation_over_500_ticks() -> None:
    config = _held_config()
    simulation = TeamSimulation(config)
    noise, cooperative, relative = _run_inputs(config, 500)
    final, outputs = scan_closed_loop(simulation, noise, cooperative, relative)
    reference = TeamSimulation(config)
    reference.rng = _Draws(noise)  # type: ignore[assignment]
    worst = 0.0
    for k in range(len(noise)):
        tick = reference.tick(k * simulation.period)
        for index, expected in ((2, tick.subtask_twist), (3, tick.flange_wrenches),
                                (6, tick.reference_cooperative)):
            worst = max(worst, float(np.max(np.abs(outputs[index][k] - expected))))
        assert tick.contact is not None
        assert abs(outputs[1][k][0] - tick.contact.pad_normal_forces_n[0]) <= 1e-9
    assert worst <= 1e-9, worst
    plant = layouts.TEAM_PLANT_N2_STATE.unpack(final[:layouts.TEAM_PLANT_N2_STATE.size])
    np.testing.assert_allclose(plant["joint_positions"], np.concatenate(reference.q),
                               rtol=0, atol=1e-9)
    assert reference.box is not None
    np.testing.assert_allclose(plant["box_position"], reference.box.position, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_generated_python_and_native_equal_casadi_on_a_moving_grasp() -> None:
    simulation = TeamSimulation(_held_config())
    for k in range(50):
        simulation.tick(k * 1e-3)
    loop = FusedLoop(simulation)
    noise = np.random.default_rng(5).normal(0.0, 1.0, 14)
    v_c, v_r = _motion(0.3)
    assert_forms_agree("team_loop", "n2_closed_loop_tick",
                       [loop.state, noise, v_c, v_r, loop.gains, loop.parameters])
    assert_forms_agree("team_loop", "n2_controller_tick",
                       [controller_state(simulation), np.concatenate(simulation.q),
                        np.concatenate(simulation.qdot), np.concatenate(simulation.tau), noise,
                        v_c, v_r, loop.gains])


@pytest.mark.slow
def test_three_arm_tick_native_equals_casadi() -> None:
    functions = casadi_functions("team_loop")
    rng = np.random.default_rng(3)
    state_layout, gains_layout = (layouts.TEAM_LOOP_N3_CONTROLLER_STATE,
                                  layouts.TEAM_LOOP_N3_GAINS)
    home = np.array([-0.986, -1.504, 1.474, 1.549, 0.128, -1.018, -1.683])
    q = np.tile(home, 3) + rng.normal(0, 0.05, 21)
    R = np.column_stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]])
    state = state_layout.pack(
        qdot_previous=rng.normal(0, 0.1, 21), p_ref=rng.normal(0, 0.3, 9),
        R_ref=np.tile(R.ravel(), 3), q_ref=q + rng.normal(0, 1e-3, 21),
        cooperative=rng.normal(0, 1e-3, 12), relative=rng.normal(0, 1e-3, 24))
    zoh = [0.99, 1e-3, -0.5, 0.98, 5e-8, 1e-4]
    gains = gains_layout.pack(
        base_position_m=[-0.55, 0, 0, 0.55, 0, 0, 0, 0.9, 0], base_yaw_rad=[0, math.pi, -1.5],
        servo_stiffness=np.full(21, 400.0), servo_damping=np.full(21, 20.0),
        torque_noise_std_nm=[0.02] * 3, ik_pose_gain_per_s=[100.0] * 3,
        ik_posture_gain_per_s=[1.0] * 3, ik_damping=[1e-4] * 3, home_rad=np.tile(home, 3),
        cooperative_translation=zoh, cooperative_rotation=zoh, cooperative_kappa=15.0,
        relative_translation=zoh, relative_rotation=zoh, relative_kappa=15.0,
        period_s=1e-3, wrench_feedback=1.0, acceleration_compensation=1.0)
    arguments = [state, q, rng.normal(0, 0.2, 21), rng.normal(0, 5, 21), rng.normal(0, 1, 21),
                 rng.normal(0, 0.05, 6), rng.normal(0, 0.01, 12), gains]
    expected = functions["n3_controller_tick"](*arguments)
    actual = team_loop.n3_controller_tick(*arguments)
    for a, b in zip(actual, expected, strict=True):
        assert_close(np.ravel(a), np.ravel(np.asarray(b)), 1e-12)


def test_four_arms_are_refused_with_the_exported_team_sizes() -> None:
    simulation = TeamSimulation(_held_config())
    simulation.arms = simulation.arms * 2
    with pytest.raises(ConfigurationError, match="arms"):
        controller_gains(simulation)
