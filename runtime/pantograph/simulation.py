"""The closed-loop simulation of the Pantograph: devices, controller, plant, safety, log.

One control tick at T (docs/hardware.md#pantograph, paper P Fig. 5): the encoders read the joint
angles (counts),
the watchdog and the workspace guard check them, the fused generated control tick computes
the currents, the DAC (16 bit) and the current amplifier turn them into motor currents, and
the plant (generated RK4 of the device and the operator's hand; with the rigid hand, the RK4
of :mod:`haptic_codegen.runtime.pantograph.hardware.rigid_hand`) advances T in fixed substeps.
With ``SimulationConfig.estimator`` the per-tick EKF
(:class:`~haptic_codegen.runtime.pantograph.ekf.Estimator`) replaces the DOBC: it runs on every
tick with usable encoders, rendering or not, fed the current the monitor measured (zero
where the drive was cut), so a fault or a clip does not desynchronise it.
Every tick is logged in the run-log format of :mod:`haptic_codegen.runtime.core.log`, with the TRUE
hand-handle
force beside the observer's estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_CONTROL_STATE as CONTROL_STATE
from haptic_codegen.generated.layouts import PANTOGRAPH_PARAMETERS as PARAMETERS
from haptic_codegen.generated.layouts import PANTOGRAPH_PLANT_ENVIRONMENT as PLANT_ENVIRONMENT
from haptic_codegen.generated.layouts import PANTOGRAPH_PLANT_STATE as PLANT_STATE
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.errors import ConfigurationError, DomainError
from haptic_codegen.runtime.core.faults import FaultSchedule
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.device.hardware.drive import (
    CurrentAmplifier,
    CurrentAmplifierConfig,
    Dac,
    DacConfig,
    Encoder,
    EncoderConfig,
    Motor,
    MotorConfig,
    counts_to_angle,
)
from haptic_codegen.runtime.device.hardware.force_sensor import ForceSensor, ForceSensorConfig
from haptic_codegen.runtime.device.hardware.hand import HandConfig, HandTrajectory, Stationary
from haptic_codegen.runtime.device.hardware.safety import SafetyConfig, Watchdog
from haptic_codegen.runtime.pantograph.controller import Controller, ControllerConfig, initial_state
from haptic_codegen.runtime.pantograph.ekf import (
    Estimator,
    EstimatorConfig,
    EstimatorTickResult,
    LoopEstimator,
)
from haptic_codegen.runtime.pantograph.hardware.description import PantographHardware
from haptic_codegen.runtime.pantograph.hardware.rigid_hand import rigid_hand_step_repeat

__all__ = ["DeviceFaults", "SimulationConfig", "SimulationResult", "simulate"]

#: F_ref(time [s], measured E (2,) [m] or None) -> (2,) [N] in the base frame.
ForceProfile = Callable[[float, np.ndarray | None], np.ndarray]


def _zero_force(_: float, __: np.ndarray | None) -> np.ndarray:
    return np.zeros(2)


@dataclass(frozen=True)
class DeviceFaults:
    """Fault schedules per device (docs/hardware.md#safety), each optional.

    ``dac`` and ``amplifier`` are the channels of joint 1, ``dac5`` and ``amplifier5`` those
    of joint 5.
    """

    encoder1: FaultSchedule | None = None
    encoder5: FaultSchedule | None = None
    dac: FaultSchedule | None = None
    amplifier: FaultSchedule | None = None
    force_sensor: FaultSchedule | None = None
    dac5: FaultSchedule | None = None
    amplifier5: FaultSchedule | None = None


@dataclass(frozen=True)
class SimulationConfig:
    """One closed-loop run (SI units).

    Attributes:
        duration_s: Simulated time [s].
        start_position_m: Initial E in the base frame, (2,) [m]; the device starts at rest.
        controller: Controller settings (law, observer, rate, gains).
        force_reference: F_ref(t, measured E) in the base frame, (2,) [N].
        hand_trajectory: Reference of the operator's hand, or None for no operator.
        hand: Hand model parameters (``hand.model``: the grasp spring or the rigid hand).
        sensor_contact: True to clamp the handle to the Nano17 at the start position.
        plant_step_s: RK4 step of the plant [s] (a divisor of the control period).
        parameters: Pantograph parameter vector (18,).
        encoder, dac, amplifier, motor, force_sensor: Device configurations
        (docs/hardware.md#pantograph).
        safety: Watchdog and guard limits.
        stop_outside_workspace: End the run when E leaves the workspace rectangle.
        watchdog_reset_s: When to reset a latched watchdog (an operator's reset), or None.
        estimator: The per-tick EKF and its ``inertia`` law instead of the DOBC of
            ``controller`` (whose rate, K_t and current limit it keeps), or None.
        plant_parameters: The TRUE device's parameter vector (18,) where it differs from the
            model's ``parameters`` (which the controller and the estimator keep): used by
            the plant steps and the true kinematics only; None for the model's.
    """

    duration_s: float
    start_position_m: tuple[float, float] = (-0.0125, 0.080)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    force_reference: ForceProfile = _zero_force
    hand_trajectory: HandTrajectory | None = None
    hand: HandConfig = field(default_factory=HandConfig)
    sensor_contact: bool = False
    plant_step_s: float = 50e-6
    parameters: tuple[float, ...] = tuple(pantograph.DEFAULT_PARAMETERS.tolist())
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    dac: DacConfig = field(default_factory=DacConfig)
    amplifier: CurrentAmplifierConfig = field(default_factory=CurrentAmplifierConfig)
    motor: MotorConfig = field(default_factory=MotorConfig)
    force_sensor: ForceSensorConfig = field(default_factory=ForceSensorConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    stop_outside_workspace: bool = False
    watchdog_reset_s: float | None = None
    estimator: EstimatorConfig | None = None
    plant_parameters: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        """Reject parameters, a duration, plant step or start pose that cannot run.

        The parameter vector is checked field by field (layout ``pantograph.parameters``:
        positive lengths, masses and inertias, centres of mass on their links) before the
        start pose, so a bad parameter is named as such.
        """
        PARAMETERS.validate(np.asarray(self.parameters, dtype=np.float64))
        if self.hand_trajectory is not None:
            shape = np.shape(self.hand_trajectory.position(0.0))
            if shape != (2,):
                raise ConfigurationError(
                    "hand_trajectory", f"a trajectory of shape {shape}",
                    "a trajectory in the Pantograph's plane: positions of shape (2,), x and y")
        PARAMETERS.validate(np.asarray(self.true_parameters, dtype=np.float64))
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigurationError("duration_s", self.duration_s, "a finite time > 0 s")
        ratio = self.controller.period_s / self.plant_step_s
        if not (self.plant_step_s > 0 and abs(ratio - round(ratio)) < 1e-9 and ratio >= 1):
            raise ConfigurationError(
                "plant_step_s", self.plant_step_s,
                f"a divisor of the control period {self.controller.period_s} s")
        try:
            pantograph.inverse_kinematics(np.array(self.start_position_m),
                                          np.array(self.parameters))
        except DomainError as error:
            raise ConfigurationError(
                "start_position_m", self.start_position_m,
                "a position where the chain with these link lengths can be assembled (home "
                "is (-0.0125, 0.080) m)") from error

    @property
    def true_parameters(self) -> tuple[float, ...]:
        """The device's parameters: ``plant_parameters``, else the model's."""
        return self.parameters if self.plant_parameters is None else self.plant_parameters

    @property
    def substeps(self) -> int:
        """Plant substeps per control period."""
        return round(self.controller.period_s / self.plant_step_s)

    @property
    def trajectory(self) -> HandTrajectory:
        """The hand's reference: the configured one, or the start position held still."""
        return self.hand_trajectory or Stationary(np.array(self.start_position_m))

    def initial_conditions(self) -> tuple[np.ndarray, np.ndarray]:
        """The plant state (8,) and the controller state (16,) at t = 0.

        The device starts at ``start_position_m``; the operator grasps the handle moving with
        it, so the device starts at the hand's velocity, and the controller's velocity
        estimate at that true rate.
        """
        p = np.array(self.true_parameters)
        theta = pantograph.inverse_kinematics(np.array(self.start_position_m), p)
        trajectory = self.trajectory
        hand, hand_velocity = trajectory.position(0.0), trajectory.velocity(0.0)
        thetadot = (np.linalg.solve(pantograph.jacobian(theta, p), hand_velocity)
                    if self.hand_trajectory is not None else np.zeros(2))
        controller = initial_state(theta)
        controller[CONTROL_STATE.slice("thetadot_estimate")] = thetadot
        plant = PLANT_STATE.pack(theta=theta, thetadot=thetadot, hand_position=hand,
                                 hand_velocity=hand_velocity)
        return plant, controller

    def hardware_description(self) -> PantographHardware:
        """The hardware of this run as the estimator sees it (direct drive, gear 1)."""
        controller = self.controller
        return PantographHardware(
            torque_constant_nm_per_a=controller.torque_constant_nm_per_a, gear_ratio=1.0,
            counts_per_turn=self.encoder.counts_per_turn, rate_hz=controller.rate_hz,
            current_limit_a=controller.current_limit_a,
            current_resolution_a=self.amplifier.gain_a_per_v * self.dac.step_v)

    def environment(self) -> np.ndarray:
        """The (14,) environment vector of the generated plant step."""
        hand, sensor, motor = self.hand, self.force_sensor, self.motor
        anchor = self.start_position_m
        return PLANT_ENVIRONMENT.pack(
            hand_engaged=0.0 if self.hand_trajectory is None else 1.0,
            hand_mass_kg=hand.mass_kg, hand_stiffness_n_per_m=hand.stiffness_n_per_m,
            hand_damping_n_s_per_m=hand.damping_n_s_per_m,
            grasp_stiffness_n_per_m=hand.grasp_stiffness_n_per_m,
            grasp_damping_n_s_per_m=hand.grasp_damping_n_s_per_m,
            sensor_engaged=1.0 if self.sensor_contact else 0.0,
            sensor_stiffness_n_per_m=sensor.stiffness_n_per_m,
            sensor_damping_n_s_per_m=sensor.damping_n_s_per_m,
            sensor_anchor_x_m=anchor[0], sensor_anchor_y_m=anchor[1],
            viscous_friction_nm_s_per_rad=motor.viscous_friction_nm_s_per_rad,
            coulomb_friction_nm=motor.coulomb_friction_nm,
            friction_velocity_scale_rad_s=motor.friction_velocity_scale_rad_s)


@dataclass(frozen=True)
class SimulationResult:
    """The log and the fault counts of a run.

    Attributes:
        log: One row per control tick run (fewer than planned when the run ended early).
        fault_counts: Fault kind -> events (``safety.FAULT_NAMES``).
        stopped_early: Whether the run ended before its duration.
        stop_cause: Why it ended early (a fault kind or ``"outside_workspace"``), else None.
        fault_times: Fault kind -> time of its first event [s].
        latched: The fault the watchdog is latched on at the end, or None.
    """

    log: RunLog
    fault_counts: dict[str, int]
    stopped_early: bool
    stop_cause: str | None = None
    fault_times: dict[str, float] = field(default_factory=dict)
    latched: str | None = None


def _new_log(rows: int, estimator: bool) -> RunLog:
    log = RunLog(rows)
    extra = ((("force_estimate_filtered", "N", 2), ("thetadot", "rad/s", 2),
              ("thetadot_estimate", "rad/s", 2)) if estimator else ())
    for name, unit, width in (*extra,
        ("time", "s", 1), ("theta", "rad", 2), ("theta_measured", "rad", 2),
        ("position", "m", 2), ("force_reference", "N", 2), ("felt_force", "N", 2),
        ("force_estimate", "N", 2), ("inertia_force", "N", 2), ("motor_force", "N", 2),
        ("currents", "A", 2), ("motor_current", "A", 2), ("sensor_reading", "N", 2),
        ("rendering", "1", 1), ("braking", "1", 1),
    ):
        log.add(name, unit, width)
    return log


def _drive(dacs: tuple[Dac, Dac], amplifiers: tuple[CurrentAmplifier, CurrentAmplifier],
           motors: tuple[Motor, Motor], commanded: np.ndarray, alpha: float,
           watchdog: Watchdog, time: float) -> tuple[np.ndarray, np.ndarray]:
    """DAC -> amplifier -> current monitor -> motors; (torques (2,) [N m], currents [A]).

    The monitor sees the measured currents before they reach the windings: on any fault it
    cuts both motors (zero current, hence zero torque) the same tick.
    """
    dac = tuple(dacs[j].write(commanded[j] / alpha, time) for j in range(2))
    amplifier = tuple(amplifiers[j].write(dac[j].value, time) for j in range(2))
    measured = np.array([sample.value for sample in amplifier])
    if not watchdog.check_drive(dac, amplifier, commanded, time):
        measured = np.zeros(2)
    torque = np.array([motors[j].write(float(measured[j]), time).value for j in range(2)])
    return torque, measured


def simulate(config: SimulationConfig, faults: DeviceFaults | None = None,
             progress: Callable[[int, int], None] | None = None) -> SimulationResult:
    """Run the closed loop (module docstring) and log every control tick.

    Never raises for what happens during the run: a fault leaves the device safe and is
    counted; a pose where the chain cannot be assembled ends the run with that cause and
    the log so far.

    Args:
        config: The run.
        faults: Fault schedules of the devices (docs/hardware.md#safety), or None.
        progress: Called as progress(done_ticks, total_ticks) every 1000 ticks.

    Returns:
        The log (one row per tick), the fault counts, and whether (and why) the run stopped
        early.
    """
    faults = faults or DeviceFaults()
    p, true_p = np.array(config.parameters), np.array(config.true_parameters)
    period = config.controller.period_s
    ticks = round(config.duration_s / period)
    encoders = (Encoder(config.encoder, faults.encoder1), Encoder(config.encoder, faults.encoder5))
    dacs = (Dac(config.dac, faults.dac), Dac(config.dac, faults.dac5))
    amplifiers = (CurrentAmplifier(config.amplifier, faults.amplifier),
                  CurrentAmplifier(config.amplifier, faults.amplifier5))
    motors = (Motor(config.motor), Motor(config.motor))
    sensor = ForceSensor(config.force_sensor, faults.force_sensor)
    trajectory = config.trajectory
    controller = Controller(config.controller, p)
    plant_steps = (rigid_hand_step_repeat if config.hand.model == "rigid"
                   else pantograph.plant_step_repeat)
    watchdog = Watchdog(config.safety, period, config.encoder.counts_per_turn,
                        config.controller.current_limit_a)
    environment, substeps, step = config.environment(), config.substeps, config.plant_step_s
    plant, state = config.initial_conditions()
    tracker = (None if config.estimator is None else LoopEstimator(
        Estimator(config.estimator, config.hardware_description(), p),
        plant[PLANT_STATE.slice("theta")], state[CONTROL_STATE.slice("thetadot_estimate")]))
    log = _new_log(ticks, tracker is not None)
    alpha = config.amplifier.gain_a_per_v
    hand_force = sensor_force = np.zeros(2)
    stop_cause: str | None = None
    theta_previous = plant[PLANT_STATE.slice("theta")].copy()
    for k in range(ticks):
        time = k * period
        watchdog.time_s = time
        samples = (encoders[0].read(plant[0], time), encoders[1].read(plant[1], time))
        theta = np.array([counts_to_angle(s.value, config.encoder) for s in samples])
        reset = config.watchdog_reset_s
        if reset is not None and abs(time - reset) < 0.5 * period:
            watchdog.reset()
            if tracker is None:  # observer reset after the fault (docs/hardware.md#safety)
                state = initial_state(theta)
        usable = watchdog.check_encoders(samples, time)
        position = transmission = None
        if usable:
            try:
                position = pantograph.forward_kinematics(theta, p)
                transmission = pantograph.transmission_angles(theta, p)
            except DomainError:
                position = None
        inside = watchdog.check_workspace(position, transmission) if usable else False
        force_reference = np.asarray(config.force_reference(time, position), dtype=float)
        finite_reference = watchdog.check_reference(force_reference)
        rendering = usable and inside and finite_reference and watchdog.latched is None
        braking = usable and not inside and watchdog.latched is None
        estimated: EstimatorTickResult | None = None
        if tracker is not None and not watchdog.readings_plausible:
            tracker.miss()  # restart at the next plausible reading
        elif tracker is not None:  # in step, rendering or not
            estimated = tracker.tick(theta, time, force_reference if finite_reference
                                     else np.zeros(2))
            rendering = rendering and estimated is not None
            if estimated is not None:
                log["force_estimate"][k] = estimated.force_estimate
                log["force_estimate_filtered"][k] = estimated.filtered_force
                log["thetadot_estimate"][k] = estimated.state[tracker.rates]
        if rendering:
            result = estimated or controller.tick(theta, state, force_reference)
            currents = result.currents
            if tracker is None:
                state = result.state
                log["force_estimate"][k] = result.force_estimate
            watchdog.note_saturation(result.saturation_scale)
            log["inertia_force"][k] = result.inertia_force
            log["motor_force"][k] = result.motor_force
        else:  # safe state; the observer restarts from rest when force resumes
            currents = (watchdog.brake_currents(theta, theta_previous,
                                                config.controller.torque_constant_nm_per_a)
                        if braking else np.zeros(2))
            if usable and tracker is None:
                state = initial_state(theta)
        if usable:
            theta_previous = theta
        torque, measured = _drive(dacs, amplifiers, motors, currents, alpha, watchdog, time)
        if tracker is not None:
            tracker.measured = measured
        try:
            plant, hand_force, sensor_force = plant_steps(
                substeps, plant, torque, np.concatenate([trajectory.position(time),
                                                          trajectory.velocity(time)]),
                environment, step, true_p)
            true_position = pantograph.forward_kinematics(plant[PLANT_STATE.slice("theta")],
                                                          true_p)
        except DomainError:
            watchdog.note_unassemblable()
            stop_cause = "chain_unassemblable"
            log.truncate(k)
            break
        if config.hand_trajectory is not None:
            watchdog.check_hand_force(hand_force)
        log["time"][k] = time
        log["theta"][k] = plant[PLANT_STATE.slice("theta")]
        log["theta_measured"][k] = theta
        if tracker is not None:
            log["thetadot"][k] = plant[PLANT_STATE.slice("thetadot")]
        log["position"][k] = true_position
        log["force_reference"][k] = force_reference
        log["felt_force"][k] = hand_force
        log["currents"][k] = currents
        log["motor_current"][k] = measured
        log["rendering"][k] = float(rendering)
        log["braking"][k] = float(braking)
        if config.sensor_contact:
            reading = sensor.sample(-sensor_force, time)
            watchdog.check_force_sensor(reading, time)
            log["sensor_reading"][k] = reading.value
        if progress is not None and k % 1000 == 0:
            progress(k, ticks)
        if config.stop_outside_workspace and not inside and k > 0:
            stop_cause = "outside_workspace"
            log.truncate(k + 1)
            break
    estimator = config.estimator
    log.metadata.update({"rate_hz": config.controller.rate_hz,
                         "law": config.controller.law if estimator is None else "inertia",
                         "observer": (config.controller.observer if estimator is None
                                      else f"ekf_{estimator.force_model}"),
                         "hand_model": config.hand.model,
                         "torque_feedback": None if estimator is None
                         else estimator.torque_feedback,
                         "plant_step_s": config.plant_step_s,
                         "observer_gain_radps": config.controller.observer_gain_radps,
                         "stop_cause": stop_cause})
    return SimulationResult(log, dict(watchdog.counts), stop_cause is not None, stop_cause,
                            dict(watchdog.first_seen_s), watchdog.latched)
