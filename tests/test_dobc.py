"""The generic DOBC tick (issue 11, item 4): the Pantograph as its n = m = 2 instance, a second
device against an independent numpy step-by-step, a closed-loop estimate of a constant force
on the README paddle, the package option, and bad input."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from functools import partial
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.generated.native import pantograph
from haptic_codegen.modeling.codegen.package import package_files
from haptic_codegen.modeling.devices.model import device_from_dh, device_from_lagrangian
from haptic_codegen.modeling.dobc.device import device_dobc_model, dobc_functions
from haptic_codegen.modeling.dobc.tick import LAWS, OBSERVERS, DobcModel, build_dobc_tick
from haptic_codegen.modeling.pantograph import export as pantograph_export
from haptic_codegen.modeling.pantograph.control import build_control_tick
from haptic_codegen.modeling.pantograph.model import build_pantograph
from haptic_codegen.modeling.registry import exported

ROOT = Path(__file__).resolve().parents[1]
COMBINATIONS = [(law, observer) for law in LAWS for observer in OBSERVERS]


def _function(tick: object, with_parameters: bool = True) -> ca.Function:
    inputs = [tick.theta, tick.state, tick.force_reference, tick.gains]  # type: ignore[attr-defined]
    if with_parameters:
        inputs.append(tick.parameters)  # type: ignore[attr-defined]
    outputs = [getattr(tick, name) for name in ("currents", "next_state", "force_estimate",
                                                "inertia_force", "motor_force",
                                                "saturation_scale")]
    return ca.Function("tick", inputs, outputs)


def _outputs(function: ca.Function, *arguments: np.ndarray) -> list[np.ndarray]:
    return [np.array(value, dtype=float).ravel() for value in function(*arguments)]


# --- the Pantograph is the n = m = 2 instance -------------------------------------------------

def test_pantograph_ticks_are_the_previous_graphs() -> None:
    """Every fused tick's instruction list hashes to the committed MANIFEST's (byte-identical C)."""
    ticks = pantograph_export._control_ticks(build_pantograph(), partial(exported, "pantograph"))
    manifest = json.loads((ROOT / "generated" / "MANIFEST.json").read_text())
    committed = manifest["systems"]["pantograph"]["functions"]
    assert len(ticks) == 1 + len(COMBINATIONS)
    for tick in ticks:
        assert tick.graph_hash() == committed[tick.quantity]["graph_hash"], tick.quantity


@pytest.mark.parametrize(("law", "observer"), COMBINATIONS)
def test_pantograph_instance_equals_the_previous_tick(law: str, observer: str) -> None:
    """The generic tick at n = 2 == the committed native tick, over random states and gains."""
    function = _function(build_control_tick(build_pantograph(), law, observer))  # type: ignore[arg-type]
    previous = getattr(pantograph, f"control_tick_{law}_{observer}")
    p = np.array(pantograph.DEFAULT_PARAMETERS)
    home = pantograph.inverse_kinematics(np.array([-0.0125, 0.080]), p)
    rng = np.random.default_rng(11)
    for k in range(20):
        theta = home + rng.normal(0, 0.05, 2)
        state = rng.normal(0, 1, 16)
        state[:2] = theta - rng.normal(0, 1e-3, 2)
        gains = np.array([1e-3 if k % 2 else 1e-4, 23.0 + k, 400.0, 40.0, 16.1e-3,
                          1.5 if k % 3 else 0.01])
        arguments = (theta, state, rng.normal(0, 0.1, 2), gains, p)
        for new, old in zip(_outputs(function, *arguments), previous(*arguments), strict=True):
            np.testing.assert_allclose(new, np.ravel(old), rtol=1e-12, atol=1e-14)


# --- a second device: a vertical 2-link arm with gravity, against numpy ----------------------

L1, L2, M1, M2, G = 0.09, 0.07, 0.04, 0.025, 9.81


def _vertical_arm() -> object:
    """Point masses at the link ends, in the root x-z plane, gravity -z; task (x, z)."""
    q, qdot = ca.SX.sym("q", 2), ca.SX.sym("qdot", 2)
    elbow = ca.vertcat(L1 * ca.cos(q[0]), 0, L1 * ca.sin(q[0]))
    tip = elbow + ca.vertcat(L2 * ca.cos(q[0] + q[1]), 0, L2 * ca.sin(q[0] + q[1]))
    kinetic = 0.5 * (M1 * ca.sumsqr(ca.jtimes(elbow, q, qdot))
                     + M2 * ca.sumsqr(ca.jtimes(tip, q, qdot)))
    potential = G * (M1 * elbow[2] + M2 * tip[2])
    angle = -(q[0] + q[1])
    rotation = ca.vertcat(ca.horzcat(ca.cos(angle), 0, ca.sin(angle)), ca.horzcat(0, 1, 0),
                          ca.horzcat(-ca.sin(angle), 0, ca.cos(angle)))
    pose = ca.vertcat(ca.horzcat(rotation, tip), ca.horzcat(0, 0, 0, 1))
    return device_from_lagrangian("vertical_arm", q, qdot, kinetic, potential, pose)


def _arm_terms(q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
    """Textbook closed forms: J, M_n, C_n, dM_n/dt, G_n of the vertical arm."""
    s1, c1, s12, c12 = math.sin(q[0]), math.cos(q[0]), math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    w12 = qd[0] + qd[1]
    jac = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    jac_rate = np.array([[-L1 * c1 * qd[0] - L2 * c12 * w12, -L2 * c12 * w12],
                         [-L1 * s1 * qd[0] - L2 * s12 * w12, -L2 * s12 * w12]])
    a, b, h = (M1 + M2) * L1**2 + M2 * L2**2, M2 * L1 * L2, M2 * L1 * L2 * s2
    mass = np.array([[a + 2 * b * c2, M2 * L2**2 + b * c2], [M2 * L2**2 + b * c2, M2 * L2**2]])
    mass_rate = np.array([[-2 * h * qd[1], -h * qd[1]], [-h * qd[1], 0.0]])
    coriolis = np.array([[-h * qd[1], -h * w12], [h * qd[0], 0.0]])
    gravity = np.array([(M1 + M2) * G * L1 * c1 + M2 * G * L2 * c12, M2 * G * L2 * c12])
    inv = np.linalg.inv(jac)
    inv_rate = -inv @ jac_rate @ inv
    task_mass = inv.T @ mass @ inv
    task_rate = inv_rate.T @ mass @ inv + inv.T @ mass_rate @ inv + inv.T @ mass @ inv_rate
    task_coriolis = inv.T @ (coriolis - mass @ inv @ jac_rate) @ inv
    return jac, task_mass, task_coriolis, task_rate, inv.T @ gravity


def _numpy_tick(law: str, observer: str, theta: np.ndarray, state: np.ndarray,
                force_reference: np.ndarray, gains: np.ndarray) -> list[np.ndarray]:
    """docs/models.md#dobc steps 1-5 in numpy, per-motor K_t and I_max, gravity compensated."""
    period, g, f_v, f_a = gains[:4]
    k_t, limit = np.abs(gains[4:6]), np.abs(gains[6:8])
    prev = {name: state[2 * i:2 * i + 2] for i, name in enumerate(
        ("theta", "thetadot", "v", "a", "z", "applied", "inertia", "estimate"))}
    pole = math.exp(-2 * math.pi * f_v * period)
    thetadot = pole * prev["thetadot"] + (1 - pole) * (theta - prev["theta"]) / period
    jac, mass, cor, rate, grav = _arm_terms(theta, thetadot)
    v = jac @ thetadot
    pole = math.exp(-2 * math.pi * f_a * period)
    acc = pole * prev["a"] + (1 - pole) * (v - prev["v"]) / period
    decay, p = math.exp(-g * period), mass @ v
    if law == "literal":
        estimate = force_reference.copy()
        if observer == "momentum":
            net = (force_reference / g - prev["z"] + p) / period - cor.T @ v + prev["estimate"]
            z = prev["z"] + period * (net + cor.T @ v - prev["estimate"])
            force = net - cor @ v
        else:
            correction = rate @ v if observer == "corrected" else np.zeros(2)
            force = (force_reference + g * p - decay * prev["z"]) / (1 - decay) - correction - g * p
            z = force_reference + g * p
        motor = force + cor @ v + grav
        inertia = force - estimate
    else:
        if observer == "momentum":
            z = prev["z"] + period * (prev["applied"] - grav + cor.T @ v - prev["estimate"])
            estimate = g * (z - p)
        else:
            observed = prev["applied"] - grav - cor @ v + (rate @ v if observer == "corrected"
                                                           else 0.0)
            z = decay * prev["z"] + (1 - decay) * (observed + g * p)
            estimate = z - g * p
        inertia = mass @ acc
        motor = grav + {"none": force_reference, "coriolis": force_reference + cor @ v,
                        "inertia": force_reference + inertia + cor @ v}[law]
    raw = jac.T @ motor / k_t
    scale = min(1.0, *(limit / np.maximum(np.abs(raw), 1e-300)))
    currents = scale * raw
    applied = np.linalg.solve(jac.T, k_t * currents)
    rest = np.concatenate([thetadot, v, acc, z, applied, inertia, estimate])
    next_state = np.concatenate([theta, np.where(np.abs(rest) < 1e-200, 0.0, rest)])
    return [currents, next_state, estimate, inertia, motor, np.array([scale])]


