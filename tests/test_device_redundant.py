"""Redundant devices (issue 25, item 4): a vertical 3R planar arm with gravity on [x, z].

The dynamically consistent generalised inverse (Khatib, "A unified approach for motion and
force control of robot manipulators: the operational space formulation") against numpy:
projector identities, no task acceleration from null-space torques, the task dynamics with
a finite-difference Jdot, the Christoffel consistency of C_n; the tick's static torques; the
joint-space observer's estimate of a constant hand force in a simulated closed loop; the EKF
(its joint-space prediction, its torques, its estimate in closed loop with quantised
encoders); the packages; the refusals."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.codegen.package import package_files
from haptic_codegen.modeling.devices.model import DeviceModel, device_from_lagrangian
from haptic_codegen.modeling.dobc.device import device_dobc_model, dobc_functions
from haptic_codegen.modeling.dobc.estimator import (
    _accelerations,
    build_estimator_tick,
    estimator_gains_layout,
    initial_estimator_state,
)
from haptic_codegen.modeling.dobc.redundant import (
    REDUNDANT_LAWS,
    build_redundant_tick,
    redundant_task_model,
)
from haptic_codegen.modeling.dobc.tick import OBSERVERS, DobcModel, build_dobc_tick
from haptic_codegen.runtime.cli import main

LENGTHS, MASSES, G = (0.09, 0.07, 0.05), (0.04, 0.025, 0.015), 9.81


def _arm() -> DeviceModel:
    """Point masses at the link ends in the root x-z plane, gravity -z; task (x, z)."""
    q, qdot = ca.SX.sym("q", 3), ca.SX.sym("qdot", 3)
    points, angle, point = [], ca.SX(0.0), ca.SX.zeros(3, 1)
    for k in range(3):
        angle = angle + q[k]
        point = point + LENGTHS[k] * ca.vertcat(ca.cos(angle), 0, ca.sin(angle))
        points.append(point)
    kinetic = 0.5 * sum(MASSES[k] * ca.sumsqr(ca.jtimes(points[k], q, qdot)) for k in range(3))
    potential = G * sum(MASSES[k] * points[k][2] for k in range(3))
    pitch = -angle  # rotation about root y by -(q1 + q2 + q3)
    rotation = ca.vertcat(ca.horzcat(ca.cos(pitch), 0, ca.sin(pitch)), ca.horzcat(0, 1, 0),
                          ca.horzcat(-ca.sin(pitch), 0, ca.cos(pitch)))
    pose = ca.vertcat(ca.horzcat(rotation, points[2]), ca.horzcat(0, 0, 0, 1))
    return device_from_lagrangian("planar3", q, qdot, kinetic, potential, pose,
                                  task_axes=("x", "z"))


def _configurations(count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    samples: list[tuple[np.ndarray, np.ndarray]] = []
    while len(samples) < count:
        q = rng.uniform(-2.0, 2.0, 3)
        if min(abs(np.sin(q[1])), abs(np.sin(q[2]))) > 0.3:  # away from stretched links
            samples.append((q, rng.uniform(-1.0, 1.0, 3)))
    return samples


@pytest.fixture(scope="module")
def arm() -> tuple[DeviceModel, DobcModel, ca.Function, ca.Function]:
    model = _arm()
    dobc = device_dobc_model(model)
    joint = ca.Function("joint", [model.q, model.qdot],
                        [model.mass_matrix, model.bias_forces, model.gravity_torques,
                         model.task_jacobian])
    task = ca.Function("task", [model.q, model.qdot],
                       [*redundant_task_model(dobc)(model.q, model.qdot, dobc.parameters),
                        dobc.task_coriolis])
    return model, dobc, joint, task


def _values(function: ca.Function, *arguments: np.ndarray) -> list[np.ndarray]:
    return [np.array(value, dtype=np.float64) for value in function(*arguments)]


def test_generalised_inverse_identities(
        arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """M_n = (J M^-1 J^T)^-1, Jbar = M^-1 J^T M_n, J Jbar = I, N^2 = N, J N = 0, N Jbar = 0,
    N M^-1 symmetric (dynamic consistency), J M^-1 N^T tau_0 = 0 for any tau_0."""
    _, dobc, joint, task = arm
    assert dobc.redundant and dobc.dof == 3 and dobc.task_dimension == 2
    rng = np.random.default_rng(1)
    for q, qd in _configurations(5, 1):
        mass, _, _, jacobian = _values(joint, q, qd)
        j_t, inertia, inverse = _values(task, q, qd)[:3]
        np.testing.assert_allclose(j_t, jacobian, rtol=0, atol=1e-15)
        mobility = np.linalg.inv(mass)
        expected = np.linalg.inv(jacobian @ mobility @ jacobian.T)
        np.testing.assert_allclose(inertia, expected, rtol=1e-10, atol=0)
        np.testing.assert_allclose(inverse, mobility @ jacobian.T @ expected, rtol=1e-10,
                                   atol=1e-12)
        projector = np.eye(3) - inverse @ jacobian
        assert np.max(np.abs(jacobian @ inverse - np.eye(2))) < 1e-12
        assert np.max(np.abs(projector @ projector - projector)) < 1e-12
        assert np.max(np.abs(jacobian @ projector)) < 1e-12
        assert np.max(np.abs(projector @ inverse)) < 1e-10
        weighted = projector @ mobility
        assert np.max(np.abs(weighted - weighted.T)) < 1e-10 * np.max(np.abs(mobility))
        tau_0 = rng.normal(0, 1.0, 3)
        accel = jacobian @ mobility @ projector.T @ tau_0
        assert np.max(np.abs(accel)) < 1e-10 * np.max(np.abs(mobility @ tau_0)), accel
        assert np.linalg.norm(projector.T @ tau_0) > 0.1 * np.linalg.norm(tau_0)  # not trivial


def test_task_dynamics_with_the_null_space_motion(
        arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """M_n xddot + mu + G_n = Jbar^T tau for tau = M qddot + c + g, any qdot (self-motion
    too), xddot = J qddot + Jdot qdot with Jdot by central differences; C_n xdot = mu when
    qdot = Jbar xdot; dM_n/dt (central differences) = C_n + C_n^T."""
    model, _, joint, task = arm
    jacobian_of = ca.Function("J", [model.q], [model.task_jacobian])
    rng = np.random.default_rng(2)
    step = 1e-6
    for q, qd in _configurations(5, 2):
        qdd = rng.uniform(-3.0, 3.0, 3)
        mass, bias, gravity, jacobian = _values(joint, q, qd)
        _, inertia, inverse, task_bias, task_gravity, _, _, _, coriolis = _values(task, q, qd)
        torque = mass @ qdd + bias.ravel()
        rate = (np.array(jacobian_of(q + step * qd)) - np.array(jacobian_of(q - step * qd))
                ) / (2 * step)
        xdd = jacobian @ qdd + rate @ qd
        left = inertia @ xdd + task_bias.ravel() + task_gravity.ravel()
        right = inverse.T @ torque
        np.testing.assert_allclose(left, right, rtol=0, atol=1e-7 * np.max(np.abs(right)))
        np.testing.assert_allclose(task_gravity.ravel(), inverse.T @ gravity.ravel(),
                                   rtol=1e-12, atol=1e-15)
        # the minimum-energy motion: mu = C_n xdot
        minimal = inverse @ (jacobian @ qd)
        bias_minimal = _values(task, q, minimal)[3].ravel()
        np.testing.assert_allclose(np.array(_values(task, q, minimal)[8]) @ jacobian @ qd,
                                   bias_minimal, rtol=0, atol=1e-10 * np.max(np.abs(
                                       bias_minimal)))
        inertia_at = [_values(task, q + sign * step * qd, qd)[1] for sign in (1, -1)]
        difference = (inertia_at[0] - inertia_at[1]) / (2 * step)
        np.testing.assert_allclose(coriolis + coriolis.T, difference, rtol=0,
                                   atol=1e-6 * np.max(np.abs(difference)))


def _tick_function(dobc: DobcModel, law: str, observer: str) -> ca.Function:
    tick = build_redundant_tick(dobc, law, observer)
    return ca.Function("tick", [tick.theta, tick.state, tick.force_reference, tick.gains],
                       [tick.currents, tick.next_state, tick.force_estimate,
                        tick.saturation_scale])


def _gains(dobc: DobcModel, k_t: float, damping: float) -> np.ndarray:
    return dobc.gains_layout.pack(control_period_s=1e-3, observer_gain_radps=30.0,
                                  velocity_cutoff_hz=400.0, acceleration_cutoff_hz=40.0,
                                  torque_constant_nm_per_a=[k_t] * 3,
                                  current_limit_a=[1e6] * 3, null_space_damping=[damping] * 3)


def test_static_request_renders_j_transpose_f_and_gravity(
        arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """At rest, law ``none``: K_t I = J^T F_ref + g(q) (the task part J^T (F_ref + G_n) plus
    the null-space gravity N^T g); the layouts' sizes."""
    _, dobc, joint, _ = arm
    layout = dobc.state_layout
    assert layout.size == 5 * 3 + 3 * 2
    assert dobc.gains_layout.names[-1] == "null_space_damping"
    function = _tick_function(dobc, "none", "corrected")
    k_t = 0.02
    request = np.array([0.3, -0.2])
    for q, _ in _configurations(3, 3):
        state = np.concatenate([q, np.zeros(layout.size - 3)])
        currents, _, _, scale = (np.array(v).ravel() for v in function(
            q, state, request, _gains(dobc, k_t, 0.01)))
        _, _, gravity, jacobian = _values(joint, q, np.zeros(3))
        np.testing.assert_allclose(k_t * currents, jacobian.T @ request + gravity.ravel(),
                                   rtol=1e-10, atol=1e-14)
        assert scale[0] == 1.0


