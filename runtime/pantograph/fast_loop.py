"""The fault-free fast path of the Pantograph simulation: one generated C call per run.

``haptic_codegen.generated.native.pantograph.closed_loop_tick_scan`` runs every tick of a run
(encoders,
workspace guard, fused DOBC tick, DAC, amplifier, RK4 plant in LOOP_PLANT_SUBSTEPS steps,
hand-force latch) in C. It serves runs whose F_ref depends on time only, with the default
law and observer, and no injected faults;
:func:`haptic_codegen.runtime.pantograph.simulation.simulate`
(the device-object loop) is the reference it is tested against and the path for everything
else.
"""

from __future__ import annotations

import math

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_LOOP_HARDWARE as LOOP_HARDWARE
from haptic_codegen.generated.layouts import PANTOGRAPH_LOOP_STATE as LOOP_STATE
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.device.hardware.safety import FAULT_NAMES
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, SimulationResult

__all__ = ["FAST_PLANT_SUBSTEPS", "require_grasp_hand", "simulate_fast"]

FAST_PLANT_SUBSTEPS = int(pantograph.LOOP_PLANT_SUBSTEPS[0])


def require_grasp_hand(config: SimulationConfig) -> None:
    """Refuse the rigid hand on a one-call C path (its generated plant is the grasp spring).

    Raises:
        ConfigurationError: ``config.hand.model`` is not ``grasp``.
    """
    if config.hand.model != "grasp":
        raise ConfigurationError("hand.model", config.hand.model,
                                 "'grasp' on the one-call C paths (their generated plant "
                                 "holds the hand through the grasp spring); run the rigid "
                                 "hand with simulate()")


def _hardware(config: SimulationConfig) -> np.ndarray:
    safety = config.safety
    return LOOP_HARDWARE.pack(
        encoder_counts_per_turn=config.encoder.counts_per_turn, dac_step_v=config.dac.step_v,
        dac_half_range_codes=2.0 ** (config.dac.bits - 1),
        amplifier_gain_a_per_v=config.amplifier.gain_a_per_v,
        amplifier_limit_a=config.amplifier.current_limit_a,
        workspace_x_min_m=safety.workspace_x_m[0], workspace_x_max_m=safety.workspace_x_m[1],
        workspace_y_min_m=safety.workspace_y_m[0], workspace_y_max_m=safety.workspace_y_m[1],
        min_transmission_rad=math.radians(safety.min_transmission_deg),
        hand_force_limit_n=(safety.hand_force_limit_n if config.hand_trajectory is not None
                            else math.inf),
        brake_damping_nm_s_per_rad=safety.brake_damping_nm_s_per_rad)


def simulate_fast(config: SimulationConfig) -> SimulationResult:
    """Run ``config`` in one generated C call (module docstring for the scope).

    Args:
        config: The run; its law and observer must be the defaults (``inertia``,
            ``corrected``), its F_ref a function of time only, and its plant step
            T / LOOP_PLANT_SUBSTEPS.

    Returns:
        The log (the columns of the device loop that the fast path computes) and the
        counts of guard events, saturated ticks and hand-force latches.

    Raises:
        ConfigurationError: the configuration is outside the fast path's scope (another law
            or observer, another plant step, the rigid hand).
    """
    controller = config.controller
    if (controller.law, controller.observer) != ("inertia", "corrected"):
        raise ConfigurationError("controller", (controller.law, controller.observer),
                                 "('inertia', 'corrected') on the fast path; use simulate()")
    require_grasp_hand(config)
    period = controller.period_s
    if abs(config.plant_step_s * FAST_PLANT_SUBSTEPS - period) > 1e-12:
        raise ConfigurationError("plant_step_s", config.plant_step_s,
                                 f"T / {FAST_PLANT_SUBSTEPS} = {period / FAST_PLANT_SUBSTEPS} s "
                                 "on the fast path")
    p = np.array(config.parameters)
    ticks = round(config.duration_s / period)
    times = np.arange(ticks) * period
    trajectory = config.trajectory
    forces = np.array([config.force_reference(t, None) for t in times])
    sample = getattr(trajectory, "sample", None)
    hands = sample(times) if sample is not None else np.array(
        [np.concatenate([trajectory.position(t), trajectory.velocity(t)]) for t in times])
    plant, controller_state = config.initial_conditions()
    state = LOOP_STATE.pack(plant=plant, controller=controller_state, latched=0.0)
    final, felt, estimate, inertia, currents, position, flags = pantograph.closed_loop_tick_scan(
        ticks, state, forces, hands, config.environment(), controller.gains(),
        _hardware(config), p)
    log = RunLog(ticks)
    for name, unit, values in (
        ("time", "s", times), ("position", "m", position), ("force_reference", "N", forces),
        ("felt_force", "N", felt), ("force_estimate", "N", estimate),
        ("inertia_force", "N", inertia), ("currents", "A", currents),
        ("rendering", "1", flags[:, 0]),
    ):
        log.add(name, unit, 1 if values.ndim == 1 else values.shape[1])[...] = values
    log.metadata.update({"rate_hz": controller.rate_hz, "law": controller.law,
                         "observer": controller.observer, "path": "fast (closed_loop_tick_scan)",
                         "plant_step_s": config.plant_step_s, "final_state": final.tolist()})
    rendering = flags[:, 0] > 0.5
    entries = int(np.count_nonzero(rendering[:-1] & ~rendering[1:])) + int(not rendering[0])
    counts = dict.fromkeys(FAULT_NAMES, 0)  # no injected faults on this path
    counts.update({"hand_force_limit": int(flags[-1, 2] > 0.5),
                   "workspace": entries if not flags[-1, 2] > 0.5 else entries - 1,
                   "current_saturation": int(np.count_nonzero(flags[:, 1] > 0.5))})
    return SimulationResult(log, counts, False)
