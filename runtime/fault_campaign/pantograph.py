"""The Pantograph's fault campaign: every fault kind at several magnitudes, one run each.

Each case runs the device loop (``simulate``) for 0.4 s with the operator's hand moving and
F_ref = (50, 20) mN, injects one fault at 0.2 s and reports what the safety layer did
(docs/hardware.md#safety): the tick it detected the fault, the fault kinds counted, the
largest motor current reaching a winding and the largest force felt after the onset, and
whether the two promises held: the measured current never above the continuous limit, and
never a current that reverses the command.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.device.faults import fault_outcome
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.device.hardware.safety import SafetyConfig
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.simulation import (
    DeviceFaults,
    SimulationConfig,
    simulate,
)

__all__ = ["ONSET_S", "FaultCase", "pantograph_cases", "run_case"]

ONSET_S = 0.2  # [s] fault onset
_HOME = (-0.0125, 0.080)


@dataclass(frozen=True)
class FaultCase:
    """One injected fault.

    Attributes:
        device: ``DeviceFaults`` field (``encoder1``, ``dac``, ``amplifier5``, ...), or
            ``reference`` / ``coast`` for the application-level cases.
        kind: The fault kind.
        magnitude: GLITCH offset or SATURATION level, in the device's units.
        unit: The unit of ``magnitude``.
        duration_s: How long the fault lasts [s] (inf = to the end).
    """

    device: str
    kind: str
    magnitude: float = 0.0
    unit: str = "-"
    duration_s: float = math.inf


def pantograph_cases() -> list[FaultCase]:
    """The campaign: each device x fault kind, glitches and clips at several magnitudes."""
    cases = [FaultCase("encoder1", kind.name) for kind in (FaultKind.NAN, FaultKind.STALE,
                                                             FaultKind.DROPOUT)]
    cases += [FaultCase("encoder1", "GLITCH", m, "counts", 1e-3) for m in (5000, -800, 1e9, 1e300)]
    cases.append(FaultCase("encoder5", "GLITCH", 5000, "counts"))  # a lasting offset
    for device in ("dac", "dac5"):
        cases += [FaultCase(device, kind) for kind in ("NAN", "STALE", "DROPOUT")]
        cases += [FaultCase(device, "GLITCH", m, "V") for m in (0.5, -7.0)]
        cases += [FaultCase(device, "SATURATION", m, "V") for m in (0.0, 0.2)]
    for device in ("amplifier", "amplifier5"):
        cases += [FaultCase(device, kind) for kind in ("NAN", "STALE", "DROPOUT")]
        cases += [FaultCase(device, "GLITCH", m, "A", d)
                  for m, d in ((0.05, math.inf), (3.0, 0.05), (100.0, 1e-3))]
        cases += [FaultCase(device, "SATURATION", m, "A") for m in (0.001, 0.1)]
    cases += [FaultCase("force_sensor", kind) for kind in ("NAN", "STALE", "DROPOUT")]
    cases += [FaultCase("reference", "NAN"), FaultCase("coast", "PUSH", 0.4, "N")]
    return cases


def _config(case: FaultCase) -> SimulationConfig:
    base = SimulationConfig(
        duration_s=0.4, start_position_m=_HOME, plant_step_s=2e-4,
        hand_trajectory=Sinusoid(np.array(_HOME), np.array([0.01, 0.0]), 1.0),
        force_reference=lambda t, _e: np.array([0.05 + 0.02 * math.sin(20 * t), 0.02]))
    if case.device == "force_sensor":  # the Nano17 clamp of paper P's experiment A (F_m = F_ref)
        return replace(base, hand_trajectory=None, sensor_contact=True,
                       controller=ControllerConfig(law="none"))
    if case.device == "reference":
        def reference(time: float, _position: object) -> np.ndarray:
            return np.array([math.nan, 0.0]) if time >= ONSET_S else np.array([0.05, 0.0])

        return replace(base, force_reference=reference)
    if case.device == "coast":  # no operator, pushed out of the workspace
        return replace(base, duration_s=1.0, hand_trajectory=None, start_position_m=(0.055, 0.045),
                       force_reference=_push(case.magnitude))
    return base


def _push(force_n: float) -> Callable[[float, object], np.ndarray]:
    def reference(_time: float, _position: object) -> np.ndarray:
        return np.array([force_n, -force_n])

    return reference


def _faults(case: FaultCase) -> DeviceFaults:
    if case.device in ("reference", "coast"):
        return DeviceFaults()
    fault = Fault(FaultKind[case.kind], ONSET_S, ONSET_S + case.duration_s, case.magnitude)
    return DeviceFaults(**{case.device: FaultSchedule([fault])})


def run_case(case: FaultCase) -> dict[str, object]:
    """Run one case; return its row of the campaign table (SI units in the keys)."""
    config = _config(case)
    result = simulate(config, _faults(case))
    log = result.log
    after = log["time"] >= (0.0 if case.device == "coast" else ONSET_S)
    counted = {kind: count for kind, count in result.fault_counts.items()
               if count and kind != "current_saturation"}
    detected = min((time for kind, time in result.fault_times.items() if kind in counted),
                   default=None)
    measured, commanded = log["motor_current"], log["currents"]
    limit = config.controller.current_limit_a
    tolerance = SafetyConfig().current_tracking_tolerance_a
    reaching = np.any(measured != 0.0, axis=1)
    reversed_force = bool(np.any(np.abs(measured[reaching] - commanded[reaching]) > tolerance))
    onset = 0.0 if case.device == "coast" else ONSET_S
    return {
        "device": case.device, "fault": case.kind, "magnitude": case.magnitude,
        "unit": case.unit,
        "detected_tick": (None if detected is None
                          else round((detected - onset) / config.controller.period_s)),
        "counted": ";".join(f"{kind}={count}" for kind, count in sorted(counted.items())),
        "max_motor_current_A": float(np.abs(measured[after]).max()) if after.any() else 0.0,
        "max_felt_force_N": float(np.hypot(*log["felt_force"][after].T).max())
        if after.any() else 0.0,
        "current_within_limit": bool(np.abs(measured).max() <= limit + tolerance),
        "no_reversed_force": not reversed_force,
        "log_rows": log.rows,
        "outcome": fault_outcome(result, counted),
    }
