"""Paper P's experiments, each reporting the TRUE felt force beside F_hat_h.

See docs/experiments.md#paper-p.

A. force generation on the Nano17 (F_ref steps, handle clamped to the sensor);
B. observer with no operator (F_m = F_ref, F_ref = 10, 50, 100 mN: F_hat_h -> 0 and
   F_inertia -> F_ref), the corrected observer beside paper P eq. 22 as printed;
C. force feeling with the operator's hand moving slowly (0.5 Hz) and fast (2 Hz), with and
   without compensation (paper Figs. 10, 11);
D. positioning by force: F_ref = 10 mN (along +y) while X_E is in [20, 30] U [40, 50] U
   [60, 100] mm, X_E measured from the left edge of the workspace rectangle (x = -87 mm),
   along the line y = 70 mm, slow and fast sweeps (paper Figs. 12, 13).

Every function returns an :class:`ExperimentResult`: metrics with units in their names
(``summary``), the logs of its runs, and their labels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.device.hardware.hand import Sinusoid, Sweep
from haptic_codegen.runtime.device.hardware.safety import WORKSPACE_X_M
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.simulation import (
    SimulationConfig,
    simulate,
)

__all__ = [
    "HOME_M",
    "ExperimentResult",
    "force_feeling",
    "force_generation",
    "observer_without_operator",
    "positioning",
    "zone_force",
]

HOME_M = (-0.0125, 0.080)  # [m] docs/conventions.md#pantograph
# [m] left edge of the workspace rectangle, docs/models.md#kinematics
_LEFT_EDGE_M = WORKSPACE_X_M[0]
_ZONES_MM = ((20.0, 30.0), (40.0, 50.0), (60.0, 100.0))
Progress = Callable[[int, int], None] | None


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(np.atleast_2d(values.T).T ** 2, axis=-1))))


def _constant_force(force: tuple[float, float]) -> Callable[..., np.ndarray]:
    def profile(_time: float, _position: np.ndarray | None) -> np.ndarray:
        return np.array(force)

    return profile


def _step_profile(levels: tuple[float, ...], hold_s: float) -> Callable[..., np.ndarray]:
    def profile(time: float, _: np.ndarray | None) -> np.ndarray:
        index = min(int(time / hold_s), len(levels) - 1)
        return np.array([levels[index], 0.0])

    return profile


def force_generation(base: SimulationConfig | None = None, progress: Progress = None
                     ) -> ExperimentResult:
    """Experiment A: F_ref steps rendered on the Nano17 (handle clamped to the sensor).

    The paper renders F_m = F_ref here (law ``none``, the default of this experiment); the
    configured law is run too (``with_<law>``): on the stiff contact (a 92 Hz resonance)
    the acceleration-based compensation feeds back the resonance.

    Metrics: ``force_error_mean_N``, mean |reading - F_ref| over the second half of each
    step; ``response_time_90_s``, mean time from a step to the first reading past 90 % of
    the step change; the paper reports < 7 mN and ~0.1 s.
    """
    levels, hold = (0.0, 0.03, 0.07, 0.12, 0.05, 0.0), 0.5  # [N]; not multiples of 1/320 N
    base = base or SimulationConfig(duration_s=1.0)
    result = ExperimentResult("force-generation")
    for law in dict.fromkeys(("none", base.controller.law)):
        config = replace(base, duration_s=hold * len(levels), start_position_m=HOME_M,
                         hand_trajectory=None, sensor_contact=True,
                         controller=replace(base.controller, law=law),
                         force_reference=_step_profile(levels, hold))
        log = result.record(law, simulate(config, progress=progress))
        time, reading = log["time"], log["sensor_reading"][:, 0]
        errors, responses = [], []
        for index in range(1, len(levels)):
            start, change = index * hold, levels[index] - levels[index - 1]
            window = (time >= start + 0.5 * hold) & (time < start + hold)
            errors.append(np.mean(np.abs(reading[window] - levels[index])))
            after = time >= start
            crossed = (reading[after] - levels[index - 1]) / change >= 0.9
            responses.append(float(time[after][np.argmax(crossed)] - start) if crossed.any()
                             else float("nan"))
        metrics = {"force_error_mean_N": float(np.mean(errors)),
                   "force_error_max_step_mean_N": float(np.max(errors)),
                   "response_time_90_s": float(np.nanmean(responses))}
        if law == "none":
            result.summary.update(metrics)
        else:
            result.summary[f"with_{law}"] = metrics
    result.summary.update({"paper_force_error_mean_N": 0.007, "paper_response_time_s": 0.1})
    return result


def observer_without_operator(base: SimulationConfig | None = None, progress: Progress = None
                              ) -> ExperimentResult:
    """Experiment B: no operator, F_m = F_ref + C_n xdot (paper P eq. 24) along +x from the left.

    With the Coriolis force fed back, M_n xddot = F_ref, so F_inertia -> F_ref and the
    true F_h = 0.

    For each F_ref and each observer (the configured one and paper P eq. 22 as printed), the run
    stops at 0.3 s or when E leaves the workspace. Metrics per F_ref: ``observer_bias_N``
    (|mean F_hat_h| after 0.1 s, the true F_h being 0) and ``inertia_estimate_ratio``
    (mean F_inertia,x / F_ref after 0.1 s, expected 1).
    """
    base = base or SimulationConfig(duration_s=1.0)
    result = ExperimentResult("observer")
    observers = dict.fromkeys((base.controller.observer, "printed"))
    for reference in (0.01, 0.05, 0.10):
        row: dict[str, object] = {}
        for observer in observers:
            controller = replace(base.controller, law="coriolis", observer=observer)
            config = replace(base, duration_s=0.3, start_position_m=(-0.080, 0.070),
                             controller=controller, hand_trajectory=None, sensor_contact=False,
                             stop_outside_workspace=True,
                             force_reference=_constant_force((reference, 0.0)))
            log = result.record(f"{observer}_{reference:.2f}N",
                                simulate(config, progress=progress))
            settled = log["time"] >= 0.1
            bias = np.nanmean(log["force_estimate"][settled], axis=0)
            ratio = np.nanmean(log["inertia_force"][settled, 0]) / reference
            row[observer] = {"observer_bias_N": float(np.hypot(*bias)),
                             "inertia_estimate_ratio": float(ratio),
                             "duration_s": float(log["time"][-1])}
        result.summary[f"F_ref_{reference:.2f}_N"] = row
    return result


def force_feeling(base: SimulationConfig | None = None, fast_hz: float = 2.0,
                  slow_hz: float = 0.5, progress: Progress = None) -> ExperimentResult:
    """Experiment C: the operator moves the handle (20 mm along x about home); F_ref = 50 mN.

    For each speed, runs without compensation (law ``none``), with the configured law, and
    with the literal law of the paper. Metrics after 1 s: ``felt_force_rms_N`` (TRUE
    hand-handle force minus F_ref) and ``estimate_error_rms_N`` (F_hat_h minus F_ref).
    """
    base = base or SimulationConfig(duration_s=1.0)
    result = ExperimentResult("force-feeling")
    laws = dict.fromkeys(("none", base.controller.law, "literal"))
    for speed, frequency in (("slow", slow_hz), ("fast", fast_hz)):
        trajectory = Sinusoid(np.array(HOME_M), np.array([0.02, 0.0]), frequency)
        row: dict[str, object] = {}
        for law in laws:
            config = replace(base, duration_s=max(4.0, 2.0 / frequency + 1.0),
                             start_position_m=HOME_M, hand_trajectory=trajectory,
                             controller=replace(base.controller, law=law),
                             force_reference=lambda _t, _e: np.array([0.05, 0.0]))
            log = result.record(f"{speed}_{law}", simulate(config, progress=progress))
            settled = log["time"] >= 1.0
            felt = log["felt_force"][settled] - log["force_reference"][settled]
            estimate = log["force_estimate"][settled] - log["force_reference"][settled]
            label = {"none": "without_compensation"}.get(law, f"with_{law}")
            row[label] = {"felt_force_rms_N": _rms(felt),
                          "estimate_error_rms_N": _rms(np.nan_to_num(estimate)),
                          "hand_frequency_hz": frequency}
        result.summary[speed] = row
    return result


def zone_force(_: float, position: np.ndarray | None) -> np.ndarray:
    """F_ref of experiment D: 10 mN along +y while X_E is in a zone, else 0, (2,) [N]."""
    if position is None:
        return np.zeros(2)
    x_mm = (position[0] - _LEFT_EDGE_M) * 1e3
    inside = any(low <= x_mm <= high for low, high in _ZONES_MM)
    return np.array([0.0, 0.010 if inside else 0.0])


def positioning(base: SimulationConfig | None = None, progress: Progress = None
                ) -> ExperimentResult:
    """Experiment D: F_ref = 10 mN (+y) in the zones of X_E, slow and fast sweeps.

    The hand sweeps X_E from 5 to 115 mm and back along y = 70 mm at 20 mm/s (slow) and
    80 mm/s (fast). Metric: ``within_5mN_fraction``, the fraction of samples whose TRUE felt
    force is within 5 mN of F_ref (and the same for the estimate, what the paper plots).
    """
    base = base or SimulationConfig(duration_s=1.0)
    result = ExperimentResult("positioning")
    start, end = np.array([_LEFT_EDGE_M + 0.005, 0.070]), np.array([_LEFT_EDGE_M + 0.115, 0.070])
    for speed, velocity in (("slow", 0.02), ("fast", 0.08)):
        trajectory = Sweep(start, end, velocity)
        config = replace(base, duration_s=float(trajectory.period_s), start_position_m=tuple(start),
                         hand_trajectory=trajectory, force_reference=zone_force)
        log = result.record(speed, simulate(config, progress=progress))
        felt = np.linalg.norm(log["felt_force"] - log["force_reference"], axis=1)
        estimate = np.linalg.norm(np.nan_to_num(log["force_estimate"]) - log["force_reference"],
                                  axis=1)
        result.summary[speed] = {"within_5mN_fraction": float(np.mean(felt < 0.005)),
                                 "estimate_within_5mN_fraction": float(np.mean(estimate < 0.005)),
                                 "felt_force_rms_N": _rms(log["felt_force"]
                                                          - log["force_reference"]),
                                 "sweep_speed_mps": velocity}
    return result


def default_config(controller: ControllerConfig | None = None) -> SimulationConfig:
    """The base configuration of the CLI (defaults of SimulationConfig)."""
    return SimulationConfig(duration_s=1.0, controller=controller or ControllerConfig())
