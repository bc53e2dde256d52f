"""Rotational task axes (issue 25, item 4): a PUMA-like 6R arm on x y z rx ry rz.

The DOBC tick's task model against independent numpy derivations (Khatib's operational-space
inertia, finite differences of M_n and J along qdot, the joint-space dynamics of the RNEA),
the torques of a static request, the orientation error of ``task_position`` (zero at the
reference, exact rotation vectors, first-order derivative = the angular Jacobian) and the
generated package's Python form."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.codegen.package import package_files
from haptic_codegen.modeling.devices.model import (
    DeviceModel,
    device_from_dh,
    orientation_error,
    parse_task_axes,
)
from haptic_codegen.modeling.dobc.device import device_dobc_model, estimator_functions
from haptic_codegen.modeling.dobc.estimator import _accelerations
from haptic_codegen.modeling.dobc.tick import build_dobc_tick
from haptic_codegen.runtime.cli import main

SIX_AXES = ("x", "y", "z", "rx", "ry", "rz")
# PUMA 560 standard DH table (Corke, "A robotics toolbox for MATLAB"), masses of its links
PUMA_A = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
PUMA_D = [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0]
PUMA_ALPHA = [np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0]
PUMA_MASSES = [2.0, 17.4, 4.8, 0.82, 0.34, 0.09]


def _puma(task_axes: tuple[str, ...] = SIX_AXES) -> DeviceModel:
    inertial: list[float] = []
    for k, mass in enumerate(PUMA_MASSES):  # off-centre masses, a full inertia tensor
        inertial += [mass, 0.01 * (k + 1), -0.02, 0.03, 0.05 * mass, 0.002 * mass,
                     -0.001 * mass, 0.04 * mass, 0.001 * mass, 0.03 * mass]
    return device_from_dh("puma", PUMA_A, PUMA_D, PUMA_ALPHA, np.array(inertial),
                          task_axes=task_axes)


def _numeric(expression: ca.SX, symbols: list[ca.SX], *values: np.ndarray) -> np.ndarray:
    return np.array(ca.Function("f", symbols, [expression])(*values), dtype=np.float64)


def _configurations(count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Away from the wrist singularity (q5 = 0) and the stretched elbow."""
    rng = np.random.default_rng(seed)
    samples: list[tuple[np.ndarray, np.ndarray]] = []
    while len(samples) < count:
        q = rng.uniform(-1.5, 1.5, 6)
        if abs(np.sin(q[4])) > 0.3 and abs(np.cos(q[2])) > 0.3:
            samples.append((q, rng.uniform(-1.0, 1.0, 6)))
    return samples


@pytest.fixture(scope="module")
def puma() -> tuple[DeviceModel, ca.Function]:
    model = _puma()
    dobc = device_dobc_model(model)
    task = dobc.task_model
    return model, ca.Function("task", [model.q, model.qdot],
                              list(task(model.q, model.qdot, dobc.parameters)))