def _pushed_arm(dobc: DobcModel, joint: ca.Function, observer: str) -> tuple[float, float]:
    """The arm under law ``coriolis`` while the hand pushes with a constant F_h.

    F_ref = F_h + a ripple so the arm keeps moving; the plant M qddot = K_t I - J^T F_h - c - g,
    RK4 with 4 substeps per 1 ms tick, 0.5 s, exact encoders, null-space damping 2e-3 N m s.

    Returns:
        |F_hat_h - F_h| / |F_h| at the end, and the largest joint rate at the end [rad/s].
    """
    tick = _tick_function(dobc, "coriolis", observer)
    felt = np.array([0.05, -0.03])  # F_h [N] on x, z: what the handle exerts on the hand
    k_t = 0.02
    gains = _gains(dobc, k_t, 2e-3)
    position, rate = np.array([0.4, 1.0, -0.9]), np.array([0.3, -0.4, 0.5])
    state = np.concatenate([position, rate, np.zeros(dobc.state_layout.size - 6)])

    def derivative(x: np.ndarray, currents: np.ndarray) -> np.ndarray:
        mass, bias, _, jacobian = _values(joint, x[:3], x[3:])
        torque = k_t * currents - jacobian.T @ felt
        return np.concatenate([x[3:], np.linalg.solve(mass, torque - bias.ravel())])

    for k in range(500):
        reference = felt + 0.004 * np.array([math.sin(k / 30), 0.5 * math.cos(k / 45)])
        currents, state, estimate, _ = (np.array(v).ravel() for v in tick(
            position, state, reference, gains))
        x, h = np.concatenate([position, rate]), 1e-3 / 4
        for _ in range(4):
            k1 = derivative(x, currents)
            k2 = derivative(x + h / 2 * k1, currents)
            k3 = derivative(x + h / 2 * k2, currents)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + derivative(x + h * k3, currents))
        position, rate = x[:3], x[3:]
    return float(np.linalg.norm(estimate - felt) / np.linalg.norm(felt)), float(
        np.max(np.abs(rate)))


