"""The per-tick EKF estimator of the Pantograph for real hardware: one native call a tick.

Beyond paper P ("Disturbance Observer Based Control Approach for Collaborative Robotics at
Small Scales", whose DOBC it replaces): an extended Kalman filter over [theta, thetadot, F_h]
on the device's exact dynamics, with its inertia law.

See docs/models.md#estimator (the filter and its law) and docs/hardware.md#pantograph (the
per-tick API). :class:`Estimator` binds the generated
``haptic_codegen.generated.native.pantograph.estimator_tick_<law>_<force_model>`` as
:class:`~haptic_codegen.runtime.pantograph.controller.Controller` binds the DOBC tick. Three
things the whole-run scan does not need and a bench does:

* **the measured current**: the generated tick stores the torque of its own command,
  K_t I_cmd, and predicts the next state with it, assuming the command reached the motors.
  A DAC or amplifier clip, or the current monitor cutting the drive on a fault, breaks that
  assumption and the force state absorbs the missing torque. :meth:`Estimator.tick` takes the
  current the monitor measured over the last period and overwrites the stored torque with
  N K_t I_measured before the call, so the prediction uses the torque that acted;
* **gains from the hardware** (a
  :class:`~haptic_codegen.runtime.pantograph.hardware.description.PantographHardware`), not a
  whole simulation configuration;
* **an initial state with a velocity** (a device grasped while moving), a **restart** after
  missed readings that keeps the force estimate and the filters, and a **filtered
  force estimate**: the posterior F_hat_h carries the encoder quantisation as broadband noise
  (docs/models.md#estimator gives its measured RMS), so the tick also returns F_hat_h through
  a second-order low-pass (:attr:`EstimatorConfig.force_output_bandwidth_hz`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_ESTIMATOR_STATE_INTEGRATED as INTEGRATED
from haptic_codegen.generated.layouts import (
    PANTOGRAPH_ESTIMATOR_STATE_INTEGRATED_PASSIVE as INTEGRATED_PASSIVE,
)
from haptic_codegen.generated.layouts import PANTOGRAPH_ESTIMATOR_STATE_RANDOM_WALK as RANDOM_WALK
from haptic_codegen.generated.layouts import (
    PANTOGRAPH_ESTIMATOR_STATE_RANDOM_WALK_PASSIVE as RANDOM_WALK_PASSIVE,
)
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.errors import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.device.estimator import (
    FORCE_MODELS,
    FORCE_OUTPUT_SECTION_RATIO,
    EstimatorConfig,
    EstimatorTickResult,
    HasHardware,
    LoopEstimator,
)
from haptic_codegen.runtime.pantograph.hardware.description import PantographHardware

__all__ = ["FORCE_MODELS", "FORCE_OUTPUT_SECTION_RATIO", "Estimator", "EstimatorConfig",
           "EstimatorTickResult", "HasHardware", "LoopEstimator"]

_STATES = {"random_walk": RANDOM_WALK, "integrated": INTEGRATED,
           "random_walk_passive": RANDOM_WALK_PASSIVE, "integrated_passive": INTEGRATED_PASSIVE}


def _vector2(name: str, value: object) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (2,):
        raise InputShapeError("Estimator.tick", name, array.shape, (2,))
    if not (math.isfinite(array[0]) and math.isfinite(array[1])):
        raise NonFiniteInputError("Estimator.tick", name, array.tolist())
    return array


class Estimator:
    """The fused generated EKF tick with its law, fed the measured current (module docstring).

    The state is one vector: the generated tick's state (layout
    ``PANTOGRAPH_ESTIMATOR_STATE_<FORCE_MODEL>``) followed by the four states of the output
    low-pass (section 1 then section 2, x and y each).
    """

    def __init__(self, config: EstimatorConfig, hardware: PantographHardware,
                 parameters: np.ndarray, law: Literal["inertia", "none"] = "inertia") -> None:
        """Bind the generated tick of ``law`` and ``config.force_model``.

        Args:
            config: Estimator settings.
            hardware: The device's hardware (gains, and N K_t for the measured current).
            parameters: Pantograph parameter vector, (18,) (layout ``PANTOGRAPH_PARAMETERS``).
            law: ``inertia`` (the compensation of docs/models.md#estimator) or ``none``
                (F_m = F_ref: the EKF as a pure state and force estimator).

        Raises:
            ConfigurationError: an unknown law, or gains out of range
                (:meth:`EstimatorConfig.gains`).
        """
        if law not in pantograph.ESTIMATOR_LAWS:
            raise ConfigurationError("law", law, f"one of {pantograph.ESTIMATOR_LAWS}")
        passive = config.passivity == "tank"
        if passive and law != "inertia":
            raise ConfigurationError("law", law, "'inertia' with passivity='tank' (the layer "
                                     "limits the compensation), or passivity='off'")
        self.config, self.hardware, self.law = config, hardware, law
        self.parameters = np.array(parameters, dtype=float)
        self.gains = config.gains(hardware)
        self.layout = _STATES[config.force_model + ("_passive" if passive else "")]
        self._torque = self.layout.slice("torque_applied_previous")
        name = f"estimator_tick_{law}{'_passive' if passive else ''}_{config.force_model}"
        self._tick: Callable[..., tuple[np.ndarray, ...]] = getattr(pantograph, name)
        self._initial = getattr(pantograph, "estimator_initial_state_"
                                f"{'passive_' if passive else ''}{config.force_model}")
        section = FORCE_OUTPUT_SECTION_RATIO * config.force_output_bandwidth_hz
        self._pole = math.exp(-2.0 * math.pi * section * hardware.period_s)

    @property
    def state_size(self) -> int:
        """Length of the state vector: the generated tick's and 4 of the output low-pass."""
        return self.layout.size + 4

    def initial_state(self, theta: np.ndarray, thetadot: np.ndarray | None = None
                      ) -> np.ndarray:
        """The state at the measured angles theta (2,) [rad], moving at thetadot (2,) [rad/s].

        The state of the instant of the reading ``theta``: the next :meth:`tick` takes the
        reading one period later (its prediction advances T). To start on the reading of
        the first tick itself, pass theta - T thetadot.

        The generated initial state (docs/models.md#estimator: P_0 one encoder step on theta,
        one count per period on thetadot, 1 N on F_h; no torque applied yet) with the rate
        estimate set to ``thetadot`` (zero when None: at rest) and the output low-pass at 0.
        """
        theta = np.asarray(theta, dtype=np.float64)
        state = np.zeros(self.state_size)
        state[:self.layout.size] = self._initial(theta, self.gains)
        if thetadot is not None:
            state[self.layout.slice("thetadot_estimate")] = _vector2("thetadot", thetadot)
        return state

    def restart(self, state: np.ndarray, theta: np.ndarray, thetadot: np.ndarray
                ) -> np.ndarray:
        """Restart the motion states from the encoders, keeping the force and the filters.

        After readings were missed (a rejected encoder glitch), the motion states are
        re-initialised as :meth:`initial_state` does (theta (2,) [rad], thetadot (2,)
        [rad/s], the covariance P_0) while the force estimate (and its rate), the law's
        filter H and the output low-pass keep their values, so the rendered compensation
        does not restart from zero.

        Args:
            state: The estimator state before the gap, (:attr:`state_size`,).
            theta: Joint angles of the restart instant, (2,) [rad].
            thetadot: Joint rates then, (2,) [rad/s].

        Returns:
            The restarted state, (:attr:`state_size`,).
        """
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self.state_size,):
            raise InputShapeError("Estimator.restart", "state", state.shape, (self.state_size,))
        fresh = self.initial_state(theta, thetadot)
        kept = ["force_estimate", "compensation_filter"]
        if "force_rate_estimate" in self.layout.slices():
            kept.append("force_rate_estimate")
        for name in kept:
            part = self.layout.slice(name)
            fresh[part] = state[part]
        fresh[-4:] = state[-4:]
        return fresh

    def tick(self, theta: np.ndarray, state: np.ndarray, force_reference: np.ndarray,
             measured_current: np.ndarray | None = None) -> EstimatorTickResult:
        """One estimator tick (docs/models.md#estimator steps 1-4), one native call.

        Args:
            theta: Measured joint angles, (2,) [rad].
            state: Estimator state, (:attr:`state_size`,).
            force_reference: F_ref in the base frame, (2,) [N].
            measured_current: The motor currents the current monitor measured over the last
                period, (2,) [A] (zero where the drive was cut); the prediction then uses the
                torque N K_t I_measured. None (or ``torque_feedback="commanded"``) keeps the
                torque of the last command.

        Returns:
            The tick's outputs.

        Raises:
            InputShapeError, NonFiniteInputError: a bad argument (named).
        """
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self.state_size,):
            raise InputShapeError("Estimator.tick", "state", state.shape, (self.state_size,))
        size = self.layout.size
        native = state[:size]
        if measured_current is not None and self.config.torque_feedback == "measured":
            current = _vector2("measured_current", measured_current)
            native = native.copy()
            torque = self.hardware.joint_torque_constant_nm_per_a
            native[self._torque] = (torque * current[0], torque * current[1])
        next_state = np.empty(self.state_size)
        outputs = (np.empty(2), next_state[:size], np.empty(2), np.empty(2), np.empty(2),
                   np.empty(()))
        currents, _, estimate, inertia, motor, scale = self._tick(
            theta, native, force_reference, self.gains, self.parameters, out=outputs)
        # the output low-pass, in floats (two sections, x and y each)
        pole, gain = self._pole, 1.0 - self._pole
        x1, y1, x2, y2 = state[size:].tolist()
        x1, y1 = pole * x1 + gain * estimate[0], pole * y1 + gain * estimate[1]
        x2, y2 = pole * x2 + gain * x1, pole * y2 + gain * y1
        next_state[size:] = (x1, y1, x2, y2)
        return EstimatorTickResult(currents, next_state, estimate, np.array([x2, y2]), inertia,
                                   motor, float(scale))


