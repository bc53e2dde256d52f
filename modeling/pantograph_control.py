"""Symbolic control tick of the Pantograph DOBC (paper P eqs. 18-24, corrected).

See docs/models.md#dobc.

One tick at period T takes the measured motor angles, the controller state, F_ref and the
parameters, and returns the motor currents, the next state, the operator-force estimate
F_hat_h and the inertia force F_inertia. It is built as one SX graph so that ``make codegen``
exports it as a single fused C function (the default law and observer), while
``haptic_codegen.runtime.pantograph.controller`` implements the same steps with separate generated
calls
(the step-by-step path the tests compare it with).

Sign convention (docs/models.md#dobc): M_n xddot + C_n xdot = F_m - F_h, F_h the force the handle
exerts on the operator's hand (what the operator feels). Goal: F_h = F_ref.

Steps of one tick k:
1. velocity: thetadot_k = a_v thetadot_{k-1} + (1 - a_v) (theta_k - theta_{k-1}) / T,
   a_v = exp(-2 pi f_v T) (finite difference of the encoder angles, first-order low-pass);
   xdot = J thetadot;
2. acceleration: xddot_k = a_a xddot_{k-1} + (1 - a_a) (xdot_k - xdot_{k-1}) / T;
3. observer (exact ZOH of g/(s + g), docs/models.md#dobc), fed with the force applied over the last
   period F = F_m,applied,k-1 - C_n xdot (paper P eq. 21):
   * ``printed`` (paper P eq. 22): z_k = e^{-gT} z_{k-1} + (1 - e^{-gT}) (F + g M_n v),
     F_hat = z_k - g M_n v; it estimates F_h - dM_n/dt v when M_n varies;
   * ``corrected`` (default): the same with F + dM_n/dt v, unbiased;
   * ``momentum``: generalised-momentum observer on p = M_n v, with dM_n/dt = C_n + C_n^T,
     sigma_k = sigma_{k-1} + T (F_m,applied,k-1 + C_n^T v - F_hat_{k-1}),
     F_hat_k = g (sigma_k - p_k) (needs no acceleration);
4. law: ``none`` F_m = F_ref; ``coriolis`` (paper P eq. 24) F_m = F_ref + C_n xdot; ``literal``
   (paper P eqs. 20 + 22 + 23 solved exactly each tick, :func:`_literal_tick`): F_hat_h = F_ref by
   construction; ``inertia`` (default, well-posed) F_m = F_ref + M_n xddot_hat + C_n xdot.
   (Breaking the literal loop with a one-sample delay on F_inertia instead makes it a
   positive feedback of unit gain through the observer's high-pass: in closed loop with the
   hand it limit-cycles at the current limit, felt force 0.44 N RMS for F_ref = 50 mN.);
5. torques tau = J^T F_m, currents I = tau / K_t, scaled by min(1, I_max / max|I_i|) so
   that saturation keeps the force direction; the applied force J^-T K_t I is stored.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca

from haptic_codegen.modeling.pantograph import PantographSymbols
from haptic_codegen.modeling.pantograph_layouts import CONTROL_GAINS, CONTROL_STATE

__all__ = [
    "GAIN_NAMES",
    "LAWS",
    "OBSERVERS",
    "STATE_LAYOUT",
    "STATE_SIZE",
    "TINY",
    "ControlTickSymbols",
    "LawName",
    "ObserverName",
    "build_control_tick",
    "flush_tiny",
]

LawName = Literal["none", "coriolis", "literal", "inertia"]
ObserverName = Literal["printed", "corrected", "momentum"]
LAWS: tuple[LawName, ...] = ("none", "coriolis", "literal", "inertia")
OBSERVERS: tuple[ObserverName, ...] = ("printed", "corrected", "momentum")

#: Slices of the controller state vector, by name (layout pantograph.control_state).
STATE_LAYOUT: dict[str, slice] = CONTROL_STATE.slices()
STATE_SIZE = CONTROL_STATE.size

#: Gains vector of the tick, in this order (layout pantograph.control_gains).
GAIN_NAMES: tuple[str, ...] = CONTROL_GAINS.names


@dataclass(frozen=True)
class ControlTickSymbols:
    """Inputs and outputs of one control tick, SX.

    Attributes:
        theta: Measured motor angles, (2, 1) [rad].
        state: Controller state, (16, 1), layout STATE_LAYOUT.
        force_reference: F_ref in the base frame, (2, 1) [N].
        parameters: Pantograph parameter vector, (18, 1).
        gains: Tick gains, (6, 1), order GAIN_NAMES.
        currents: Motor currents after saturation, (2, 1) [A].
        next_state: (16, 1).
        force_estimate: F_hat_h, (2, 1) [N].
        inertia_force: F_inertia, (2, 1) [N].
        motor_force: F_m commanded before saturation, (2, 1) [N].
        saturation_scale: min(1, I_max / max|I_i|), scalar (1 = not saturated).
    """

    theta: ca.SX
    state: ca.SX
    force_reference: ca.SX
    parameters: ca.SX
    gains: ca.SX
    currents: ca.SX
    next_state: ca.SX
    force_estimate: ca.SX
    inertia_force: ca.SX
    motor_force: ca.SX
    saturation_scale: ca.SX


def _at(model: PantographSymbols, expression: ca.SX, theta: ca.SX, thetadot: ca.SX) -> ca.SX:
    """``expression`` of the model's symbols evaluated at (theta, thetadot)."""
    return ca.substitute(expression, ca.vertcat(model.theta, model.thetadot),
                         ca.vertcat(theta, thetadot))


