"""Paper P's experiments for any generated device, each reporting the TRUE felt force.

See docs/devices.md#experiments. The Pantograph's experiments (docs/experiments.md#paper-p) on
a device package and its hardware, along the device's own task axes:

* ``force-generation``: the handle clamped to a stiff force sensor at the start position,
  F_ref steps 0, 30, 70, 120, 50, 0 mN (0.5 s each) along every task axis in turn, with the
  law ``none`` (F_m = F_ref, as paper P renders it) and the configured law; per step the mean
  |reading - F_ref| over its second half, the response time to 90 %, and ``stable``: every
  step's mean error under paper P's 7 mN and no saturated tick;
* ``observer``: no operator, law ``coriolis`` (paper P eq. 24), F_ref = 10, 50, 100 mN along the
  first task axis from the start position (default: near the box's low side) until the tip
  leaves the box, at most 0.3 s: the observer's bias
  (the true F_h is 0) and F_inertia / F_ref (expected 1), the corrected observer beside paper
  P eq. 22 as printed;
* ``force-feeling``: the operator's hand moves about the start position (default the
  workspace centre) along a task axis (default the first; amplitude the smaller of 20 mm and a
  fifth of the box, 0.2 rad on a rotational axis) at 0.5, 2 and 3 Hz for max(4 s, 2 periods +
  1 s), F_ref = 50 mN along it (2.5 mN m, 50 mN at the hand radius, on a rotational axis), with
  the grasp spring and with the rigid hand; laws ``none``, the configured law and
  ``literal``: the TRUE felt force minus F_ref, RMS after the first second;
* ``transparency``: the table of methods (``none``, ``paper_dobc`` = literal law and printed
  observer, ``default`` = inertia law and corrected observer, ``ekf`` = the package's EKF
  when generated with ``--estimator``) x hand model x hand frequency, and each method on the
  clamp (force generation along the first axis);
* ``faults``: :mod:`haptic_codegen.runtime.device.faults`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import replace
from typing import Literal, cast

import numpy as np

from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.device.controller import ControllerSettings
from haptic_codegen.runtime.device.estimator import EstimatorConfig
from haptic_codegen.runtime.device.hardware.hand import HAND_MODELS, HandConfig, Sinusoid
from haptic_codegen.runtime.device.package import HAND_RADIUS_M, DevicePackage
from haptic_codegen.runtime.device.simulation import DeviceRun, simulate

__all__ = [
    "CLAMP_LEVELS_N",
    "FREQUENCIES_HZ",
    "METHODS",
    "clamp_metrics",
    "default_run",
    "force_feeling",
    "force_generation",
    "method_run",
    "observer_without_operator",
    "transparency",
    "transparency_table",
]

CLAMP_LEVELS_N = (0.0, 0.03, 0.07, 0.12, 0.05, 0.0)
_HOLD_S = 0.5
#: paper P's force-generation accuracy [N].
PAPER_FORCE_ERROR_N = 0.007
FREQUENCIES_HZ = (0.5, 2.0, 3.0)
_FORCE_N, _SETTLE_S = 0.05, 1.0
METHODS = ("none", "paper_dobc", "default", "ekf")
_METHOD_TICKS = {"none": ("none", "corrected"), "paper_dobc": ("literal", "printed"),
                 "default": ("inertia", "corrected")}


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(np.atleast_2d(values.T).T ** 2, axis=-1))))


def _along(run: DeviceRun, axis: int, magnitude: float) -> np.ndarray:
    vector = np.zeros(run.package.m)
    vector[axis] = magnitude
    return vector


def _constant(force: np.ndarray) -> Callable[[float, np.ndarray | None], np.ndarray]:
    def profile(_time: float, _position: np.ndarray | None) -> np.ndarray:
        return force

    return profile


def _steps(run: DeviceRun, axis: int) -> Callable[[float, np.ndarray | None], np.ndarray]:
    def profile(time: float, _: np.ndarray | None) -> np.ndarray:
        index = min(int(time / _HOLD_S), len(CLAMP_LEVELS_N) - 1)
        return _along(run, axis, CLAMP_LEVELS_N[index])

    return profile


def clamp_metrics(log: RunLog, axis: int, saturated_ticks: int) -> dict[str, object]:
    """Force generation's metrics of a clamp run along ``axis`` (module docstring)."""
    time, reading = log["time"], log["sensor_reading"][:, axis]
    errors, responses, ripples = [], [], []
    for index in range(1, len(CLAMP_LEVELS_N)):
        start = index * _HOLD_S
        change = CLAMP_LEVELS_N[index] - CLAMP_LEVELS_N[index - 1]
        window = (time >= start + 0.5 * _HOLD_S) & (time < start + _HOLD_S)
        errors.append(float(np.mean(np.abs(reading[window] - CLAMP_LEVELS_N[index]))))
        ripples.append(float(np.std(reading[window])))
        after = time >= start
        crossed = (reading[after] - CLAMP_LEVELS_N[index - 1]) / change >= 0.9
        responses.append(float(time[after][np.argmax(crossed)] - start) if crossed.any()
                         else float("nan"))
    finite = bool(np.all(np.isfinite(errors)))
    return {"force_error_mean_N": float(np.mean(errors)),
            "force_error_max_step_mean_N": float(np.max(errors)),
            "ripple_max_std_N": float(np.max(ripples)),
            "response_time_90_s": float(np.nanmean(responses)) if finite else float("nan"),
            "saturated_ticks": saturated_ticks,
            "stable": finite and float(np.max(errors)) < PAPER_FORCE_ERROR_N
            and saturated_ticks == 0}


