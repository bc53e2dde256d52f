"""Joint-space tracking of an excitation on the simulated Pantograph, logged.

docs/identification.md#excitation. Each control tick: the encoders read the joint angles
(counts), a computed-torque feedforward of the MODEL (``SimulationConfig.parameters``) plus
a PD on the measured angles and a filtered difference of them gives the motor torque, the
current command tau / K_t is clipped at the current limit, the 16-bit DAC and the amplifier
turn it into the winding current (the current monitor's reading, logged), and the generated
plant steps the TRUE device (``SimulationConfig.true_parameters``) with the operator's hand
disengaged. The log holds what a real experiment records: the measured angles and the
measured currents (and, for the tests, the true angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_PLANT_STATE as PLANT_STATE
from haptic_codegen.generated.native import pantograph, pantograph_identification
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.device.hardware.drive import (
    CurrentAmplifier,
    Dac,
    Encoder,
    Motor,
    counts_to_angle,
)
from haptic_codegen.runtime.identification.excitation import FourierTrajectory
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig

__all__ = ["TrackingGains", "track_excitation"]


@dataclass(frozen=True)
class TrackingGains:
    """The joint PD of the excitation run.

    Attributes:
        stiffness_nm_per_rad: K_p [N m/rad].
        damping_nm_s_per_rad: K_d [N m s/rad].
        velocity_cutoff_hz: First-order low-pass of the differenced encoder angles [Hz].
    """

    stiffness_nm_per_rad: float = 1.0
    damping_nm_s_per_rad: float = 0.01
    velocity_cutoff_hz: float = 100.0

    def __post_init__(self) -> None:
        """Refuse negative gains and a non-positive cut-off."""
        for name in ("stiffness_nm_per_rad", "damping_nm_s_per_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigurationError(name, value, "a finite gain >= 0")
        if not (math.isfinite(self.velocity_cutoff_hz) and self.velocity_cutoff_hz > 0):
            raise ConfigurationError("velocity_cutoff_hz", self.velocity_cutoff_hz,
                                     "a finite frequency > 0 Hz")


def _new_log(rows: int) -> RunLog:
    log = RunLog(rows)
    for name, unit in (("time", "s"), ("theta_reference", "rad"), ("theta_measured", "rad"),
                       ("theta", "rad"), ("currents", "A"), ("motor_current", "A")):
        log.add(name, unit, 1 if name == "time" else 2)
    return log


def track_excitation(config: SimulationConfig, trajectory: FourierTrajectory, periods: int = 4,
                     gains: TrackingGains | None = None) -> RunLog:
    """Run the excitation for ``periods`` periods on the simulated device (module docstring).

    Args:
        config: The device: its hardware (encoder, DAC, amplifier, motor), rate, plant step,
            the model's ``parameters`` (feedforward) and the TRUE ``plant_parameters``.
        trajectory: The excitation in joint space.
        periods: Whole periods to run (>= 1).
        gains: The PD; default :class:`TrackingGains`.

    Returns:
        The log, one row per tick: time [s], theta_reference, theta_measured (encoders),
        theta (true) [rad], currents (commanded) and motor_current (measured) [A]; metadata
        with the rate, K_t, the trajectory and the count of clipped ticks.
    """
    if not (isinstance(periods, int) and periods >= 1):
        raise ConfigurationError("periods", periods, "an integer >= 1")
    gains = gains or TrackingGains()
    model, true = np.array(config.parameters), np.array(config.true_parameters)
    period, controller = config.controller.period_s, config.controller
    ticks = round(periods * trajectory.period_s / period)
    encoders = (Encoder(config.encoder), Encoder(config.encoder))
    dacs, amplifiers = (Dac(config.dac), Dac(config.dac)), (
        CurrentAmplifier(config.amplifier), CurrentAmplifier(config.amplifier))
    motors = (Motor(config.motor), Motor(config.motor))
    environment = config.environment()
    environment[0] = 0.0  # hand_engaged: nobody holds the handle
    theta0, rate0, _ = trajectory.evaluate(np.array([0.0]))
    position = pantograph.forward_kinematics(theta0[0], true)
    plant = PLANT_STATE.pack(theta=theta0[0], thetadot=rate0[0], hand_position=position,
                             hand_velocity=np.zeros(2))
    base = pantograph_identification.base_parameters(model)
    smoothing = 1.0 - math.exp(-2.0 * math.pi * gains.velocity_cutoff_hz * period)
    log, alpha = _new_log(ticks), config.amplifier.gain_a_per_v
    reference, reference_rate, reference_acceleration = trajectory.evaluate(
        np.arange(ticks) * period)
    previous, velocity, clipped = theta0[0].copy(), rate0[0].copy(), 0
    torque_constant = controller.torque_constant_nm_per_a
    for k in range(ticks):
        time = k * period
        theta = np.array([counts_to_angle(encoders[j].read(plant[j], time).value, config.encoder)
                          for j in range(2)])
        velocity += smoothing * ((theta - previous) / period - velocity)
        previous = theta
        feedforward = pantograph_identification.regressor(
            reference[k], reference_rate[k], reference_acceleration[k], model) @ base
        torque = (feedforward + gains.stiffness_nm_per_rad * (reference[k] - theta)
                  + gains.damping_nm_s_per_rad * (reference_rate[k] - velocity))
        commanded = torque / torque_constant
        limit = controller.current_limit_a
        clipped += int(np.any(np.abs(commanded) > limit))
        commanded = np.clip(commanded, -limit, limit)
        measured = np.array([amplifiers[j].write(dacs[j].write(commanded[j] / alpha, time).value,
                                                 time).value for j in range(2)])
        motor_torque = np.array([motors[j].write(float(measured[j]), time).value
                                 for j in range(2)])
        log["time"][k] = time
        log["theta_reference"][k] = reference[k]
        log["theta_measured"][k] = theta
        log["theta"][k] = plant[PLANT_STATE.slice("theta")]
        log["currents"][k] = commanded
        log["motor_current"][k] = measured
        plant, _, _ = pantograph.plant_step_repeat(
            config.substeps, plant, motor_torque, np.concatenate([position, np.zeros(2)]),
            environment, config.plant_step_s, true)
    log.metadata.update({"rate_hz": controller.rate_hz,
                         "torque_constant_nm_per_a": torque_constant,
                         "current_limit_a": controller.current_limit_a,
                         "clipped_ticks": clipped, "system": "pantograph",
                         "trajectory": trajectory.as_dict(),
                         "model_parameters": model.tolist()})
    return log
