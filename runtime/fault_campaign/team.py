"""The robot team's fault campaign: operator-side and arm faults, one run each.

Cases (docs/hardware.md#safety): a motion-capture marker lost shorter and longer than the
hold timeout (hold, then stop commanding), a thimble link outage (rest pose), the QP
allocator forced to fail (the scaled fallback within the device limits), a NaN joint angle
measured on an arm, and a diverging joint servo (1 MHz bandwidth): both end the run safely
with the log kept. Each row says when the fault was detected, what was counted and the
outcome.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.team.control.arms import facing_pair
from haptic_codegen.runtime.team.control.joint_servo import ServoConfig
from haptic_codegen.runtime.team.experiments.teleoperation import LoopConfig, run_loop
from haptic_codegen.runtime.team.haptics.allocator import (
    Allocator,
    AllocatorConfig,
    limit_violation,
)
from haptic_codegen.runtime.team.haptics.qp_backends import BackendResult, QPBackend
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig, simulate

__all__ = ["TeamCase", "run_case", "team_cases"]

ONSET_S = 0.5  # [s] fault onset in the arm cases


@dataclass(frozen=True)
class TeamCase:
    """One injected fault: ``device`` and ``fault`` name it, ``magnitude`` in ``unit``."""

    device: str
    fault: str
    magnitude: float = 0.0
    unit: str = "-"


def team_cases() -> list[TeamCase]:
    """The campaign's team cases."""
    return [TeamCase("mocap", "DROPOUT", 0.05, "s"), TeamCase("mocap", "DROPOUT", 0.3, "s"),
            TeamCase("thimble_link", "DROPOUT", 0.3, "s"),
            TeamCase("allocator", "SOLVER_ERROR", 200, "solves"),
            TeamCase("allocator", "ITERATION_LIMIT", 1, "iterations"),
            TeamCase("joint_encoder", "NAN", 0.0), TeamCase("joint_servo", "BANDWIDTH", 1e6, "Hz")]


def _row(case: TeamCase, detected_s: float | None, counted: dict[str, int], outcome: str,
         rows: int) -> dict[str, object]:
    return {"device": case.device, "fault": case.fault, "magnitude": case.magnitude,
            "unit": case.unit,
            "detected_tick": None if detected_s is None else round(detected_s / 1e-3),
            "counted": ";".join(f"{kind}={count}" for kind, count in sorted(counted.items())
                                if count),
            "max_motor_current_A": None, "max_felt_force_N": None,
            "current_within_limit": None, "no_reversed_force": None,
            "log_rows": rows, "outcome": outcome}


def _operator_case(case: TeamCase) -> dict[str, object]:
    """Mocap dropout or link outage during the pick and place, from t = 1.0 s."""
    start = 1.0
    schedule = FaultSchedule([Fault(FaultKind.DROPOUT, start, start + case.magnitude,
                                    channel=0 if case.device == "mocap" else None)])
    config = (LoopConfig(mocap_faults=schedule) if case.device == "mocap"
              else LoopConfig(link_faults=schedule))
    result = run_loop(config)
    names = (("mocap_holds", "mocap_stops") if case.device == "mocap"
             else ("link_losses",))
    counted = {name: int(result.fault_counts[name]) for name in names}
    if case.device == "mocap":
        outcome = ("stopped commanding after the timeout" if counted["mocap_stops"]
                   else "held the last valid marker")
    else:
        outcome = "thimbles at rest during the outage" if counted["link_losses"] else "no effect"
    # the hold (and the rest pose) act from the first frame (packet) missed: at the onset
    return _row(case, 0.0 if any(counted.values()) else None, counted, outcome,
                result.log.rows)


