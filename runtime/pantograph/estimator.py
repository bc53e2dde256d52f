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

import numpy as np

from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.device.hardware.safety import FAULT_NAMES
from haptic_codegen.runtime.pantograph.ekf import FORCE_MODELS, EstimatorConfig
from haptic_codegen.runtime.pantograph.fast_loop import (
    FAST_PLANT_SUBSTEPS,
    _hardware,
    require_grasp_hand,
)
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, SimulationResult

__all__ = ["FORCE_MODELS", "EstimatorConfig", "simulate_estimator"]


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
        ConfigurationError: passivity other than ``off`` (the scan runs the tick without
            the layer), a plant step other than T / LOOP_PLANT_SUBSTEPS, or the rigid
            hand (run it with :func:`~haptic_codegen.runtime.pantograph.simulation.simulate`
            and ``SimulationConfig.estimator``).
    """
    estimator = estimator or EstimatorConfig()
    if estimator.passivity != "off":
        raise ConfigurationError("passivity", estimator.passivity,
                                 "'off' for the whole-run scan; run the passive tick with "
                                 "simulate() and SimulationConfig.estimator")
    controller = config.controller
    require_grasp_hand(config)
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
