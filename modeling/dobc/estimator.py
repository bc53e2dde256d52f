"""Symbolic model-based state and force estimator (EKF) fused with a control law, any device.

See docs/models.md#estimator.

Beyond paper P: instead of a finite difference of the encoder angles filtered at 40 Hz and
the DOBC of paper P eqs. 21-22, an extended Kalman filter over the device state and the
operator's force, built on the device's exact dynamics (the task-space model of
:class:`~haptic_codegen.modeling.dobc.tick.DobcModel`), exported as one fused tick with its law.

State (N = 2 n + order m): x = [theta (n), thetadot (n), f (m)] for ``order = 1``
(``random_walk``: f' = w), and x = [theta, thetadot, f, fdot (m)] for ``order = 2``
(``integrated``: f'' = w), f = F_h the force the handle exerts on the operator's hand in the
task frame (the sign of docs/models.md#dobc: M_n xddot + C_n xdot + G_n = F_m - F_h).

Continuous model, with the joint torques tau held over the period (zero-order hold):

    thetaddot = J^-1 (M_n^-1 (J^-T tau - f - C_n xdot - G_n) - Jdot thetadot),  xdot = J thetadot,

discretised over the period T with the acceleration held (a second-order Taylor step:
theta + T thetadot + T^2/2 thetaddot, thetadot + T thetaddot, f + T fdot; its error,
T^3/6 times the jerk, is 0.1 um for a 20 mm, 5 Hz hand motion at 1 kHz, 2 % of an
encoder count of the Pantograph). One
tick k:

1. predict: x_k|k-1 = Phi(x_k-1, tau_k-1), P_k|k-1 = A P A^T + Q, A = dPhi/dx and
   B = dPhi/dtau by CasADi's exact Jacobians of the discrete map;
   Q = B diag(sigma_tau^2) B^T + Q_f, with sigma_tau,i^2 = (epsilon K_t |I_i|)^2
   + (K_t Delta_I)^2 / 12 (torque-constant tolerance epsilon times the commanded current, and
   the current resolution Delta_I of the DAC and amplifier as uniform quantisation noise), and
   the force model's noise Q_f = q T I_m (order 1), or per axis [[q T^3/3, q T^2/2],
   [q T^2/2, q T]] (order 2; q is the intensity of the white f'' in N^2/s^3);
2. update with the quantised encoder angles theta_k: H = [I_n 0], R = diag(delta_i^2 / 12)
   (delta_i the encoder step), S = P_nn + R, K = P H^T S^-1 (Cholesky solve), x += K (theta_k -
   theta_k|k-1), P = (I - K H) P (I - K H)^T + K R K^T (Joseph form), symmetrised;
3. law: the estimated inertia and Coriolis force F_hat_inertia = M_n xddot_hat + C_n xdot_hat,
   xddot_hat = J thetaddot_hat + Jdot thetadot_hat from the model at the posterior state with
   tau_k-1 and f_hat; ``none`` F_m = F_ref (+ G_n); ``inertia`` F_m = F_ref + H F_hat_inertia
   (+ G_n), H(s) = N(s) / D(s), D(s) = (tau s + 1)^2 (tau^2 s^2 + 2 zeta tau s + 1), tau =
   1 / (2 pi f_c), N(s) the first three terms of D(s) e^{s T_d}, by Tustin: H(0) = 1 and
   H e^{-s T_d} = 1 + O(s^3) (a slow hand motion is compensated after the loop delay T_d),
   while above f_c the handle keeps its own mass, which a stiff contact needs to stay
   stable (docs/models.md#estimator);
4. currents I = J^T F_m / K_t, scaled by the largest s <= 1 within the current limits (as the
   DOBC tick), torques tau_k = K_t I stored for the next prediction.

A redundant device (n > m, docs/models.md#rotational-and-redundant-task-spaces): the
prediction in joint space, thetaddot = M^-1 (tau - J^T f - C thetadot - g) (the same EKF
state: the joint state and the task force), F_hat_inertia = M_n xddot_hat + mu, and the
torques J^T F_m + N^T (g - D thetadot_hat), D the last gain ``null_space_damping``.

The force state absorbs whatever the model does not know (joint friction, a contact such as
the Nano17 clamp): F_hat_h is the force the model needs to explain the encoder motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.dobc.compensation import FILTER_ORDER, compensation_filter
from haptic_codegen.modeling.dobc.estimator_layouts import (
    ESTIMATOR_LAWS,
    FORCE_MODELS,
    EstimatorLawName,
    ForceModelName,
    estimator_gains_layout,
    estimator_state_layout,
    force_model_order,
)
from haptic_codegen.modeling.dobc.passivity import passivity_layer
from haptic_codegen.modeling.dobc.tick import DobcModel, flush_tiny
from haptic_codegen.modeling.mechanics.linalg import spd_solve
from haptic_codegen.modeling.registry import kernel

__all__ = [
    "ESTIMATOR_LAWS",
    "FORCE_MODELS",
    "EstimatorLawName",
    "EstimatorTickSymbols",
    "ForceModelName",
    "build_estimator_tick",
    "estimator_gains_layout",
    "estimator_state_layout",
    "force_model_order",
    "initial_estimator_state",
]

@dataclass(frozen=True)
class EstimatorTickSymbols:
    """Inputs and outputs of one estimator tick, SX (n joints, m = n task coordinates).

    Attributes:
        theta: Measured (quantised) joint coordinates, (n, 1).
        state: Estimator state, layout ``<system>.estimator_state_<force_model>``.
        force_reference: F_ref, (m, 1) [N].
        parameters: Device parameters, (p, 1).
        gains: Layout ``<system>.estimator_gains``.
        currents: Motor currents after saturation, (n, 1) [A].
        next_state: The estimator state after the tick.
        force_estimate: F_hat_h at this tick (posterior), (m, 1) [N].
        inertia_force: M_n xddot_hat + C_n xdot_hat, (m, 1) [N].
        motor_force: F_m before saturation, (m, 1) [N].
        saturation_scale: Current scale in (0, 1].
        predicted: The prediction x_k|k-1, (N, 1) (for the tests).
        transition: A = dPhi/dx at x_k-1, (N, N).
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
    predicted: ca.SX
    transition: ca.SX


