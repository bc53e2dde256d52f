"""The generated team plant (arms + box + pads + table, docs/models.md#team-plant) against the
numpy object loop it replaces: per step, over 2 s of closed loop, and in its three forms."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from helpers import assert_forms_agree

from haptic_codegen.generated import layouts
from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.native import team_plant
from haptic_codegen.runtime.team.control.arms import Arm, ArmConfig, facing_pair
from haptic_codegen.runtime.team.generated_plant import GeneratedPlant, plant_parameters
from haptic_codegen.runtime.team.plant.grasped_object import (
    GRAVITY_MPS2,
    BoxConfig,
    ContactConfig,
    GraspedObject,
    TableConfig,
)
from haptic_codegen.runtime.team.rotations import rotation_from_vector
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig, simulate

STEP_S = 5e-4
# Per step: the same operations as the numpy loop except LAPACK's Cholesky for M^-1 and
# numpy's summation order, so the states agree at rounding level; 1e-9 is the requirement.
TOLERANCE_STEP = 1e-9


def _three_arms() -> tuple[ArmConfig, ...]:
    """facing_pair plus a third arm across the box's +x face (base on world +y)."""
    return (*facing_pair(), ArmConfig((0.0, 0.75, 0.0), -0.5 * math.pi))


def _numpy_step(arms: list[Arm], box: GraspedObject, q: list[np.ndarray],
                qdot: list[np.ndarray], tau: list[np.ndarray], dt: float) -> bool:
    """One substep of TeamSimulation._plant for any N; returns whether a pad point slipped."""
    poses = [arm.plant.flange_pose(qi) for arm, qi in zip(arms, q, strict=True)]
    jacobians = [arm.plant.jacobian(qi) for arm, qi in zip(arms, q, strict=True)]
    twists = [J @ v for J, v in zip(jacobians, qdot, strict=True)]
    wrenches, report = box.step(np.array([p for p, _ in poses]), np.array([R for _, R in poses]),
                                np.array(twists), dt)
    for i, arm in enumerate(arms):
        qddot = arm.plant.acceleration(q[i], qdot[i], tau[i], wrenches[i], jacobians[i])
        qdot[i] = qdot[i] + dt * qddot
        q[i] = q[i] + dt * qdot[i]
    return bool(report.pad_slipping.any())


def _sample_states(configs: tuple[ArmConfig, ...], count: int, seed: int
                   ) -> list[tuple[np.ndarray, np.ndarray]]:
    """States (S,) and torques (7N,) in which each pad in turn presses on the box, with random
    anchors (sticking and slipping points), twists and tilts, the box near the table top."""
    rng = np.random.default_rng(seed)
    arms = [Arm(config) for config in configs]
    n = len(arms)
    plant = GeneratedPlant(configs, BoxConfig(), ContactConfig(), TableConfig(), STEP_S, 1)
    box = GraspedObject(BoxConfig(), ContactConfig(), TableConfig(), n, np.zeros(3))
    samples = []
    for k in range(count):
        q = [arm.home + rng.normal(0.0, 0.05, 7) for arm in arms]
        qdot = [rng.normal(0.0, 0.3, 7) for _ in arms]
        pressed = k % n
        position, rotation = arms[pressed].plant.flange_pose(q[pressed])
        tilt = rng.normal(0.0, 0.05, 3)
        box.rotation = rotation_from_vector(tilt)
        depth = rng.uniform(-2e-4, 2e-3)  # some samples out of contact
        box.position = (position + (0.05 - depth) * rotation[:, 2]
                        + rng.normal(0.0, 0.01, 3) * [1.0, 1.0, 0.0])
        box.velocity = rng.normal(0.0, 0.05, 3)
        box.angular_velocity = rng.normal(0.0, 0.5, 3)
        pad_anchors, table_anchors = box.anchors
        pad_anchors[...] = rng.normal(0.0, 1e-3, pad_anchors.shape)
        table_anchors[...] = rng.normal(0.0, 1e-4, table_anchors.shape)
        box.falling, box.drops = bool(k % 3 == 0), k % 2
        if k % 4 == 1:  # lower the table to the box's bottom face: corners touch
            box.position[2] = TableConfig().height_m + 0.05 - rng.uniform(0.0, 1e-3)
        x = plant.pack(q, qdot, box).copy()
        samples.append((x, rng.normal(0.0, 10.0, 7 * n)))
    return samples