@pytest.mark.parametrize(("law", "observer"), COMBINATIONS)
def test_generic_tick_on_a_second_device_equals_numpy(law: str, observer: str) -> None:
    """The vertical arm's generated tick == the closed-form numpy steps over 200 ticks."""
    function = _function(build_dobc_tick(device_dobc_model(_vertical_arm()), law, observer),  # type: ignore[arg-type]
                         with_parameters=False)
    rng = np.random.default_rng(5)
    theta = np.array([0.4, 1.1])
    fused = reference = np.concatenate([theta, np.zeros(14)])
    gains = np.array([1e-3, 30.0, 300.0, 40.0, 0.02, 0.03, 2.0, 0.5])  # K_t, I_max per motor
    for k in range(200):
        theta = theta + 2e-3 * np.array([np.sin(k / 20), np.cos(k / 30)]) + rng.normal(0, 1e-5, 2)
        force = np.array([0.2 * np.sin(k / 40), 0.1])
        new = _outputs(function, theta, fused, force, gains)
        expected = _numpy_tick(law, observer, theta, reference, force, gains)
        for a, b in zip(new, expected, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-11)
        fused, reference = new[1], expected[1]


# --- closed loop on the README paddle: a constant external force is estimated ----------------

def _paddle() -> object:
    def rod(mass: float, length: float) -> list[float]:
        transverse = mass * length**2 / 12
        return [mass, -length / 2, 0, 0, 1e-7, 0, 0, transverse, 0, transverse]

    return device_from_dh("paddle", a=[0.08, 0.07], d=[0, 0], alpha=[0, 0],
                          inertial=np.array(rod(0.05, 0.08) + rod(0.03, 0.07)),
                          joint_names=["shoulder", "elbow"])


