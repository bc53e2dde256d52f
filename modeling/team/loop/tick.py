"""The robot team's 1 kHz control tick, and its fault-free closed loop, as single SX graphs.

See docs/models.md#team-loop.

:func:`build_controller_tick` fuses, for N robots, every step of the team's control tick
(``haptic_codegen.runtime.team.simulation.TeamSimulation.tick``, the numpy reference):

1. measure: flange poses, Jacobians and twists v = [J_1 qdot_1; ...] (world); the team
   inertia M = blockdiag(Lambda_1, ..., Lambda_N); the wrench estimates
   h_hat_i = R_b,i J#_i^T (c + g - tau_measured + a M qddot_m), tau_measured = tau + sigma n
   (the standard-normal noise n is an input, so the reference's seeded draws are matched),
   qddot_m = (qdot - qdot_previous) / dt and a the acceleration-compensation switch;
2. project: v_s = P_s^-1 v (paper T eq. 11) and [h_c; h_r] = P_s^T h_hat (paper T eq. 14);
3. impedance (paper T eq. 15, exact zero-order-hold maps passed in as gains): the cooperative
   one in world components, one relative impedance per consecutive pair (i, i+1) in the frame
   of robot i's reference flange;
4. compose v_ref = P_s(M, r_ref) [v_c,ref; v_r,ref] (paper T eqs. 11-12) and integrate the
   reference flange poses, R_ref <- exp(S(dt omega_ref)) R_ref;
5. resolved-rate IK to the joint references (clipped to the joint limits) and the joint servo
   :func:`servo_torque` (clipped to the torque limits).

:func:`tick_kernel` is the tick as one kernel, called by the exported tick and by the closed
loop of :mod:`haptic_codegen.modeling.team.loop.closed_loop`, which appends the team plant.

The branches of the numpy path are ``if_else`` here, with the same thresholds: the
second-order series of exp(S(phi)) below 1e-8 rad, the small-angle log map below
sin(theta) = 1e-9, the quaternion torque's series below 1e-4 rad, the clipping flags. The log
map's theta ~ pi branch is not in the graph: its argument is the IK's pose error R_ref R^T of
one period, far from a half turn.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca

from haptic_codegen.modeling.lwr4.model import (
    DEFAULT_INERTIAL_PARAMETERS,
    DH,
    POSITION_LIMITS,
    TORQUE_LIMITS,
)
from haptic_codegen.modeling.mechanics.linalg import spd_solve
from haptic_codegen.modeling.mechanics.serial_arm import build_serial_arm
from haptic_codegen.modeling.registry import kernel, kernel_of
from haptic_codegen.modeling.team.loop.layouts import IMPEDANCE_STATE as _IMPEDANCE
from haptic_codegen.modeling.team.loop.layouts import JOINTS, controller_state_layout, gains_layout
from haptic_codegen.modeling.team.model import (
    check_robot_count,
    relative_jacobian,
    relative_offsets,
    skew,
    subtask_projection,
    subtask_projection_inverse,
    subtask_wrenches,
)
from haptic_codegen.modeling.team.plant.step import ARM_MODEL

__all__ = ["JOINTS", "PLANT_SUBSTEPS", "TICK_INPUTS", "TickSymbols", "build_controller_tick",
           "called_tick", "controller_state_layout", "gains_layout", "impedance_step",
           "rotation_from_vector", "rotation_vector", "servo_torque", "tick_kernel"]

PLANT_SUBSTEPS = 2  # semi-implicit Euler steps per control period (0.5 ms at 1 kHz)


def rotation_from_vector(phi: ca.SX) -> ca.SX:
    """exp(S(phi)) by Rodrigues' formula, the series below 1e-8 rad (SX (3, 3)).

    Args:
        phi: Rotation vector theta u, SX (3, 1) [rad].
    """
    theta = ca.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    small = theta < 1e-8
    safe = ca.if_else(small, 1.0, theta)
    K = skew(phi)
    first = ca.if_else(small, 1.0, ca.sin(safe) / safe)
    second = ca.if_else(small, 0.5, (1.0 - ca.cos(safe)) / (safe * safe))
    return ca.SX.eye(3) + first * K + second * ca.mtimes(K, K)


def rotation_vector(R: ca.SX) -> ca.SX:
    """Log map of a rotation matrix away from a half turn (module docstring), SX (3, 1) [rad].

    Args:
        R: Rotation matrix, SX (3, 3).
    """
    vee = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    sine = ca.sqrt(vee[0] * vee[0] + vee[1] * vee[1] + vee[2] * vee[2])
    cosine = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    small = sine < 1e-9
    theta = ca.atan2(sine, cosine)
    return ca.if_else(small, vee, (theta / ca.if_else(small, 1.0, sine)) * vee)


def impedance_step(state: ca.SX, wrench: ca.SX, translation: ca.SX, rotation: ca.SX,
                   kappa: ca.SX) -> tuple[ca.SX, ca.SX]:
    """One period of a subtask's error dynamics (paper T eq. 15, exact zero-order hold).

    The map of ``haptic_codegen.runtime.team.control.impedance.SubtaskImpedance.step``: the
    translation is linear; the orientation's quaternion torque 2 E^T kappa eps departs from
    kappa phi by kappa (1 - sin(theta) / theta) phi, held over the period.

    Args:
        state: [e_p, edot_p, phi, phidot], SX (12, 1) [m | m/s | rad | rad/s].
        wrench: Measured subtask wrench [f; t], SX (6, 1) [N | N m].
        translation: Translational map [Phi00, Phi01, Phi10, Phi11, Gamma0, Gamma1], SX (6, 1).
        rotation: Rotational map, same order, SX (6, 1).
        kappa: Rotational stiffness, SX scalar [N m/rad].

    Returns:
        The next state, SX (12, 1), and the twist deviation [edot_p; phidot], SX (6, 1).
    """
    e, edot, phi, phidot = state[0:3], state[3:6], state[6:9], state[9:12]
    t = translation
    e_next = t[0] * e + t[1] * edot + t[4] * wrench[0:3]
    edot_next = t[2] * e + t[3] * edot + t[5] * wrench[0:3]
    theta = ca.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    large = theta > 1e-4
    safe = ca.if_else(large, theta, 1.0)
    shortfall = ca.if_else(large, 1.0 - ca.sin(safe) / safe, theta * theta / 6.0)
    torque = wrench[3:6] + (kappa * shortfall) * phi
    r = rotation
    phi_next = r[0] * phi + r[1] * phidot + r[4] * torque
    phidot_next = r[2] * phi + r[3] * phidot + r[5] * torque
    return ca.vertcat(e_next, edot_next, phi_next, phidot_next), ca.vertcat(edot_next,
                                                                           phidot_next)


def servo_torque(q: ca.SX, qdot: ca.SX, q_ref: ca.SX, qdot_ref: ca.SX, gravity: ca.SX,
                 stiffness: ca.SX, damping: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The joint servo law, clipped to the torque limits: the one place of its structure.

    tau = K_p (q_ref - q) + K_d (qdot_ref - qdot) + g(q), the law of
    ``haptic_codegen.runtime.team.control.joint_servo.JointServo.torque`` (paper T section V-A's
    position mode, approximated; docs/models.md#arms).

    Args:
        q: Joint angles, SX (7, 1) [rad].
        qdot: Joint rates, SX (7, 1) [rad/s].
        q_ref: Reference angles, SX (7, 1) [rad].
        qdot_ref: Reference rates, SX (7, 1) [rad/s].
        gravity: g(q), SX (7, 1) [N m].
        stiffness: K_p, SX (7, 1) [N m/rad].
        damping: K_d, SX (7, 1) [N m s/rad].

    Returns:
        tau, SX (7, 1) [N m], and the flag 1 when any joint was clipped, SX scalar.
    """
    tau = stiffness * (q_ref - q) + damping * (qdot_ref - qdot) + gravity
    limits = ca.DM(TORQUE_LIMITS)
    clipped = ca.mmax(ca.fabs(tau) > limits)
    return ca.fmin(ca.fmax(tau, -limits), limits), clipped


