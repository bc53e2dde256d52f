"""Franka Panda and UR5 from the URDFs of ``example-robot-data`` against Pinocchio on the same
files (issue 11 item 5): FK, J, M, bias and gravity at 100 random configurations.

Our side is the CasADi Function of the SX model (RNEA/CRBA of ``modeling.mechanics.rigid_body``);
the C of these large robots is not compiled here (CI time); the generated forms are checked
against CasADi by the consistency suite on the small devices.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.modeling.devices.model import device_from_urdf
from haptic_codegen.modeling.devices.urdf import example_robot_urdf, read_urdf

pin = pytest.importorskip("pinocchio")
pytest.importorskip("cmeel")  # example-robot-data ships through cmeel (extra `robots`)
pytestmark = pytest.mark.pinocchio

ROBOTS = {"panda": "panda_hand_tcp", "ur5": "tool0"}
# Two float64 implementations of the same rigid-body algorithms on the same numbers: the
# differences are rounding (1e-15 measured); 1e-10 relative is the bound.
RTOL = 1e-10


def _relative(value: np.ndarray, reference: np.ndarray) -> float:
    return float(np.max(np.abs(value - reference)) / max(np.max(np.abs(reference)), 1e-300))


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot(request: pytest.FixtureRequest) -> tuple[str, object, ca.Function]:
    name = request.param
    path = example_robot_urdf(name)
    model = device_from_urdf(name, path, ROBOTS[name], mimic="independent")
    function = ca.Function(name, [model.q, model.qdot], [
        model.pose, model.jacobian, model.mass_matrix, model.bias_forces,
        model.gravity_torques, model.task_inertia])
    return name, read_urdf(path, ROBOTS[name], mimic="independent"), function


def test_matches_pinocchio_at_100_configurations(robot: tuple[str, object, ca.Function]
                                                 ) -> None:
    name, urdf, function = robot
    model = pin.buildModelFromUrdf(str(urdf.path))  # type: ignore[attr-defined]
    data = model.createData()
    frame = model.getFrameId(ROBOTS[name])
    rng = np.random.default_rng(11)
    worst = dict.fromkeys(("pose", "jacobian", "mass_matrix", "bias", "gravity", "task"), 0.0)
    for _ in range(100):
        q = rng.uniform(-np.pi, np.pi, model.nv)
        qdot = rng.uniform(-2.0, 2.0, model.nv)
        configuration = urdf.pinocchio_configuration(q)  # type: ignore[attr-defined]
        pose, jacobian, inertia, bias, gravity, task = (np.array(v) for v in function(q, qdot))
        pin.framesForwardKinematics(model, data, configuration)
        reference_jacobian = pin.computeFrameJacobian(model, data, configuration, frame,
                                                      pin.LOCAL_WORLD_ALIGNED)
        upper = pin.crba(model, data, configuration)  # Pinocchio fills the upper triangle
        reference_inertia = np.triu(upper) + np.triu(upper, 1).T
        linear = reference_jacobian[:3]
        reference_task = np.linalg.inv(linear @ np.linalg.solve(reference_inertia, linear.T))
        for key, value, reference in (
                ("pose", pose, data.oMf[frame].homogeneous),
                ("jacobian", jacobian, reference_jacobian),
                ("mass_matrix", inertia, reference_inertia),
                ("bias", bias.ravel(), pin.nonLinearEffects(model, data, configuration, qdot)),
                ("gravity", gravity.ravel(), pin.computeGeneralizedGravity(model, data,
                                                                           configuration)),
                ("task", task, reference_task)):
            worst[key] = max(worst[key], _relative(value, reference))
    # The task inertia goes through two solves with M: its rounding grows with cond(M) ~1e4.
    assert max(value for key, value in worst.items() if key != "task") < RTOL, worst
    assert worst["task"] < 1e-8, worst


def test_panda_has_nine_coordinates_with_both_fingers(robot: tuple[str, object, ca.Function]
                                                      ) -> None:
    name, urdf, _ = robot
    kinds = [body.kind for body in urdf.tree.bodies]  # type: ignore[attr-defined]
    if name == "panda":
        assert kinds == ["revolute"] * 7 + ["prismatic"] * 2
    else:
        assert kinds == ["revolute"] * 6
