"""The fault campaign of any generated device: every fault kind on its channels, one run each.

See docs/devices.md#fault-campaign and docs/hardware.md#safety. Each case runs the reference
loop (:func:`~haptic_codegen.runtime.device.simulation.simulate`) for 0.4 s with the operator's
hand moving along the first task axis and F_ref = 50 mN along it plus a 20 mN ripple, injects
one fault at 0.2 s on the first or the last joint's encoder, DAC or amplifier, the clamp's
sensor or the application's F_ref (or pushes the device out of its workspace with no
operator), and reports what the safety layer did: the tick it detected the fault, the kinds
counted, the largest motor current that reached a winding and the largest felt force after
the onset, and whether the two promises held: the measured current never above the limit,
and never one that differs from the command (a reversed or enlarged force).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Protocol, cast

import numpy as np

from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.device.simulation import (
    DeviceFaults,
    DeviceRun,
    simulate,
)

__all__ = ["ONSET_S", "FaultCase", "RunOutcome", "fault_campaign", "fault_cases", "fault_outcome",
           "run_case"]

ONSET_S = 0.2  # [s] fault onset


@dataclass(frozen=True)
class FaultCase:
    """One injected fault.

    ``channel`` (``encoder``, ``dac``, ``amplifier``, ``force_sensor``, ``reference`` or
    ``coast``) of joint ``joint``, a fault kind, its magnitude (in the channel's unit) and
    duration [s].
    """

    channel: str
    kind: str
    joint: int = 0
    magnitude: float = 0.0
    unit: str = "-"
    duration_s: float = math.inf


def fault_cases(joints: int) -> list[FaultCase]:
    """The campaign of a device with ``joints`` joints: its first and last joint's channels."""
    cases: list[FaultCase] = []
    for joint in dict.fromkeys((0, joints - 1)):
        cases += [FaultCase("encoder", kind, joint) for kind in ("NAN", "STALE", "DROPOUT")]
        cases += [FaultCase("encoder", "GLITCH", joint, m, "counts", 1e-3)
                  for m in (5000, -800, 1e9)]
        cases += [FaultCase("dac", kind, joint) for kind in ("NAN", "STALE", "DROPOUT")]
        cases += [FaultCase("dac", "GLITCH", joint, m, "V") for m in (0.5, -7.0)]
        cases += [FaultCase("dac", "SATURATION", joint, 0.0, "V")]
        cases += [FaultCase("amplifier", kind, joint) for kind in ("NAN", "STALE")]
        cases += [FaultCase("amplifier", "GLITCH", joint, m, "A", d)
                  for m, d in ((0.05, math.inf), (3.0, 0.05))]
        cases += [FaultCase("amplifier", "SATURATION", joint, 0.001, "A")]
    cases += [FaultCase("force_sensor", kind) for kind in ("NAN", "STALE", "DROPOUT")]
    cases += [FaultCase("reference", "NAN"), FaultCase("coast", "PUSH", 0, 0.4, "N")]
    return cases


def _run(base: DeviceRun, case: FaultCase) -> DeviceRun:
    package = base.package
    centre = package.workspace_centre_m
    width = package.workspace_max_m[0] - package.workspace_min_m[0]
    axis = np.zeros(package.m)
    axis[0] = 1.0
    run = replace(base, duration_s=0.4, start_position_m=tuple(centre),
                  hand_trajectory=Sinusoid(centre, min(0.01, 0.1 * width) * axis, 1.0),
                  force_reference=lambda t, _x: (0.05 + 0.02 * math.sin(20 * t)) * axis)
    if case.channel == "force_sensor":  # the clamp of force generation, F_m = F_ref
        return replace(run, hand_trajectory=None, sensor_contact=True,
                       controller=replace(base.controller, law="none"))
    if case.channel == "reference":
        def reference(time: float, _x: object) -> np.ndarray:
            return np.full(package.m, math.nan) if time >= ONSET_S else 0.05 * axis

        return replace(run, force_reference=reference)
    if case.channel == "coast":  # no operator, pushed out of the workspace along axis 0
        start = centre.copy()
        start[0] = package.workspace_max_m[0] - 0.1 * width
        return replace(run, duration_s=1.0, hand_trajectory=None, start_position_m=tuple(start),
                       force_reference=lambda _t, _x: case.magnitude * axis)
    return run


def _faults(case: FaultCase) -> DeviceFaults:
    if case.channel in ("reference", "coast"):
        return DeviceFaults()
    schedule = FaultSchedule([Fault(FaultKind[case.kind], ONSET_S, ONSET_S + case.duration_s,
                                    case.magnitude)])
    if case.channel == "force_sensor":
        return DeviceFaults(force_sensor=schedule)
    per_joint = {case.joint: schedule}
    if case.channel == "encoder":
        return DeviceFaults(encoder=per_joint)
    if case.channel == "dac":
        return DeviceFaults(dac=per_joint)
    return DeviceFaults(amplifier=per_joint)


class RunOutcome(Protocol):
    """How a run ended: the Pantograph's SimulationResult or a device's DeviceRunResult."""

    @property
    def stopped_early(self) -> bool:
        """Whether the run ended before its duration."""
        ...

    @property
    def stop_cause(self) -> str | None:
        """Why it ended early."""
        ...

    @property
    def latched(self) -> str | None:
        """The fault the watchdog is latched on at the end."""
        ...


def fault_outcome(result: RunOutcome, counted: dict[str, int]) -> str:
    """What the safety layer did in one fault case, for the campaign tables (one phrase)."""
    if result.stopped_early:
        return f"run ended: {result.stop_cause} (log kept)"
    if result.latched is not None:
        return f"safe, latched: {result.latched}"
    if "workspace" in counted:
        return "braked outside the workspace"
    if counted.get("encoder_glitch"):
        return "sample rejected"
    return "tolerated" if counted else "no effect"


def run_case(base: DeviceRun, case: FaultCase) -> dict[str, object]:
    """Run one case; its row of the campaign table (SI units in the keys)."""
    run = _run(base, case)
    result = simulate(run, _faults(case))
    log = result.log
    onset = 0.0 if case.channel == "coast" else ONSET_S
    after = log["time"] >= onset
    counted = {kind: count for kind, count in result.fault_counts.items()
               if count and kind != "current_saturation"}
    detected = min((time for kind, time in result.fault_times.items() if kind in counted),
                   default=None)
    measured, commanded = log["motor_current"], log["currents"]
    limit = max(drive.current_limit for drive in run.package.drives)
    tolerance = run.safety.current_tracking_tolerance_a
    reaching = np.any(measured != 0.0, axis=1)
    reversed_force = bool(np.any(np.abs(measured[reaching] - commanded[reaching]) > tolerance))
    return {
        "channel": case.channel, "joint": run.package.joint_names[case.joint],
        "fault": case.kind, "magnitude": case.magnitude, "unit": case.unit,
        "detected_tick": (None if detected is None
                          else round((detected - onset) / run.controller.period_s)),
        "counted": ";".join(f"{kind}={count}" for kind, count in sorted(counted.items())),
        "max_motor_current_A": float(np.abs(measured[after]).max()) if after.any() else 0.0,
        "max_felt_force_N": (float(np.linalg.norm(log["felt_force"][after], axis=1).max())
                             if after.any() else 0.0),
        "current_within_limit": bool(np.abs(measured).max() <= limit + tolerance),
        "no_reversed_force": not reversed_force,
        "log_rows": log.rows,
        "outcome": fault_outcome(result, counted),
    }


def fault_campaign(base: DeviceRun) -> ExperimentResult:
    """Every case of :func:`fault_cases`; the rows under ``summary['cases']``."""
    result = ExperimentResult("faults")
    rows = [run_case(base, case) for case in fault_cases(base.package.n)]
    result.summary.update({
        "cases": rows, "cases_run": len(rows),
        "all_within_limit": all(row["current_within_limit"] for row in rows),
        "no_reversed_force": all(row["no_reversed_force"] for row in rows),
        "logs_kept": all(cast(int, row["log_rows"]) > 0 for row in rows)})
    return result
