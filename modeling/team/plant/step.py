"""The robot team's plant as one SX graph: N LWR 4+ arms, the box, its pads and the table.

See docs/models.md#team-plant. One semi-implicit Euler step of length dt of

* each arm i: M(q_i) qddot_i + c(q_i, qdot_i) + g(q_i) = tau_i + J_i^T h_i, with the
  generated LWR 4+ dynamics (:mod:`haptic_codegen.modeling.lwr4.model`) at its base pose (a
  position and a yaw about world z), h_i the wrench the box applies at the flange (world);
* the box: Newton's equation in the world and Euler's in the box frame,
  I_b wdot_b = tau_b - w_b x I_b w_b, its orientation advanced by the exponential map
  R <- exp(S(dt w)) R;
* the contacts, regularised stick-slip points: the 4 points of each pad patch on the box face
  the pad normal faces, and the 8 box corners on the table z = h (docs/models.md#arms):
  f_n = max(0, k_n d + c_n ddot), F_t = -(k_t delta + c_t v_t) limited to mu f_n (slip:
  F_t scaled to mu f_n and delta reset to -F_t / k_t).

It is the graph of the runtime's numpy object loop (``TeamSimulation._plant`` with
``GraspedObject.step`` and ``ArmPlant.acceleration``), operation for operation, and every
branch of that loop is a ``casadi.if_else`` on the same condition: the face a pad presses on
(the first largest component of its normal in the box frame), whether a point touches,
whether it slips, the small-angle series of the exponential map (|dt w| < 1e-8 rad), the drop
test. The contact wrenches are evaluated at the start of the step, then the arms and the box
advance with them (semi-implicit Euler: velocities first, positions with the new velocities).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca

from haptic_codegen.modeling.lwr4.model import DEFAULT_INERTIAL_PARAMETERS, DH
from haptic_codegen.modeling.mechanics.linalg import spd_solve
from haptic_codegen.modeling.mechanics.serial_arm import build_serial_arm
from haptic_codegen.modeling.registry import kernel
from haptic_codegen.modeling.team.plant.layouts import (
    JOINTS,
    PAD_POINTS,
    parameter_layout,
    state_layout,
)

__all__ = ["ARM_MODEL", "GRAVITY_MPS2", "SMALL_ROTATION_RAD", "TeamPlantSymbols",
           "arm_model", "exponential_map", "plant_dynamics_kernel", "team_plant_step"]

GRAVITY_MPS2 = 9.81  # [m/s^2], along -z of the world (the runtime's value)
#: Below this |phi| the exponential map uses its second-order series (as the runtime) [rad].
SMALL_ROTATION_RAD = 1e-8


@dataclass(frozen=True)
class TeamPlantSymbols:
    """Inputs and outputs of one plant step of N arms holding the box, SX column vectors.

    The ports are stable (the closed-loop graph composes them by ``casadi.substitute``).

    Attributes:
        robots: N.
        state: x, (S, 1), layout ``team_plant.n{N}_state`` (:func:`state_layout`): joint
            angles [rad] and rates [rad/s] of every arm, box position [m], velocity [m/s],
            rotation (row by row), angular velocity [rad/s] (world), the pad and table
            anchors [m], and the falling flag, drop count and slip latch.
        joint_torques: tau_1, ..., tau_N stacked, (7N, 1) [N m], held over the step.
        step: dt, scalar SX [s].
        parameters: (P, 1), layout ``team_plant.n{N}_parameters`` (:func:`parameter_layout`).
        next_state: x after the step, (S, 1).
        flange_wrenches: h_i the box applies at each flange origin at the start of the step,
            [f_1; t_1; ...], (6N, 1) [N | N m], world.
        pad_normal_forces: total normal force of each pad, (N, 1) [N].
        pad_slipping: 1 where a touching point of the pad slips, else 0, (N, 1).
        table_normal_force: total normal force of the table, (1, 1) [N].
        falling: 1 when the box falls in this step (docs/models.md#arms), (1, 1).
    """

    robots: int
    state: ca.SX
    joint_torques: ca.SX
    step: ca.SX
    parameters: ca.SX
    next_state: ca.SX
    flange_wrenches: ca.SX
    pad_normal_forces: ca.SX
    pad_slipping: ca.SX
    table_normal_force: ca.SX
    falling: ca.SX


def _select(condition: ca.SX | bool, yes: ca.SX | float, no: ca.SX | float) -> ca.SX:
    """casadi.if_else: ``yes`` where ``condition`` holds, else ``no`` (exactly, not blended)."""
    return ca.if_else(condition, yes, no)


def _rotation_z(yaw: ca.SX) -> ca.SX:
    c, s = ca.cos(yaw), ca.sin(yaw)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def exponential_map(phi: ca.SX) -> ca.SX:
    """exp(S(phi)) by Rodrigues' formula, the series I + K + K^2 / 2 below 1e-8 rad.

    Args:
        phi: Rotation vector, SX (3, 1) [rad].

    Returns:
        R, SX (3, 3).
    """
    theta = ca.sqrt(ca.dot(phi, phi))
    small = theta < SMALL_ROTATION_RAD
    theta = _select(small, 1.0, theta)  # no 0 / 0 in the branch not taken
    K = ca.skew(phi)
    K2 = ca.mtimes(K, K)
    series = ca.SX.eye(3) + K + 0.5 * K2
    exact = ca.SX.eye(3) + (ca.sin(theta) / theta) * K + ((1.0 - ca.cos(theta)) / theta**2) * K2
    return _select(small, series, exact)


def _contact(depth: ca.SX, normal: ca.SX, velocity: ca.SX, anchor: ca.SX,
             gains: dict[str, ca.SX], points: int, dt: ca.SX
             ) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """One regularised stick-slip probe (the runtime's contact_forces for one point).

    Written inline at every probe, not a kernel: inline, the table's constant normal and the
    probes' shared terms fold away; as a kernel, the closed loop of ``team_loop`` counted
    3.9k more instructions per tick (docs/architecture.md#composition).

    Returns:
        The force on the probe (3, 1) [N], its normal force f_n [N], whether it slips (0/1)
        and its new anchor delta (3, 1) [m].
    """
    touching = depth > 0.0
    rate = -ca.dot(velocity, normal)
    f_n = ((gains["normal_stiffness_n_per_m"] * depth + gains["normal_damping_n_s_per_m"] * rate)
           * _select(touching, 1.0 / points, 0.0))
    f_n = ca.fmax(f_n, 0.0)
    v_t = velocity + rate * normal
    moved = anchor + v_t * dt
    moved = moved - ca.dot(moved, normal) * normal
    moved = _select(touching, moved, ca.SX.zeros(3, 1))
    k_t = gains["tangential_stiffness_n_per_m"] / points
    f_t = k_t * moved + (gains["tangential_damping_n_s_per_m"] / points) * v_t
    f_t = _select(touching, -f_t, ca.SX.zeros(3, 1))
    magnitude = ca.sqrt(ca.dot(f_t, f_t))
    limit = gains["friction_coefficient"] * f_n
    slipping = magnitude > limit
    f_t = _select(slipping, (limit / ca.fmax(magnitude, 1e-300)) * f_t, f_t)
    moved = _select(slipping, f_t / -k_t, moved)
    return f_n * normal + f_t, f_n, slipping, moved


@cache
def _arm_model() -> ca.Function:
    """The kernel ``lwr4_flange_dynamics``: (q, qdot) -> (T_flange, J, M, bias) of one arm."""
    arm = build_serial_arm(DH, DEFAULT_INERTIAL_PARAMETERS)
    return kernel("lwr4_flange_dynamics", [("q", arm.q), ("qdot", arm.qdot)],
                  [("flange_pose", arm.flange_pose), ("jacobian", arm.jacobian),
                   ("mass_matrix", arm.mass_matrix), ("bias_forces", arm.bias_forces)])


def arm_model(q: ca.SX, qdot: ca.SX) -> tuple[ca.SX, ...]:
    """One arm's model, the inputs of :func:`plant_dynamics_kernel` in the order ARM_MODEL.

    Args:
        q: Joint angles, SX (7, 1) [rad].
        qdot: Joint rates, SX (7, 1) [rad/s].

    Returns:
        The upper 3 x 4 of the flange pose T (3, 4) [1 | m], the flange Jacobian J (6, 7),
        the mass matrix M(q) (7, 7) [kg m^2] and the bias c + g (7, 1) [N m] (docs/models.md#arms),
        a call of the kernel ``lwr4_flange_dynamics``.
    """
    pose, jacobian, mass, bias = _arm_model()(q, qdot)
    return pose[0:3, :], jacobian, mass, bias


def _arm_step(q: ca.SX, qdot: ca.SX, tau: ca.SX, bias: ca.SX, mass: ca.SX, jacobian: ca.SX,
              wrench: ca.SX, dt: ca.SX) -> tuple[ca.SX, ca.SX]:
    """One semi-implicit Euler step of one arm: (q_next, qdot_next), SX (7, 1) each.

    qddot = M^-1 (tau - bias + J^T h), qdot_next = qdot + dt qddot, q_next = q + dt qdot_next
    (written inline: a kernel's copies of M and J cost more than its 7 x 7 solve).
    """
    qddot = spd_solve(mass, tau - bias + ca.mtimes(jacobian.T, wrench))
    rate = qdot + dt * qddot
    return q + dt * rate, rate


def _first_largest(values: list[ca.SX]) -> list[ca.SX]:
    """0/1 selectors of numpy's argmax of three values (the first of equal maxima)."""
    first = (values[0] >= values[1]) * (values[0] >= values[2])
    second = (1 - first) * (values[1] >= values[2])
    return [first, second, (1 - first) * (1 - second)]


def _pick(selectors: list[ca.SX], values: list[ca.SX]) -> ca.SX:
    """The value whose selector is 1 (exactly, without arithmetic on the others)."""
    return _select(selectors[0], values[0], _select(selectors[1], values[1], values[2]))


def team_plant_step(robots: int) -> TeamPlantSymbols:
    """One semi-implicit Euler step of N arms, the box, its pads and the table.

    Implements the plant of paper T section V-A's simulated setup (module docstring;
    docs/models.md#team-plant): the LWR 4+ rigid-body dynamics (docs/models.md#arms), the box
    and the stick-slip contacts of the runtime's object loop, branch for branch.

    Stable signature (composed by the closed-loop graph): ``team_plant_step(robots)`` returns
    fresh symbols ``state``, ``joint_torques``, ``step``, ``parameters`` and the expressions
    ``next_state``, ``flange_wrenches``, ``pad_normal_forces``, ``pad_slipping``,
    ``table_normal_force``, ``falling`` of :class:`TeamPlantSymbols`; the vectors follow
    :func:`state_layout` and :func:`parameter_layout` of ``robots``.

    Args:
        robots: N >= 1 arms; arm i's pad (its flange) presses on whichever box face its tool
            axis faces.

    Returns:
        The step's symbols and expressions.
    """
    n = robots
    states, parameter_fields = state_layout(n), parameter_layout(n)
    state = ca.SX.sym("state", states.size)
    torques = ca.SX.sym("joint_torques", JOINTS * n)
    dt = ca.SX.sym("step")
    parameters = ca.SX.sym("parameters", parameter_fields.size)
    q_all, qdot_all = state[states.slice("joint_positions")], state[states.slice("joint_rates")]
    arms = [arm_model(q_all[JOINTS * i: JOINTS * (i + 1)], qdot_all[JOINTS * i: JOINTS * (i + 1)])
            for i in range(n)]
    results = plant_dynamics_kernel(n)(state, torques, dt, parameters,
                                       *[value for arm in arms for value in arm])
    return TeamPlantSymbols(n, state, torques, dt, parameters, *results)


#: The names of one arm's model quantities, the inputs of :func:`plant_dynamics_kernel` per arm.
ARM_MODEL = ("flange_pose", "jacobian", "mass_matrix", "bias_forces")


@cache
def plant_dynamics_kernel(robots: int) -> ca.Function:
    """The kernel ``team_plant_n{N}_dynamics``: :func:`team_plant_step` given the arm models.

    Inputs: ``state``, ``joint_torques``, ``step``, ``parameters`` of :func:`team_plant_step`,
    then per arm i = 1..N the LWR 4+ model at its joint angles and rates of the state:
    ``arm<i>_flange_pose`` the upper 3 x 4 of T [1 | m] in the arm's base frame,
    ``arm<i>_jacobian`` J (6, 7) [m | 1], ``arm<i>_mass_matrix`` M(q) (7, 7) [kg m^2] and
    ``arm<i>_bias_forces`` c(q, qdot) + g(q) (7,) [N m] (from the kernel
    ``lwr4_flange_dynamics`` or the controller tick's ``lwr4_control_model``,
    docs/models.md#arms). Outputs: those of :class:`TeamPlantSymbols` from ``next_state`` on.

    The closed loop of ``team_loop`` passes the controller tick's arm model to its first
    plant step, which so evaluates the arms' dynamics once for both
    (docs/architecture.md#composition).
    """
    n = robots
    states, parameter_fields = state_layout(n), parameter_layout(n)
    state = ca.SX.sym("state", states.size)
    torques = ca.SX.sym("joint_torques", JOINTS * n)
    dt = ca.SX.sym("step")
    parameters = ca.SX.sym("parameters", parameter_fields.size)
    shapes = {"flange_pose": (3, 4), "jacobian": (6, JOINTS), "mass_matrix": (JOINTS, JOINTS),
              "bias_forces": (JOINTS, 1)}
    arms = [[ca.SX.sym(f"arm{i + 1}_{name}", *shapes[name]) for name in ARM_MODEL]
            for i in range(n)]
    outputs = _dynamics(n, state, torques, dt, parameters, arms)
    names = ("next_state", "flange_wrenches", "pad_normal_forces", "pad_slipping",
             "table_normal_force", "falling")
    inputs = [("state", state), ("joint_torques", torques), ("step", dt),
              ("parameters", parameters)]
    inputs += [(f"arm{i + 1}_{name}", symbol) for i, arm in enumerate(arms)
               for name, symbol in zip(ARM_MODEL, arm, strict=True)]
    return kernel(f"team_plant_n{n}_dynamics", inputs,
                  list(zip(names, outputs, strict=True)))


def _dynamics(n: int, state: ca.SX, torques: ca.SX, dt: ca.SX, parameters: ca.SX,
              arms: list[list[ca.SX]]) -> tuple[ca.SX, ...]:
    """The step of :func:`team_plant_step` given each arm's (T, J, M, bias): its outputs."""
    states, parameter_fields = state_layout(n), parameter_layout(n)
    x = {name: state[part] for name, part in states.slices().items()}
    p = {name: parameters[part] for name, part in parameter_fields.slices().items()}
    pads = {key[4:]: value for key, value in p.items() if key.startswith("pad_")}
    table = {key[6:]: value for key, value in p.items() if key.startswith("table_")}
    box_on, table_on = p["box_present"] != 0, p["table_present"] != 0

    q_all, qdot_all = x["joint_positions"], x["joint_rates"]
    kinematics = []  # per arm: p (3), R (3, 3), J world (6, 7), twist (6), M, bias
    for i in range(n):
        qdot = qdot_all[JOINTS * i: JOINTS * (i + 1)]
        pose, jacobian, mass, bias = arms[i]
        base = _rotation_z(p[f"arm{i + 1}_base_yaw_rad"])
        position = ca.mtimes(base, pose[:3, 3]) + p[f"arm{i + 1}_base_position_m"]
        world_jacobian = ca.vertcat(ca.mtimes(base, jacobian[:3, :]),
                                    ca.mtimes(base, jacobian[3:, :]))
        kinematics.append((position, ca.mtimes(base, pose[:3, :3]), world_jacobian,
                           ca.mtimes(world_jacobian, qdot), mass, bias))

    # --- the box and its pads (GraspedObject.step) ---------------------------------------
    mass_box = p["box_mass_kg"]
    half = 0.5 * p["box_size_m"]
    R = ca.vertcat(*[ca.horzcat(*[x["box_rotation"][3 * r + c] for c in range(3)])
                     for r in range(3)])
    centre, velocity, omega_world = x["box_position"], x["box_velocity"], x["box_angular_velocity"]
    w = pads["patch_half_width_m"]
    patch = [ca.vertcat(w, w, 0), ca.vertcat(-w, w, 0), ca.vertcat(-w, -w, 0), ca.vertcat(w, -w, 0)]
    anchors_in = x["pad_anchors"]
    wrenches, pad_forces, pad_slips, new_anchors = [], [], [], []
    box_force = ca.vertcat(0, 0, -mass_box * GRAVITY_MPS2)
    box_torque = ca.SX.zeros(3, 1)
    for i, (position, rotation, _, twist, _, _) in enumerate(kinematics):
        facing = ca.mtimes(R.T, rotation[:, 2])  # the pad normal in the box frame
        selectors = _first_largest([ca.fabs(facing[k]) for k in range(3)])
        facing_axis = _pick(selectors, [facing[k] for k in range(3)])
        half_axis = _pick(selectors, [half[k] for k in range(3)])
        sign = _select(facing_axis > 0.0, -1.0, 1.0)
        normal = sign * _pick(selectors, [R[:, k] for k in range(3)])
        force, moment = ca.SX.zeros(3, 1), ca.SX.zeros(3, 1)
        normal_total, slips = ca.SX(0.0), ca.SX(0.0)
        for k in range(PAD_POINTS):
            lever = ca.mtimes(rotation, patch[k])
            offset = lever + (position - centre)
            in_box = ca.mtimes(R.T, offset)
            inside = [(ca.fabs(in_box[c]) <= half[c]) for c in range(3)]
            inside = [_select(selectors[c], 1.0, inside[c]) for c in range(3)]
            d = half_axis - sign * _pick(selectors, [in_box[c] for c in range(3)])
            depth = d * (inside[0] * inside[1] * inside[2] * (d < 2.0 * half_axis))
            probe_velocity = (twist[:3] - velocity + ca.cross(twist[3:], lever)
                              - ca.cross(omega_world, offset))
            start = 3 * (PAD_POINTS * i + k)
            on_pad, f_n, slipping, anchor = _contact(  # inline: see _contact
                depth, normal, probe_velocity, anchors_in[start: start + 3], pads, PAD_POINTS, dt)
            force += on_pad
            moment += ca.cross(lever, on_pad)
            box_torque -= ca.cross(offset, on_pad)
            normal_total += f_n
            slips = ca.fmax(slips, slipping)
            new_anchors.append(anchor)
        wrenches.append(_select(box_on, ca.vertcat(force, moment), ca.SX.zeros(6, 1)))
        box_force -= force
        pad_forces.append(normal_total)
        pad_slips.append(slips)

    # --- the table under the 8 corners -----------------------------------------------------
    up = ca.SX(ca.DM([0.0, 0.0, 1.0]))
    table_anchors, table_total = [], ca.SX(0.0)
    corner = 0
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                lever = ca.mtimes(R, ca.vertcat(sx * half[0], sy * half[1], sz * half[2]))
                depth = table["height_m"] - centre[2] - lever[2]
                corner_velocity = velocity + ca.cross(omega_world, lever)
                start = 3 * corner
                on_box, f_n, _, anchor = _contact(
                    depth, up, corner_velocity, x["table_anchors"][start: start + 3], table, 4, dt)
                on_box = _select(table_on, on_box, ca.SX.zeros(3, 1))
                box_force += on_box
                box_torque += ca.cross(lever, on_box)
                table_total += _select(table_on, f_n, 0.0)
                table_anchors.append(_select(table_on, anchor, ca.SX.zeros(3, 1)))
                corner += 1

    # --- integration: the box --------------------------------------------------------------
    a, b, c = p["box_size_m"][0], p["box_size_m"][1], p["box_size_m"][2]
    inertia = (mass_box / 12.0) * ca.vertcat(b * b + c * c, a * a + c * c, a * a + b * b)
    velocity_next = velocity + (dt / mass_box) * box_force
    position_next = centre + dt * velocity_next
    omega_body = ca.mtimes(R.T, omega_world)
    momentum = inertia * omega_body
    gyroscopic = ca.cross(omega_body, momentum)
    omega_body = omega_body + (dt / inertia) * (ca.mtimes(R.T, box_torque) - gyroscopic)
    omega_next = ca.mtimes(R, omega_body)
    rotation_next = ca.mtimes(exponential_map(dt * omega_next), R)

    # the drop test: off the table, no touching pad sticks, sinking past the pads
    touching: list[ca.SX] = [force_total > 0.0 for force_total in pad_forces]
    touching_count = sum(touching, ca.SX(0))
    pad_sink = sum((_select(touching[i], kinematics[i][3][2], 0.0) for i in range(n)), ca.SX(0))
    sinking = velocity_next[2] - _select(touching_count > 0,
                                         pad_sink / ca.fmax(touching_count, 1.0), 0.0)
    held_by_sticking = sum(((touching[i]) * (1 - pad_slips[i]) for i in range(n)), ca.SX(0)) > 0
    falling = box_on * (table_total == 0.0) * (1 - held_by_sticking) * (
        sinking < -p["box_drop_speed_mps"])
    drops = x["drops"] + falling * (1 - (x["falling"] != 0))
    slipped = ca.fmax(x["slipped"], box_on * ca.mmax(ca.vertcat(*pad_slips)))

    # --- integration: the arms ---------------------------------------------------------------
    q_next, qdot_next = [], []
    for i, (_, _, jacobian, _, mass, bias) in enumerate(kinematics):
        q, qdot = q_all[JOINTS * i: JOINTS * (i + 1)], qdot_all[JOINTS * i: JOINTS * (i + 1)]
        q_i, qdot_i = _arm_step(q, qdot, torques[JOINTS * i: JOINTS * (i + 1)], bias, mass,
                                jacobian, wrenches[i], dt)
        q_next.append(q_i)
        qdot_next.append(qdot_i)

    def box_part(new: ca.SX, old: ca.SX) -> ca.SX:
        return _select(box_on, new, old)

    next_state = ca.vertcat(
        *q_next, *qdot_next,
        box_part(position_next, centre), box_part(velocity_next, velocity),
        box_part(ca.reshape(rotation_next.T, 9, 1), x["box_rotation"]),
        box_part(omega_next, omega_world),
        box_part(ca.vertcat(*new_anchors), anchors_in),
        box_part(ca.vertcat(*table_anchors), x["table_anchors"]),
        box_part(falling, x["falling"]), box_part(drops, x["drops"]), slipped)
    report_on = [box_on * value for value in (*pad_forces, *pad_slips)]
    return (next_state, ca.vertcat(*wrenches), ca.vertcat(*report_on[:n]),
            ca.vertcat(*report_on[n:]), box_on * table_total, falling)