def test_task_inertia_is_the_operational_space_inertia(
        puma: tuple[DeviceModel, ca.Function]) -> None:
    """M_n == (J M^-1 J^T)^-1 of the 6 x 6 geometric Jacobian, in numpy; also the export."""
    model, task = puma
    for q, qd in _configurations(4, 1):
        jacobian = _numeric(model.jacobian, [model.q], q)  # rows [v; omega]
        mass = _numeric(model.mass_matrix, [model.q], q)
        expected = np.linalg.inv(jacobian @ np.linalg.solve(mass, jacobian.T))
        j_t, inertia = (np.array(v) for v in task(q, qd)[:2])
        np.testing.assert_allclose(j_t, jacobian, rtol=0, atol=1e-15)  # CSE rounding
        scale = np.max(np.abs(expected))
        np.testing.assert_allclose(inertia, expected, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(_numeric(model.task_inertia, [model.q], q), expected,
                                   rtol=0, atol=1e-9 * scale)


def test_task_coriolis_is_christoffel_consistent(puma: tuple[DeviceModel, ca.Function]) -> None:
    """dM_n/dt by central differences of M_n along qdot: = the tick's, and - 2 C_n is skew."""
    _, task = puma
    step = 1e-6
    for q, qd in _configurations(4, 2):
        _, _, coriolis, rate, _ = (np.array(v) for v in task(q, qd))
        inertia_at = [np.array(task(q + sign * step * qd, qd)[1]) for sign in (1, -1)]
        difference = (inertia_at[0] - inertia_at[1]) / (2 * step)
        scale = np.max(np.abs(difference))
        np.testing.assert_allclose(rate, difference, rtol=0, atol=1e-6 * scale)
        skew = difference - 2 * coriolis
        assert np.max(np.abs(skew + skew.T)) < 1e-6 * scale


def test_task_dynamics_match_the_joint_dynamics(puma: tuple[DeviceModel, ca.Function]) -> None:
    """M_n xddot + C_n xdot + G_n = J^-T tau for tau = M qddot + c + g (RNEA), with
    xddot = J qddot + Jdot qdot and Jdot by central differences of J along qdot."""
    model, task = puma
    rng = np.random.default_rng(3)
    step = 1e-6
    for q, qd in _configurations(4, 3):
        qdd = rng.uniform(-2.0, 2.0, 6)
        mass = _numeric(model.mass_matrix, [model.q], q)
        bias = _numeric(model.bias_forces, [model.q, model.qdot], q, qd).ravel()
        torque = mass @ qdd + bias
        jacobian, inertia, coriolis, _, gravity = (np.array(v) for v in task(q, qd))
        jacobian_rate = (_numeric(model.jacobian, [model.q], q + step * qd)
                         - _numeric(model.jacobian, [model.q], q - step * qd)) / (2 * step)
        xdd = jacobian @ qdd + jacobian_rate @ qd
        task_force = inertia @ xdd + coriolis @ (jacobian @ qd) + gravity.ravel()
        expected = np.linalg.solve(jacobian.T, torque)
        np.testing.assert_allclose(task_force, expected, rtol=0,
                                   atol=1e-6 * np.max(np.abs(expected)))


def test_static_request_renders_j_transpose_f() -> None:
    """At rest, law ``none``: K_t I = J^T F_ref + g(q) (forces in N, torques in N m)."""
    model = _puma()
    dobc = device_dobc_model(model)
    tick = build_dobc_tick(dobc, "none", "corrected")
    function = ca.Function("tick", [tick.theta, tick.state, tick.force_reference, tick.gains],
                           [tick.currents, tick.motor_force, tick.saturation_scale])
    k_t = np.array([0.2, 0.3, 0.2, 0.05, 0.05, 0.04])
    gains = dobc.gains_layout.pack(control_period_s=1e-3, observer_gain_radps=30.0,
                                   velocity_cutoff_hz=400.0, acceleration_cutoff_hz=40.0,
                                   torque_constant_nm_per_a=k_t,
                                   current_limit_a=np.full(6, 1e6))
    request = np.array([3.0, -2.0, 5.0, 0.4, -0.2, 0.3])  # [N, N, N, N m, N m, N m]
    for q, _ in _configurations(3, 4):
        state = np.concatenate([q, np.zeros(dobc.state_layout.size - 6)])  # at rest
        currents, _, scale = (np.array(v).ravel() for v in function(q, state, request, gains))
        jacobian = _numeric(model.jacobian, [model.q], q)
        gravity = _numeric(model.gravity_torques, [model.q], q).ravel()
        expected = jacobian.T @ request + gravity
        assert scale == 1.0
        np.testing.assert_allclose(k_t * currents, expected, rtol=0,
                                   atol=1e-9 * np.max(np.abs(expected)))


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    u = axis / np.linalg.norm(axis)
    cross = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def test_orientation_error_convention() -> None:
    """e(R, R_ref) = phi u for R = Rot(u, phi) R_ref (root frame), 0 at the reference."""
    rotation, reference = ca.SX.sym("R", 3, 3), ca.SX.sym("R_ref", 3, 3)
    error = ca.Function("e", [rotation, reference], [orientation_error(rotation, reference)])
    rng = np.random.default_rng(5)
    base = _rotation(rng.normal(size=3), 0.7)
    assert np.array_equal(np.array(error(base, base)).ravel(), np.zeros(3))
    for angle in (1e-9, 1e-4, 0.3, 2.0, 3.0):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        value = np.array(error(_rotation(axis, angle) @ base, base)).ravel()
        np.testing.assert_allclose(value, angle * axis, rtol=1e-12, atol=1e-15)
    # a positive turn about the root z axis gives a positive rz entry
    assert np.array(error(_rotation(np.array([0, 0, 1.0]), 0.1) @ base, base))[2] > 0


def test_task_position_rates_are_the_task_jacobian() -> None:
    """d task_position / dt along qdot == J_t qdot at the reference orientation, and the
    rotational entries move as omega to first order (error O(|e|) away from it)."""
    model = _puma()
    reference = ca.SX.sym("R_ref", 3, 3)
    position = ca.Function("x", [model.q, reference], [model.task_position(reference)])
    pose = ca.Function("pose", [model.q], [model.pose])
    jacobian = ca.Function("J", [model.q], [model.task_jacobian])
    step = 1e-6
    for q, qd in _configurations(3, 6):
        at = np.array(pose(q))[:3, :3]
        np.testing.assert_array_equal(np.array(position(q, at)).ravel()[3:], np.zeros(3))
        rate = (np.array(position(q + step * qd, at)) - np.array(position(q - step * qd, at))
                ).ravel() / (2 * step)
        np.testing.assert_allclose(rate, np.array(jacobian(q)) @ qd, rtol=0, atol=1e-7)
        # away from the reference by 0.05 rad: the rotational rate differs by O(0.05)
        moved = q + 0.05 * qd / np.linalg.norm(qd)
        rate = (np.array(position(moved + step * qd, at))
                - np.array(position(moved - step * qd, at))).ravel() / (2 * step)
        gap = np.linalg.norm(rate[3:] - (np.array(jacobian(moved)) @ qd)[3:])
        assert gap < 0.1 * np.linalg.norm(qd), gap


def test_estimator_prediction_is_the_joint_dynamics() -> None:
    """The EKF's model on rotational axes: thetaddot = M^-1 (tau - J^T f - c - g)."""
    model = _puma()
    dobc = device_dobc_model(model)
    torque, force = ca.SX.sym("tau", 6), ca.SX.sym("f", 6)
    acceleration, _ = _accelerations(dobc, model.q, model.qdot, torque, force)
    function = ca.Function("a", [model.q, model.qdot, torque, force], [acceleration])
    rng = np.random.default_rng(7)
    for q, qd in _configurations(3, 7):
        tau, f = rng.normal(0, 2.0, 6), rng.normal(0, 1.0, 6)
        mass = _numeric(model.mass_matrix, [model.q], q)
        bias = _numeric(model.bias_forces, [model.q, model.qdot], q, qd).ravel()
        jacobian = _numeric(model.jacobian, [model.q], q)
        expected = np.linalg.solve(mass, tau - jacobian.T @ f - bias)
        np.testing.assert_allclose(np.array(function(q, qd, tau, f)).ravel(), expected,
                                   rtol=0, atol=1e-8 * np.max(np.abs(expected)))


@pytest.mark.slow
def test_every_estimator_tick_builds_on_six_axes() -> None:
    """``--estimator`` on x y z rx ry rz: the ten functions, ports in N or N m (~40 s)."""
    functions = estimator_functions(_puma())
    assert len(functions) == 10
    tick = next(f for f in functions if f.quantity == "estimator_tick_inertia_integrated")
    assert tick.inputs[2].unit == "N or N m"


def _planar(task_axes: tuple[str, ...]) -> DeviceModel:
    link = [0.05, -0.04, 0.0, 0.0, 1e-6, 0.0, 0.0, 1e-5, 0.0, 1e-5]
    return device_from_dh("planar", a=[0.08, 0.07, 0.03], d=[0, 0, 0], alpha=[0, 0, 0],
                          inertial=np.array(link * 3), task_axes=task_axes)


@pytest.mark.slow
def test_package_task_position_and_rotational_ticks(tmp_path: Path) -> None:
    """A 3R planar arm on x y rz: the generated Python form's task_position (a non-symmetric
    R_ref, row-major) and control_tick == CasADi's."""
    model = _planar(("x", "y", "rz"))
    for path, text in package_files(model, tmp_path, dobc=True).items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    reference = _rotation(np.array([0.2, -0.3, 1.0]), 0.4)
    q = np.array([0.3, 0.9, -0.4])
    code = ("import json, numpy as np, planar\n"
            "from planar.layouts import PLANAR_CONTROL_STATE as S, PLANAR_CONTROL_GAINS as G\n"
            f"R = np.array({reference.tolist()!r})\nq = np.array({q.tolist()!r})\n"
            "g = G.pack(control_period_s=1e-3, observer_gain_radps=23, velocity_cutoff_hz=400,"
            " acceleration_cutoff_hz=40, torque_constant_nm_per_a=[.02, .02, .02],"
            " current_limit_a=[1, 1, 1])\n"
            "s = np.zeros(S.size); s[:3] = q - 1e-4\n"
            "print(json.dumps([planar.task_position(q, R).tolist(),"
            " planar.control_tick(q, s, np.array([.1, -.2, .01]), g)[0].tolist(),"
            " list(planar.TASK_AXES)]))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, check=True)
    position, currents, axes = json.loads(done.stdout)
    symbol = ca.SX.sym("R", 3, 3)
    expected = np.array(ca.Function("x", [model.q, symbol], [model.task_position(symbol)])(
        q, reference)).ravel()
    np.testing.assert_allclose(position, expected, rtol=1e-13, atol=1e-15)
    assert axes == ["x", "y", "rz"]
    dobc = device_dobc_model(model)
    tick = build_dobc_tick(dobc, "inertia", "corrected")
    function = ca.Function("t", [tick.theta, tick.state, tick.force_reference, tick.gains],
                           [tick.currents])
    gains = np.array([1e-3, 23, 400, 40, .02, .02, .02, 1, 1, 1])
    state = np.concatenate([q - 1e-4, np.zeros(dobc.state_layout.size - 3)])
    np.testing.assert_allclose(currents, np.array(function(q, state, [.1, -.2, .01], gains))
                               .ravel(), rtol=1e-12, atol=1e-15)


def test_task_axes_refusals(capsys: pytest.CaptureFixture[str]) -> None:
    """Bad names, an axis the tip never moves along, dependent axes, the CLI flag."""
    assert parse_task_axes("xyzrxryrz") == SIX_AXES
    assert parse_task_axes("x, y,rz") == ("x", "y", "rz")
    with pytest.raises(ConfigurationError, match="--task-axes"):
        parse_task_axes("xyq")
    with pytest.raises(ConfigurationError, match="never moves along"):
        device_dobc_model(_planar(("x", "y", "rx")))  # the planar tip never turns about x
    with pytest.raises(ConfigurationError, match="rank 2 < m = 3"):
        link = [0.05, -0.04, 0.0, 0.0, 1e-6, 0.0, 0.0, 1e-5, 0.0, 1e-5]
        # a prismatic-free planar 3R whose last two joints are coaxial at the tip (a = 0)
        device_dobc_model(device_from_dh("coaxial", a=[0.08, 0.0, 0.0], d=[0, 0, 0],
                                         alpha=[0, 0, 0], inertial=np.array(link * 3),
                                         task_axes=("x", "y", "rz")))
    status = main(["codegen", "--urdf", "missing.urdf", "--tip", "t", "--name", "x",
                   "--task-axes", "xw", "--out", "unused"])
    error = capsys.readouterr().err
    assert status == 2 and error.startswith("--task-axes: "), error


def test_a_closed_chain_description_refuses_rotational_axes() -> None:
    """The delta's description with task_axes ["x", "y", "rz"]: refused at its line."""
    from haptic_codegen.modeling.devices.described import device_from_description
    from haptic_codegen.modeling.devices.description_file import DescriptionError

    path = Path(__file__).resolve().parents[1] / "devices" / "delta.toml"
    text = path.read_text().replace('task_axes = ["x", "y", "z"]', 'task_axes = ["x", "y", "rz"]')
    with pytest.raises(DescriptionError, match="need a serial device") as raised:
        device_from_description(path, text)
    assert "device.task_axes" in str(raised.value)


def _planar_urdf() -> str:
    link = ('<link name="{0}"><inertial><origin xyz="0.04 0 0"/><mass value="0.05"/>'
            '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="3e-5"/></inertial>'
            '</link>')
    joint = ('<joint name="j{0}" type="revolute"><parent link="l{1}"/><child link="l{0}"/>'
             '<origin xyz="{2} 0 0"/><axis xyz="0 0 1"/>'
             '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')
    links = "".join(link.format(f"l{k}") for k in range(4))
    joints = "".join(joint.format(k, k - 1, 0.0 if k == 1 else 0.08) for k in range(1, 4))
    return f'<robot name="planar">{links}{joints}</robot>'


def test_cli_urdf_with_rotational_task_axes(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """``--task-axes x,y,rz --dobc`` writes the package; four axes on three joints and an axis
    the tip never moves along are refused naming the flag."""
    pytest.importorskip("pinocchio")
    urdf = tmp_path / "planar.urdf"
    urdf.write_text(_planar_urdf())
    common = ["codegen", "--urdf", str(urdf), "--tip", "l3", "--name", "planar_urdf",
              "--no-build", "--dobc", "--out", str(tmp_path / "out")]
    assert main([*common, "--task-axes", "x,y,rz"]) == 0, capsys.readouterr().err
    manifest = json.loads((tmp_path / "out" / "planar_urdf" / "MANIFEST.json").read_text())
    assert manifest["device"]["task_axes"] == ["x", "y", "rz"]
    for axes, flag, words in (("xyzrz", "--task-axes", "under-actuated"),
                              ("xyrx", "--dobc", "never moves along")):
        status = main([*common, "--task-axes", axes])
        error = capsys.readouterr().err
        assert status == 2 and error.startswith(f"{flag}: ") and words in error, error


def test_a_urdf_description_takes_rotational_axes(tmp_path: Path) -> None:
    """A description naming a URDF with task_axes ["x", "y", "rz"]: the model's axes."""
    pytest.importorskip("pinocchio")
    from haptic_codegen.modeling.devices.described import device_from_description

    (tmp_path / "planar.urdf").write_text(_planar_urdf())
    path = tmp_path / "planar.toml"
    path.write_text('[device]\nname = "planar_toml"\nurdf = "planar.urdf"\ntip = "l3"\n'
                    'task_axes = ["x", "y", "rz"]\n')
    model = device_from_description(path)
    assert model.task_axes == ("x", "y", "rz") and model.rotational
    assert device_dobc_model(model).task_dimension == 3