def _accelerations(model: DobcModel, theta: ca.SX, thetadot: ca.SX, torque: ca.SX,
                   force: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(thetaddot (n,), xddot (m,)) of the model under torque tau and hand force f.

    Square: through the task-space model (module docstring). Redundant (m < n): in joint
    space, M thetaddot = tau - J^T f - C thetadot - g and xddot = J thetaddot + Jdot thetadot
    (docs/models.md#rotational-and-redundant-task-spaces).
    """
    jacobian = model.at(model.jacobian, theta, thetadot)
    inertia = model.at(model.task_inertia, theta, thetadot)
    coriolis = model.at(model.task_coriolis, theta, thetadot)
    # Jdot thetadot = d(J thetadot)/dtheta thetadot, exact
    bias = ca.mtimes(ca.jacobian(ca.mtimes(model.jacobian, model.thetadot), model.theta),
                     model.thetadot)
    bias = model.at(bias, theta, thetadot)
    joint = model.redundancy
    if joint is not None:
        load = torque - ca.mtimes(jacobian.T, force) - ca.mtimes(
            model.at(joint.joint_coriolis, theta, thetadot), thetadot)
        if joint.joint_gravity is not None:
            load = load - model.at(joint.joint_gravity, theta, thetadot)
        joint_acceleration = spd_solve(model.at(joint.joint_inertia, theta, thetadot), load)
        return joint_acceleration, ca.mtimes(jacobian, joint_acceleration) + bias
    velocity = ca.mtimes(jacobian, thetadot)
    task_force = ca.solve(jacobian.T, torque) - force - ca.mtimes(coriolis, velocity)
    if model.task_gravity is not None:
        task_force = task_force - model.at(model.task_gravity, theta, thetadot)
    task_acceleration = ca.solve(inertia, task_force)
    return ca.solve(jacobian, task_acceleration - bias), task_acceleration


def _law_model(model: DobcModel) -> ca.Function:
    """The kernel ``<system>_estimator_law_model`` shared by the estimator's laws.

    (theta (n,), thetadot (n,), tau (n,) [N m], f (m,) [N], parameters) -> (xddot (m,),
    J (m, n), M_n (m, m), C_n (m, m), G_n (m,), zero without gravity): the task acceleration
    of :func:`_accelerations` and the quantities of the law at the posterior state. For a
    redundant device, mu (m,) in place of C_n, then Jbar (n, m) and g (n,) (zero without
    gravity) for the null-space torque.
    """
    torque = ca.SX.sym("tau", model.dof)
    force = ca.SX.sym("force", model.task_dimension)
    _, task_acceleration = _accelerations(model, model.theta, model.thetadot, torque, force)
    gravity = (ca.SX.zeros(model.task_dimension, 1) if model.task_gravity is None
               else model.task_gravity)
    joint = model.redundancy
    if joint is not None:
        joint_gravity = (ca.SX.zeros(model.dof, 1) if joint.joint_gravity is None
                         else joint.joint_gravity)
        return kernel(f"{model.system}_estimator_law_model",
                      [("theta", model.theta), ("thetadot", model.thetadot), ("tau", torque),
                       ("force", force), ("parameters", model.parameters)],
                      [("task_acceleration", task_acceleration), ("jacobian", model.jacobian),
                       ("task_inertia", model.task_inertia), ("task_bias", joint.task_bias),
                       ("task_gravity", gravity),
                       ("generalised_inverse", joint.generalised_inverse),
                       ("joint_gravity", joint_gravity)])
    return kernel(f"{model.system}_estimator_law_model",
                  [("theta", model.theta), ("thetadot", model.thetadot), ("tau", torque),
                   ("force", force), ("parameters", model.parameters)],
                  [("task_acceleration", task_acceleration), ("jacobian", model.jacobian),
                   ("task_inertia", model.task_inertia), ("task_coriolis", model.task_coriolis),
                   ("task_gravity", gravity)])


def _update(model: DobcModel, force_model: ForceModelName, gains_layout: Layout,
            predicted: ca.SX, transition: ca.SX, input_map: ca.SX, covariance: ca.SX,
            torque_previous: ca.SX, theta: ca.SX, gains: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The prior covariance and the update with the encoder angles (steps 1-2).

    (predicted x_k|k-1 (N,), A (N, N), B (N, n), P_k-1 (N, N), tau_k-1 (n,) [N m], theta_k
    (n,) [rad], gains) -> (posterior x_k|k (N,), P_k (N, N)): the process noise of the
    torque and of the force model, then the Kalman update (Joseph form, symmetrised).
    """
    order = force_model_order(force_model)
    n, m = model.dof, model.task_dimension
    size = 2 * n + order * m
    g = {name: gains[part] for name, part in gains_layout.slices().items()}
    period = g["control_period_s"]
    torque_constant = ca.fabs(g["torque_constant_nm_per_a"])
    currents_previous = torque_previous / torque_constant
    torque_variance = ((g["torque_constant_tolerance"] * torque_constant * currents_previous) ** 2
                       + (torque_constant * g["current_resolution_a"]) ** 2 / 12.0)
    process = ca.mtimes([input_map, ca.diag(torque_variance * ca.SX.ones(n, 1)), input_map.T])
    q = ca.fabs(g["force_noise_intensity"])
    force_noise = ca.SX.zeros(size, size)
    for axis in range(m):
        i = 2 * n + axis
        if order == 1:
            force_noise[i, i] = q * period
        else:
            j = i + m
            force_noise[i, i] = q * period**3 / 3.0
            force_noise[i, j] = force_noise[j, i] = q * period**2 / 2.0
            force_noise[j, j] = q * period
    prior = ca.mtimes([transition, covariance, transition.T]) + process + force_noise

    # 2. update with the quantised encoder angles
    measurement_noise = ca.diag(g["encoder_step"] ** 2 / 12.0 * ca.SX.ones(n, 1))
    innovation_covariance = prior[0:n, 0:n] + measurement_noise
    gain = spd_solve(innovation_covariance, prior[0:n, :]).T  # K = P H^T S^-1, (N, n)
    posterior = predicted + ca.mtimes(gain, theta - predicted[0:n])
    reduction = ca.SX.eye(size)
    reduction[:, 0:n] -= gain
    updated = (ca.mtimes([reduction, prior, reduction.T])
               + ca.mtimes([gain, measurement_noise, gain.T]))
    updated = 0.5 * (updated + updated.T)

    return posterior, updated


def build_estimator_tick(model: DobcModel, law: EstimatorLawName = "inertia",
                         force_model: ForceModelName = "integrated",
                         passivity: bool = False) -> EstimatorTickSymbols:
    """One estimator-and-law tick as an SX graph (module docstring, steps 1-4).

    Args:
        model: The device's task-space model (the one of the DOBC tick).
        law: ``none`` or ``inertia``.
        force_model: ``random_walk`` or ``integrated``.
        passivity: The passive variant (law ``inertia`` only): the compensation H F_hat_inertia
            through the energy tank of :mod:`haptic_codegen.modeling.dobc.passivity`
            (Hannaford and Ryu, "Time-domain passivity control of haptic interfaces"), with
            the ``_passive`` state and gains layouts.

    Returns:
        The tick's symbols and expressions.

    Raises:
        ConfigurationError: an unknown law or force model, or passivity without compensation.
    """
    if law not in ESTIMATOR_LAWS:
        raise ConfigurationError("law", law, f"one of {ESTIMATOR_LAWS}")
    if passivity and law != "inertia":
        raise ConfigurationError("law", law, "'inertia' for the passive tick (the layer "
                                 "limits the compensation; law 'none' has none)")
    order = force_model_order(force_model)
    n, m = model.dof, model.task_dimension
    size = 2 * n + order * m
    layout = estimator_state_layout(model.system, n, m, force_model, model.words, passivity)
    gains_layout = estimator_gains_layout(model.system, n, model.per_joint_motors, model.words,
                                          passivity, null_space=model.redundant)
    theta = ca.SX.sym("theta", n)
    state = ca.SX.sym("state", layout.size)
    force_reference = ca.SX.sym("force_reference", m)
    gains = ca.SX.sym("gains", gains_layout.size)
    g = {name: gains[part] for name, part in gains_layout.slices().items()}
    period = g["control_period_s"]
    estimate = state[0:size]
    covariance = ca.reshape(state[layout.slice("covariance")], size, size).T  # row-major
    torque_previous = state[layout.slice("torque_applied_previous")]

    # 1. prediction: one Taylor-2 step of the continuous model, f (and fdot) as states
    x = ca.SX.sym("x", size)
    tau = ca.SX.sym("tau", n)

    def derivative(z: ca.SX) -> ca.SX:
        acceleration, _ = _accelerations(model, z[0:n], z[n:2 * n], tau, z[2 * n:2 * n + m])
        force_rate = z[2 * n + m:size] if order == 2 else ca.SX.zeros(m, 1)
        parts = [z[n:2 * n], acceleration, force_rate]
        if order == 2:
            parts.append(ca.SX.zeros(m, 1))
        return ca.vertcat(*parts)

    step = ca.SX.sym("step")
    rate = derivative(x)  # constant acceleration and force rate over the step (Taylor 2)
    advanced = x + step * rate
    advanced[0:n] += 0.5 * step**2 * rate[n:2 * n]
    # the filter's gains: the leading entries (the passive and redundant layouts append theirs)
    filter_layout = estimator_gains_layout(model.system, n, model.per_joint_motors, model.words)
    filter_gains = (gains if not (passivity or model.redundant)
                    else ca.SX.sym("gains", filter_layout.size))
    predicted, transition, input_map = ca.substitute(
        [advanced, ca.jacobian(advanced, x), ca.jacobian(advanced, tau)], [step],
        [filter_gains[filter_layout.slice("control_period_s")]])
    prior_covariance = ca.SX.sym("covariance", size, size)
    posterior, updated = _update(model, force_model, filter_layout, predicted, transition,
                                 input_map, prior_covariance, tau, theta, filter_gains)
    # one kernel of prediction and update per force model, shared by the laws (the
    # transition's structural zeros stay visible to the update's products)
    ekf = kernel(f"{model.system}_estimator_filter_{force_model}",
                 [("x", x), ("tau", tau), ("covariance", prior_covariance), ("theta", theta),
                  ("gains", filter_gains), ("parameters", model.parameters)],
                 [("posterior", posterior), ("covariance_updated", updated),
                  ("predicted", predicted), ("transition", transition)])
    posterior, updated, predicted, transition = ekf(
        estimate, torque_previous, covariance, theta, gains[0:filter_layout.size], model.parameters)
    torque_constant = ca.fabs(g["torque_constant_nm_per_a"])

    # 3. law from the estimated motion and force
    theta_hat, thetadot_hat = posterior[0:n], posterior[n:2 * n]
    force_hat = posterior[2 * n:2 * n + m]
    values = _law_model(model)(theta_hat, thetadot_hat, torque_previous, force_hat,
                               model.parameters)
    task_acceleration, jacobian, inertia, coriolis, gravity = values[:5]
    velocity = ca.mtimes(jacobian, thetadot_hat)
    if model.redundant:  # coriolis is mu = (Jbar^T C - M_n Jdot) thetadot, (m,)
        inertia_force = ca.mtimes(inertia, task_acceleration) + coriolis
    else:
        inertia_force = ca.mtimes(inertia, task_acceleration) + ca.mtimes(coriolis, velocity)
    filter_state = state[layout.slice("compensation_filter")]
    compensation, next_filter = compensation_filter(
        inertia_force, filter_state, period, g["compensation_cutoff_hz"],
        g["compensation_damping"], g["compensation_lead_s"])
    if passivity:  # the energy tank around the compensation (F_ref is not limited)
        first = layout.slice("tank_level").start
        layer = passivity_layer(compensation, velocity, inertia, state[first:layout.size], g,
                                period)
        compensation = layer.force
    motor_force = force_reference + (compensation if law == "inertia" else 0.0)
    if model.task_gravity is not None:
        motor_force = motor_force + gravity

    # 4. currents with direction-preserving saturation (as the DOBC tick)
    limit = ca.fabs(g["current_limit_a"])
    torque = ca.mtimes(jacobian.T, motor_force)
    if model.redundancy is not None:  # + N^T tau_0, tau_0 = g - D thetadot (as the DOBC tick)
        inverse, joint_gravity = values[5:]
        null_torque = -ca.fabs(g["null_space_damping"]) * thetadot_hat
        if model.redundancy.joint_gravity is not None:
            null_torque = null_torque + joint_gravity
        torque = torque + null_torque - ca.mtimes(jacobian.T, ca.mtimes(inverse.T, null_torque))
    raw_currents = torque / torque_constant
    ratios = limit / ca.fmax(ca.fabs(raw_currents), 1e-300)
    scale = ca.SX(1.0)
    for i in range(n):
        scale = ca.fmin(scale, ratios[i])
    currents = scale * raw_currents
    next_state = ca.vertcat(theta_hat, flush_tiny(ca.vertcat(
        posterior[n:size], ca.reshape(updated.T, size * size, 1))), torque_constant * currents,
        flush_tiny(next_filter))
    if passivity:
        next_state = ca.vertcat(next_state, layer.tank_level, flush_tiny(ca.vertcat(
            layer.kinetic_energy, scale * layer.observed_force, layer.next_lowpass)))
    return EstimatorTickSymbols(
        theta=theta, state=state, force_reference=force_reference,
        parameters=model.parameters, gains=gains, currents=currents, next_state=next_state,
        force_estimate=force_hat, inertia_force=inertia_force, motor_force=motor_force,
        saturation_scale=scale, predicted=predicted, transition=transition,
    )


def initial_estimator_state(model: DobcModel, force_model: ForceModelName, theta: ca.SX,
                            gains: ca.SX, initial_force_std_n: float = 1.0,
                            passivity: bool = False) -> ca.SX:
    """The estimator state at rest at the measured angles theta (n,), SX.

    With ``passivity`` (gains of the ``_passive`` layout), the passive tick's state: the
    same, then the tank full (L_0 = E_max [J]) and the layer's other states at 0.

    x_0 = [theta, 0, 0 (, 0)], P_0 diagonal: delta^2 / 12 on theta (one encoder step,
    uniform), (delta / T)^2 on thetadot (one count per period), sigma_F0^2 on f
    (``initial_force_std_n``, 1 N: the order of the largest force a haptic handle renders)
    and q x 1 s on fdot (the variance the force model reaches in one second); tau_(-1) = 0
    and the filter H at rest.
    """
    order = force_model_order(force_model)
    n, m = model.dof, model.task_dimension
    size = 2 * n + order * m
    gains_layout = estimator_gains_layout(model.system, n, model.per_joint_motors, model.words,
                                          passivity, null_space=model.redundant)
    g = {name: gains[part] for name, part in gains_layout.slices().items()}
    step = g["encoder_step"] * ca.SX.ones(n, 1)
    variances = [step**2 / 12.0, (step / g["control_period_s"]) ** 2,
                 initial_force_std_n**2 * ca.SX.ones(m, 1)]
    if order == 2:
        variances.append(ca.fabs(g["force_noise_intensity"]) * 1.0 * ca.SX.ones(m, 1))
    covariance = ca.diag(ca.vertcat(*variances))
    tank = [ca.fabs(g["passivity_tank_j"]), ca.SX.zeros(3 * m + 1, 1)] if passivity else []
    return ca.vertcat(theta, ca.SX.zeros(size - n, 1), ca.reshape(covariance, size * size, 1),
                      ca.SX.zeros(n + FILTER_ORDER * m, 1), *tank)
