"""The simulated robot team: arms, box, impedance, closed loop.

See docs/conventions.md#team, docs/experiments.md#paper-t, docs/hardware.md#safety.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError, DomainError, InputShapeError
from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.log import load
from haptic_codegen.runtime.team.control.arms import Arm, ArmConfig, facing_pair, pad_rotation
from haptic_codegen.runtime.team.control.impedance import (
    COOPERATIVE_GAINS,
    RELATIVE_GAINS,
    ImpedanceGains,
    SubtaskImpedance,
    quaternion_error_torque,
    quaternion_from_rotation_vector,
    second_order_step_response,
)
from haptic_codegen.runtime.team.control.joint_servo import ServoConfig
from haptic_codegen.runtime.team.control.resolved_rate_ik import IKConfig
from haptic_codegen.runtime.team.experiments import autonomous
from haptic_codegen.runtime.team.plant.arm import spd_solve
from haptic_codegen.runtime.team.plant.grasped_object import (
    GRAVITY_MPS2,
    GRIP_FRICTION_COEFFICIENT,
    BoxConfig,
    ContactConfig,
    GraspedObject,
    TableConfig,
)
from haptic_codegen.runtime.team.rotations import rotation_from_vector, rotation_vector
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig, simulate

NOISE_FREE = facing_pair(ServoConfig(torque_noise_std_nm=0.0))


def _cooperative_motion(time: float) -> tuple[np.ndarray, np.ndarray]:
    """A brisk translation and rotation of the team, no relative motion."""
    v_c = np.array([0.02, 0.05, 0.04, 0.0, 0.0, 0.1]) * math.sin(2 * math.pi * time)
    return v_c, np.zeros(6)


# --- rotations, IK, dynamics -------------------------------------------------------------
def test_rotation_vector_round_trip() -> None:
    rng = np.random.default_rng(3)
    axes = rng.normal(0.0, 1.0, (20, 3))
    angles = rng.uniform(0.0, math.pi - 1e-3, 20)
    for phi in [*(axes.T / np.linalg.norm(axes, axis=1) * angles).T, np.full(3, 1e-10)]:
        # theta < pi: the log map inverts Rodrigues' formula to rounding
        np.testing.assert_allclose(rotation_vector(rotation_from_vector(phi)), phi, atol=1e-12)
    near_pi = rotation_from_vector(np.array([0.0, 0.0, math.pi - 1e-12]))
    # at theta = pi the axis comes from R + I: the rotation is recovered
    np.testing.assert_allclose(rotation_from_vector(rotation_vector(near_pi)), near_pi, atol=1e-9)
    R = rotation_from_vector(rng.normal(0.0, 1.0, 3))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)


def test_inverse_kinematics_reaches_the_grasp_and_clips_at_limits() -> None:
    arm = Arm(facing_pair()[0])
    target, rotation = np.array([0.0, -0.05, 0.30]), pad_rotation(np.array([0.0, 1.0, 0.0]))
    q = arm.ik.solve(target, rotation)
    p, R = arm.plant.flange_pose(q)
    np.testing.assert_allclose(p, target, atol=1e-7)  # the IK tolerance
    np.testing.assert_allclose(R, rotation, atol=1e-7)
    margin = np.min(lwr4.POSITION_LIMITS - np.abs(q))
    assert margin > np.deg2rad(20), "the home grasp keeps >= 20 deg to every joint limit"
    # a reference beyond joint 4's limit is clipped back and reported
    q_beyond = q.copy()
    q_beyond[3] = lwr4.POSITION_LIMITS[3] + 0.05
    p_beyond, R_beyond = arm.plant.flange_pose(q_beyond)
    q_next, _, clipped = arm.ik.step(q_beyond, p_beyond, R_beyond, np.zeros(6), 1e-3)
    assert clipped and np.all(np.abs(q_next) <= lwr4.POSITION_LIMITS)
    _, _, clipped = arm.ik.step(q, p, R, np.zeros(6), 1e-3)
    assert not clipped
    with pytest.raises(ConfigurationError, match="reaches within its joint limits"):
        arm.ik.solve(np.array([1.5, 0.0, 0.3]), rotation, iterations=200)


def test_free_arm_conserves_energy_to_first_order_in_the_step() -> None:
    """tau = g(q): M qddot + c = 0 conserves 1/2 qdot^T M qdot; semi-implicit Euler drifts O(dt)."""
    arm = Arm(ArmConfig())
    qdot0 = np.random.default_rng(1).normal(0.0, 0.5, 7)
    drifts = []
    for dt in (1e-3, 5e-4):
        q, qdot = arm.home.copy(), qdot0.copy()
        energy0 = arm.plant.kinetic_energy(q, qdot)
        for _ in range(round(1.0 / dt)):
            qdot = qdot + dt * arm.plant.acceleration(q, qdot, lwr4.gravity_torques(q), None)
            q = q + dt * qdot
        drifts.append(abs(arm.plant.kinetic_energy(q, qdot) - energy0) / energy0)
    assert drifts[1] < 2e-3, "0.1 % in 1 s at 0.5 ms, the default plant step"
    assert 1.8 < drifts[0] / drifts[1] < 2.2, "first order: halving the step halves the drift"


def test_wrench_estimate_recovers_a_static_wrench() -> None:
    arm = Arm(facing_pair()[1])
    q = arm.home
    h = np.array([3.0, -5.0, 10.0, 0.2, -0.1, 0.05])
    tau = lwr4.gravity_torques(q) - arm.plant.jacobian(q).T @ h  # static equilibrium under h
    np.testing.assert_allclose(arm.plant.acceleration(q, np.zeros(7), tau, h), 0.0, atol=1e-10)
    np.testing.assert_allclose(arm.estimator.estimate(q, np.zeros(7), tau), h, atol=1e-10)


def test_servo_clips_to_the_torque_limits() -> None:
    arm = Arm(ArmConfig())
    q = arm.home
    tau, clipped = arm.servo.torque(q, np.zeros(7), q + 0.5, np.zeros(7))
    assert clipped
    assert np.all(np.abs(tau) <= lwr4.TORQUE_LIMITS)
    _, clipped = arm.servo.torque(q, np.zeros(7), q, np.zeros(7))
    assert not clipped


def test_spd_solve_rejects_an_indefinite_matrix() -> None:
    with pytest.raises(DomainError, match="not positive definite"):
        spd_solve(np.diag([1.0, -1.0]), np.ones(2), "M")


# --- impedance ---------------------------------------------------------------------------
@pytest.mark.parametrize("gains", [COOPERATIVE_GAINS, RELATIVE_GAINS], ids=["coop", "rel"])
def test_impedance_step_response_matches_the_analytic_response(gains: ImpedanceGains) -> None:
    assert gains.overdamped
    impedance = SubtaskImpedance(gains, 1e-3)
    wrench = np.array([2.0, -1.0, 0.5, 0.01, -0.02, 0.005])
    steps = 3000
    errors, rates, angles = np.empty((steps, 3)), np.empty((steps, 3)), np.empty((steps, 3))
    for k in range(steps):
        impedance.step(wrench)
        errors[k], rates[k] = impedance.position_error, impedance.velocity_error
        angles[k] = impedance.rotation_error
    time = 1e-3 * np.arange(1, steps + 1)
    for axis in range(3):
        e, edot = second_order_step_response(time, gains.inertia_kg, gains.damping_n_s_per_m,
                                             gains.stiffness_n_per_m, wrench[axis])
        # exact zero-order-hold discretisation: rounding only, far below 1e-6 of h / k
        scale = abs(wrench[axis]) / gains.stiffness_n_per_m
        np.testing.assert_allclose(errors[:, axis], e, atol=1e-6 * scale)
        np.testing.assert_allclose(rates[:, axis], edot, atol=1e-6 * scale)
        phi, _ = second_order_step_response(
            time, gains.rotational_inertia_kgm2, gains.rotational_damping_nms_per_rad,
            gains.rotational_stiffness_nm_per_rad, wrench[3 + axis])
        # the quaternion spring departs from kappa phi by kappa theta^3 / 6: 1e-7 relative at
        # theta = 1.5e-3 rad
        scale = abs(wrench[3 + axis]) / gains.rotational_stiffness_nm_per_rad
        np.testing.assert_allclose(angles[:, axis], phi, atol=1e-6 * scale)


def test_impedance_restores_an_orientation_error() -> None:
    impedance = SubtaskImpedance(COOPERATIVE_GAINS, 1e-3)
    impedance.rotation_error = np.array([0.0, 0.0, 0.5])
    for _ in range(5000):
        impedance.step(np.zeros(6))
    assert abs(impedance.rotation_error[2]) < 1e-3, "the spring pulls the error back to zero"


def test_quaternion_error_torque_sign_and_magnitude() -> None:
    kappa = 15.0  # TABLE I [N m/rad]
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    for theta in (0.1, 1.0, 2.5):
        eta, eps = quaternion_from_rotation_vector(theta * axis)
        torque = quaternion_error_torque(eta, eps, kappa)
        # kappa sin(theta) u: along the error's axis (restoring on the left of paper T eq. 15)
        np.testing.assert_allclose(torque, kappa * math.sin(theta) * axis, rtol=1e-12)
    eta, eps = quaternion_from_rotation_vector(np.array([0.0, 0.0, 0.3]))
    assert quaternion_error_torque(eta, eps, kappa)[2] > 0.0
    assert quaternion_error_torque(eta, -eps, kappa)[2] < 0.0
    K = np.diag([10.0, 15.0, 20.0])  # anisotropic: 2 (eta I + S(eps)) K eps
    eta, eps = quaternion_from_rotation_vector(np.array([0.3, -0.2, 0.4]))
    expected = 2.0 * (eta * K @ eps + np.cross(eps, K @ eps))
    np.testing.assert_allclose(quaternion_error_torque(eta, eps, K), expected, rtol=1e-12)
    with pytest.raises(InputShapeError, match="eps"):
        quaternion_error_torque(1.0, np.zeros(4), kappa)


# --- the box -----------------------------------------------------------------------------
def test_friction_is_derived_from_the_9_newton_slip_onset() -> None:
    # m g shared by two pads: 2 mu F_slip = m g
    assert math.isclose(GRIP_FRICTION_COEFFICIENT, GRAVITY_MPS2 / 18.0)


def test_box_comes_to_rest_on_the_table() -> None:
    box = GraspedObject(BoxConfig(), ContactConfig(), TableConfig(), 2,
                        np.array([0.0, 0.0, 0.31]))
    far = np.array([[0.0, -1.0, 0.3], [0.0, 1.0, 0.3]])
    rotations = np.array([pad_rotation(np.array([0.0, 1.0, 0.0])),
                          pad_rotation(np.array([0.0, -1.0, 0.0]))])
    energy0 = box.energy()
    for _ in range(2000):
        _, report = box.step(far, rotations, np.zeros((2, 6)), 5e-4)
    assert box.energy() < energy0, "the table dissipates the fall"
    assert box.drops == 1, "the 10 mm fall off no pad is a drop"
    # at rest the table carries the weight: 0.1 % (the contact damping's last transient)
    assert report.table_normal_force_n == pytest.approx(GRAVITY_MPS2, rel=1e-3)
    np.testing.assert_allclose(box.velocity, 0.0, atol=1e-4)


def test_fast_held_descent_is_not_a_drop() -> None:
    box = GraspedObject(BoxConfig(), ContactConfig(), TableConfig(), 2,
                        np.array([0.0, 0.0, 0.40]))
    rotations = np.array([pad_rotation(np.array([0.0, 1.0, 0.0])),
                          pad_rotation(np.array([0.0, -1.0, 0.0]))])
    y = 0.05 - 20.0 / ContactConfig().normal_stiffness_n_per_m  # a 20 N grip
    dt, speed, ramp = 5e-4, 0.3, 0.1  # down at 0.3 m/s (3x the drop threshold) after 0.1 s
    z = 0.40
    for k in range(600):
        t = max(0.0, k * dt - 0.1)  # 0.1 s to load the grip, then a smooth start (3 m/s^2)
        descending = speed * (min(t, ramp) / ramp)
        z -= dt * descending
        twists = np.array([[0.0, 0.0, -descending, 0.0, 0.0, 0.0]] * 2)
        box.step(np.array([[0.0, -y, z], [0.0, y, z]]), rotations, twists, dt)
    assert box.velocity[2] == pytest.approx(-speed, abs=0.01), "the box follows the pads"
    assert box.drops == 0


@pytest.mark.slow
def test_slip_onset_near_9_newton_and_20_newton_lifts_safely() -> None:
    result = autonomous.slip_test(release_rate_n_per_s=5.0, step_s=1e-3)
    assert result.summary["slip_onset_grip_N"] == pytest.approx(9.0, abs=1.0)
    assert result.summary["lift_pads_slipped"] is False, "20 N holds the 1 kg box"
    assert result.summary["object_drops"] == 1, "the released box's fall is detected"


# --- the closed loop ---------------------------------------------------------------------
def test_cooperative_command_has_no_relative_velocity() -> None:
    """J_sr P_sc = 0 on the commanded motion (noise-free, no object, docs/conventions.md#team)."""
    base = TeamSimulationConfig(duration_s=0.5, command=_cooperative_motion, box=None,
                                table=None, arms=NOISE_FREE, pad_gap_m=0.02)
    log = simulate(base).log
    # the cooperative channel's contribution to v_r: rounding of J_sr P_sc v_c (~1e-17)
    assert np.max(np.abs(log["cooperative_reference_relative_velocity"])) <= 1e-9
    assert np.max(np.abs(log["cooperative_reference_relative_angular_velocity"])) <= 1e-9
    # J_sr P_sr = I: the composed team twist carries exactly the relative reference
    np.testing.assert_allclose(log["reference_relative_velocity"],
                               log["relative_velocity_reference"], rtol=0, atol=1e-12)
    # the whole reference twist is relative-free when the impedance feels no wrench
    pure = simulate(replace(base, wrench_feedback=False)).log
    assert np.max(np.abs(pure["reference_relative_velocity"])) <= 1e-9
    # the closed loop: the joint servos' lag and the inertial wrench estimate leave mm/s
    closed = np.max(np.linalg.norm(log["relative_velocity"], axis=1))
    assert closed < 1e-2, f"closed-loop relative velocity {closed:.2e} m/s"


def test_torque_limits_are_counted() -> None:
    def violent(time: float) -> tuple[np.ndarray, np.ndarray]:
        return np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]) if time < 0.05 else np.zeros(6), \
            np.zeros(6)

    result = simulate(TeamSimulationConfig(
        duration_s=0.1, command=violent, box=None, table=None, pad_gap_m=0.02,
        arms=facing_pair(ServoConfig(bandwidth_hz=40.0))))
    assert result.fault_counts["torque_limit"] > 0
    torques = result.log["joint_torques"].reshape(-1, 2, 7)
    assert np.all(np.abs(torques) <= lwr4.TORQUE_LIMITS + 1e-12)
    assert result.log["torque_limit_count"][-1] == result.fault_counts["torque_limit"]