def _pushed_paddle(observer: str) -> tuple[float, float]:
    """Paddle moving under law ``coriolis`` while the hand pushes with F_h = const.

    F_ref = F_h + a 2 mN ripple, so the device keeps moving (M_n, C_n and dM_n/dt vary) for
    0.3 s at 1 kHz (RK4 plant, 4 substeps, exact encoders).

    Returns:
        |F_hat_h - F_h| / |F_h| at the end, and the largest joint rate at the end [rad/s].
    """
    model = _paddle()
    dobc = device_dobc_model(model)  # type: ignore[arg-type]
    tick = _function(build_dobc_tick(dobc, "coriolis", observer),  # type: ignore[arg-type]
                     with_parameters=False)
    dynamics = ca.Function("f", [model.q, model.qdot],  # type: ignore[attr-defined]
                           [model.mass_matrix, model.bias_forces, dobc.jacobian])  # type: ignore[attr-defined]
    felt = np.array([0.02, -0.015])  # F_h [N]: what the handle exerts on the hand
    k_t = 0.02
    gains = dobc.gains_layout.pack(control_period_s=1e-3, observer_gain_radps=23.0,
                                   velocity_cutoff_hz=400.0, acceleration_cutoff_hz=40.0,
                                   torque_constant_nm_per_a=[k_t, k_t],
                                   current_limit_a=[1.0, 1.0])
    position, rate = np.array([0.3, 1.2]), np.array([0.4, -0.3])
    state = np.concatenate([position, rate, np.zeros(12)])  # the device was already moving

    def derivative(x: np.ndarray, currents: np.ndarray) -> np.ndarray:
        mass, bias, jac = (np.array(v) for v in dynamics(x[:2], x[2:]))
        torque = k_t * currents - jac.T @ felt
        return np.concatenate([x[2:], np.linalg.solve(mass, torque - bias.ravel())])

    for k in range(300):
        reference = felt + 0.002 * np.array([math.sin(k / 30), 0.5])
        currents, state, estimate = _outputs(tick, position, state, reference, gains)[:3]
        x, h = np.concatenate([position, rate]), 1e-3 / 4
        for _ in range(4):  # RK4, currents held over the period
            k1 = derivative(x, currents)
            k2 = derivative(x + h / 2 * k1, currents)
            k3 = derivative(x + h / 2 * k2, currents)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + derivative(x + h * k3, currents))
        position, rate = x[:2], x[2:]
    return float(np.linalg.norm(estimate - felt) / np.linalg.norm(felt)), float(
        np.max(np.abs(rate)))


@pytest.mark.slow
def test_paddle_observers_estimate_a_constant_external_force() -> None:
    """Corrected and momentum observers: F_hat_h within 1 % of F_h; printed is biased."""
    corrected, moving = _pushed_paddle("corrected")
    momentum, _ = _pushed_paddle("momentum")
    printed, _ = _pushed_paddle("printed")
    assert moving > 0.1  # still moving at the end: the estimate is not that of a still device
    assert corrected < 0.01 and momentum < 0.01, (corrected, momentum)
    assert printed > 2 * max(corrected, momentum)  # paper P eq. 22 as printed misses dM_n/dt v


# --- the package option and bad input ---------------------------------------------------------

