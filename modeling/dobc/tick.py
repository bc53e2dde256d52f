"""Symbolic fused DOBC control tick of any n-joint device (paper P eqs. 18-24, corrected).

See docs/models.md#dobc.

One tick at period T takes the measured joint coordinates theta (n,), the controller state,
F_ref (m,) and the device parameters, and returns the motor currents, the next state, the
operator-force estimate F_hat_h and the inertia force F_inertia, as one SX graph that
``make codegen`` exports as a single fused C function. The Pantograph's tick
(:mod:`haptic_codegen.modeling.pantograph.control`) is the instance n = m = 2; a user device
gets its ticks from :mod:`haptic_codegen.modeling.dobc.device`.

What the tick needs of a device (:class:`DobcModel`), as SX functions of theta (and
thetadot): the task Jacobian J (m, n), the task inertia M_n (m, m), a Christoffel-consistent
Coriolis matrix C_n (m, m) (dM_n/dt - 2 C_n skew), dM_n/dt (m, m), optionally the task gravity
force G_n (m,), and the motor torque constants. Supported: J square (m = n) and invertible on
the workspace, every joint driven by its own motor. A redundant (m < n) or under-actuated
device is refused with :class:`~haptic_codegen.generated.exceptions.ConfigurationError`: the
force J^-T K_t I applied by the motors and the exact literal solve need an invertible J.
A redundant device (n > m, with ``DobcModel.redundancy``) has the tick of
:mod:`haptic_codegen.modeling.dobc.redundant`, which :func:`build_dobc_tick` refuses.

Sign convention (docs/models.md#dobc): M_n xddot + C_n xdot + G_n = F_m - F_h, F_h the force the
handle exerts on the operator's hand (what the operator feels). Goal: F_h = F_ref.

Steps of one tick k:

1. velocity: thetadot_k = a_v thetadot_{k-1} + (1 - a_v) (theta_k - theta_{k-1}) / T,
   a_v = exp(-2 pi f_v T) (finite difference of the encoder angles, first-order low-pass);
   xdot = J thetadot;
2. acceleration: xddot_k = a_a xddot_{k-1} + (1 - a_a) (xdot_k - xdot_{k-1}) / T;
3. observer (exact ZOH of g/(s + g), docs/models.md#dobc), fed with the force applied over the last
   period F = F_m,applied,k-1 - C_n xdot - G_n (paper P eq. 21):

   * ``printed`` (paper P eq. 22): z_k = e^{-gT} z_{k-1} + (1 - e^{-gT}) (F + g M_n v),
     F_hat = z_k - g M_n v; it estimates F_h - dM_n/dt v when M_n varies;
   * ``corrected`` (default): the same with F + dM_n/dt v, unbiased;
   * ``momentum``: generalised-momentum observer on p = M_n v, with dM_n/dt = C_n + C_n^T,
     sigma_k = sigma_{k-1} + T (F_m,applied,k-1 + C_n^T v - G_n - F_hat_{k-1}),
     F_hat_k = g (sigma_k - p_k) (needs no acceleration);

4. law (each adds G_n to F_m when the device has gravity, i.e. gravity is compensated):
   ``none`` F_m = F_ref; ``coriolis`` (paper P eq. 24) F_m = F_ref + C_n xdot; ``literal``
   (paper P eqs. 20 + 22 + 23 solved exactly each tick, :func:`_literal_tick`): F_hat_h = F_ref
   by construction; ``inertia`` (default, well-posed) F_m = F_ref + M_n xddot_hat + C_n xdot;
5. torques tau = J^T F_m, currents I = tau / K_t, scaled by the largest s <= 1 that keeps
   every |I_i| <= I_max (min(1, I_max / max|I_i|) with one shared limit) so that saturation
   keeps the force direction; the applied force J^-T K_t I is stored.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import casadi as ca

from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.modeling.dobc.layouts import (
    JointWords,
    control_gains_layout,
    control_state_layout,
    redundant_control_state_layout,
)
from haptic_codegen.modeling.dobc.operational import Redundancy
from haptic_codegen.modeling.registry import kernel

__all__ = [
    "LAWS",
    "OBSERVERS",
    "TINY",
    "DobcModel",
    "DobcTickSymbols",
    "LawName",
    "ObserverName",
    "TaskQuantities",
    "build_dobc_tick",
    "flush_tiny",
]

LawName = Literal["none", "coriolis", "literal", "inertia"]
ObserverName = Literal["printed", "corrected", "momentum"]
LAWS: tuple[LawName, ...] = ("none", "coriolis", "literal", "inertia")
OBSERVERS: tuple[ObserverName, ...] = ("printed", "corrected", "momentum")

#: Magnitude below which a filter state is flushed to zero: far below any physical value
#: (1e-200 m/s), far above the subnormal range (< 2.2e-308) whose arithmetic is ~100x slower.
TINY = 1e-200


def flush_tiny(values: ca.SX) -> ca.SX:
    """``values`` with every entry of magnitude below :data:`TINY` set to exactly zero.

    A filter whose input stays zero (a still hand, quantised encoders) decays geometrically
    into subnormal numbers after minutes; flushing keeps the tick's speed constant.
    """
    return ca.if_else(ca.fabs(values) < TINY, 0.0, values)


def _shape(argument: str, value: ca.SX, expected: tuple[int, int]) -> None:
    if tuple(value.shape) != expected:
        raise InputShapeError("DobcModel", argument, tuple(value.shape), expected)


@dataclass(frozen=True)
class DobcModel:
    """What the DOBC tick needs of a device: its task-space model, SX of theta and thetadot.

    Attributes:
        system: System name, prefix of the layouts (``"pantograph"``).
        theta: Joint coordinates, purely symbolic SX (n, 1) [rad or m].
        thetadot: Joint rates, purely symbolic SX (n, 1) [rad/s or m/s].
        parameters: Parameter vector the expressions depend on, symbolic SX (p, 1) (p may be
            0: an SX (0, 1) for a device with numeric parameters).
        jacobian: Task Jacobian J = dx/dtheta of theta, SX (m, n) [m/rad or 1], m = n.
        task_inertia: M_n of theta, SX (m, m) [kg].
        task_coriolis: C_n of theta and thetadot, SX (m, m) [kg/s], Christoffel-consistent.
        task_inertia_rate: dM_n/dt of theta and thetadot, SX (m, m) [kg/s].
        task_gravity: G_n = J^-T g of theta, SX (m, 1) [N], or None for no gravity force.
        per_joint_motors: One K_t and I_max per motor (True) or one shared (False).
        words: Descriptions and units of the joint entries of the layouts.
        redundancy: The joint-space model of a redundant device (n > m), or None.

    Raises:
        InputShapeError: an expression has another shape than the one above.
        ConfigurationError: m > n (under-actuated device), m < n without ``redundancy``,
            or theta, thetadot or parameters are not purely symbolic.
    """

    system: str
    theta: ca.SX
    thetadot: ca.SX
    parameters: ca.SX
    jacobian: ca.SX
    task_inertia: ca.SX
    task_coriolis: ca.SX
    task_inertia_rate: ca.SX
    task_gravity: ca.SX | None = None
    per_joint_motors: bool = True
    words: JointWords = field(default_factory=JointWords)
    redundancy: Redundancy | None = None

    def __post_init__(self) -> None:
        """Check the sizes (see the class docstring)."""
        n = self.theta.numel()
        _shape("theta", self.theta, (n, 1))
        _shape("thetadot", self.thetadot, (n, 1))
        for name in ("theta", "thetadot", "parameters"):
            value = getattr(self, name)
            if value.numel() and not value.is_valid_input():
                raise ConfigurationError(name, value, "a purely symbolic SX column vector")
        m = self.jacobian.shape[0]
        _shape("jacobian", self.jacobian, (m, n))
        if m < n and self.redundancy is not None:
            self.redundancy.check(n, m)
        elif m != n:
            raise ConfigurationError(
                "jacobian", self.jacobian.shape,
                f"a square task Jacobian (m = n = {n}), or m < n with the redundancy "
                f"(joint-space model) of a redundant device: an under-actuated device "
                f"(m > n) cannot render m task forces with n motors; choose at most n "
                f"task axes, e.g. task_axes=...")
        for name in ("task_inertia", "task_coriolis", "task_inertia_rate"):
            _shape(name, getattr(self, name), (m, m))
        if self.task_gravity is not None:
            _shape("task_gravity", self.task_gravity, (m, 1))

    def at(self, expression: ca.SX, theta: ca.SX, thetadot: ca.SX) -> ca.SX:
        """``expression`` of the model's symbols evaluated at (theta [rad], thetadot [rad/s])."""
        return ca.substitute(expression, ca.vertcat(self.theta, self.thetadot),
                             ca.vertcat(theta, thetadot))

    @cached_property
    def task_model(self) -> ca.Function:
        """The shared kernel ``<system>_task_model`` of every tick (composition).

        (theta (n,), thetadot (n,), parameters (p,)) -> (J (m, n), M_n (m, m), C_n (m, m),
        dM_n/dt (m, m), G_n (m,), zero without gravity): generated once per system and called
        by each law and observer instead of a copy of the dynamics in each.
        """
        gravity = (ca.SX.zeros(self.task_dimension, 1) if self.task_gravity is None
                   else self.task_gravity)
        return kernel(f"{self.system}_task_model",
                      [("theta", self.theta), ("thetadot", self.thetadot),
                       ("parameters", self.parameters)],
                      [("jacobian", self.jacobian), ("task_inertia", self.task_inertia),
                       ("task_coriolis", self.task_coriolis),
                       ("task_inertia_rate", self.task_inertia_rate),
                       ("task_gravity", gravity)])

    def task_quantities(self, theta: ca.SX, thetadot: ca.SX) -> TaskQuantities:
        """J, M_n, C_n, dM_n/dt and G_n at (theta, thetadot), one call of :attr:`task_model`."""
        jacobian, inertia, coriolis, rate, gravity = self.task_model(theta, thetadot,
                                                                     self.parameters)
        return TaskQuantities(jacobian, inertia, coriolis, rate,
                              None if self.task_gravity is None else gravity)

    @property
    def dof(self) -> int:
        """Number of joint coordinates n."""
        return int(self.theta.numel())

    @property
    def redundant(self) -> bool:
        """True for n > m (the tick of :mod:`haptic_codegen.modeling.dobc.redundant`)."""
        return self.task_dimension < self.dof

    @property
    def task_dimension(self) -> int:
        """Number of task coordinates m."""
        return int(self.jacobian.shape[0])

    @property
    def state_layout(self) -> Layout:
        """Layout ``<system>.control_state``: size 2 n + 6 m (5 n + 3 m if redundant)."""
        if self.redundant:
            return redundant_control_state_layout(self.system, self.dof, self.task_dimension,
                                                  self.words)
        return control_state_layout(self.system, self.dof, self.task_dimension, self.words)

    @property
    def gains_layout(self) -> Layout:
        """Layout ``<system>.control_gains`` (null-space damping last if redundant)."""
        return control_gains_layout(self.system, self.dof, self.per_joint_motors, self.words,
                                    null_space=self.redundant)