def method_run(base: DeviceRun, method: str) -> DeviceRun:
    """``base`` with the tick of a transparency method (``ekf``: the package's EKF)."""
    if method == "ekf":
        return replace(base, estimator=base.estimator or EstimatorConfig())
    law, observer = _METHOD_TICKS[method]
    return replace(base, estimator=None,
                   controller=replace(base.controller, law=law, observer=observer))


def _clamp(result: ExperimentResult, base: DeviceRun, label: str, axis: int
           ) -> dict[str, object]:
    run = replace(base, duration_s=_HOLD_S * len(CLAMP_LEVELS_N),
                  hand_trajectory=None, sensor_contact=True, force_reference=_steps(base, axis))
    outcome = simulate(run)
    log = result.record(label, outcome)
    return clamp_metrics(log, axis, outcome.fault_counts.get("current_saturation", 0))


def force_generation(base: DeviceRun) -> ExperimentResult:
    """Force generation on the clamp along every task axis (module docstring)."""
    result = ExperimentResult("force-generation")
    for law in dict.fromkeys(("none", base.controller.law)):
        run = replace(base, controller=replace(base.controller, law=law))
        rows = {axis_name: _clamp(result, run, f"{law}_{axis_name}", axis)
                for axis, axis_name in enumerate(base.package.task_axes)}
        result.summary["none" if law == "none" else f"with_{law}"] = rows
    result.summary["paper_force_error_mean_N"] = PAPER_FORCE_ERROR_N
    return result


def observer_without_operator(base: DeviceRun) -> ExperimentResult:
    """The observer with no operator, law ``coriolis`` (module docstring)."""
    result = ExperimentResult("observer")
    package = base.package
    low, high = package.workspace_min_m[0], package.workspace_max_m[0]
    start = package.workspace_centre_m.copy()
    start[0] = low + 0.1 * (high - low)
    if base.start_position_m is not None:
        start = np.asarray(base.start_position_m, dtype=float)
    for reference in (0.01, 0.05, 0.10):
        row: dict[str, object] = {}
        for observer in dict.fromkeys((base.controller.observer, "printed")):
            run = replace(base, duration_s=0.3, start_position_m=tuple(start),
                          controller=replace(base.controller, law="coriolis",
                                             observer=observer),
                          hand_trajectory=None, sensor_contact=False, estimator=None,
                          stop_outside_workspace=True,
                          force_reference=_constant(_along(base, 0, reference)))
            log = result.record(f"{observer}_{reference:.2f}N", simulate(run))
            settled = log["time"] >= 0.1
            bias = np.nanmean(log["force_estimate"][settled], axis=0)
            ratio = np.nanmean(log["inertia_force"][settled, 0]) / reference
            row[observer] = {"observer_bias_N": float(np.linalg.norm(bias)),
                             "inertia_estimate_ratio": float(ratio),
                             "duration_s": float(log["time"][-1])}
        result.summary[f"F_ref_{reference:.2f}_N"] = row
    return result


def _motion(base: DeviceRun, axis: int) -> tuple[float, float]:
    """The hand's amplitude and F_ref along a task axis.

    On a translational axis the smaller of 20 mm and a fifth of the box, and 50 mN; on a
    rotational one 0.2 rad and 50 mN at the hand radius (2.5 mN m).
    """
    package = base.package
    if package.rotational[axis]:
        return 0.2, _FORCE_N * HAND_RADIUS_M
    width = package.workspace_max_m[axis] - package.workspace_min_m[axis]
    return min(0.02, 0.2 * width), _FORCE_N