@pytest.mark.slow
def test_joint_space_observers_estimate_a_constant_hand_force(
        arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """Corrected and momentum: F_hat_h = Jbar^T tau_hat within 1 % of F_h after 0.5 s of
    motion (self-motion included); printed (no dM/dt qdot) is biased."""
    _, dobc, joint, _ = arm
    errors = {observer: _pushed_arm(dobc, joint, observer) for observer in OBSERVERS}
    assert errors["corrected"][1] > 0.05  # still moving: not the estimate of a still arm
    assert errors["corrected"][0] < 0.01 and errors["momentum"][0] < 0.01, errors
    assert errors["printed"][0] > 2 * max(errors["corrected"][0], errors["momentum"][0])


def test_refusals(arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """literal on m < n, the square builder, more task axes than joints."""
    model, dobc, _, _ = arm
    with pytest.raises(ConfigurationError, match="literal"):
        build_redundant_tick(dobc, "literal", "corrected")
    with pytest.raises(ConfigurationError, match="redundant"):
        build_dobc_tick(dobc, "inertia", "corrected")
    with pytest.raises(ConfigurationError, match="literal"):
        dobc_functions(model, laws=("literal",))
    assert len(dobc_functions(model)) == 1 + len(REDUNDANT_LAWS) * len(OBSERVERS)
    with pytest.raises(ConfigurationError, match="under-actuated"):
        device_dobc_model(DeviceModel(**{**model.__dict__,
                                         "task_axes": ("x", "y", "z", "rx")}))


@pytest.mark.slow
def test_cli_redundant_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                               capsys: pytest.CaptureFixture[str]) -> None:
    """``codegen --dobc --estimator`` on m < n: the ticks and the damping in both gains."""
    (tmp_path / "planar3_model.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_device_redundant import _arm\n")
    monkeypatch.chdir(tmp_path)
    status = main(["codegen", "--model", "planar3_model:_arm", "--dobc", "--estimator",
                   "--no-build", "--out", str(tmp_path / "out")])
    assert status == 0, capsys.readouterr().err
    code = ("import planar3\n"
            "assert planar3.CONTROL_GAIN_NAMES[-1] == planar3.ESTIMATOR_GAIN_NAMES[-1] =="
            " planar3.ESTIMATOR_GAIN_PASSIVE_NAMES[-1] == 'null_space_damping'\n"
            "assert callable(planar3.estimator_tick_inertia_passive_integrated)\n")
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path / "out", check=True)


