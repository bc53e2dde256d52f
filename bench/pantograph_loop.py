"""The Pantograph's fused control tick and closed-loop simulation speed (issue 3 item 9).

The fused tick in a C loop, from Python (native), as generated Python, and as the
step-by-step path (separate generated calls + numpy); the closed loop (devices, fused tick,
plant substeps, safety, logging) in simulated seconds per wall second.
"""

from __future__ import annotations

import time

import numpy as np

import haptic_codegen.generated.pantograph as generated_python
from bench.model_calls import c_loop_ns, preallocated
from bench.timing import per_call_ns
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.pantograph.controller import (
    ControllerConfig,
    initial_state,
    step_by_step_tick,
)
from haptic_codegen.runtime.pantograph.fast_loop import simulate_fast
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

__all__ = ["measure"]


def measure() -> dict[str, list[dict[str, object]]]:
    """Rows of the tick timings and of the closed-loop speeds."""
    p = pantograph.DEFAULT_PARAMETERS.copy()
    config = ControllerConfig()
    theta = pantograph.inverse_kinematics(np.array([-0.0125, 0.080]), p)
    state, force, gains = initial_state(theta), np.array([0.05, 0.0]), config.gains()
    ticks = [
        {"form": "fused tick, generated C in a C loop",
         "us_per_tick": c_loop_ns()["control_tick"] / 1000},
        {"form": "fused tick, native from Python", "us_per_tick": per_call_ns(
            pantograph.control_tick, (theta, state, force, gains, p), 20000) / 1000},
        {"form": "fused tick, native from Python with out=", "us_per_tick": per_call_ns(
            pantograph.control_tick, (theta, state, force, gains, p), 20000, keywords={
                "out": preallocated(pantograph.control_tick(theta, state, force, gains, p))})
         / 1000},
        {"form": "fused tick, generated Python", "us_per_tick": per_call_ns(
            generated_python.control_tick, (theta, state, force, gains, p), 500) / 1000},
        {"form": "step-by-step path (4 generated calls + numpy)", "us_per_tick": per_call_ns(
            step_by_step_tick, (theta, state, force, config, p), 2000) / 1000},
    ]
    loops = []
    home = (-0.0125, 0.080)
    for rate, plant_step in ((1000.0, 50e-6), (1000.0, 200e-6), (10000.0, 50e-6)):
        run = SimulationConfig(
            duration_s=2.0, start_position_m=home, plant_step_s=plant_step,
            controller=ControllerConfig(rate_hz=rate),
            hand_trajectory=Sinusoid(np.array(home), np.array([0.02, 0.0]), 2.0),
            force_reference=lambda _t, _e: np.array([0.05, 0.0]))
        start = time.perf_counter()
        simulate(run)
        wall = time.perf_counter() - start
        loops.append({"path": "device objects (simulate)", "rate_hz": rate,
                      "plant_step_s": plant_step, "real_time_factor": run.duration_s / wall})
    run = SimulationConfig(
        duration_s=10.0, start_position_m=home, plant_step_s=2.5e-4,
        hand_trajectory=Sinusoid(np.array(home), np.array([0.02, 0.0]), 2.0),
        force_reference=lambda _t, _e: np.array([0.05, 0.0]))
    start = time.perf_counter()
    simulate_fast(run)
    wall = time.perf_counter() - start
    loops.append({"path": "fast (closed_loop_tick_scan, one C call)", "rate_hz": 1000.0,
                  "plant_step_s": 2.5e-4, "real_time_factor": run.duration_s / wall})
    # 10 simulated minutes with a still hand: the filter states would decay into subnormal
    # numbers (~100x slower arithmetic) without the flush of the generated tick.
    idle = SimulationConfig(
        duration_s=600.0, start_position_m=home, plant_step_s=2.5e-4,
        hand_trajectory=Sinusoid(np.array(home), np.zeros(2), 1.0),
        force_reference=lambda _t, _e: np.zeros(2))
    start = time.perf_counter()
    simulate_fast(idle)
    wall = time.perf_counter() - start
    loops.append({"path": "fast, 10 min idle soak (still hand)", "rate_hz": 1000.0,
                  "plant_step_s": 2.5e-4, "real_time_factor": idle.duration_s / wall})
    return {"ticks": ticks, "loops": loops}
