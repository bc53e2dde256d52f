"""The modelling API for user devices (issue 11): trees, URDF refusals, DH, Lagrangian, the
consistency suite over every registered device, and the CLI's errors."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.devices import consistency
from haptic_codegen.modeling.devices.model import (
    DeviceModel,
    device_from_dh,
    device_from_lagrangian,
    device_from_tree,
)
from haptic_codegen.modeling.lwr4.model import DEFAULT_INERTIAL_PARAMETERS, DH
from haptic_codegen.modeling.mechanics.rigid_body import Body, RigidBodyTree, TipFrame
from haptic_codegen.modeling.mechanics.serial_arm import build_serial_arm
from haptic_codegen.modeling.sympy_reference.rigid_body import derive_lagrangian
from haptic_codegen.runtime.cli import main

EYE = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _body(name: str, parent: int, kind: str, axis: tuple[float, float, float],
          translation: tuple[float, float, float], rotation: tuple = EYE) -> Body:
    return Body(name=name, joint=f"{name}_joint", parent=parent, kind=kind,  # type: ignore[arg-type]
                axis=axis, origin_rotation=rotation, origin_translation=translation,
                mass=0.4, com=(0.02, -0.01, 0.03),
                inertia=((2e-3, 1e-4, 0.0), (1e-4, 3e-3, 2e-4), (0.0, 2e-4, 1e-3)))


def branched_tree() -> tuple[RigidBodyTree, TipFrame]:
    """Revolute base, a prismatic slide on it with a skew axis, and a second branch."""
    c, s = np.cos(0.4), np.sin(0.4)
    tilted = ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c))
    norm = np.sqrt(0.3**2 + 0.4**2 + 1.0)
    bodies = (
        _body("base", -1, "revolute", (0.0, 0.0, 1.0), (0.0, 0.0, 0.1)),
        _body("slide", 0, "prismatic", (0.3 / norm, 0.4 / norm, 1.0 / norm), (0.1, 0.0, 0.2),
              tilted),
        _body("wrist", 1, "revolute", (0.0, 1.0, 0.0), (0.0, 0.05, 0.1)),
        _body("side", 0, "revolute", (1.0, 0.0, 0.0), (-0.1, 0.0, 0.0)),
    )
    return RigidBodyTree(bodies), TipFrame("tool", 2, tilted, (0.0, 0.0, 0.08))


def _branched() -> tuple[DeviceModel, list[object]]:
    tree, tip = branched_tree()
    return device_from_tree("branched", tree, tip), []


def _urdf(robot: str, tip: str) -> tuple[DeviceModel, list[object]]:
    pytest.importorskip("pinocchio")
    pytest.importorskip("cmeel")
    from haptic_codegen.modeling.devices.model import device_from_urdf
    from haptic_codegen.modeling.devices.urdf import example_robot_urdf

    return device_from_urdf(robot, example_robot_urdf(robot), tip, mimic="independent"), []


# Every registered device: the built-in ones by their generated modules, a hand-written tree,
# and the robots from their URDFs. The sympy engine takes minutes for n >= 6 (run it with
# `haptic-codegen check`); here it runs where it takes seconds.
DEVICES = {
    **{name: (builder, False) for name, builder in consistency.BUILT_IN.items()},
    "branched": (_branched, True),
    "panda": (lambda: _urdf("panda", "panda_hand_tcp"), False),
    "ur5": (lambda: _urdf("ur5", "tool0"), False),
}


@pytest.mark.parametrize("name", sorted(DEVICES))
def test_consistency_suite(name: str) -> None:
    builder, sympy = DEVICES[name]
    model, forms = builder()
    results = consistency.check_device(model, forms, sympy=sympy)  # type: ignore[arg-type]
    failed = [result for result in results if not result.passed]
    assert not failed, failed
    assert {result.name for result in results} >= {"jacobian_fd", "coriolis_fd", "spd", "skew",
                                                   "energy", "forms"}


def test_dh_tree_equals_the_serial_arm_of_the_lwr() -> None:
    """The DH route of the new API and the LWR's serial_arm: the same arm, to rounding."""
    tree_model = device_from_dh("lwr", DH.a, DH.d, DH.alpha, DEFAULT_INERTIAL_PARAMETERS)
    arm = build_serial_arm(DH, DEFAULT_INERTIAL_PARAMETERS)
    ours = ca.Function("ours", [tree_model.q, tree_model.qdot], [
        tree_model.pose, tree_model.jacobian, tree_model.mass_matrix, tree_model.bias_forces])
    theirs = ca.Function("theirs", [arm.q, arm.qdot], [
        arm.flange_pose, arm.jacobian, arm.mass_matrix, arm.bias_forces])
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qdot = rng.uniform(-2, 2, 7), rng.uniform(-1, 1, 7)
        for value, reference in zip(ours(q, qdot), theirs(q, qdot), strict=True):
            # world-frame spatial RNEA vs base-frame Newton-Euler: rounding of O(1) values
            np.testing.assert_allclose(np.array(value), np.array(reference), rtol=0, atol=1e-12)