# --- the EKF on a redundant device -------------------------------------------------------------

def _estimator(dobc: DobcModel, law: str, force_model: str, damping: float,
               noise: float) -> tuple[ca.Function, ca.Function, np.ndarray]:
    """(tick, initial state, gains): 40000 counts per turn, K_t 0.02 N m/A per joint."""
    tick = build_estimator_tick(dobc, law, force_model)  # type: ignore[arg-type]
    function = ca.Function("e", [tick.theta, tick.state, tick.force_reference, tick.gains],
                           [tick.currents, tick.next_state, tick.force_estimate])
    gains = estimator_gains_layout("planar3", 3, True, null_space=True).pack(
        control_period_s=1e-3, encoder_step=[2 * math.pi / 40000] * 3,
        torque_constant_nm_per_a=[0.02] * 3, current_limit_a=[1e6] * 3,
        torque_constant_tolerance=0.02, current_resolution_a=1e-4,
        force_noise_intensity=noise, compensation_cutoff_hz=16.0, compensation_damping=0.7,
        compensation_lead_s=1e-3, null_space_damping=[damping] * 3)
    theta, symbols = ca.SX.sym("theta", 3), ca.SX.sym("gains", gains.size)
    start = ca.Function("start", [theta, symbols], [initial_estimator_state(
        dobc, force_model, theta, symbols)])  # type: ignore[arg-type]
    return function, start, gains


