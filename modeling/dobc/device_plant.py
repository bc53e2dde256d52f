"""The simulated plant of a user device: one RK4 step of the device, the hand and a clamp.

See docs/models.md#device-plant. For any :class:`~haptic_codegen.modeling.devices.model.DeviceModel`
(serial, or a closed chain reduced to its actuated coordinates), with n joint coordinates q and
m task coordinates x(q) (the tip position on the translational task axes, the orientation
error on the rotational ones), J = dx/dq (m, n); the hand's and the clamp's parameters are per
task axis (a mass and linear springs on x y z, an inertia and torsion springs on rx ry rz):

State [q (n), qdot (n), x_h (m), v_h (m)]: the device and the operator's hand. Forces on the
handle, in the root frame:

* the grasp hand (``hand_rigid = 0``): a hand mass m_h held to its reference (r, rdot) by
  k, b, grasping the handle through k_g, b_g; the handle pushes the hand with
  F_h = k_g (x - x_h) + b_g (xdot - v_h);
* the rigid hand (``hand_rigid = 1``): the hand's mass on the handle, pulled by
  F_k = k (r - x) + b (rdot - xdot); the felt force, the handle on the hand, is
  F_h = m_h xddot - F_k (the hand's own equation of motion);
* the clamp: a stiff force sensor, F_s = -(k_s (x - anchor) + b_s xdot) when engaged;
* the joint friction tau_f = -(b_v qdot + tau_c tanh(qdot / w_eps)), per joint.

Joint-space dynamics (Siciliano et al., "Robotics: Modelling, Planning and Control", eq. 7.81
with the interaction forces through J^T, eq. 3.111), with the rigid hand's mass m_r = m_h
when engaged and rigid::

    (M + m_r J^T J) qddot = tau + tau_f + J^T (F_s - F_grasp + F_k) - c(q, qdot) - g(q)
                            - m_r J^T Jdot qdot,
    m_h vdot_h = k (r - x_h) + b (rdot - v_h) + F_grasp        (grasp hand only),

with F_grasp the grasp force (zero for the rigid hand) and F_k zero for the grasp hand; the
same equations for a redundant device (n > m). Torques are held over the step (zero-order
hold). After a rigid-hand step the hand state is set to the handle's (x, xdot).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.generated._layout import Field, Layout
from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.devices.model import DeviceModel
from haptic_codegen.modeling.registry import kernel

__all__ = ["DevicePlant", "build_device_plant", "plant_environment_layout", "plant_state_layout",
           "task_coordinates"]

_AXIS_NAMES = ("x", "y", "z")


def plant_state_layout(system: str, n: int, m: int) -> Layout:
    """Layout ``<system>.plant_state``: q (n), qdot (n), hand position (m), hand velocity (m)."""
    return Layout(f"{system}.plant_state", (
        Field("q", n, "rad or m", "joint coordinates, JOINT_NAMES"),
        Field("qdot", n, "rad/s or m/s", "joint rates"),
        Field("hand_position", m, "m", "the operator's hand on the task axes, root frame"),
        Field("hand_velocity", m, "m/s", "its velocity, root frame"),
    ))


def plant_environment_layout(system: str, n: int, m: int, rotational: bool = False) -> Layout:
    """Layout ``<system>.plant_environment``: the hand model, the clamp, the joint friction.

    The hand's and the clamp's parameters are per task axis (m): kg, N/m and N s/m on a
    translational axis, kg m^2, N m/rad and N m s/rad on a rotational one. A device with
    rotational axes also has ``reference_rotation`` (9, row-major), the root-frame
    orientation where its orientation error is zero.
    """
    fields = [
        Field("hand_engaged", 1, "1", "1 when the hand holds the handle, else 0", minimum=0.0),
        Field("hand_rigid", 1, "1", "1: the hand's mass on the handle; 0: the grasp spring",
              minimum=0.0),
        Field("hand_mass", m, "kg or kg m^2", "mass (inertia) of the hand model per axis",
              minimum=0.0, strict=True),
        Field("hand_stiffness", m, "N/m or N m/rad", "hand to its reference", minimum=0.0),
        Field("hand_damping", m, "N s/m or N m s/rad", "hand to its reference", minimum=0.0),
        Field("grasp_stiffness", m, "N/m or N m/rad", "hand-handle coupling", minimum=0.0),
        Field("grasp_damping", m, "N s/m or N m s/rad", "hand-handle coupling", minimum=0.0),
        Field("sensor_engaged", 1, "1", "1 when the handle is clamped to the sensor, else 0",
              minimum=0.0),
        Field("sensor_stiffness", m, "N/m or N m/rad", "clamp contact", minimum=0.0),
        Field("sensor_damping", m, "N s/m or N m s/rad", "clamp contact", minimum=0.0),
        Field("sensor_anchor", m, "m or rad", "clamp anchor in task coordinates, root frame"),
        Field("viscous_friction", n, "N m s/rad or N s/m", "joint friction b_v", minimum=0.0),
        Field("coulomb_friction", n, "N m or N", "joint friction tau_c", minimum=0.0),
        Field("friction_velocity_scale", 1, "rad/s or m/s", "w_eps of tanh(qdot / w_eps)",
              minimum=0.0, strict=True),
    ]
    if rotational:
        fields.append(Field("reference_rotation", 9, "1",
                            "R_ref (row-major): the orientation of zero orientation error"))
    return Layout(f"{system}.plant_environment", tuple(fields))


def task_coordinates(model: DeviceModel, reference_rotation: ca.SX | None = None
                     ) -> tuple[ca.SX, ca.SX]:
    """The task coordinates x(q) (m,) [m or rad] and their Jacobian J = dx/dq (m, n).

    Translational axes: the tip position's rows and the matching rows of the linear geometric
    Jacobian (world-aligned at the tip, Siciliano et al., eq. 3.30). With rotational axes:
    ``model.task_position(reference_rotation)`` (the rotation vector of R R_ref^T on rx, ry,
    rz; docs/models.md#rotational-and-redundant-task-spaces) and its exact Jacobian, so that
    the hand's and the clamp's springs on x are conservative.

    Raises:
        ConfigurationError: rotational axes without ``reference_rotation``.
    """
    if not model.rotational:
        rows = [_AXIS_NAMES.index(axis) for axis in model.task_axes]
        return model.pose[rows, 3], model.jacobian[rows, :]
    if reference_rotation is None:
        raise ConfigurationError("reference_rotation", None, "R_ref (3, 3) for the rotational "
                                 f"task axes {model.task_axes}")
    position = model.task_position(reference_rotation)
    return position, ca.jacobian(position, model.q)


@dataclass(frozen=True)
class DevicePlant:
    """One plant step of a device (module docstring), SX.

    Attributes:
        state: (2 n + 2 m, 1), layout ``<system>.plant_state``.
        motor_torque: tau, (n, 1) [N m or N] at the joints, held over the step.
        hand_reference: [r (m) m, rdot (m) m/s], (2 m, 1).
        environment: layout ``<system>.plant_environment``.
        step: dt, scalar [s].
        next_state: state after one RK4 step.
        hand_force: F_h, the handle on the hand at the end of the step, (m, 1) [N].
        sensor_force: F_s, the clamp on the handle at the end of the step, (m, 1) [N].
        state_layout: the state's layout.
        environment_layout: the environment's layout.
    """

    state: ca.SX
    motor_torque: ca.SX
    hand_reference: ca.SX
    environment: ca.SX
    step: ca.SX
    next_state: ca.SX
    hand_force: ca.SX
    sensor_force: ca.SX
    state_layout: Layout
    environment_layout: Layout


def _rate_kernel(model: DeviceModel, environment_layout: Layout) -> ca.Function:
    """``<name>_plant_rate``: d/dt of the state, F_h and F_s at one point (module docstring)."""
    n, m = model.dof, len(model.task_axes)
    q, qdot = model.q, model.qdot
    hand_position, hand_velocity = ca.SX.sym("hand_position", m), ca.SX.sym("hand_velocity", m)
    torque, reference = ca.SX.sym("motor_torque", n), ca.SX.sym("hand_reference", 2 * m)
    environment = ca.SX.sym("environment", environment_layout.size)
    e = {field.name: environment[environment_layout.slice(field.name)]
         for field in environment_layout.fields}
    reference_rotation = (ca.reshape(e["reference_rotation"], 3, 3).T if model.rotational
                          else None)
    position, jacobian = task_coordinates(model, reference_rotation)
    velocity = ca.mtimes(jacobian, qdot)
    bias_acceleration = ca.jtimes(velocity, q, qdot)  # Jdot qdot
    engaged, rigid = e["hand_engaged"], e["hand_rigid"]
    grasp = engaged * (1 - rigid) * (e["grasp_stiffness"] * (position - hand_position)
                                     + e["grasp_damping"] * (velocity - hand_velocity))
    pull = engaged * rigid * (e["hand_stiffness"] * (reference[:m] - position)
                              + e["hand_damping"] * (reference[m:] - velocity))
    sensor = -e["sensor_engaged"] * (e["sensor_stiffness"] * (position - e["sensor_anchor"])
                                     + e["sensor_damping"] * velocity)
    friction = -(e["viscous_friction"] * qdot
                 + e["coulomb_friction"] * ca.tanh(qdot / e["friction_velocity_scale"]))
    carried = engaged * rigid * e["hand_mass"]  # (m,): kg, or kg m^2 on a rotational axis
    weighted = ca.mtimes(ca.diag(carried), jacobian)
    inertia = model.mass_matrix + ca.mtimes(jacobian.T, weighted)
    generalised = (torque + friction + ca.mtimes(jacobian.T, sensor - grasp + pull)
                   - model.bias_forces - ca.mtimes(jacobian.T, carried * bias_acceleration))
    qddot = ca.solve(inertia, generalised)
    hand_acceleration = (1 - rigid) * (
        e["hand_stiffness"] * (reference[:m] - hand_position)
        + e["hand_damping"] * (reference[m:] - hand_velocity) + grasp) / e["hand_mass"]
    handle_acceleration = ca.mtimes(jacobian, qddot) + bias_acceleration
    felt = grasp + carried * handle_acceleration - pull
    rate = ca.vertcat(qdot, qddot, (1 - rigid) * hand_velocity, hand_acceleration)
    return kernel(f"{model.name}_plant_rate",
                  [("q", q), ("qdot", qdot), ("hand_position", hand_position),
                   ("hand_velocity", hand_velocity), ("motor_torque", torque),
                   ("hand_reference", reference), ("environment", environment)],
                  [("state_rate", rate), ("hand_force", felt), ("sensor_force", sensor),
                   ("position", position), ("velocity", velocity)])


def build_device_plant(model: DeviceModel) -> DevicePlant:
    """One RK4 step of the device, the hand and the clamp (module docstring).

    The four stages and the forces at the end call one kernel, ``<name>_plant_rate``.

    Args:
        model: The device, any task axes (:func:`task_coordinates`).

    Returns:
        The step's symbols and expressions.
    """
    n, m = model.dof, len(model.task_axes)
    state_layout = plant_state_layout(model.name, n, m)
    environment_layout = plant_environment_layout(model.name, n, m, model.rotational)
    rate = _rate_kernel(model, environment_layout)
    state = ca.SX.sym("state", state_layout.size)
    torque, reference = ca.SX.sym("motor_torque", n), ca.SX.sym("hand_reference", 2 * m)
    environment = ca.SX.sym("environment", environment_layout.size)
    step = ca.SX.sym("step")

    def evaluate(x: ca.SX) -> list[ca.SX]:
        return list(rate(x[:n], x[n:2 * n], x[2 * n:2 * n + m], x[2 * n + m:], torque,
                         reference, environment))

    k1 = evaluate(state)[0]
    k2 = evaluate(state + 0.5 * step * k1)[0]
    k3 = evaluate(state + 0.5 * step * k2)[0]
    k4 = evaluate(state + step * k3)[0]
    advanced = state + step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    _, felt, sensor, position, velocity = evaluate(advanced)
    rigid = environment[environment_layout.slice("hand_rigid")]
    hand = ca.vertcat(position, velocity)
    next_state = ca.vertcat(advanced[:2 * n],
                            rigid * hand + (1 - rigid) * advanced[2 * n:])
    return DevicePlant(state=state, motor_torque=torque, hand_reference=reference,
                       environment=environment, step=step, next_state=next_state,
                       hand_force=felt, sensor_force=sensor, state_layout=state_layout,
                       environment_layout=environment_layout)