class _FailingBackend(QPBackend):
    """A backend whose solves fail (status ``solver_error``) ``failures`` times."""

    def __init__(self, inner: QPBackend, failures: int) -> None:
        self.inner, self.remaining = inner, failures

    def set_hessian(self, hessian: np.ndarray) -> None:
        self.inner.set_hessian(hessian)

    def solve(self, linear: np.ndarray) -> BackendResult:
        if self.remaining > 0:
            self.remaining -= 1
            return BackendResult(None, "solver_error", 0, False)
        return self.inner.solve(linear)

    def warm_start(self, x: np.ndarray) -> None:
        self.inner.warm_start(x)


def _allocator_case(case: TeamCase) -> dict[str, object]:
    """Binding desired forces (beyond f_max) while the solver cannot deliver.

    ``SOLVER_ERROR``: OSQP's Python backend raises ``magnitude`` times (the error path of the
    Python allocator). ``ITERATION_LIMIT``: the default C backend (OSQP's generated code) with
    an iteration budget of ``magnitude`` and no polishing, so every binding solve of 200 ends
    at the limit; each must give the scaled fallback within the device limits.
    """
    if case.fault == "SOLVER_ERROR":
        allocator = Allocator(AllocatorConfig(backend="osqp"))
        failures = int(case.magnitude)
        inner = allocator.backend
        if not isinstance(inner, QPBackend):  # backend="osqp": OSQP's Python backend
            raise AssertionError(f"expected a Python QP backend, got {type(inner).__name__}")
        allocator.backend = _FailingBackend(inner, failures)
        solves = failures + 50
    else:
        allocator = Allocator(AllocatorConfig(max_iter=int(case.magnitude), polishing=False))
        solves = 200
    rng = np.random.default_rng(4)
    rotations = np.tile(np.eye(3), (2, 1, 1))
    points = np.array([[0.0, -0.03, 0.0], [0.0, 0.03, 0.0]])
    worst = 0.0
    for _ in range(solves):
        desired = np.column_stack([rng.normal(0, 1.0, (2, 2)), rng.uniform(4.0, 12.0, 2)])
        allocation = allocator.solve(desired, rotations, points)
        worst = max(worst, limit_violation(allocation.forces, allocator.config.f_max_n,
                                           allocator.config.tan_tilt))
    counted = {"allocator_fallbacks": allocator.fallbacks}
    outcome = ("scaled fallback within the device limits" if worst == 0.0
               else f"limits violated by {worst:.2e} N")
    if case.fault == "ITERATION_LIMIT" and allocator.fallbacks != solves - allocator.closed_form:
        outcome = (f"{solves - allocator.closed_form - allocator.fallbacks} binding solves "
                   "at the iteration limit without the fallback")
    return _row(case, 0.0, counted, outcome, solves)


def _arm_case(case: TeamCase) -> dict[str, object]:
    """A NaN joint angle on arm 1, or a 1 MHz servo, during a 1 s cooperative hold."""
    base = TeamSimulationConfig(duration_s=1.0)
    if case.device == "joint_encoder":
        schedule = FaultSchedule([Fault(FaultKind.NAN, ONSET_S, math.inf, channel=3)])
        config = replace(base, joint_encoder_faults=schedule)
    else:
        servo = ServoConfig(bandwidth_hz=case.magnitude)
        config = replace(base, arms=tuple(replace(arm, servo=servo) for arm in facing_pair()))
    result = simulate(config)
    counted = {name: count for name, count in result.fault_counts.items()
               if name in ("joint_encoder_nonfinite", "servo_divergence", "diverged")}
    detected = result.log.rows * config.control_period_s if result.stopped_early else None
    outcome = (f"run stopped safely: {result.stop_cause} (log kept)" if result.stopped_early
               else "no effect")
    onset = ONSET_S if case.device == "joint_encoder" else 0.0
    return _row(case, None if detected is None else detected - onset, counted, outcome,
                result.log.rows)


def run_case(case: TeamCase) -> dict[str, object]:
    """Run one case; return its row of the campaign table."""
    if case.device in ("mocap", "thimble_link"):
        return _operator_case(case)
    if case.device == "allocator":
        return _allocator_case(case)
    return _arm_case(case)