def test_estimator_prediction_and_torques_on_a_redundant_device(
        arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """The EKF's model: thetaddot = M^-1 (tau - J^T f - c - g); its torques (law ``none``)
    K_t I = J^T F_ref + g - N^T D thetadot_hat at the posterior (theta_hat, thetadot_hat)."""
    model, dobc, joint, task = arm
    torque, force = ca.SX.sym("tau", 3), ca.SX.sym("f", 2)
    acceleration, _ = _accelerations(dobc, model.q, model.qdot, torque, force)
    predict = ca.Function("a", [model.q, model.qdot, torque, force], [acceleration])
    rng = np.random.default_rng(8)
    for q, qd in _configurations(3, 8):
        tau, f = rng.normal(0, 0.05, 3), rng.normal(0, 0.1, 2)
        mass, bias, _, jacobian = _values(joint, q, qd)
        expected = np.linalg.solve(mass, tau - jacobian.T @ f - bias.ravel())
        np.testing.assert_allclose(np.array(predict(q, qd, tau, f)).ravel(), expected,
                                   rtol=0, atol=1e-10 * np.max(np.abs(expected)))
    function, start, gains = _estimator(dobc, "none", "random_walk", 0.01, 1e-4)
    request = np.array([0.3, -0.2])
    for q, _ in _configurations(3, 9):
        state = np.array(start(q, gains)).ravel()
        currents, following, _ = (np.array(v).ravel() for v in function(
            q + 1e-4, state, request, gains))
        theta_hat, thetadot_hat = following[:3], following[3:6]
        _, _, gravity, jacobian = _values(joint, theta_hat, thetadot_hat)
        inverse = _values(task, theta_hat, thetadot_hat)[2]
        projector = np.eye(3) - inverse @ jacobian
        expected = (jacobian.T @ request + gravity.ravel()
                    - projector.T @ (0.01 * thetadot_hat))
        assert np.linalg.norm(thetadot_hat) > 0.01  # the damping term is exercised
        np.testing.assert_allclose(0.02 * currents, expected, rtol=0,
                                   atol=1e-10 * np.max(np.abs(expected)))


@pytest.mark.slow
@pytest.mark.parametrize(("force_model", "noise"), [("random_walk", 1e-4), ("integrated", 0.1)])
def test_estimator_estimates_a_constant_hand_force(
        arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function], force_model: str,
        noise: float) -> None:
    """Law ``none``, F_ref = F_h + a ripple, quantised encoders (40000 counts per turn), RK4
    plant, 0.5 s: the mean |F_hat_h - F_h| / |F_h| over the last 0.1 s below 1.5 % (measured
    0.75 % random walk, 0.83 % integrated), from above 50 % over the first 50 ms."""
    _, dobc, joint, _ = arm
    function, start, gains = _estimator(dobc, "none", force_model, 2e-3, noise)
    felt, k_t, step = np.array([0.05, -0.03]), 0.02, 2 * math.pi / 40000
    position, rate = np.array([0.4, 1.0, -0.9]), np.array([0.3, -0.4, 0.5])
    state = np.array(start(position, gains)).ravel()

    def derivative(x: np.ndarray, currents: np.ndarray) -> np.ndarray:
        mass, bias, _, jacobian = _values(joint, x[:3], x[3:])
        torque = k_t * currents - jacobian.T @ felt
        return np.concatenate([x[3:], np.linalg.solve(mass, torque - bias.ravel())])

    errors = []
    for k in range(500):
        reference = felt + 0.004 * np.array([math.sin(k / 30), 0.5 * math.cos(k / 45)])
        currents, state, estimate = (np.array(v).ravel() for v in function(
            np.round(position / step) * step, state, reference, gains))
        x, h = np.concatenate([position, rate]), 1e-3 / 4
        for _ in range(4):
            k1 = derivative(x, currents)
            k2 = derivative(x + h / 2 * k1, currents)
            k3 = derivative(x + h / 2 * k2, currents)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + derivative(x + h * k3, currents))
        position, rate = x[:3], x[3:]
        errors.append(float(np.linalg.norm(estimate - felt) / np.linalg.norm(felt)))
    assert np.max(np.abs(rate)) > 0.05  # still moving
    assert np.mean(errors[:50]) > 0.5 and np.mean(errors[400:]) < 0.015, (
        np.mean(errors[:50]), np.mean(errors[400:]))


