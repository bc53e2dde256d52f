"""One robot-team controller tick from Python (issue 5 item 8; target <= 200 us).

Parts measured in one run: the team controller of ``haptic_codegen.runtime.team.simulation`` (wrench
estimation, subtask projections, both impedance updates, resolved-rate IK, joint servo:
``TeamSimulation.tick`` with its plant step removed), the feedback mapping (DF) and the QP
allocator; and their sum. The plant (arms and box integration) is simulation, not
controller, and is timed apart.

The generated control tick (``team_loop.n2_controller_tick``, docs/models.md#team-loop) is
timed side by side with the numpy tick in the same run: the kernel call alone; the whole
period (tick and the generated plant of arms, box, pads and table) as one call, as a
``_scan`` over 2 s of a held box, through ``TeamSimulation.tick`` with the default
``backend="generated"`` (objects and TickResult included, the teleoperation loop's path) and
as ``simulate`` of 2 s of the held box (the experiments' path, log included); with the ratios
to the numpy tick (``backend="numpy"``) and the real-time factors at 1 kHz.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from bench.timing import per_call_ns
from haptic_codegen.generated.native import team_loop
from haptic_codegen.runtime.team.experiments import autonomous
from haptic_codegen.runtime.team.fused_loop import FusedLoop
from haptic_codegen.runtime.team.generated_loop import controller_state
from haptic_codegen.runtime.team.haptics.allocator import Allocator, AllocatorConfig
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackMappingConfig, FeedbackType
from haptic_codegen.runtime.team.haptics.feedback_mapping import FeedbackMapping, thimble_rotations
from haptic_codegen.runtime.team.simulation import (
    TeamSimulation,
    TeamSimulationConfig,
    hold_still,
    simulate,
)

__all__ = ["measure"]


def _median_us(samples: list[float]) -> float:
    return float(np.median(samples)) * 1e6


def _generated(ticks: int) -> dict[str, float]:
    """The generated kernel, the fused period, its scan, its simulation tick and run [us]."""
    simulation = TeamSimulation(TeamSimulationConfig(duration_s=1.0))
    assert simulation.fused is not None
    arguments = (controller_state(simulation), np.concatenate(simulation.q),
                 np.concatenate(simulation.qdot), np.concatenate(simulation.tau),
                 np.zeros(14), np.zeros(6), np.zeros(6), simulation.fused.gains)
    kernel_ns = per_call_ns(team_loop.n2_controller_tick, arguments, number=200)
    held = autonomous._held(None, 1.0, hold_still, 0.0)
    loop = FusedLoop(TeamSimulation(replace(held, settle_s=0.0)))
    fused_ns = per_call_ns(team_loop.n2_closed_loop_tick,
                           (loop.state, np.zeros(14), np.zeros(6), np.zeros(6), loop.gains,
                            loop.parameters), number=200)
    count = 2000
    scan_arguments = (count, loop.state, np.zeros((count, 14)), np.zeros((count, 6)),
                      np.zeros((count, 6)), loop.gains, loop.parameters)
    scan_ns = per_call_ns(team_loop.n2_closed_loop_tick_scan, scan_arguments, number=1,
                          repeat=3)
    simulation = TeamSimulation(replace(held, settle_s=0.0))
    fused_times = []
    for k in range(ticks):
        start = time.perf_counter()
        simulation.tick(k * 1e-3)
        fused_times.append(time.perf_counter() - start)
    run = simulate(replace(held, duration_s=2.0, settle_s=0.0))
    return {"kernel": kernel_ns * 1e-3, "fused": fused_ns * 1e-3, "scan": scan_ns * 1e-3 / count,
            "fused_tick": _median_us(fused_times), "run": 1e3 / run.real_time_factor}


def measure(ticks: int = 400) -> list[dict[str, object]]:
    """Rows (part, median us per tick)."""
    simulation = TeamSimulation(TeamSimulationConfig(duration_s=1.0, backend="numpy"))
    plant = simulation._plant
    controller, plant_times = [], []
    generated = _generated(ticks)
    for k in range(ticks):
        simulation._plant = lambda *args: None  # type: ignore[method-assign]
        start = time.perf_counter()
        simulation.tick(k * 1e-3)
        controller.append(time.perf_counter() - start)
        simulation._plant = plant  # type: ignore[method-assign]
        start = time.perf_counter()
        arms = [(arm.plant, q) for arm, q in zip(simulation.arms, simulation.q, strict=True)]
        plant([arm.flange_pose(q) for arm, q in arms], [arm.jacobian(q) for arm, q in arms],
              [np.zeros(6), np.zeros(6)])
        plant_times.append(time.perf_counter() - start)
    mapping = FeedbackMapping(FeedbackMappingConfig(feedback_type=FeedbackType.DF))
    allocator = Allocator(AllocatorConfig())
    rng = np.random.default_rng(0)
    fingertips = np.array([[0.0, 0.03, 0.0], [0.0, -0.03, 0.0]])
    robots = np.array([[0.55, 0.05, 0.2], [0.55, -0.05, 0.2]])
    rotations = thimble_rotations(fingertips)
    mapping_times, allocator_times = [], []
    for _ in range(ticks):
        wrenches = np.concatenate([[0, -20, 4.9, 0, 0, 0], [0, 20, 4.9, 0, 0, 0]])
        wrenches = wrenches + rng.normal(0, 0.2, 12)
        start = time.perf_counter()
        command = mapping.update(wrenches, robots, fingertips)
        mapping_times.append(time.perf_counter() - start)
        start = time.perf_counter()
        allocator.solve(np.asarray(command.thimble_forces), rotations, fingertips)
        allocator_times.append(time.perf_counter() - start)
    parts = {"team controller (projections, 2 impedances, IK, servo)": _median_us(controller),
             "feedback mapping (DF, paper T eqs. 21-24)": _median_us(mapping_times),
             "QP allocator (generated C, the default)": _median_us(allocator_times)}
    rows: list[dict[str, object]] = [{"part": k, "us_per_tick": v} for k, v in parts.items()]
    rows.append({"part": "one controller tick (sum)", "us_per_tick": sum(parts.values())})
    rows.append({"part": "plant: arms + box, 2 substeps (simulation, not controller)",
                 "us_per_tick": _median_us(plant_times)})
    numpy_tick = parts["team controller (projections, 2 impedances, IK, servo)"]
    rows += [
        {"part": "team controller kernel alone (team_loop.n2_controller_tick)",
         "us_per_tick": generated["kernel"], "numpy_over_this": numpy_tick / generated["kernel"]},
        {"part": "whole period, tick + 2 steps of arms, box, pads, table "
                 "(team_loop.n2_closed_loop_tick, one call)",
         "us_per_tick": generated["fused"], "real_time_factor": 1e3 / generated["fused"]},
        {"part": "the same as a run (n2_closed_loop_tick_scan, 2 s held box)",
         "us_per_tick": generated["scan"], "real_time_factor": 1e3 / generated["scan"]},
        {"part": "TeamSimulation.tick, backend='generated' (objects and TickResult included)",
         "us_per_tick": generated["fused_tick"],
         "real_time_factor": 1e3 / generated["fused_tick"]},
        {"part": "simulate, backend='generated' (2 s held box, set-up and log included)",
         "us_per_tick": generated["run"], "real_time_factor": 1e3 / generated["run"]},
        {"part": "numpy reference: controller + plant (TeamSimulation.tick)",
         "us_per_tick": numpy_tick + _median_us(plant_times),
         "real_time_factor": 1e3 / (numpy_tick + _median_us(plant_times))},
    ]
    return rows
