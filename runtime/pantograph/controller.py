"""The DOBC controller of the Pantograph (docs/models.md#dobc): fused tick and step-by-step path.

:class:`Controller` runs one fused generated C function per tick
(``haptic_codegen.generated.native.pantograph.control_tick_<law>_<observer>``).
:func:`step_by_step_tick`
implements the same steps with separate generated calls (J, M_n, C_n, dM_n/dt) and numpy;
the tests require both to agree to 1e-12. The step list is in
:mod:`haptic_codegen.modeling.pantograph.control`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_CONTROL_GAINS as GAINS
from haptic_codegen.generated.layouts import PANTOGRAPH_CONTROL_STATE as STATE
from haptic_codegen.generated.layouts import PantographLaw as LawName
from haptic_codegen.generated.layouts import PantographObserver as ObserverName
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = [
    "LAWS",
    "OBSERVERS",
    "STATE_SIZE",
    "Controller",
    "ControllerConfig",
    "LawName",
    "ObserverName",
    "TickResult",
    "initial_state",
    "step_by_step_tick",
]

LAWS: tuple[str, ...] = pantograph.CONTROL_LAWS
OBSERVERS: tuple[str, ...] = pantograph.CONTROL_OBSERVERS
#: Length of the controller state (layout ``PANTOGRAPH_CONTROL_STATE``).
STATE_SIZE = STATE.size


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of the DOBC controller (docs/models.md#dobc; defaults: see each field).

    Attributes:
        law: ``inertia`` (default, well-posed compensation), ``literal`` (paper P eqs. 20 + 23 with
            the algebraic loop solved exactly each tick), ``coriolis`` (paper P eq. 24) or
            ``none`` (F_m = F_ref).
        observer: ``corrected`` (default), ``printed`` (paper P eq. 22) or ``momentum``.
        rate_hz: Control rate [Hz] (1 kHz default, 10 kHz supported).
        observer_gain_radps: g [rad/s]; 20-25 gives the paper's ~0.1 s (90 % at 2.3/g).
        velocity_cutoff_hz: Low-pass of the encoder finite difference [Hz].
        acceleration_cutoff_hz: Low-pass of the acceleration estimate [Hz].
        torque_constant_nm_per_a: K_t of the Maxon RE 25 [N m/A].
        current_limit_a: Continuous current limit [A].
    """

    law: LawName = "inertia"
    observer: ObserverName = "corrected"
    rate_hz: float = 1000.0
    observer_gain_radps: float = 23.0
    velocity_cutoff_hz: float = 400.0
    acceleration_cutoff_hz: float = 40.0
    torque_constant_nm_per_a: float = 16.1e-3
    current_limit_a: float = 1.5

    def __post_init__(self) -> None:
        """Reject unknown kinds and non-positive rates and gains, naming the field."""
        if self.law not in LAWS:
            raise ConfigurationError("law", self.law, f"one of {LAWS}")
        if self.observer not in OBSERVERS:
            raise ConfigurationError("observer", self.observer, f"one of {OBSERVERS}")
        for name in ("rate_hz", "observer_gain_radps", "velocity_cutoff_hz",
                     "acceleration_cutoff_hz", "torque_constant_nm_per_a", "current_limit_a"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite number > 0")
        for name in ("velocity_cutoff_hz", "acceleration_cutoff_hz"):
            if getattr(self, name) >= 0.5 * self.rate_hz:
                raise ConfigurationError(name, getattr(self, name),
                                         f"below the Nyquist rate {0.5 * self.rate_hz} Hz")
        if self.observer_gain_radps >= math.pi * self.rate_hz:
            raise ConfigurationError(
                "observer_gain_radps", self.observer_gain_radps,
                f"a bandwidth below the Nyquist rate pi / T = {math.pi * self.rate_hz:.0f} rad/s")

    @property
    def period_s(self) -> float:
        """Control period T [s]."""
        return 1.0 / self.rate_hz

    def gains(self) -> np.ndarray:
        """The (6,) gains vector of the generated tick (layout ``PANTOGRAPH_CONTROL_GAINS``)."""
        return GAINS.pack(control_period_s=self.period_s,
                          observer_gain_radps=self.observer_gain_radps,
                          velocity_cutoff_hz=self.velocity_cutoff_hz,
                          acceleration_cutoff_hz=self.acceleration_cutoff_hz,
                          torque_constant_nm_per_a=self.torque_constant_nm_per_a,
                          current_limit_a=self.current_limit_a)


@dataclass(frozen=True)
class TickResult:
    """Outputs of one control tick (SI, base frame).

    Attributes:
        currents: Motor currents after saturation, (2,) [A].
        state: Next controller state, (16,).
        force_estimate: F_hat_h, (2,) [N].
        inertia_force: F_inertia, (2,) [N].
        motor_force: F_m before saturation, (2,) [N].
        saturation_scale: min(1, I_max / max|I|); 1 when not saturated.
    """

    currents: np.ndarray
    state: np.ndarray
    force_estimate: np.ndarray
    inertia_force: np.ndarray
    motor_force: np.ndarray
    saturation_scale: float


def initial_state(theta: np.ndarray) -> np.ndarray:
    """Controller state at rest at the measured angles theta (2,) [rad]: F_hat_h = 0."""
    state = np.zeros(STATE.size)
    state[STATE.slice("theta_previous")] = theta
    return state


class Controller:
    """The fused generated tick of one law and observer (one native call per tick)."""

    def __init__(self, config: ControllerConfig, parameters: np.ndarray) -> None:
        """Bind the generated tick of ``config.law`` and ``config.observer``.

        Args:
            config: Controller settings.
            parameters: Pantograph parameter vector, (18,).
        """
        self.config = config
        self.parameters = np.array(parameters, dtype=float)
        self._gains = config.gains()
        name = f"control_tick_{config.law}_{config.observer}"
        self._tick: Callable[..., tuple[np.ndarray, ...]] = getattr(pantograph, name)

    def tick(self, theta: np.ndarray, state: np.ndarray, force_reference: np.ndarray
             ) -> TickResult:
        """One control tick (docs/models.md#dobc).

        Args:
            theta: Measured motor angles, (2,) [rad].
            state: Controller state, (16,).
            force_reference: F_ref in the base frame, (2,) [N].

        Returns:
            The tick's outputs.
        """
        currents, state, estimate, inertia, motor, scale = self._tick(
            theta, state, force_reference, self._gains, self.parameters)
        return TickResult(currents, state, estimate, inertia, motor, float(scale))


def step_by_step_tick(theta: np.ndarray, state: np.ndarray, force_reference: np.ndarray,
                      config: ControllerConfig, parameters: np.ndarray) -> TickResult:
    """The tick of :class:`Controller` as separate generated calls and numpy (reference).

    Args:
        theta: Measured motor angles, (2,) [rad].
        state: Controller state, (16,).
        force_reference: F_ref, (2,) [N].
        config: Controller settings.
        parameters: Pantograph parameter vector, (18,).

    Returns:
        The tick's outputs (steps 1-5 of :mod:`haptic_codegen.modeling.pantograph.control`).
    """
    period, gain = config.period_s, config.observer_gain_radps
    previous = STATE.unpack(state)
    velocity_pole = math.exp(-2 * math.pi * config.velocity_cutoff_hz * period)
    thetadot = (velocity_pole * previous["thetadot_estimate"]
                + (1 - velocity_pole) * (theta - previous["theta_previous"]) / period)
    jacobian = pantograph.jacobian(theta, parameters)
    inertia = pantograph.task_inertia(theta, parameters)
    coriolis = pantograph.task_coriolis(theta, thetadot, parameters)
    velocity = jacobian @ thetadot
    acceleration_pole = math.exp(-2 * math.pi * config.acceleration_cutoff_hz * period)
    acceleration = (acceleration_pole * previous["acceleration_estimate"]
                    + (1 - acceleration_pole) * (velocity - previous["velocity_previous"])
                    / period)
    coriolis_force = coriolis @ velocity
    momentum = inertia @ velocity
    # the observer's previous z (or sigma), F applied and F_hat_h, by name
    z = previous["observer_state"]
    applied_previous = previous["applied_force_previous"]
    estimate_previous = previous["force_estimate_previous"]
    decay = math.exp(-gain * period)
    if config.law == "literal" and config.observer == "momentum":
        motor = ((force_reference / gain - z + momentum) / period
                 - coriolis.T @ velocity + estimate_previous)
        observer_state = z + period * (motor + coriolis.T @ velocity - estimate_previous)
        estimate = np.array(force_reference, dtype=float)
        inertia_force = (motor - coriolis_force) - estimate
    elif config.law == "literal":
        correction = np.zeros(2)
        if config.observer == "corrected":
            correction = pantograph.task_inertia_rate(theta, thetadot, parameters) @ velocity
        force = ((force_reference + gain * momentum - decay * z) / (1 - decay)
                 - correction - gain * momentum)
        observer_state = force_reference + gain * momentum
        motor = force + coriolis_force
        estimate = np.array(force_reference, dtype=float)
        inertia_force = force - estimate
    elif config.observer == "momentum":
        observer_state = z + period * (applied_previous + coriolis.T @ velocity
                                       - estimate_previous)
        estimate = gain * (observer_state - momentum)
    else:
        observed = applied_previous - coriolis_force
        if config.observer == "corrected":
            rate = pantograph.task_inertia_rate(theta, thetadot, parameters)
            observed = observed + rate @ velocity
        observer_state = decay * z + (1 - decay) * (observed + gain * momentum)
        estimate = observer_state - gain * momentum
    if config.law != "literal":
        inertia_force = inertia @ acceleration
        motor = {"none": force_reference, "coriolis": force_reference + coriolis_force,
                 "inertia": force_reference + inertia_force + coriolis_force}[config.law]
    raw = jacobian.T @ motor / config.torque_constant_nm_per_a
    scale = min(1.0, config.current_limit_a / max(abs(raw[0]), abs(raw[1]), 1e-300))
    currents = scale * raw
    applied = np.linalg.solve(jacobian.T, config.torque_constant_nm_per_a * currents)
    next_state = STATE.pack(theta_previous=theta, thetadot_estimate=thetadot,
                            velocity_previous=velocity, acceleration_estimate=acceleration,
                            observer_state=observer_state, applied_force_previous=applied,
                            inertia_force_previous=inertia_force,
                            force_estimate_previous=estimate)
    return TickResult(currents, next_state, estimate, inertia_force, motor, scale)