@cache
def _arm_functions() -> tuple[ca.Function, ca.Function]:
    """The LWR 4+ (default inertial parameters): kinematics(q) and the model (q, qdot).

    The model gives the flange pose and Jacobian with the dynamics (one forward kinematics
    for the measurement); the kinematics alone serves the IK at the reference angles.

    Kernels (composition): one copy of each in the generated code, called per arm.
    """
    arm = build_serial_arm(DH, DEFAULT_INERTIAL_PARAMETERS)
    kinematics = kernel("lwr4_flange_kinematics", [("q", arm.q)],
                        [("flange_pose", arm.flange_pose), ("jacobian", arm.jacobian)])
    dynamics = kernel("lwr4_control_model", [("q", arm.q), ("qdot", arm.qdot)],
                      [("flange_pose", arm.flange_pose), ("jacobian", arm.jacobian),
                       ("mass_matrix", arm.mass_matrix), ("bias_forces", arm.bias_forces),
                       ("gravity_torques", arm.gravity_torques),
                       ("cartesian_inertia", arm.cartesian_inertia),
                       ("dynamically_consistent_inverse", arm.dynamically_consistent_inverse)])
    return kinematics, dynamics


def _yaw_rotation(c: ca.SX, s: ca.SX) -> ca.SX:
    """R_z(yaw) from its cosine and sine, SX (3, 3)."""
    return ca.vertcat(ca.horzcat(c, -s, 0.0), ca.horzcat(s, c, 0.0), ca.horzcat(0.0, 0.0, 1.0))