@pytest.mark.slow
def test_opening_the_grip_drops_the_box_and_counts_it() -> None:
    def opening(_: float) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(6), np.array([0.0, -0.1, 0.0, 0.0, 0.0, 0.0])

    grip = 20.0
    config = TeamSimulationConfig(
        duration_s=0.5, command=opening, box_position_m=(0.0, 0.0, 0.31),
        pad_gap_m=-grip / ContactConfig().normal_stiffness_n_per_m, grip_force_n=grip,
        held=True, settle_s=0.2, arms=NOISE_FREE)
    result = simulate(config)
    assert result.fault_counts["object_drop"] == 1
    assert result.log["object_drop_count"][-1] == 1
    assert result.log["pad_normal_force"][-1].max() == 0.0


@pytest.mark.slow
def test_held_box_at_20_newton_is_stable() -> None:
    grip = 20.0
    config = TeamSimulationConfig(
        duration_s=0.3, box_position_m=(0.0, 0.0, 0.305),
        pad_gap_m=-grip / ContactConfig().normal_stiffness_n_per_m, grip_force_n=grip,
        held=True, settle_s=0.5)
    result = simulate(config)
    log = result.log
    assert result.fault_counts["object_drop"] == 0 and not result.stopped_early
    assert np.all(log["table_force"] == 0.0), "held in the air"
    # the estimate tracks the true grip: 0.5 N (torque noise, inertial term neglected)
    assert np.mean(log["grip_force_estimate"]) == pytest.approx(
        np.mean(log["pad_normal_force"]), abs=0.5)
    assert np.mean(log["pad_normal_force"]) > 15.0
    assert np.max(np.abs(log["box_velocity"])) < 5e-3


