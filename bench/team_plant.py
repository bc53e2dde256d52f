"""The robot team's plant for 1 ms of simulated time: numpy object loop against the generated step.

Measured side by side in one run (``python -m bench.team_plant``, also part of ``make bench``):
two closed-loop simulations of the held box (paper T section V-A's setup, 1 kHz control,
0.5 ms plant step, the numpy tick: ``backend="numpy"``), one with the numpy object loop
(``TeamSimulation._plant``: ``ArmPlant`` + ``GraspedObject``, the reference), one with its plant
call replaced by the generated plant (``GeneratedPlant.advance``: pack the objects' state, one
``team_plant.n2_step_repeat(2, ...)`` call, unpack), ticked alternately so that both see the
same machine load. Each tick's plant call is timed; the table gives the median. Also timed:
the bare native ``_repeat`` call for N = 2 and N = 3 (no packing), the per-call figure of
:func:`bench.timing.per_call_ns`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from bench.timing import per_call_ns
from haptic_codegen.generated import layouts
from haptic_codegen.generated.native import team_plant
from haptic_codegen.runtime.team.generated_plant import GeneratedPlant
from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig, ContactConfig, TableConfig
from haptic_codegen.runtime.team.simulation import TeamSimulation, TeamSimulationConfig

__all__ = ["measure"]

_GRIP_N = 20.0


def _timed(simulation: TeamSimulation, samples: list[float]) -> None:
    """Wrap the simulation's plant call so that each call's wall time goes to ``samples``."""
    plant: Callable[..., Any] = simulation._plant

    def timed(*args: Any) -> Any:
        start = time.perf_counter()
        result = plant(*args)
        samples.append(time.perf_counter() - start)
        return result

    # The timing wrapper stands in for the method (same arguments and result, untyped).
    simulation._plant = timed  # type: ignore[method-assign, assignment]


def measure(ticks: int = 400) -> list[dict[str, object]]:
    """Rows (path, median us per 1 ms of simulated time, ratio to the numpy loop)."""
    config = TeamSimulationConfig(duration_s=1.0, pad_gap_m=-_GRIP_N / 2e4,
                                  grip_force_n=_GRIP_N, held=True, backend="numpy")
    simulations = {"numpy": TeamSimulation(config), "generated": TeamSimulation(config)}
    generated = simulations["generated"]
    plant = GeneratedPlant(config.arms, config.box, config.pads, config.table,
                           config.plant_step_s, config.substeps)

    def generated_plant(*_: Any) -> Any:
        return plant.advance(generated.q, generated.qdot, generated.tau, generated.box)[0]

    generated._plant = generated_plant  # type: ignore[method-assign,assignment]
    samples: dict[str, list[float]] = {name: [] for name in simulations}
    for name, simulation in simulations.items():
        _timed(simulation, samples[name])
    for k in range(ticks):
        for simulation in simulations.values():
            simulation.tick(k * config.control_period_s)
    numpy_us = float(np.median(samples["numpy"])) * 1e6
    rows: list[dict[str, object]] = []

    def add(path: str, us: float) -> None:
        rows.append({"path": path, "us_per_ms_simulated": us, "speedup_vs_numpy": numpy_us / us})

    add("numpy object loop (ArmPlant + GraspedObject, 2 steps of 0.5 ms)", numpy_us)
    add("generated plant: pack + n2_step_repeat(2) + unpack",
        float(np.median(samples["generated"])) * 1e6)
    state = plant.pack(generated.q, generated.qdot, generated.box).copy()
    torques = np.concatenate(generated.tau)
    add("native n2_step_repeat(2, ...) alone",
        per_call_ns(team_plant.n2_step_repeat, (2, state, torques, 5e-4, plant.parameters),
                    2000) / 1000)
    three = GeneratedPlant((*config.arms, config.arms[0]), BoxConfig(), ContactConfig(),
                           TableConfig(), 5e-4, 2)
    # the third arm a copy of the first (same base, posture and pad), for the timing only
    values = layouts.TEAM_PLANT_N2_STATE.unpack(state)
    for name in ("joint_positions", "joint_rates"):
        values[name] = np.concatenate([values[name], np.asarray(values[name])[:7]])
    values["pad_anchors"] = np.concatenate([values["pad_anchors"], np.zeros(12)])
    state3 = layouts.TEAM_PLANT_N3_STATE.pack(values)
    add("native n3_step_repeat(2, ...) alone (N = 3)",
        per_call_ns(team_plant.n3_step_repeat,
                    (2, state3, np.concatenate([torques, torques[:7]]), 5e-4, three.parameters),
                    2000) / 1000)
    return rows


def main() -> list[dict[str, object]]:
    """Print the markdown table and return its rows."""
    rows = measure()
    print("| team plant, 1 ms of simulated time | time | speed-up vs numpy loop |")
    print("|---|---:|---:|")
    for row in rows:
        print(f"| {row['path']} | {float(row['us_per_ms_simulated']):.1f} us | "  # type: ignore[arg-type]
              f"{float(row['speedup_vs_numpy']):.1f}x |")  # type: ignore[arg-type]
    return rows


if __name__ == "__main__":
    main()