def build_control_tick(
    model: PantographSymbols, law: LawName = "inertia", observer: ObserverName = "corrected"
) -> ControlTickSymbols:
    """One control tick as an SX graph (module docstring, steps 1-5).

    Args:
        model: The Pantograph model of :func:`haptic_codegen.modeling.pantograph.build_pantograph`.
        law: Control law.
        observer: Disturbance observer.

    Returns:
        The tick's symbols and expressions.
    """
    theta = ca.SX.sym("theta", 2)
    state = ca.SX.sym("state", STATE_SIZE)
    force_reference = ca.SX.sym("force_reference", 2)
    gains = ca.SX.sym("gains", len(GAIN_NAMES))
    period, gain, velocity_cutoff, acceleration_cutoff = (gains[i] for i in range(4))
    previous = {name: state[part] for name, part in STATE_LAYOUT.items()}

    velocity_pole = ca.exp(-2 * ca.pi * velocity_cutoff * period)
    thetadot = (velocity_pole * previous["thetadot_estimate"]
                + (1 - velocity_pole) * (theta - previous["theta_previous"]) / period)
    jacobian = _at(model, model.jacobian, theta, thetadot)
    inertia = _at(model, model.task_inertia, theta, thetadot)
    coriolis = _at(model, model.task_coriolis, theta, thetadot)
    velocity = ca.mtimes(jacobian, thetadot)
    acceleration_pole = ca.exp(-2 * ca.pi * acceleration_cutoff * period)
    acceleration = (acceleration_pole * previous["acceleration_estimate"]
                    + (1 - acceleration_pole) * (velocity - previous["velocity_previous"])
                    / period)
    coriolis_force = ca.mtimes(coriolis, velocity)
    momentum = ca.mtimes(inertia, velocity)

    decay = ca.exp(-gain * period)
    if law == "literal":
        return _literal_tick(model, theta, state, force_reference, gains, thetadot, jacobian,
                             inertia, coriolis, velocity, acceleration, observer)
    if observer == "momentum":
        observer_state = previous["observer_state"] + period * (
            previous["applied_force_previous"] + ca.mtimes(coriolis.T, velocity)
            - previous["force_estimate_previous"])
        force_estimate = gain * (observer_state - momentum)
    else:
        observed = previous["applied_force_previous"] - coriolis_force
        if observer == "corrected":
            rate = _at(model, model.task_inertia_rate, theta, thetadot)
            observed = observed + ca.mtimes(rate, velocity)
        observer_state = decay * previous["observer_state"] + (1 - decay) * (
            observed + gain * momentum)
        force_estimate = observer_state - gain * momentum

    if law == "none":
        motor_force = force_reference
        inertia_force = ca.mtimes(inertia, acceleration)
    elif law == "coriolis":
        motor_force = force_reference + coriolis_force
        inertia_force = ca.mtimes(inertia, acceleration)
    else:
        inertia_force = ca.mtimes(inertia, acceleration)
        motor_force = force_reference + inertia_force + coriolis_force

    return _finish(model, theta, state, force_reference, gains, thetadot, jacobian, velocity,
                   acceleration, observer_state, inertia_force, force_estimate, motor_force)


#: Magnitude below which a filter state is flushed to zero: far below any physical value
#: (1e-200 m/s), far above the subnormal range (< 2.2e-308) whose arithmetic is ~100x slower.
TINY = 1e-200