@pytest.mark.slow
def test_package_with_redundant_ticks(
        tmp_path: Path, arm: tuple[DeviceModel, DobcModel, ca.Function, ca.Function]) -> None:
    """The generated Python form's control_tick == CasADi's; its layouts name the damping."""
    model, dobc, _, _ = arm
    for path, text in package_files(model, tmp_path, dobc=True).items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    q = np.array([0.4, 1.0, -0.9])
    code = ("import json, numpy as np, planar3\n"
            "from planar3.layouts import PLANAR3_CONTROL_STATE as S, PLANAR3_CONTROL_GAINS as G\n"
            "g = G.pack(control_period_s=1e-3, observer_gain_radps=30, velocity_cutoff_hz=400,"
            " acceleration_cutoff_hz=40, torque_constant_nm_per_a=[.02] * 3,"
            " current_limit_a=[1] * 3, null_space_damping=[2e-3] * 3)\n"
            f"q = np.array({q.tolist()!r})\n"
            "s = np.zeros(S.size); s[:3] = q - 1e-4\n"
            "print(json.dumps([planar3.control_tick(q, s, np.array([.1, -.2]), g)[0].tolist(),"
            " list(planar3.CONTROL_LAWS), S.size]))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, check=True)
    currents, laws, size = json.loads(done.stdout)
    assert laws == list(REDUNDANT_LAWS) and size == 21
    tick = build_redundant_tick(dobc, "inertia", "corrected")
    function = ca.Function("t", [tick.theta, tick.state, tick.force_reference, tick.gains],
                           [tick.currents])
    state = np.concatenate([q - 1e-4, np.zeros(18)])
    gains = _gains(dobc, 0.02, 2e-3)
    gains[dobc.gains_layout.slice("current_limit_a")] = 1.0
    np.testing.assert_allclose(currents, np.array(function(q, state, [.1, -.2], gains)).ravel(),
                               rtol=1e-12, atol=1e-15)


def test_a_seven_joint_arm_on_its_position() -> None:
    """The LWR 4+ (its DH table, 7 joints) on x y z: the identities, J M^-1 N^T tau_0 = 0 and
    the static torques J^T F_ref + g of its redundant tick, at random configurations."""
    from haptic_codegen.modeling.devices.model import device_from_dh
    from haptic_codegen.modeling.lwr4.model import DEFAULT_INERTIAL_PARAMETERS, DH

    model = device_from_dh("lwr", DH.a, DH.d, DH.alpha, DEFAULT_INERTIAL_PARAMETERS,
                           task_axes=("x", "y", "z"))
    dobc = device_dobc_model(model)
    assert dobc.redundant and dobc.state_layout.size == 5 * 7 + 3 * 3
    joint = ca.Function("joint", [model.q], [model.mass_matrix, model.gravity_torques,
                                             model.task_jacobian])
    zero = np.zeros(7)
    task = ca.Function("task", [model.q], [*redundant_task_model(dobc)(
        model.q, ca.DM(zero), dobc.parameters)][:3])
    tick = _tick_function(dobc, "none", "momentum")
    k_t = np.linspace(0.1, 0.4, 7)
    gains = dobc.gains_layout.pack(control_period_s=1e-3, observer_gain_radps=30.0,
                                   velocity_cutoff_hz=400.0, acceleration_cutoff_hz=40.0,
                                   torque_constant_nm_per_a=k_t, current_limit_a=[1e6] * 7,
                                   null_space_damping=[0.5] * 7)
    rng = np.random.default_rng(10)
    request = np.array([4.0, -3.0, 2.0])
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, 7)
        mass, gravity, jacobian = (np.array(v) for v in joint(q))
        _, inertia, inverse = (np.array(v) for v in task(q))
        mobility = np.linalg.inv(mass)
        np.testing.assert_allclose(inertia, np.linalg.inv(jacobian @ mobility @ jacobian.T),
                                   rtol=1e-9)
        projector = np.eye(7) - inverse @ jacobian
        assert np.max(np.abs(jacobian @ inverse - np.eye(3))) < 1e-10
        assert np.max(np.abs(projector @ projector - projector)) < 1e-10
        tau_0 = rng.normal(0, 1.0, 7)
        assert np.max(np.abs(jacobian @ mobility @ projector.T @ tau_0)) < 1e-9 * np.max(
            np.abs(mobility @ tau_0))
        state = np.concatenate([q, np.zeros(dobc.state_layout.size - 7)])
        currents = np.array(tick(q, state, request, gains)[0]).ravel()
        expected = jacobian.T @ request + gravity.ravel()
        np.testing.assert_allclose(k_t * currents, expected, rtol=0,
                                   atol=1e-10 * np.max(np.abs(expected)))
