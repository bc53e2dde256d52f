"""The device-generic runtime on a generated package (devices/arm3.toml, a 3-DoF serial arm).

The generated plant against an independent numpy form of its equations and the work-energy
theorem; the generated closed loop (``closed_loop_tick_scan``) against the reference loop with
its device objects; the safety promises under injected faults; the CLI's refusals.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.modeling.codegen.driver import REPOSITORY
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.device import experiments
from haptic_codegen.runtime.device.faults import FaultCase, run_case
from haptic_codegen.runtime.device.hardware.hand import HandConfig, Sinusoid
from haptic_codegen.runtime.device.package import DevicePackage, load_device
from haptic_codegen.runtime.device.simulation import (
    DeviceFaults,
    DeviceRun,
    simulate,
    simulate_scan,
)

DESCRIPTION = REPOSITORY / "devices" / "arm3.toml"


@pytest.fixture(scope="module")
def package(tmp_path_factory: pytest.TempPathFactory) -> DevicePackage:
    out = tmp_path_factory.mktemp("arm3")
    subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli", "codegen",
                    "--description", str(DESCRIPTION), "--dobc", "--out", str(out)],
                   check=True, capture_output=True, timeout=600)
    return load_device(out / "arm3")


def _environment(package: DevicePackage, **values: float) -> np.ndarray:
    layout = package.layouts["plant_environment"]
    m = package.m
    fields = {"hand_engaged": 0.0, "hand_rigid": 0.0, "hand_mass": np.full(m, 0.2),
              "hand_stiffness": np.full(m, 200.0), "hand_damping": np.full(m, 3.5),
              "grasp_stiffness": np.full(m, 2000.0), "grasp_damping": np.full(m, 10.0),
              "sensor_engaged": 0.0, "sensor_stiffness": np.full(m, 2e4),
              "sensor_damping": np.full(m, 2.0), "sensor_anchor": np.zeros(m),
              "viscous_friction": np.zeros(package.n), "coulomb_friction": np.zeros(package.n),
              "friction_velocity_scale": 1e-2}
    fields.update(values)
    return layout.pack(fields)


def _pose(package: DevicePackage) -> tuple[np.ndarray, np.ndarray]:
    q = package.joint_coordinates(package.workspace_centre_m + np.array([0.01, -0.02, 0.005]))
    return q, np.array([0.4, -0.3, 0.5])


def test_start_pose_is_the_working_mode_nearest_the_reference(package: DevicePackage) -> None:
    centre = package.workspace_centre_m
    q = package.joint_coordinates(centre)
    np.testing.assert_allclose(package.task_position(q), centre, atol=1e-12)
    assert np.all(np.abs(q) <= np.pi) and q[2] < 0.0  # the elbow bent within its limits
    with pytest.raises(ConfigurationError, match="start_position_m"):
        package.joint_coordinates(np.array([1.0, 0.0, 0.1]))  # 1 m away: out of reach


def test_rigid_hand_plant_matches_its_equations(package: DevicePackage) -> None:
    """(M + m J^T J) qddot = tau + J^T F_k - c - g - m J^T Jdot qdot, felt = m a - F_k."""
    native, (q, qdot) = package.native, _pose(package)
    x = package.task_position(q)
    reference = np.concatenate([x + np.array([0.004, -0.002, 0.003]), [0.02, 0.0, -0.01]])
    tau = np.array([0.01, -0.02, 0.03])
    environment = _environment(package, hand_engaged=1.0, hand_rigid=1.0)
    state = package.layouts["plant_state"].pack(q=q, qdot=qdot, hand_position=x,
                                                 hand_velocity=np.zeros(3))
    h = 1e-7
    forward = native.plant_step(state, tau, reference, environment, h)[0]
    backward = native.plant_step(state, tau, reference, environment, -h)[0]
    qddot_generated = (forward[3:6] - backward[3:6]) / (2 * h)
    jacobian, mass = native.jacobian(q)[:3], native.mass_matrix(q)
    eps = 1e-6
    jdot_qdot = (native.jacobian(q + eps * qdot)[:3]
                 - native.jacobian(q - eps * qdot)[:3]) / (2 * eps) @ qdot
    pull = 200.0 * (reference[:3] - x) + 3.5 * (reference[3:] - jacobian @ qdot)
    qddot = np.linalg.solve(mass + 0.2 * jacobian.T @ jacobian,
                            tau + jacobian.T @ pull - native.bias_forces(q, qdot)
                            - 0.2 * jacobian.T @ jdot_qdot)
    np.testing.assert_allclose(qddot_generated, qddot, rtol=1e-6, atol=1e-6)
    # the hand rides on the handle: its state is the handle's after the step
    np.testing.assert_allclose(forward[6:9], package.task_position(forward[:3]), atol=1e-15)


def test_free_device_obeys_the_work_energy_theorem(package: DevicePackage) -> None:
    """No hand, clamp or friction: d(KE)/dt = qdot^T (tau - g(q)) (dM/dt - 2C skew)."""
    native, (q, qdot) = package.native, _pose(package)
    tau = np.array([0.02, 0.01, -0.015])
    environment = _environment(package)
    state = package.layouts["plant_state"].pack(q=q, qdot=qdot, hand_position=np.zeros(3),
                                                hand_velocity=np.zeros(3))
    step, steps = 2e-5, 500

    def kinetic(s: np.ndarray) -> float:
        return 0.5 * float(s[3:6] @ native.mass_matrix(s[:3]) @ s[3:6])

    def power(s: np.ndarray) -> float:
        return float(s[3:6] @ (tau - native.gravity_torques(s[:3])))

    work, energy = 0.0, kinetic(state)
    for _ in range(steps):
        following = native.plant_step(state, tau, np.zeros(6), environment, step)[0]
        work += 0.5 * step * (power(state) + power(following))
        state = following
    assert abs(kinetic(state) - energy - work) < 1e-6 * abs(work) + 1e-12


def test_clamp_force_is_the_stiff_spring_damper(package: DevicePackage) -> None:
    native, (q, qdot) = package.native, _pose(package)
    x = package.task_position(q)
    anchor = x - np.array([1e-4, 0.0, -2e-4])
    environment = _environment(package, sensor_engaged=1.0, sensor_anchor=anchor)
    state = package.layouts["plant_state"].pack(q=q, qdot=qdot, hand_position=x,
                                                hand_velocity=np.zeros(3))
    next_state, felt, sensor = native.plant_step(state, np.zeros(3), np.zeros(6), environment,
                                                 1e-5)
    x_next = package.task_position(next_state[:3])
    velocity = native.jacobian(next_state[:3])[:3] @ next_state[3:6]
    np.testing.assert_allclose(sensor, -(2e4 * (x_next - anchor) + 2.0 * velocity),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(felt, np.zeros(3))  # no hand engaged


@pytest.mark.parametrize("hand", ["grasp", "rigid"])
def test_generated_closed_loop_equals_the_reference_loop(package: DevicePackage,
                                                         hand: str) -> None:
    centre = package.workspace_centre_m
    run = DeviceRun(package, 0.6, hand=HandConfig(model=hand),  # type: ignore[arg-type]
                    hand_trajectory=Sinusoid(centre, np.array([0.01, 0.0, 0.0]), 2.0),
                    force_reference=lambda _t, _x: np.array([0.05, 0.0, 0.02]))
    reference = simulate(run).log
    scan = simulate_scan(run, np.tile([0.05, 0.0, 0.02], (600, 1)))
    assert np.all(reference["rendering"] == 1.0)
    for name in ("felt_force", "position", "currents", "force_estimate"):
        np.testing.assert_allclose(scan[name], reference[name], rtol=0, atol=1e-12)


def test_encoder_fault_latches_and_cuts_every_motor(package: DevicePackage) -> None:
    centre = package.workspace_centre_m
    base = DeviceRun(package, 0.4, hand_trajectory=Sinusoid(centre, np.array([0.01, 0, 0]), 1.0),
                     force_reference=lambda _t, _x: np.array([0.1, 0.0, 0.0]))
    faults = DeviceFaults(encoder={2: FaultSchedule([Fault(FaultKind.NAN, 0.2, np.inf)])})
    result = simulate(base, faults)
    after = result.log["time"] > 0.2
    assert result.latched == "encoder_nonfinite"
    assert np.all(result.log["motor_current"][after] == 0.0)
    assert result.log.rows == 400  # the log is kept whole


@pytest.mark.parametrize("case", [
    FaultCase("dac", "GLITCH", 1, -7.0, "V"), FaultCase("amplifier", "GLITCH", 0, 3.0, "A", 0.05),
    FaultCase("encoder", "GLITCH", 2, 5000, "counts", 1e-3), FaultCase("coast", "PUSH", 0, 0.4),
    FaultCase("reference", "NAN")])
def test_faults_leave_the_device_safe(package: DevicePackage, case: FaultCase) -> None:
    row = run_case(experiments.default_run(package), case)
    assert row["current_within_limit"] and row["no_reversed_force"], row
    assert row["counted"], row  # every fault is counted


def test_bad_runs_are_refused_naming_the_field(package: DevicePackage) -> None:
    with pytest.raises(ConfigurationError, match="start_position_m"):
        DeviceRun(package, 1.0, start_position_m=(0.5, 0.0, 0.1))  # outside the box
    with pytest.raises(ConfigurationError, match="hand_trajectory"):
        DeviceRun(package, 1.0, hand_trajectory=Sinusoid(np.zeros(2), np.zeros(2), 1.0))
    with pytest.raises(ConfigurationError, match="duration_s"):
        DeviceRun(package, -1.0)
    with pytest.raises(ConfigurationError, match="controller"):
        simulate_scan(replace(DeviceRun(package, 0.1),
                              controller=replace(DeviceRun(package, 0.1).controller,
                                                 law="none")))


def _cli(*arguments: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli", *arguments],
                          capture_output=True, text=True, timeout=600, check=False)


def test_cli_refuses_bad_input_without_traceback(package: DevicePackage,
                                                 tmp_path: Path) -> None:
    cases = [(("device", "simulate", str(tmp_path), "--experiment", "observer", "--out",
               str(tmp_path / "a")), "PACKAGE: "),
             (("device", "simulate", str(package.folder), "--experiment", "observer",
               "--hand", "rigid", "--out", str(tmp_path / "b")), "--hand: does not apply"),
             (("device", "simulate", str(package.folder), "--experiment", "observer",
               "--hand", "stiff", "--out", str(tmp_path / "c")), "--hand"),
             (("device", "faults", str(package.folder), "--rate", "50", "--out",
               str(tmp_path / "d")), "--rate"),
             (("device", "simulate", str(package.folder), "--experiment", "force-feeling",
               "--axis", "rz", "--out", str(tmp_path / "e")), "--axis: 'rz' is not a task axis"),
             (("device", "simulate", str(package.folder), "--experiment", "observer",
               "--axis", "x", "--out", str(tmp_path / "f")), "--axis: does not apply")]
    for arguments, message in cases:
        done = _cli(*arguments)
        assert done.returncode == 2, (arguments, done.stderr)
        assert message in done.stderr and "Traceback" not in done.stderr, done.stderr


@pytest.mark.slow
def test_cli_experiments_write_summaries_and_figures(package: DevicePackage,
                                                     tmp_path: Path) -> None:
    for experiment, figure in (("force-generation", "force_generation.png"),
                               ("observer", "observer.png")):
        out = tmp_path / experiment
        done = _cli("device", "simulate", str(package.folder), "--experiment", experiment,
                    "--out", str(out))
        assert done.returncode == 0, done.stderr
        assert (out / "summary.json").is_file() and (out / figure).is_file()
    done = _cli("device", "faults", str(package.folder), "--out", str(tmp_path / "faults"))
    assert done.returncode == 0, done.stderr
    assert "within limit: True; no reversed force: True" in done.stdout