@pytest.mark.slow
def test_plant_step_convergence() -> None:
    """The default 0.5 ms step agrees with 0.25 ms to well below the sensor noise.

    The numpy reference (the generated backend runs 0.5 ms only and refuses other steps).
    """
    finals = []
    for step in (1e-3, 5e-4, 2.5e-4):
        config = TeamSimulationConfig(duration_s=0.3, command=_cooperative_motion,
                                      box_position_m=(0.0, 0.0, 0.305), pad_gap_m=-1e-3,
                                      grip_force_n=20.0, held=True, arms=NOISE_FREE,
                                      plant_step_s=step, backend="numpy")
        log = simulate(config).log
        finals.append(np.concatenate([log["box_position"][-1], log["pad_normal_force"][-1]]))
    coarse, default = np.abs(finals[0] - finals[2]), np.abs(finals[1] - finals[2])
    assert np.max(default[:3]) < 1e-5, "box position within 10 um"
    assert np.max(default[3:]) < 0.05, "grip within 50 mN"
    assert np.max(default) <= np.max(coarse) + 1e-12


# --- configuration errors ----------------------------------------------------------------
@pytest.mark.parametrize(("build", "match"), [
    (lambda: TeamSimulationConfig(duration_s=0.0), "duration_s"),
    (lambda: TeamSimulationConfig(duration_s=1.0, plant_step_s=3e-4), "plant_step_s"),
    (lambda: TeamSimulationConfig(duration_s=1.0, settle_s=-1.0), "settle_s"),
    (lambda: TeamSimulationConfig(duration_s=1.0, arms=facing_pair()[:1]), "arms"),
    (lambda: ImpedanceGains(damping_n_s_per_m=-1.0), "damping_n_s_per_m"),
    (lambda: ImpedanceGains(damping_n_s_per_m=1.0, stiffness_n_per_m=math.nan), "stiffness"),
    (lambda: BoxConfig(mass_kg=0.0), "mass_kg"),
    (lambda: ContactConfig(friction_coefficient=-0.1), "friction_coefficient"),
    (lambda: ServoConfig(bandwidth_hz=0.0), "bandwidth_hz"),
    (lambda: IKConfig(pose_gain_per_s=-1.0), "pose_gain_per_s"),
    (lambda: ArmConfig(home_joint_positions_rad=(4.0,) * 7), "home_joint_positions_rad"),
    (lambda: SubtaskImpedance(COOPERATIVE_GAINS, 0.0), "period_s"),
    (lambda: autonomous.relative_approach(manipulation_s=-1.0), "manipulation_s"),
])
def test_bad_configuration_is_rejected_naming_the_field(build: object, match: str) -> None:
    with pytest.raises(ConfigurationError, match=match):
        build()  # type: ignore[operator]