def test_lagrangian_device_matches_sympy() -> None:
    """A cart with a pendulum (prismatic x, revolute about y), from T and V."""
    q, qdot = ca.SX.sym("q", 2), ca.SX.sym("qdot", 2)
    cart, bob, length = 1.5, 0.3, 0.4
    bob_position = ca.vertcat(q[0] + length * ca.sin(q[1]), 0, -length * ca.cos(q[1]))
    bob_velocity = ca.jtimes(bob_position, q, qdot)
    kinetic = 0.5 * cart * qdot[0] ** 2 + 0.5 * bob * ca.sumsqr(bob_velocity)
    potential = bob * 9.81 * bob_position[2]
    c, s = ca.cos(q[1]), ca.sin(q[1])
    rotation = ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    pose = ca.vertcat(ca.horzcat(rotation, bob_position), ca.SX(np.array([[0, 0, 0, 1.0]])))
    model = device_from_lagrangian("cart", q, qdot, kinetic, potential, pose, ["x", "phi"])
    assert model.task_axes == ("x", "z")
    reference = derive_lagrangian(q, qdot, kinetic, potential, pose)
    function = ca.Function("f", [q, qdot], [model.pose, model.jacobian, model.mass_matrix,
                                            model.bias_forces, model.gravity_torques])
    for values in ((0.1, 0.7, -0.3, 1.2), (-0.4, -2.0, 0.5, -0.8)):
        position, rate = np.array(values[:2]), np.array(values[2:])
        expected = reference(position, rate)
        for value, key in zip(function(position, rate), expected, strict=True):
            np.testing.assert_allclose(np.array(value).reshape(expected[key].shape),
                                       expected[key], rtol=1e-12, atol=1e-14, err_msg=key)
    failed = [r for r in consistency.check_device(model, sympy=False) if not r.passed]
    assert not failed, failed


def _urdf_text(joint: str) -> str:
    link = ('<link name="{0}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" '
            'iyy="1" iyz="0" izz="1"/></inertial></link>')
    return (f'<robot name="r">{link.format("a")}{link.format("b")}{link.format("c")}'
            '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/>'
            '<origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/></joint>'
            f'{joint}</robot>')


def test_urdf_continuous_joint_and_refusals(tmp_path: object) -> None:
    pytest.importorskip("pinocchio")
    from haptic_codegen.modeling.devices.urdf import read_urdf

    path = tmp_path / "r.urdf"  # type: ignore[operator]
    second = ('<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>'
              '<origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>'
              '<limit lower="-1" upper="1" effort="1" velocity="1"/>{0}</joint>')
    path.write_text(_urdf_text(second.format("")))
    model = read_urdf(path, "c")
    assert model.continuous == (0,) and model.tree.dof == 2
    np.testing.assert_allclose(model.tree.bodies[0].axis, np.array([0, 1, 1]) / np.sqrt(2))
    path.write_text(_urdf_text(second.format('<mimic joint="j1"/>')))
    with pytest.raises(ConfigurationError, match="mimic='independent'"):
        read_urdf(path, "c")
    assert read_urdf(path, "c", mimic="independent").tree.dof == 2
    path.write_text(_urdf_text(second.replace('type="revolute"', 'type="floating"').format("")))
    with pytest.raises(ConfigurationError, match="floating base"):
        read_urdf(path, "c")


@pytest.mark.parametrize(("arguments", "flag"), [
    (["--model", "no_such_module:device"], "--model"),
    (["--model", "nocolon"], "--model"),
    (["--urdf", "missing.urdf", "--tip", "t", "--name", "x"], "--urdf"),
    (["--model", "math:pi"], "--model"),
    (["--model", "os:getcwd"], "--model"),
])
def test_cli_errors_name_the_flag(arguments: list[str], flag: str, tmp_path: object,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["codegen", *arguments, "--out", str(tmp_path)])
    error = capsys.readouterr().err
    assert status == 2 and error.startswith(f"{flag}: "), error


def test_cli_refuses_a_bad_name(capsys: pytest.CaptureFixture[str]) -> None:
    tree, tip = branched_tree()
    with pytest.raises(ConfigurationError, match="lower-case Python identifier"):
        device_from_tree("Bad-Name", tree, tip)
    assert main(["check", "no_such_device"]) == 2
    assert capsys.readouterr().err.startswith("target: ")