def _twist_rotation(R: ca.SX) -> ca.SX:
    return ca.diagcat(R, R)


def _matrix(entries: ca.SX) -> ca.SX:
    """A (3, 3) matrix from its 9 row-major entries."""
    return ca.vertcat(*[ca.horzcat(*[entries[3 * i + j] for j in range(3)]) for i in range(3)])


def _entries(R: ca.SX) -> ca.SX:
    return ca.vertcat(*[R[i, j] for i in range(3) for j in range(3)])


@cache
def _ik_kernel() -> ca.Function:
    """:func:`_ik_step` as the kernel ``team_loop_ik_step`` (one copy, called per arm)."""
    return kernel_of("team_loop_ik_step", _ik_step,
                     [("q_ref", JOINTS), ("position", 3), ("rotation", (3, 3)), ("twist", 6),
                      ("dt", 1), ("base", 3), ("base_yaw", 2), ("gain", 1),
                      ("posture_gain", 1), ("damping", 1), ("home", JOINTS)],
                     ["q_ref_next", "qdot_ref", "clipped"])


def _ik_step(q_ref: ca.SX, position: ca.SX, rotation: ca.SX, twist: ca.SX, dt: ca.SX,
             base: ca.SX, yaw: ca.SX, gain: ca.SX, posture_gain: ca.SX, damping: ca.SX,
             home: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """ResolvedRateIK.step of the runtime: next q_ref, qdot_ref and the clipping flag.

    ``yaw`` is [cos, sin] of the base yaw, so that the base rotation's zeros stay structural
    inside the kernel (:func:`_yaw_rotation`).
    """
    Rb = _yaw_rotation(yaw[0], yaw[1])
    kinematics, _ = _arm_functions()
    T, J = kinematics(q_ref)
    p, R = ca.mtimes(Rb, T[0:3, 3]) + base, ca.mtimes(Rb, T[0:3, 0:3])
    J = ca.mtimes(_twist_rotation(Rb), J)
    error = ca.vertcat(position - p, rotation_vector(ca.mtimes(rotation, R.T)))
    pseudo_inverse = spd_solve(ca.mtimes(J, J.T) + damping * damping * ca.SX.eye(6), J).T
    qdot = ca.mtimes(pseudo_inverse, twist + gain * error)
    posture = posture_gain * (home - q_ref)
    qdot = qdot + (posture - ca.mtimes(pseudo_inverse, ca.mtimes(J, posture)))
    q_next = q_ref + dt * qdot
    limits = ca.DM(POSITION_LIMITS)
    clipped = ca.mmax(ca.fabs(q_next) > limits)
    q_clipped = ca.fmin(ca.fmax(q_next, -limits), limits)
    return (ca.if_else(clipped, q_clipped, q_next),
            ca.if_else(clipped, (q_clipped - q_ref) / dt, qdot), clipped)


@dataclass(frozen=True)
class TickSymbols:
    """Inputs and outputs of the controller tick of N robots, SX (column vectors).

    Inputs: ``state`` (controller_state_layout), ``q``, ``qdot`` (7N) [rad | rad/s],
    ``tau`` the torques held over the last period (7N) [N m], ``noise`` standard-normal
    torque-sensor draws (7N) [1], ``cooperative_command`` v_c^d (6), ``relative_command``
    v_r^d (6(N-1)) [m/s | rad/s], ``gains`` (gains_layout).

    Outputs: ``next_state``, ``torques`` (7N) [N m] for the next period and the recorded
    quantities named in ``outputs`` (see :func:`build_controller_tick`); ``arm_models``, per
    arm, its LWR 4+ model at the measured q, qdot in the order of
    ``haptic_codegen.modeling.team.plant.step.ARM_MODEL`` (the upper 3 x 4 of T, J, M, bias: what
    the plant step needs of it).
    """

    robots: int
    state: ca.SX
    q: ca.SX
    qdot: ca.SX
    tau: ca.SX
    noise: ca.SX
    cooperative_command: ca.SX
    relative_command: ca.SX
    gains: ca.SX
    next_state: ca.SX
    torques: ca.SX
    outputs: dict[str, ca.SX]
    arm_models: tuple[tuple[ca.SX, ...], ...] = ()


#: The inputs of the controller tick, in call order (the fields of :class:`TickSymbols`).
TICK_INPUTS = ("state", "q", "qdot", "tau", "noise", "cooperative_command", "relative_command",
               "gains")


def build_controller_tick(robots: int) -> TickSymbols:
    """The fused control tick of N robots (module docstring, steps 1-5).

    Recorded outputs: ``subtask_twist`` v_s (6N), ``flange_wrenches`` h_hat (6N),
    ``cooperative_wrench`` h_c (6), ``relative_wrench`` h_r (6(N-1)), ``reference_cooperative``
    (6), ``reference_relative`` (6(N-1)), ``flange_offsets`` r_{i,i+1} at the start (3(N-1))
    [m], ``grip_forces`` h_r,i . r / |r| per pair (N-1) [N], ``reference_relative_twist``
    J_sr v_ref (6(N-1)), ``cooperative_reference_relative_twist`` J_sr P_sc v_c,ref (6(N-1)),
    ``clipped`` [joint-limit flag per arm, torque-limit flag per arm] (2N).
    """
    n = check_robot_count(robots)
    layout, gains_fields = controller_state_layout(n), gains_layout(n)
    state = ca.SX.sym("state", layout.size)
    gains = ca.SX.sym("gains", gains_fields.size)
    q, qdot = ca.SX.sym("q", JOINTS * n), ca.SX.sym("qdot", JOINTS * n)
    tau, noise = ca.SX.sym("tau", JOINTS * n), ca.SX.sym("noise", JOINTS * n)
    v_c_d, v_r_d = ca.SX.sym("cooperative_command", 6), ca.SX.sym("relative_command", 6 * (n - 1))
    s = {name: state[part] for name, part in layout.slices().items()}
    g = {name: gains[part] for name, part in gains_fields.slices().items()}
    dt = g["period_s"]
    _, dynamics = _arm_functions()

    def joints(vector: ca.SX, i: int) -> ca.SX:
        return vector[JOINTS * i: JOINTS * i + JOINTS]

    bases = [g["base_position_m"][3 * i: 3 * i + 3] for i in range(n)]
    yaws = [ca.vertcat(ca.cos(g["base_yaw_rad"][i]), ca.sin(g["base_yaw_rad"][i]))
            for i in range(n)]
    Rbs = [_yaw_rotation(yaw[0], yaw[1]) for yaw in yaws]
    positions, twists, wrenches, inertias, gravities, models = [], [], [], [], [], []
    for i in range(n):
        qi, qdoti = joints(q, i), joints(qdot, i)
        T, J, M, bias, gravity, Lambda, J_sharp = dynamics(qi, qdoti)
        models.append((T[0:3, :], J, M, bias))
        Rb6 = _twist_rotation(Rbs[i])
        positions.append(ca.mtimes(Rbs[i], T[0:3, 3]) + bases[i])
        twists.append(ca.mtimes(ca.mtimes(Rb6, J), qdoti))
        measured = joints(tau, i) + g["torque_noise_std_nm"][i] * joints(noise, i)
        acceleration = (qdoti - joints(s["qdot_previous"], i)) / dt
        external = (bias - measured) + g["acceleration_compensation"] * ca.mtimes(M, acceleration)
        wrenches.append(ca.mtimes(Rb6, ca.mtimes(J_sharp.T, external)))
        inertias.append(ca.mtimes(ca.mtimes(Rb6, Lambda), Rb6.T))
        gravities.append(gravity)
    M_team = ca.diagcat(*inertias)
    centre = sum(positions[1:], positions[0]) / n if n > 2 else 0.5 * (positions[0]
                                                                        + positions[1])
    offsets = [p - centre for p in positions]
    v, h_hat = ca.vertcat(*twists), ca.vertcat(*wrenches)
    v_s = ca.mtimes(subtask_projection_inverse(M_team, offsets), v)
    h_c, h_r = subtask_wrenches(M_team, offsets, h_hat)
    feedback = g["wrench_feedback"]
    cooperative_next, deviation = impedance_step(
        s["cooperative"], feedback * h_c, g["cooperative_translation"],
        g["cooperative_rotation"], g["cooperative_kappa"])
    v_c_ref = v_c_d + deviation
    R_refs = [_matrix(s["R_ref"][9 * i: 9 * i + 9]) for i in range(n)]
    relative_next, relative_refs = [], []
    for i in range(n - 1):
        R, h = R_refs[i], h_r[6 * i: 6 * i + 6]
        framed = feedback * ca.vertcat(ca.mtimes(R.T, h[0:3]), ca.mtimes(R.T, h[3:6]))
        next_i, deviation = impedance_step(
            s["relative"][_IMPEDANCE * i: _IMPEDANCE * (i + 1)], framed,
            g["relative_translation"], g["relative_rotation"], g["relative_kappa"])
        relative_next.append(next_i)
        relative_refs.append(v_r_d[6 * i: 6 * i + 6] + ca.vertcat(
            ca.mtimes(R, deviation[0:3]), ca.mtimes(R, deviation[3:6])))
    v_r_ref = ca.vertcat(*relative_refs)
    p_refs = [s["p_ref"][3 * i: 3 * i + 3] for i in range(n)]
    ref_centre = (sum(p_refs[1:], p_refs[0]) / n if n > 2 else 0.5 * (p_refs[0] + p_refs[1]))
    ref_offsets = [p - ref_centre for p in p_refs]
    P_s = subtask_projection(M_team, ref_offsets)
    cooperative_flanges = ca.mtimes(P_s[:, 0:6], v_c_ref)
    v_ref = cooperative_flanges + ca.mtimes(P_s[:, 6:], v_r_ref)
    J_sr = relative_jacobian(relative_offsets(ref_offsets))
    next_p, next_R, next_q_ref, torques, joint_flags, torque_flags = [], [], [], [], [], []
    for i in range(n):
        twist = v_ref[6 * i: 6 * i + 6]
        p_next = p_refs[i] + dt * twist[0:3]
        R_next = ca.mtimes(rotation_from_vector(dt * twist[3:6]), R_refs[i])
        q_ref, qdot_ref, clipped = _ik_kernel()(
            joints(s["q_ref"], i), p_next, R_next, twist, dt, bases[i], yaws[i],
            g["ik_pose_gain_per_s"][i], g["ik_posture_gain_per_s"][i], g["ik_damping"][i],
            joints(g["home_rad"], i))
        torque, limited = servo_torque(joints(q, i), joints(qdot, i), q_ref, qdot_ref,
                                       gravities[i], joints(g["servo_stiffness"], i),
                                       joints(g["servo_damping"], i))
        next_p.append(p_next)
        next_R.append(_entries(R_next))
        next_q_ref.append(q_ref)
        torques.append(torque)
        joint_flags.append(clipped)
        torque_flags.append(limited)
    next_state = ca.vertcat(qdot, *next_p, *next_R, *next_q_ref, cooperative_next,
                            *relative_next)
    pairs = relative_offsets(offsets)
    grips = [ca.dot(h_r[6 * i: 6 * i + 3], r) / ca.norm_2(r) for i, r in enumerate(pairs)]
    outputs = {
        "subtask_twist": v_s, "flange_wrenches": h_hat, "cooperative_wrench": h_c,
        "relative_wrench": h_r, "reference_cooperative": v_c_ref,
        "reference_relative": v_r_ref, "flange_offsets": ca.vertcat(*pairs),
        "grip_forces": ca.vertcat(*grips), "reference_relative_twist": ca.mtimes(J_sr, v_ref),
        "cooperative_reference_relative_twist": ca.mtimes(J_sr, cooperative_flanges),
        "clipped": ca.vertcat(*joint_flags, *torque_flags),
    }
    return TickSymbols(n, state, q, qdot, tau, noise, v_c_d, v_r_d, gains, next_state,
                       ca.vertcat(*torques), outputs, tuple(models))


@cache
def tick_kernel(robots: int) -> ca.Function:
    """:func:`build_controller_tick` as the kernel ``team_loop_n{N}_tick``.

    Inputs :data:`TICK_INPUTS`; outputs ``next_state``, ``torques``, the recorded quantities
    of :func:`build_controller_tick` and, per arm i = 1..N, ``arm<i>_flange_pose``,
    ``arm<i>_jacobian``, ``arm<i>_mass_matrix``, ``arm<i>_bias_forces`` (the arm model at
    the measured state, which the closed loop passes to its first plant step:
    docs/architecture.md#composition).
    """
    tick = build_controller_tick(robots)
    outputs = [("next_state", tick.next_state), ("torques", tick.torques),
               *tick.outputs.items()]
    outputs += [(f"arm{i + 1}_{name}", value) for i, model in enumerate(tick.arm_models)
                for name, value in zip(ARM_MODEL, model, strict=True)]
    return kernel(f"team_loop_n{robots}_tick",
                  [(name, getattr(tick, name)) for name in TICK_INPUTS], outputs)


def called_tick(robots: int, arguments: dict[str, ca.SX] | None = None) -> TickSymbols:
    """The controller tick of N robots as a call of :func:`tick_kernel` (one copy of it).

    Args:
        robots: N.
        arguments: SX values of some of :data:`TICK_INPUTS` (the closed loop's q, qdot,
            tau, state); fresh symbols for the others.

    Returns:
        The tick's symbols (the fresh ones; the given values where ``arguments`` has them)
        and, as its outputs, the results of the call.
    """
    function = tick_kernel(robots)
    given = arguments or {}
    values = {name: given[name] if name in given else
              ca.SX.sym(name, function.size1_in(name)) for name in TICK_INPUTS}
    results = function.call(values)
    recorded = [function.name_out(k) for k in range(2, function.n_out())
                if not function.name_out(k).startswith("arm")]
    models = tuple(tuple(results[f"arm{i + 1}_{name}"] for name in ARM_MODEL)
                   for i in range(robots))
    return TickSymbols(robots, values["state"], values["q"], values["qdot"], values["tau"],
                       values["noise"], values["cooperative_command"], values["relative_command"],
                       values["gains"], results["next_state"], results["torques"],
                       {name: results[name] for name in recorded}, models)
