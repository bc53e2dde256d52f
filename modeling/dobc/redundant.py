"""The fused DOBC tick of a redundant device (n joints > m task axes).

See docs/models.md#rotational-and-redundant-task-spaces.

Task space through the dynamically consistent generalised inverse (Khatib, "A unified
approach for motion and force control of robot manipulators: the operational space
formulation", the redundant manipulator: eq. 51 and the dynamically consistent
generalised inverse): M_n = (J M^-1 J^T)^-1, Jbar = M^-1 J^T M_n, the task
bias mu = (Jbar^T C - M_n Jdot) thetadot and G_n = Jbar^T g, so that with the joint torques
tau = J^T F_m + N^T tau_0, N = I - Jbar J, the task obeys
M_n xddot + mu + G_n = F_m - F_h whatever tau_0 (J M^-1 N^T = 0): the null-space torque
tau_0 = g - D thetadot compensates the gravity of the self-motion and damps it
(``null_space_damping`` D, one per joint, in the gains).

The disturbance observer runs in joint space, where the model M thetaddot + C thetadot + g
= tau - J^T F_h holds for any motion, self-motion included (the task-space form
M_n xddot + C_n xdot + G_n = F_m - F_h holds only when the null-space velocity is zero). It
estimates the joint torque of the operator, tau_h = J^T F_h, and maps it by Jbar^T: since
J Jbar = I, Jbar^T tau_h = F_h exactly, and Jbar^T is the map that ignores what the motors
do in the null space (Jbar^T N^T = 0). The observers are those of the square tick in
:mod:`haptic_codegen.modeling.dobc.tick` with (M, C, g, thetadot, tau) in place of
(M_n, C_n, G_n, xdot, F):

* ``printed``: z_k = e^{-gT} z_{k-1} + (1 - e^{-gT}) (tau - C thetadot - g + g M thetadot),
  tau_hat = z_k - g M thetadot (paper P eq. 22 in joint space, biased by dM/dt thetadot);
* ``corrected``: the same with + dM/dt thetadot = (C + C^T) thetadot, unbiased;
* ``momentum``: sigma_k = sigma_{k-1} + T (tau + C^T thetadot - g - tau_hat_{k-1}),
  tau_hat_k = g (sigma_k - M thetadot) (De Luca and Mattone, "Sensorless robot collision
  detection and hybrid force/motion control");

tau being the torque applied over the last period; F_hat_h = Jbar^T tau_hat. The laws:
``none`` F_m = F_ref, ``coriolis`` F_m = F_ref + mu, ``inertia`` F_m = F_ref + M_n xddot_hat
+ mu, each + G_n; ``literal`` is not generated (the exact solve of paper P eqs. 20-23 is
written for the task-space observer). Currents, saturation and the filters are those of the
square tick.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.dobc.tick import (
    OBSERVERS,
    DobcModel,
    DobcTickSymbols,
    LawName,
    ObserverName,
    flush_tiny,
)
from haptic_codegen.modeling.registry import kernel

__all__ = ["REDUNDANT_LAWS", "RedundantQuantities", "build_redundant_tick",
           "redundant_task_model"]

#: The laws of a redundant device's tick (no ``literal``, module docstring).
REDUNDANT_LAWS: tuple[LawName, ...] = ("none", "coriolis", "inertia")


@dataclass(frozen=True)
class RedundantQuantities:
    """The task- and joint-space model at one (theta, thetadot), SX (see :class:`DobcModel`)."""

    jacobian: ca.SX
    inertia: ca.SX
    generalised_inverse: ca.SX
    task_bias: ca.SX
    gravity: ca.SX | None
    joint_inertia: ca.SX
    joint_coriolis: ca.SX
    joint_gravity: ca.SX | None


# One kernel per model (the model holds SX, so it is keyed by identity and kept alive).
_TASK_MODELS: dict[int, tuple[DobcModel, ca.Function]] = {}


def redundant_task_model(model: DobcModel) -> ca.Function:
    """The kernel ``<system>_redundant_task_model`` of a redundant device's ticks.

    (theta (n,), thetadot (n,), parameters (p,)) -> (J (m, n), M_n (m, m), Jbar (n, m),
    mu (m,), G_n (m,), M (n, n), C (n, n), g (n,)); G_n and g zero without gravity. Built
    once per model and shared by its ticks.

    Raises:
        ConfigurationError: a square model (it has no redundancy).
    """
    cached = _TASK_MODELS.get(id(model))
    if cached is not None and cached[0] is model:
        return cached[1]
    m, n, joint = model.task_dimension, model.dof, model.redundancy
    if not model.redundant or joint is None:
        raise ConfigurationError("model", (model.dof, model.task_dimension),
                                 "a redundant model (m < n) with its redundancy")
    task_gravity = ca.SX.zeros(m, 1) if model.task_gravity is None else model.task_gravity
    gravity = ca.SX.zeros(n, 1) if joint.joint_gravity is None else joint.joint_gravity
    function = kernel(f"{model.system}_redundant_task_model",
                      [("theta", model.theta), ("thetadot", model.thetadot),
                       ("parameters", model.parameters)],
                      [("jacobian", model.jacobian), ("task_inertia", model.task_inertia),
                       ("generalised_inverse", joint.generalised_inverse),
                       ("task_bias", joint.task_bias), ("task_gravity", task_gravity),
                       ("joint_inertia", joint.joint_inertia),
                       ("joint_coriolis", joint.joint_coriolis), ("joint_gravity", gravity)])
    _TASK_MODELS[id(model)] = (model, function)
    return function


def _quantities(model: DobcModel, theta: ca.SX, thetadot: ca.SX) -> RedundantQuantities:
    values = redundant_task_model(model)(theta, thetadot, model.parameters)
    jacobian, inertia, inverse, bias, task_gravity, mass, coriolis, gravity = values
    joint_gravity = model.redundancy.joint_gravity if model.redundancy is not None else None
    return RedundantQuantities(
        jacobian, inertia, inverse, bias, None if model.task_gravity is None else task_gravity,
        mass, coriolis, None if joint_gravity is None else gravity)


def build_redundant_tick(model: DobcModel, law: LawName = "inertia",
                         observer: ObserverName = "corrected") -> DobcTickSymbols:
    """One control tick of a redundant device as an SX graph (module docstring).

    Args:
        model: A redundant device's model (n > m, with ``redundancy``).
        law: One of :data:`REDUNDANT_LAWS`.
        observer: One of :data:`~haptic_codegen.modeling.dobc.tick.OBSERVERS`.

    Returns:
        The tick's symbols and expressions: the ports of the square tick, with the state
        and gains of ``model.state_layout`` and ``model.gains_layout``.

    Raises:
        ConfigurationError: a square model, ``literal`` or an unknown law or observer.
    """
    if not model.redundant:
        raise ConfigurationError("model", (model.dof, model.task_dimension),
                                 "a redundant model (m < n); a square one's tick is "
                                 "haptic_codegen.modeling.dobc.tick.build_dobc_tick")
    if law not in REDUNDANT_LAWS:
        raise ConfigurationError("law", law, f"one of {REDUNDANT_LAWS} for a redundant device "
                                 "(the literal law solves the task-space observer; pass "
                                 "laws without 'literal')")
    if observer not in OBSERVERS:
        raise ConfigurationError("observer", observer, f"one of {OBSERVERS}")
    n, m = model.dof, model.task_dimension
    layout, gains_layout = model.state_layout, model.gains_layout
    theta = ca.SX.sym("theta", n)
    state = ca.SX.sym("state", layout.size)
    force_reference = ca.SX.sym("force_reference", m)
    gains = ca.SX.sym("gains", gains_layout.size)
    g = {name: gains[part] for name, part in gains_layout.slices().items()}
    period, gain = g["control_period_s"], g["observer_gain_radps"]
    previous = {name: state[part] for name, part in layout.slices().items()}

    # 1-2. velocity and acceleration estimates (as the square tick)
    velocity_pole = ca.exp(-2 * ca.pi * g["velocity_cutoff_hz"] * period)
    thetadot = (velocity_pole * previous["thetadot_estimate"]
                + (1 - velocity_pole) * (theta - previous["theta_previous"]) / period)
    q = _quantities(model, theta, thetadot)
    velocity = ca.mtimes(q.jacobian, thetadot)
    acceleration_pole = ca.exp(-2 * ca.pi * g["acceleration_cutoff_hz"] * period)
    acceleration = (acceleration_pole * previous["acceleration_estimate"]
                    + (1 - acceleration_pole) * (velocity - previous["velocity_previous"])
                    / period)

    # 3. joint-space observer of tau_h = J^T F_h, mapped by Jbar^T
    applied = previous["torque_applied_previous"]
    if q.joint_gravity is not None:
        applied = applied - q.joint_gravity
    momentum = ca.mtimes(q.joint_inertia, thetadot)
    if observer == "momentum":
        observer_state = previous["observer_state"] + period * (
            applied + ca.mtimes(q.joint_coriolis.T, thetadot)
            - previous["torque_estimate_previous"])
        torque_estimate = gain * (observer_state - momentum)
    else:
        observed = applied - ca.mtimes(q.joint_coriolis, thetadot)
        if observer == "corrected":  # dM/dt thetadot = (C + C^T) thetadot
            observed = observed + ca.mtimes(q.joint_coriolis + q.joint_coriolis.T, thetadot)
        decay = ca.exp(-gain * period)
        observer_state = decay * previous["observer_state"] + (1 - decay) * (
            observed + gain * momentum)
        torque_estimate = observer_state - gain * momentum
    force_estimate = ca.mtimes(q.generalised_inverse.T, torque_estimate)

    # 4. law
    inertia_force = ca.mtimes(q.inertia, acceleration)
    motor_force = force_reference
    if law == "coriolis":
        motor_force = motor_force + q.task_bias
    elif law == "inertia":
        motor_force = motor_force + inertia_force + q.task_bias
    if q.gravity is not None:
        motor_force = motor_force + q.gravity

    # 5. tau = J^T F_m + N^T tau_0, tau_0 = g - D thetadot; currents and saturation
    null_torque = -ca.fabs(g["null_space_damping"]) * thetadot
    if q.joint_gravity is not None:
        null_torque = null_torque + q.joint_gravity
    projected = null_torque - ca.mtimes(q.jacobian.T, ca.mtimes(q.generalised_inverse.T,
                                                                 null_torque))
    torque_constant = ca.fabs(g["torque_constant_nm_per_a"])
    limit = ca.fabs(g["current_limit_a"])
    raw_currents = (ca.mtimes(q.jacobian.T, motor_force) + projected) / torque_constant
    if model.per_joint_motors:
        ratios = limit / ca.fmax(ca.fabs(raw_currents), 1e-300)
        scale = ca.SX(1.0)
        for i in range(n):
            scale = ca.fmin(scale, ratios[i])
    else:
        largest = ca.fabs(raw_currents[0])
        for i in range(1, n):
            largest = ca.fmax(largest, ca.fabs(raw_currents[i]))
        scale = ca.fmin(1.0, limit / ca.fmax(largest, 1e-300))
    currents = scale * raw_currents
    next_state = ca.vertcat(theta, flush_tiny(ca.vertcat(
        thetadot, velocity, acceleration, observer_state, torque_constant * currents,
        torque_estimate, force_estimate)))
    return DobcTickSymbols(
        theta=theta, state=state, force_reference=force_reference,
        parameters=model.parameters, gains=gains, currents=currents, next_state=next_state,
        force_estimate=force_estimate, inertia_force=inertia_force, motor_force=motor_force,
        saturation_scale=scale,
    )
