"""The model-based state and force estimator (EKF) on the simulated Pantograph.

See docs/models.md#estimator. The generated ``closed_loop_estimator_<force_model>_scan`` runs
a whole fault-free run in one C call: encoders, workspace guard, the fused EKF tick with the
``inertia`` law, DAC, amplifier and the RK4 plant with the hand (as
:mod:`haptic_codegen.runtime.pantograph.fast_loop` does for the DOBC tick).

Every covariance is derived from the hardware (:meth:`EstimatorConfig.gains`):

* R = delta^2 / 12 per joint, delta = 2 pi / counts per turn (the encoder's step, uniform);
* torque noise (epsilon K_t |I|)^2 + (K_t Delta_I)^2 / 12, epsilon the torque-constant
  tolerance, Delta_I = amplifier gain x DAC step (one code of the 16-bit DAC);
* the force model's intensity q = A^2 omega_h^3 (N^2/s^3, integrated random walk) or
  A^2 omega_h (N^2/s, random walk), omega_h = 2 pi f_h: a force of amplitude A = 0.5 N
  varying within the hand's bandwidth f_h = 5 Hz (the fastest motion of the sweep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_ESTIMATOR_GAINS as GAINS
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.pantograph.fast_loop import FAST_PLANT_SUBSTEPS, _hardware
from haptic_codegen.runtime.pantograph.hardware.safety import FAULT_NAMES
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, SimulationResult

__all__ = ["FORCE_MODELS", "EstimatorConfig", "simulate_estimator"]

FORCE_MODELS: tuple[str, ...] = pantograph.ESTIMATOR_FORCE_MODELS


@dataclass(frozen=True)
class EstimatorConfig:
    """Settings of the EKF estimator and its ``inertia`` law (docs/models.md#estimator).

    Attributes:
        force_model: ``random_walk`` (default: f' white) or ``integrated`` (f'' white, a
            force and its rate as states; on the Nano17 clamp at f_c = 14 Hz it keeps a
            quantisation limit cycle of up to 10 mN standard deviation, the random walk one
            of up to 2.2 mN).
        torque_constant_tolerance: epsilon, relative K_t uncertainty [1] (0.05: the motor's
            catalogue value is a nominal one; an assumption, not a measured spread).
        force_amplitude_n: A of the force model's intensity [N].
        hand_bandwidth_hz: f_h of the force model's intensity [Hz].
        compensation_cutoff_hz: f_c of the filter H of the law [Hz]; bounded by the
            stability of experiment A on the Nano17 clamp (docs/models.md#estimator). At
            1 kHz with the ``random_walk`` model the clamp keeps a bounded quantisation
            limit cycle of 2.2 mN (standard deviation) at 14 Hz, 4.6 mN at 18 Hz (the
            setting that meets both transparency targets) and 11.5 mN at 20 Hz; with the
            ``integrated`` model 14 Hz is stable, 16 Hz oscillates (6-8 mN) and 18 Hz and
            above diverge.
        compensation_damping: zeta of H [1].
        compensation_lead_periods: T_d of H in control periods (1: the law's force is the
            inertia force of the last period and acts over the next one).
    """

    force_model: str = "random_walk"
    torque_constant_tolerance: float = 0.05
    force_amplitude_n: float = 0.5
    hand_bandwidth_hz: float = 5.0
    compensation_cutoff_hz: float = 14.0
    compensation_damping: float = 0.7
    compensation_lead_periods: float = 1.0

    def __post_init__(self) -> None:
        """Reject an unknown force model and out-of-range values, naming the field."""
        if self.force_model not in FORCE_MODELS:
            raise ConfigurationError("force_model", self.force_model, f"one of {FORCE_MODELS}")
        for name in ("torque_constant_tolerance", "compensation_lead_periods"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(name, value, "a finite number >= 0")
        for name in ("force_amplitude_n", "hand_bandwidth_hz", "compensation_cutoff_hz",
                     "compensation_damping"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite number > 0")

    def force_noise_intensity(self) -> float:
        """Q [N^2/s^3 integrated, N^2/s random walk] (module docstring)."""
        omega = 2.0 * math.pi * self.hand_bandwidth_hz
        power = 3 if self.force_model == "integrated" else 1
        return self.force_amplitude_n**2 * omega**power

    def gains(self, config: SimulationConfig) -> np.ndarray:
        """The gains vector (layout ``PANTOGRAPH_ESTIMATOR_GAINS``) for the hardware of a run.

        Raises:
            ConfigurationError: f_c at or above the Nyquist rate of the control rate.
        """
        controller = config.controller
        if self.compensation_cutoff_hz >= 0.5 * controller.rate_hz:
            raise ConfigurationError("compensation_cutoff_hz", self.compensation_cutoff_hz,
                                     f"below the Nyquist rate {0.5 * controller.rate_hz} Hz")
        return GAINS.pack(
            control_period_s=controller.period_s,
            encoder_step=2.0 * math.pi / config.encoder.counts_per_turn,
            torque_constant_nm_per_a=controller.torque_constant_nm_per_a,
            current_limit_a=controller.current_limit_a,
            torque_constant_tolerance=self.torque_constant_tolerance,
            current_resolution_a=config.amplifier.gain_a_per_v * config.dac.step_v,
            force_noise_intensity=self.force_noise_intensity(),
            compensation_cutoff_hz=self.compensation_cutoff_hz,
            compensation_damping=self.compensation_damping,
            compensation_lead_s=self.compensation_lead_periods * controller.period_s)


def simulate_estimator(config: SimulationConfig,
                       estimator: EstimatorConfig | None = None) -> SimulationResult:
    """Run ``config`` with the EKF and its ``inertia`` law in one generated C call.

    Args:
        config: The run (its controller gives the rate, K_t and I_max; its law and observer
            are not used); F_ref a function of time only; plant step T / LOOP_PLANT_SUBSTEPS.
        estimator: The estimator (defaults of :class:`EstimatorConfig`).

    Returns:
        The log (time, position, force_reference, felt_force, force_estimate,
        inertia_force, currents, rendering, and contact_force: the force the handle exerts
        on the Nano17 clamp, its spring-damper on the true position, velocity by central
        differences; zero without the clamp) and the guard, saturation and latch counts.

    Raises:
        ConfigurationError: a plant step other than T / LOOP_PLANT_SUBSTEPS.
    """
    estimator = estimator or EstimatorConfig()
    controller = config.controller
    period = controller.period_s
    if abs(config.plant_step_s * FAST_PLANT_SUBSTEPS - period) > 1e-12:
        raise ConfigurationError("plant_step_s", config.plant_step_s,
                                 f"T / {FAST_PLANT_SUBSTEPS} = {period / FAST_PLANT_SUBSTEPS} s "
                                 "for the estimator's closed loop")
    gains = estimator.gains(config)
    ticks = round(config.duration_s / period)
    times = np.arange(ticks) * period
    forces = np.array([config.force_reference(t, None) for t in times])
    trajectory = config.trajectory
    sample = getattr(trajectory, "sample", None)
    hands = sample(times) if sample is not None else np.array(
        [np.concatenate([trajectory.position(t), trajectory.velocity(t)]) for t in times])
    plant, controller_state = config.initial_conditions()
    initial = getattr(pantograph, f"estimator_initial_state_{estimator.force_model}")
    state = np.concatenate([plant, initial(controller_state[0:2], gains), [0.0]])
    scan = getattr(pantograph, f"closed_loop_estimator_{estimator.force_model}_scan")
    environment = config.environment()
    # no hand: no force latch (the C API takes finite inputs only, so the largest double)
    hardware = np.nan_to_num(_hardware(config), posinf=np.finfo(np.float64).max)
    final, felt, estimate, inertia, currents, position, flags = scan(
        ticks, state, forces, hands, environment, gains, hardware,
        np.array(config.parameters))
    log = RunLog(ticks)
    sensor = config.force_sensor
    anchor = np.array(config.start_position_m)
    velocity = np.gradient(position, period, axis=0) if ticks > 1 else np.zeros_like(position)
    contact_force = ((sensor.stiffness_n_per_m * (position - anchor)
                      + sensor.damping_n_s_per_m * velocity) if config.sensor_contact
                     else np.zeros_like(position))
    for name, unit, values in (
        ("time", "s", times), ("position", "m", position), ("force_reference", "N", forces),
        ("felt_force", "N", felt), ("force_estimate", "N", estimate),
        ("inertia_force", "N", inertia), ("currents", "A", currents),
        ("rendering", "1", flags[:, 0]), ("contact_force", "N", contact_force),
    ):
        log.add(name, unit, 1 if values.ndim == 1 else values.shape[1])[...] = values
    log.metadata.update({"rate_hz": controller.rate_hz, "law": "inertia",
                         "observer": f"ekf_{estimator.force_model}",
                         "path": f"closed_loop_estimator_{estimator.force_model}_scan",
                         "plant_step_s": config.plant_step_s, "final_state": final.tolist()})
    rendering = flags[:, 0] > 0.5
    entries = int(np.count_nonzero(rendering[:-1] & ~rendering[1:])) + int(not rendering[0])
    counts = dict.fromkeys(FAULT_NAMES, 0)
    counts.update({"hand_force_limit": int(flags[-1, 2] > 0.5),
                   "workspace": entries if not flags[-1, 2] > 0.5 else entries - 1,
                   "current_saturation": int(np.count_nonzero(flags[:, 1] > 0.5))})
    return SimulationResult(log, counts, False)