def test_bad_home_shape_and_too_large_equilibrium_torque() -> None:
    with pytest.raises(InputShapeError, match="home_joint_positions_rad"):
        ArmConfig(home_joint_positions_rad=(0.0,) * 6)
    with pytest.raises(ConfigurationError, match="kappa"):
        SubtaskImpedance(COOPERATIVE_GAINS, 1e-3).set_equilibrium(
            np.array([0.0, 0.0, 0.0, 0.0, 0.0, 20.0]))


# --- experiments and CLI -----------------------------------------------------------------
@pytest.mark.slow
def test_cli_writes_summary_logs_and_figures(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    from haptic_codegen.runtime.cli import main

    assert main(["team", "coop-rotation", "--out", str(tmp_path), "--duration", "0.3",
                 "--no-progress"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    metrics = summary["metrics"]
    assert summary["experiment"] == "coop-rotation"
    assert math.isfinite(metrics["coop_angular_velocity_error_mean_radps"])
    assert metrics["cooperative_command_relative_velocity_max_mps"] <= 1e-9
    assert summary["fault_counts"]["coop_rotation"]["object_drop"] == 0
    assert (tmp_path / "coop_rotation.png").stat().st_size > 0
    log = load(tmp_path / "logs" / "coop_rotation" / "log.npz")
    assert log.units["coop_angular_velocity"] == "rad/s" and log.rows == 300
    # the default backend and the run's speed, in summary.json and the printed table
    assert summary["configuration"]["backend"] == "generated"
    assert metrics["simulated_time_s"] == pytest.approx(1.3)  # 1 s settling + 0.3 s
    assert metrics["real_time_factor"] == pytest.approx(
        metrics["simulated_time_s"] / metrics["wall_time_s"])
    assert "real_time_factor" in capsys.readouterr().out


def test_cli_backend_numpy_runs_the_reference(tmp_path: Path) -> None:
    from haptic_codegen.runtime.cli import main

    generated, reference = tmp_path / "generated", tmp_path / "numpy"
    for out, backend in ((generated, "generated"), (reference, "numpy")):
        assert main(["team", "coop-rotation", "--out", str(out), "--duration", "0.1",
                     "--no-progress", "--backend", backend]) == 0
    summaries = [json.loads((out / "summary.json").read_text())
                 for out in (generated, reference)]
    assert [s["configuration"]["backend"] for s in summaries] == ["generated", "numpy"]
    a, b = (s["metrics"]["coop_angular_velocity_error_mean_radps"] for s in summaries)
    assert a == pytest.approx(b, rel=1e-6)


@pytest.mark.slow
def test_cooperative_translation_summary_has_the_paper_keys(tmp_path: Path) -> None:
    result = autonomous.cooperative_translation(duration_s=0.2)
    errors = np.asarray(result.summary["coop_velocity_error_mean_mps"], dtype=float)
    assert errors.shape == (3,) and np.all(np.isfinite(errors))
    assert [p.name for p in autonomous.save_figures(result, tmp_path)] == [
        "coop_translation.png"]