@dataclass(frozen=True)
class TaskQuantities:
    """The task-space model at one (theta, thetadot), SX (see :class:`DobcModel`)."""

    jacobian: ca.SX
    inertia: ca.SX
    coriolis: ca.SX
    inertia_rate: ca.SX
    gravity: ca.SX | None


@dataclass(frozen=True)
class DobcTickSymbols:
    """Inputs and outputs of one control tick, SX (n joints, m = n task coordinates).

    Attributes:
        theta: Measured joint coordinates, (n, 1) [rad or m].
        state: Controller state, (2 n + 6 m, 1), layout ``<system>.control_state``.
        force_reference: F_ref in the task frame, (m, 1) [N].
        parameters: Device parameter vector, (p, 1).
        gains: Tick gains, layout ``<system>.control_gains``.
        currents: Motor currents after saturation, (n, 1) [A].
        next_state: (2 n + 6 m, 1).
        force_estimate: F_hat_h, (m, 1) [N].
        inertia_force: F_inertia, (m, 1) [N].
        motor_force: F_m commanded before saturation, (m, 1) [N].
        saturation_scale: Current scale in (0, 1], scalar (1 = not saturated).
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


@dataclass(frozen=True)
class _Tick:
    """The symbols and step-1/2 quantities shared by the observer, the law and step 5."""

    model: DobcModel
    theta: ca.SX
    state: ca.SX
    force_reference: ca.SX
    gains: ca.SX
    previous: dict[str, ca.SX]
    thetadot: ca.SX
    jacobian: ca.SX
    inertia: ca.SX
    coriolis: ca.SX
    velocity: ca.SX
    acceleration: ca.SX
    gravity: ca.SX | None
    inertia_rate: ca.SX

    def rate(self) -> ca.SX:
        """dM_n/dt at this tick, SX (m, m) [kg/s]."""
        return self.inertia_rate


def build_dobc_tick(model: DobcModel, law: LawName = "inertia",
                    observer: ObserverName = "corrected") -> DobcTickSymbols:
    """One control tick as an SX graph (module docstring, steps 1-5).

    Args:
        model: The device's task-space model.
        law: Control law, one of :data:`LAWS`.
        observer: Disturbance observer, one of :data:`OBSERVERS`.

    Returns:
        The tick's symbols and expressions.

    Raises:
        ConfigurationError: an unknown law or observer.
    """
    if law not in LAWS:
        raise ConfigurationError("law", law, f"one of {LAWS}")
    if observer not in OBSERVERS:
        raise ConfigurationError("observer", observer, f"one of {OBSERVERS}")
    if model.redundant:
        raise ConfigurationError("model", (model.dof, model.task_dimension),
                                 "a square model (m = n); a redundant device's tick is "
                                 "haptic_codegen.modeling.dobc.redundant.build_redundant_tick")
    n, m = model.dof, model.task_dimension
    layout, gains_layout = model.state_layout, model.gains_layout
    theta = ca.SX.sym("theta", n)
    state = ca.SX.sym("state", layout.size)
    force_reference = ca.SX.sym("force_reference", m)
    gains = ca.SX.sym("gains", gains_layout.size)
    period, gain, velocity_cutoff, acceleration_cutoff = (gains[i] for i in range(4))
    previous = {name: state[part] for name, part in layout.slices().items()}

    velocity_pole = ca.exp(-2 * ca.pi * velocity_cutoff * period)
    thetadot = (velocity_pole * previous["thetadot_estimate"]
                + (1 - velocity_pole) * (theta - previous["theta_previous"]) / period)
    quantities = model.task_quantities(theta, thetadot)
    jacobian, inertia, coriolis = quantities.jacobian, quantities.inertia, quantities.coriolis
    velocity = ca.mtimes(jacobian, thetadot)
    acceleration_pole = ca.exp(-2 * ca.pi * acceleration_cutoff * period)
    acceleration = (acceleration_pole * previous["acceleration_estimate"]
                    + (1 - acceleration_pole) * (velocity - previous["velocity_previous"])
                    / period)
    gravity = quantities.gravity
    tick = _Tick(model, theta, state, force_reference, gains, previous, thetadot, jacobian,
                 inertia, coriolis, velocity, acceleration, gravity, quantities.inertia_rate)
    coriolis_force = ca.mtimes(coriolis, velocity)
    momentum = ca.mtimes(inertia, velocity)

    decay = ca.exp(-gain * period)
    if law == "literal":
        return _literal_tick(tick, observer)
    applied_previous = previous["applied_force_previous"]
    if gravity is not None:
        applied_previous = applied_previous - gravity
    if observer == "momentum":
        observer_state = previous["observer_state"] + period * (
            applied_previous + ca.mtimes(coriolis.T, velocity)
            - previous["force_estimate_previous"])
        force_estimate = gain * (observer_state - momentum)
    else:
        observed = applied_previous - coriolis_force
        if observer == "corrected":
            observed = observed + ca.mtimes(tick.rate(), velocity)
        observer_state = decay * previous["observer_state"] + (1 - decay) * (
            observed + gain * momentum)
        force_estimate = observer_state - gain * momentum

    inertia_force = ca.mtimes(inertia, acceleration)
    if law == "none":
        motor_force = force_reference
    elif law == "coriolis":
        motor_force = force_reference + coriolis_force
    else:
        motor_force = force_reference + inertia_force + coriolis_force
    if gravity is not None:
        motor_force = motor_force + gravity
    return _finish(tick, observer_state, inertia_force, force_estimate, motor_force)


def _finish(tick: _Tick, observer_state: ca.SX, inertia_force: ca.SX,
            force_estimate: ca.SX, motor_force: ca.SX) -> DobcTickSymbols:
    """Step 5: currents with direction-preserving saturation, applied force, next state.

    K_t and I_max are taken by magnitude, so a negative entry can neither reverse nor enlarge
    the currents; filter states below 1e-200 are flushed to zero (see :func:`flush_tiny`).
    """
    gains_layout = tick.model.gains_layout
    torque_constant = ca.fabs(tick.gains[gains_layout.slice("torque_constant_nm_per_a")])
    limit = ca.fabs(tick.gains[gains_layout.slice("current_limit_a")])
    raw_currents = ca.mtimes(tick.jacobian.T, motor_force) / torque_constant
    if tick.model.per_joint_motors:
        # the largest s <= 1 with s |I_i| <= I_max,i for every motor
        ratios = limit / ca.fmax(ca.fabs(raw_currents), 1e-300)
        scale = ca.SX(1.0)
        for i in range(ratios.numel()):
            scale = ca.fmin(scale, ratios[i])
    else:
        largest = ca.fabs(raw_currents[0])
        for i in range(1, raw_currents.numel()):
            largest = ca.fmax(largest, ca.fabs(raw_currents[i]))
        scale = ca.fmin(1.0, limit / ca.fmax(largest, 1e-300))  # no 0/0 when F_m = 0
    currents = scale * raw_currents
    applied = ca.solve(tick.jacobian.T, torque_constant * currents)
    next_state = ca.vertcat(tick.theta, flush_tiny(ca.vertcat(
        tick.thetadot, tick.velocity, tick.acceleration, observer_state, applied,
        inertia_force, force_estimate)))
    return DobcTickSymbols(
        theta=tick.theta, state=tick.state, force_reference=tick.force_reference,
        parameters=tick.model.parameters, gains=tick.gains, currents=currents,
        next_state=next_state, force_estimate=force_estimate, inertia_force=inertia_force,
        motor_force=motor_force, saturation_scale=scale,
    )


def _literal_tick(tick: _Tick, observer: ObserverName) -> DobcTickSymbols:
    """Paper P eqs. 20, 22 (or its variants) and 23 solved exactly at each tick.

    With the observer fed the force F_k of the same tick, paper P eq. 23 (F_inertia = F - F_hat)
    and paper P eq. 20 (F = F_ref + F_inertia) leave one solution: the F_k that makes
    F_hat_h,k = F_ref. So the estimate equals F_ref by construction (docs/models.md#dobc), and F_k
    reduces to F_ref plus a one-sample finite difference of the momentum M_n v: what the
    operator feels must be read from the plant, not from F_hat_h.
    """
    period, gain = tick.gains[0], tick.gains[1]
    decay = ca.exp(-gain * period)
    previous, velocity, coriolis = tick.previous, tick.velocity, tick.coriolis
    force_reference = tick.force_reference
    momentum = ca.mtimes(tick.inertia, velocity)
    coriolis_force = ca.mtimes(coriolis, velocity)
    if observer == "momentum":
        # F_hat_k = g (sigma_{k-1} + T (F_m,k + C^T v - G - F_hat_{k-1}) - p_k) = F_ref
        motor_force = ((force_reference / gain - previous["observer_state"] + momentum) / period
                       - ca.mtimes(coriolis.T, velocity) + previous["force_estimate_previous"])
        if tick.gravity is not None:
            motor_force = motor_force + tick.gravity
            observed = motor_force - tick.gravity
        else:
            observed = motor_force
        observer_state = previous["observer_state"] + period * (
            observed + ca.mtimes(coriolis.T, velocity) - previous["force_estimate_previous"])
        force = observed - coriolis_force
    else:
        # F_hat_k = e z_{k-1} + (1 - e) (F_k + [dM/dt v] + g M v) - g M v = F_ref
        correction = ca.SX.zeros(tick.model.task_dimension, 1)
        if observer == "corrected":
            correction = ca.mtimes(tick.rate(), velocity)
        force = ((force_reference + gain * momentum - decay * previous["observer_state"])
                 / (1 - decay) - correction - gain * momentum)
        observer_state = force_reference + gain * momentum
        motor_force = force + coriolis_force
        if tick.gravity is not None:
            motor_force = motor_force + tick.gravity
    force_estimate = force_reference  # F_hat_h = F_ref: the solved loop
    inertia_force = force - force_estimate
    return _finish(tick, observer_state, inertia_force, force_estimate, motor_force)
