"""The EKF estimator tick beside the DOBC tick, and their closed loops (one run, side by side).

``python -m bench.estimator_tick`` prints the per-call time of the native fused ticks
(``control_tick``, today's default, and ``estimator_tick_inertia_<force_model>``) and the
simulated seconds per wall second of the one-call closed loops
(``closed_loop_tick_scan`` and ``closed_loop_estimator_<force_model>_scan``) on a 3 s,
2 Hz force-feeling run at 1 kHz.
"""

from __future__ import annotations

import time

import numpy as np

from bench.timing import per_call_ns
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.pantograph.controller import ControllerConfig, initial_state
from haptic_codegen.runtime.pantograph.estimator import EstimatorConfig, simulate_estimator
from haptic_codegen.runtime.pantograph.fast_loop import simulate_fast
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig

__all__ = ["measure"]

_HOME = (-0.0125, 0.080)


def _config() -> SimulationConfig:
    return SimulationConfig(
        duration_s=3.0, start_position_m=_HOME, controller=ControllerConfig(),
        plant_step_s=2.5e-4,
        hand_trajectory=Sinusoid(np.array(_HOME), np.array([0.02, 0.0]), 2.0),
        force_reference=lambda _t, _e: np.array([0.05, 0.0]))


def measure() -> dict[str, list[dict[str, object]]]:
    """Per-call tick times [us] and closed-loop real-time factors, measured in one run."""
    p = pantograph.DEFAULT_PARAMETERS
    theta = pantograph.inverse_kinematics(np.array(_HOME), p)
    config = _config()
    ticks = [{"tick": "control_tick (inertia, corrected; today's default)",
              "us_per_call": per_call_ns(pantograph.control_tick, (
                  theta, initial_state(theta), np.array([0.05, 0.0]),
                  ControllerConfig().gains(), p), 20000) / 1e3}]
    loops = []
    start = time.perf_counter()
    simulate_fast(config)
    loops.append({"loop": "closed_loop_tick_scan", "real_time_factor":
                  config.duration_s / (time.perf_counter() - start)})
    for force_model in ("random_walk", "integrated"):
        estimator = EstimatorConfig(force_model=force_model)
        gains = estimator.gains(config)
        state = getattr(pantograph, f"estimator_initial_state_{force_model}")(theta, gains)
        tick = getattr(pantograph, f"estimator_tick_inertia_{force_model}")
        ticks.append({"tick": f"estimator_tick_inertia_{force_model}",
                      "us_per_call": per_call_ns(tick, (theta, state, np.array([0.05, 0.0]),
                                                        gains, p), 20000) / 1e3})
        start = time.perf_counter()
        simulate_estimator(config, estimator)
        loops.append({"loop": f"closed_loop_estimator_{force_model}_scan", "real_time_factor":
                      config.duration_s / (time.perf_counter() - start)})
    return {"ticks": ticks, "loops": loops}


def main() -> dict[str, list[dict[str, object]]]:
    """Print the two tables; return the measurements."""
    results = measure()
    print("| fused tick (native) | time per call |\n|---|---:|")
    for row in results["ticks"]:
        print(f"| {row['tick']} | {float(row['us_per_call']):.2f} us |")  # type: ignore[arg-type]
    print("\n| closed loop, 1 kHz, RK4 at 250 us, 2 Hz hand | simulated s per wall s |")
    print("|---|---:|")
    for row in results["loops"]:
        print(f"| {row['loop']} | {float(row['real_time_factor']):.1f}x |")  # type: ignore[arg-type]
    return results


if __name__ == "__main__":
    main()