@pytest.mark.slow
def test_package_with_dobc_has_the_ticks_and_layouts(tmp_path: Path) -> None:
    """``--dobc``: the generated Python form (no compilation) has every tick and the layouts."""
    model = _paddle()
    for path, text in package_files(model, tmp_path, dobc=True).items():  # type: ignore[arg-type]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    code = ("import numpy as np, paddle\n"
            "from paddle.layouts import PADDLE_CONTROL_STATE as S, PADDLE_CONTROL_GAINS as G\n"
            "assert S.size == 16 and G.field('torque_constant_nm_per_a').size == 2\n"
            "assert paddle.CONTROL_STATE_NAMES == S.names and len(paddle.CONTROL_LAWS) == 4\n"
            "g = G.pack(control_period_s=1e-3, observer_gain_radps=23, velocity_cutoff_hz=400,"
            " acceleration_cutoff_hz=40, torque_constant_nm_per_a=[.02, .02],"
            " current_limit_a=[1, 1])\n"
            "s = np.zeros(16); s[:2] = [.3, 1.2]\n"
            "print(repr(paddle.control_tick_literal_momentum(np.array([.3001, 1.2]), s,"
            " np.array([.1, 0.]), g)[0].tolist()))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, check=True)
    function = _function(build_dobc_tick(device_dobc_model(model), "literal", "momentum"),  # type: ignore[arg-type]
                         with_parameters=False)
    gains = np.array([1e-3, 23, 400, 40, .02, .02, 1, 1])
    state = np.concatenate([[.3, 1.2], np.zeros(14)])
    expected = _outputs(function, np.array([.3001, 1.2]), state, np.array([.1, 0.]), gains)[0]
    np.testing.assert_allclose(json.loads(done.stdout), expected, rtol=1e-12, atol=1e-15)


def test_a_singular_or_mis_sized_model_is_refused() -> None:
    """A task axis the tip never moves along (a redundant one, m < n, is supported since
    issue 25: tests/test_device_redundant.py)."""
    still_axis = device_from_dh("flat", a=[0.08, 0.07], d=[0, 0], alpha=[0, 0],
                                inertial=np.tile([0.05, -0.04, 0, 0, 1e-6, 0, 0, 1e-5, 0, 1e-5],
                                                 2), task_axes=("x", "z"))
    with pytest.raises(ConfigurationError, match="never moves along") as raised:
        device_dobc_model(still_axis)
    assert raised.value.field == "task_axes"
    with pytest.raises(ConfigurationError, match="laws"):
        dobc_functions(_paddle(), laws=("pid",))  # type: ignore[arg-type]
    theta, thetadot = ca.SX.sym("theta", 2), ca.SX.sym("thetadot", 2)
    square = ca.SX.eye(2)
    good = dict(system="toy", theta=theta, thetadot=thetadot, parameters=ca.SX(0, 1),
                jacobian=square, task_inertia=square, task_coriolis=square,
                task_inertia_rate=square)
    DobcModel(**good)  # type: ignore[arg-type]
    with pytest.raises(InputShapeError, match="task_coriolis"):
        DobcModel(**{**good, "task_coriolis": ca.SX.zeros(3, 2)})  # type: ignore[arg-type]
    with pytest.raises(InputShapeError, match="task_gravity"):
        DobcModel(**{**good, "task_gravity": ca.SX.zeros(3, 1)})  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="square task Jacobian"):
        DobcModel(**{**good, "jacobian": ca.SX.zeros(1, 2), "task_inertia": ca.SX.eye(1),
                     "task_coriolis": ca.SX.eye(1), "task_inertia_rate": ca.SX.eye(1)})  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="purely symbolic"):
        DobcModel(**{**good, "theta": 2 * theta})  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="observer"):
        build_dobc_tick(DobcModel(**good), "inertia", "kalman")  # type: ignore[arg-type]


def test_cli_dobc_refuses_a_singular_task_jacobian(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    from haptic_codegen.runtime.cli import main

    (tmp_path / "dobc_flat_model.py").write_text(
        "import numpy as np\n"
        "from haptic_codegen.modeling.devices.model import device_from_dh\n"
        "def flat():\n"
        "    link = [0.05, -0.04, 0, 0, 1e-6, 0, 0, 1e-5, 0, 1e-5]\n"
        "    return device_from_dh('flat', a=[0.08, 0.07], d=[0, 0], alpha=[0, 0],\n"
        "                          inertial=np.array(link * 2), task_axes=('x', 'z'))\n")
    monkeypatch.chdir(tmp_path)
    status = main(["codegen", "--model", "dobc_flat_model:flat", "--dobc", "--no-build",
                   "--out", str(tmp_path / "out")])
    error = capsys.readouterr().err
    assert status == 2 and error.startswith("--dobc: ") and "never moves along" in error, error