def flush_tiny(values: ca.SX) -> ca.SX:
    """``values`` with every entry of magnitude below :data:`TINY` set to exactly zero.

    A filter whose input stays zero (a still hand, quantised encoders) decays geometrically
    into subnormal numbers after minutes; flushing keeps the tick's speed constant.
    """
    return ca.if_else(ca.fabs(values) < TINY, 0.0, values)


def _finish(model: PantographSymbols, theta: ca.SX, state: ca.SX, force_reference: ca.SX,
            gains: ca.SX, thetadot: ca.SX, jacobian: ca.SX, velocity: ca.SX,
            acceleration: ca.SX, observer_state: ca.SX, inertia_force: ca.SX,
            force_estimate: ca.SX, motor_force: ca.SX) -> ControlTickSymbols:
    """Step 5: currents with direction-preserving saturation, applied force, next state.

    K_t and I_max are taken by magnitude, so a negative entry can neither reverse nor enlarge
    the currents; filter states below 1e-200 are flushed to zero (see :func:`flush_tiny`).
    """
    torque_constant, limit = ca.fabs(gains[4]), ca.fabs(gains[5])
    raw_currents = ca.mtimes(jacobian.T, motor_force) / torque_constant
    largest = ca.fmax(ca.fabs(raw_currents[0]), ca.fabs(raw_currents[1]))
    scale = ca.fmin(1.0, limit / ca.fmax(largest, 1e-300))  # no 0/0 when F_m = 0
    currents = scale * raw_currents
    applied = ca.solve(jacobian.T, torque_constant * currents)
    next_state = ca.vertcat(theta, flush_tiny(ca.vertcat(
        thetadot, velocity, acceleration, observer_state, applied, inertia_force,
        force_estimate)))
    return ControlTickSymbols(
        theta=theta, state=state, force_reference=force_reference,
        parameters=model.parameters, gains=gains, currents=currents, next_state=next_state,
        force_estimate=force_estimate, inertia_force=inertia_force, motor_force=motor_force,
        saturation_scale=scale,
    )


def _literal_tick(model: PantographSymbols, theta: ca.SX, state: ca.SX,
                  force_reference: ca.SX, gains: ca.SX, thetadot: ca.SX, jacobian: ca.SX,
                  inertia: ca.SX, coriolis: ca.SX, velocity: ca.SX, acceleration: ca.SX,
                  observer: ObserverName) -> ControlTickSymbols:
    """Eqs. 20, 22 (or its variants) and 23 solved exactly at each tick.

    With the observer fed the force F_k of the same tick, paper P eq. 23 (F_inertia = F - F_hat)
    and paper P eq. 20 (F = F_ref + F_inertia) leave one solution: the F_k that makes
    F_hat_h,k = F_ref. So the estimate equals F_ref by construction (docs/models.md#dobc), and F_k
    reduces to F_ref plus a one-sample finite difference of the momentum M_n v: what the
    operator feels must be read from the plant, not from F_hat_h.
    """
    period, gain = gains[0], gains[1]
    decay = ca.exp(-gain * period)
    previous = {name: state[part] for name, part in STATE_LAYOUT.items()}
    momentum = ca.mtimes(inertia, velocity)
    coriolis_force = ca.mtimes(coriolis, velocity)
    if observer == "momentum":
        # F_hat_k = g (sigma_{k-1} + T (F_m,k + C^T v - F_hat_{k-1}) - p_k) = F_ref
        motor_force = ((force_reference / gain - previous["observer_state"] + momentum) / period
                       - ca.mtimes(coriolis.T, velocity) + previous["force_estimate_previous"])
        observer_state = previous["observer_state"] + period * (
            motor_force + ca.mtimes(coriolis.T, velocity) - previous["force_estimate_previous"])
        force = motor_force - coriolis_force
    else:
        # F_hat_k = e z_{k-1} + (1 - e) (F_k + [dM/dt v] + g M v) - g M v = F_ref
        correction = ca.SX.zeros(2, 1)
        if observer == "corrected":
            correction = ca.mtimes(_at(model, model.task_inertia_rate, theta, thetadot), velocity)
        force = ((force_reference + gain * momentum - decay * previous["observer_state"])
                 / (1 - decay) - correction - gain * momentum)
        observer_state = force_reference + gain * momentum
        motor_force = force + coriolis_force
    force_estimate = force_reference  # F_hat_h = F_ref: the solved loop
    inertia_force = force - force_estimate
    return _finish(model, theta, state, force_reference, gains, thetadot, jacobian, velocity,
                   acceleration, observer_state, inertia_force, force_estimate, motor_force)