@pytest.mark.parametrize("robots", [2, 3])
def test_one_generated_step_equals_the_numpy_object_step(robots: int) -> None:
    configs = facing_pair() if robots == 2 else _three_arms()
    arms = [Arm(config) for config in configs]
    parameters = plant_parameters(configs, BoxConfig(), ContactConfig(), TableConfig())
    plant = GeneratedPlant(configs, BoxConfig(), ContactConfig(), TableConfig(), STEP_S, 1)
    step = getattr(team_plant, f"n{robots}_step")
    state_layout = getattr(layouts, f"TEAM_PLANT_N{robots}_STATE")
    seen = {"slip": 0, "stick": 0, "table": 0, "free": 0}
    for x, tau in _sample_states(configs, 120, seed=robots):
        box = GraspedObject(BoxConfig(), ContactConfig(), TableConfig(), robots, np.zeros(3))
        q, qdot = [np.zeros(7)] * robots, [np.zeros(7)] * robots
        plant.unpack(x, q, qdot, box)
        slipped = _numpy_step(arms, box, q, qdot, list(tau.reshape(robots, 7)), STEP_S)
        expected = plant.pack(q, qdot, box).copy()
        expected[state_layout.slice("slipped")] = float(slipped)
        actual, wrenches, pad_forces, pad_slipping, table_force, _ = step(x, tau, STEP_S,
                                                                         parameters)
        scale = np.maximum(1.0, np.abs(expected))
        assert np.all(np.abs(actual - expected) <= TOLERANCE_STEP * scale), \
            np.abs(actual - expected).max()
        seen["slip"] += int(pad_slipping.any())
        seen["stick"] += int(np.any((pad_forces > 0) & (pad_slipping == 0)))
        seen["table"] += int(table_force > 0)
        seen["free"] += int(not pad_forces.any() and table_force == 0)
        assert wrenches.shape == (6 * robots,)
    # the samples cover every branch of the contact model
    assert min(seen.values()) >= 5, seen


def test_the_three_forms_agree() -> None:
    configs = _three_arms()
    parameters = plant_parameters(configs, BoxConfig(), ContactConfig(), TableConfig())
    for x, tau in _sample_states(configs, 6, seed=11):
        assert_forms_agree("team_plant", "n3_step", [x, tau, STEP_S, parameters], 1e-12)
    parameters = plant_parameters(facing_pair(), BoxConfig(), ContactConfig(), None)
    for x, tau in _sample_states(facing_pair(), 6, seed=12):
        assert_forms_agree("team_plant", "n2_step", [x, tau, STEP_S, parameters], 1e-12)


def test_repeat_is_the_step_applied_count_times() -> None:
    configs = facing_pair()
    parameters = plant_parameters(configs, BoxConfig(), ContactConfig(), TableConfig())
    x, tau = _sample_states(configs, 2, seed=3)[1]
    state = x
    for _ in range(5):
        state, *last = team_plant.n2_step(state, tau, STEP_S, parameters)
    repeated, *outputs = team_plant.n2_step_repeat(5, x, tau, STEP_S, parameters)
    np.testing.assert_array_equal(repeated, state)
    for value, reference in zip(outputs, last, strict=True):
        np.testing.assert_array_equal(value, reference)