def _feeling(result: ExperimentResult, base: DeviceRun, label: str, frequency: float,
             hand: str, axis: int = 0) -> dict[str, float]:
    """One force-feeling run along ``axis``.

    Returns the RMS of the TRUE felt force minus F_ref after 1 s: ``felt_force_rms_N`` over
    the translational axes, and on a device with rotational axes ``felt_torque_rms_Nm`` over
    those.
    """
    centre = base.start
    amplitude, force = _motion(base, axis)
    run = replace(base, duration_s=max(4.0, 2.0 / frequency + _SETTLE_S),
                  start_position_m=tuple(centre),
                  hand_trajectory=Sinusoid(centre, _along(base, axis, amplitude), frequency),
                  hand=replace(base.hand, model=cast(Literal["grasp", "rigid"], hand)),
                  sensor_contact=False, force_reference=_constant(_along(base, axis, force)))
    log = result.record(label, simulate(run))
    settled = log["time"] >= _SETTLE_S
    error = log["felt_force"][settled] - log["force_reference"][settled]
    rotational = base.package.rotational
    metrics = {"felt_force_rms_N": _rms(error[:, ~rotational])}
    if rotational.any():
        metrics["felt_torque_rms_Nm"] = _rms(error[:, rotational])
    return metrics


def force_feeling(base: DeviceRun, frequencies: Iterable[float] = FREQUENCIES_HZ,
                  hands: Iterable[str] = HAND_MODELS, axis: int = 0) -> ExperimentResult:
    """Force feeling at each hand frequency and hand model along ``axis`` (module docstring)."""
    result = ExperimentResult("force-feeling")
    for hand in hands:
        for frequency in frequencies:
            row: dict[str, object] = {}
            for law in dict.fromkeys(("none", base.controller.law, "literal")):
                run = replace(base, controller=replace(base.controller, law=law))
                label = {"none": "without_compensation"}.get(law, f"with_{law}")
                row[label] = _feeling(result, run, f"{hand}_{frequency:g}Hz_{law}", frequency,
                                      hand, axis)
            result.summary[f"{hand}_{frequency:g}_Hz"] = row
    result.summary["axis"] = base.package.task_axes[axis]
    return result


def transparency(base: DeviceRun, hands: Iterable[str] = HAND_MODELS,
                 frequencies: Iterable[float] = FREQUENCIES_HZ, axis: int = 0
                 ) -> ExperimentResult:
    """The transparency table: method x hand x frequency, and each method on the clamp."""
    result = ExperimentResult("transparency")
    methods = [method for method in METHODS if method != "ekf" or base.package.estimator]
    hands, frequencies = tuple(hands), tuple(frequencies)
    for method in methods:
        run = method_run(base, method)
        row: dict[str, object] = {"clamp": _clamp(result, run, f"{method}_clamp", axis)}
        for hand in hands:
            unit = "Nm" if base.package.rotational[axis] else "N"
            cells: dict[str, float] = {}
            for frequency in frequencies:
                felt = _feeling(result, run, f"{method}_{hand}_{frequency:g}Hz", frequency,
                                hand, axis)
                cells[f"felt_rms_{frequency:g}_Hz_{unit}"] = felt[
                    "felt_torque_rms_Nm" if unit == "Nm" else "felt_force_rms_N"]
            row[hand] = cells
        result.summary[method] = row
    result.summary["methods"] = methods
    result.summary["axis"] = base.package.task_axes[axis]
    return result


def default_run(package: DevicePackage, controller: ControllerSettings | None = None,
                hand: HandConfig | None = None) -> DeviceRun:
    """The base run of the CLI: the package's defaults, 1 s (each experiment sets its own)."""
    return DeviceRun(package, 1.0, controller=controller or ControllerSettings(),
                     hand=hand or HandConfig())


def transparency_table(result: ExperimentResult) -> list[tuple[str, str, str, float]]:
    """The transparency result as rows (method, hand or ``clamp``, frequency or metric, value).

    The felt-force RMS [N] per method, hand model and hand frequency [Hz]; per method the
    clamp's largest step mean error [N] and its stability (1 stable, 0 not).
    """
    rows: list[tuple[str, str, str, float]] = []
    for method in cast(list[str], result.summary["methods"]):
        row = cast(dict[str, dict[str, object]], result.summary[method])
        clamp = row["clamp"]
        rows.append((method, "clamp", "force_error_max_step_mean_N",
                     float(cast(float, clamp["force_error_max_step_mean_N"]))))
        rows.append((method, "clamp", "stable", float(bool(clamp["stable"]))))
        for hand, values in row.items():
            if hand != "clamp":
                rows += [(method, hand, key.split("_")[2], float(cast(float, value)))
                         for key, value in values.items()]
    return rows