def _grasp_lift_drop(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Lift at 0.1 m/s, lower at 0.15 m/s onto the table, yaw back and forth (N = 2)."""
    vz = 0.1 if t < 0.8 else (-0.15 if t < 1.6 else 0.0)
    return np.array([0.0, 0.0, vz, 0.0, 0.0, 0.3 * math.sin(4.0 * t)]), np.zeros(6)


@pytest.mark.slow
def test_two_seconds_of_closed_loop_equal_the_numpy_plant() -> None:
    # a 10 N grip (slip onset 9 N): the box slips in the pads, drops, lands on the table;
    # the generated backend's plant (and tick) against the numpy objects
    config = TeamSimulationConfig(duration_s=2.0, pad_gap_m=-10.0 / 2e4, grip_force_n=10.0,
                                  command=_grasp_lift_drop, backend="numpy")
    reference = simulate(config)
    generated = simulate(replace(config, backend="generated"))
    assert generated.fault_counts == reference.fault_counts
    assert reference.fault_counts["pad_slip_ticks"] > 100
    assert reference.fault_counts["object_drop"] >= 1
    assert reference.log["table_force"].max() > 0.0
    for name in reference.log.names():
        expected, actual = reference.log[name], generated.log[name]
        assert actual.shape == expected.shape, name
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(actual - expected).max() <= 1e-9 * scale, (
            name, np.abs(actual - expected).max())


@pytest.mark.slow
def test_free_arms_without_box_or_table_equal_the_numpy_plant() -> None:
    config = TeamSimulationConfig(duration_s=0.2, box=None, table=None, command=_grasp_lift_drop,
                                  backend="numpy")
    reference = simulate(config)
    generated = simulate(replace(config, backend="generated"))
    for name in ("joint_positions", "joint_torques", "coop_velocity"):
        expected = reference.log[name]
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(generated.log[name] - expected).max() <= 1e-9 * scale, name


def test_a_free_box_falls_with_gravity_and_keeps_its_spin_energy() -> None:
    configs = facing_pair()
    brick = BoxConfig(size_m=(0.2, 0.1, 0.05))  # three distinct principal inertias
    plant = GeneratedPlant(configs, brick, ContactConfig(), None, STEP_S, 200)
    box = GraspedObject(brick, ContactConfig(), None, 2, np.array([0.0, 0.0, 2.0]))
    box.angular_velocity = np.array([0.3, 0.2, 2.0])  # near the stable major axis z
    momentum = box.box.inertia_kgm2 @ box.angular_velocity  # world = body at R = I
    energy = 0.5 * box.angular_velocity @ box.box.inertia_kgm2 @ box.angular_velocity
    arms = [Arm(config) for config in configs]
    q, qdot = [arm.home.copy() for arm in arms], [np.zeros(7), np.zeros(7)]
    report, slipped = plant.advance(q, qdot, [np.zeros(7), np.zeros(7)], box)
    assert report is not None and not slipped and not report.pad_normal_forces_n.any()
    duration = 200 * STEP_S
    np.testing.assert_allclose(box.velocity, [0.0, 0.0, -GRAVITY_MPS2 * duration], rtol=1e-12)
    # semi-implicit Euler: z = z0 - g dt^2 (1 + 2 + ... + n)
    np.testing.assert_allclose(box.position[2], 2.0 - GRAVITY_MPS2 * STEP_S**2 * 200 * 201 / 2,
                               rtol=1e-12)
    np.testing.assert_allclose(box.rotation.T @ box.rotation, np.eye(3), atol=1e-12)
    # torque-free: the angular momentum (world) and the kinetic energy are conserved up to
    # the explicit Euler step of Euler's equations (first order in dt; measured 1e-5 and 3e-6)
    spin = box.rotation.T @ box.angular_velocity
    assert not np.allclose(spin, [0.3, 0.2, 2.0], atol=1e-3)  # the body rates did precess
    drift = box.rotation @ (box.box.inertia_kgm2 @ spin) - momentum
    assert np.abs(drift).max() <= 1e-4 * np.abs(momentum).max()
    assert abs(0.5 * spin @ box.box.inertia_kgm2 @ spin - energy) <= 1e-4 * energy


def test_bad_configurations_are_typed_errors() -> None:
    with pytest.raises(ConfigurationError, match="backend"):
        TeamSimulationConfig(duration_s=1.0, backend="rk4")  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="arms"):
        plant_parameters((*facing_pair(), *facing_pair()), BoxConfig(), ContactConfig(), None)
    with pytest.raises(ConfigurationError, match="plant_step_s"):
        GeneratedPlant(facing_pair(), BoxConfig(), ContactConfig(), None, 0.0, 2)
    with pytest.raises(ConfigurationError, match="substeps"):
        GeneratedPlant(facing_pair(), BoxConfig(), ContactConfig(), None, STEP_S, 0)

