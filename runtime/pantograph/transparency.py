"""Transparency study: TRUE felt force of paper P's DOBC, today's default and the EKF.

See docs/experiments.md#transparency.
``haptic-codegen pantograph transparency --out DIR`` (or ``python -m`` this module) runs

* force feeling (F_ref = 50 mN along x, the hand's reference 20 mm along x about home,
  3 s, the first second discarded), for each hand model of ``--hand``:

  - ``grasp``: method x hand frequency (0.5, 2, 3, 5 Hz) x grasp stiffness (1, 2, 5 kN/m and
    a near-rigid 100 kN/m: the hand's mass on the handle through a contact 50 times stiffer
    than the default one) at 1 kHz with 100k CPR encoders, and at 2 kN/m also with x4
    encoders (400k CPR) and at 10 kHz;
  - ``rigid``: method x hand frequency with the rigid hand (its mass on the handle, its
    spring-damper to the moving reference:
    :mod:`haptic_codegen.runtime.pantograph.hardware.rigid_hand`) at 1 kHz, 100k CPR, every
    method in the device-object loop (the EKF as the per-tick
    :class:`~haptic_codegen.runtime.pantograph.ekf.Estimator`, fed the measured current);

  TRUE felt force (the force of the handle on the hand) minus F_ref, RMS and peak;
* experiment A on the Nano17 clamp (F_ref steps 0, 30, 70, 120, 50, 0 mN) for every method
  and setting: mean |contact force - F_ref| over the second half of each step, the ripple
  (its largest standard deviation there) and the saturated ticks; ``stable`` when the mean
  error is under paper P's 7 mN and no tick saturates, ``limit_cycle`` when the ripple of a
  stable run exceeds 1 mN (a bounded oscillation, quantisation-driven).

Methods: ``paper_dobc`` (paper P eqs. 20 + 22 + 23 as printed: literal law, printed
observer), ``default`` (inertia law, corrected observer, 40 Hz acceleration filter, g = 23
rad/s), ``ekf`` (the generated EKF with the random-walk force model and its inertia law,
the defaults of :class:`~haptic_codegen.runtime.pantograph.estimator.EstimatorConfig`),
``ekf_integrated`` (the same with the integrated random-walk force model), ``ekf_fc18``
(the default EKF with the compensation cut-off f_c raised from 14 to 18 Hz). Writes
``transparency.csv``, ``summary.json`` and ``felt_force_vs_frequency.png``; the summary's
``felt_rms_N`` gives, per method and hand frequency, the headline grasp (2 kN/m) and the
rigid hand side by side. ``haptic-codegen pantograph transparency --parameters FILE
[--plant-parameters FILE]`` gives the model (controller, estimator) identified parameters
(docs/identification.md) and the simulated device its own; a device that differs from the
model runs every method in the device-object loop (the generated closed loops share one
parameter vector between plant and controller).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.core import options
from haptic_codegen.runtime.device.hardware.drive import EncoderConfig
from haptic_codegen.runtime.device.hardware.hand import HAND_MODELS, HandConfig, Sinusoid
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.estimator import EstimatorConfig, simulate_estimator
from haptic_codegen.runtime.pantograph.fast_loop import FAST_PLANT_SUBSTEPS, simulate_fast
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

__all__ = ["FREQUENCIES_HZ", "GRASPS_N_PER_M", "METHODS", "Case", "cases", "clamp_case",
           "hand_models", "main", "run_case", "run_study"]

METHODS = ("paper_dobc", "default", "ekf", "ekf_integrated", "ekf_fc18")
FREQUENCIES_HZ = (0.5, 2.0, 3.0, 5.0)
#: Grasp stiffnesses [N/m]; the last is the near-rigid grasp (the hand's mass on the handle).
GRASPS_N_PER_M = (1000.0, 2000.0, 5000.0, 100_000.0)
HOME_M = (-0.0125, 0.080)
_FORCE_REFERENCE_N, _AMPLITUDE_M, _SETTLE_S = 0.05, 0.02, 1.0
_CLAMP_LEVELS_N, _CLAMP_HOLD_S = (0.0, 0.03, 0.07, 0.12, 0.05, 0.0), 0.5


#: The EKF methods' estimator settings.
_ESTIMATORS = {"ekf": EstimatorConfig(),
               "ekf_integrated": EstimatorConfig(force_model="integrated"),
               "ekf_fc18": EstimatorConfig(compensation_cutoff_hz=18.0)}


@dataclass(frozen=True)
class Case:
    """One run: a method on a hand motion (frequency 0 = the Nano17 clamp) and hardware.

    ``grasp_n_per_m`` is 0 where it does not apply (the clamp, the rigid hand); ``hand`` is
    the hand model (``grasp`` or ``rigid``).
    """

    method: str
    frequency_hz: float
    grasp_n_per_m: float
    rate_hz: float = 1000.0
    counts_per_turn: int = 100_000
    hand: str = "grasp"
    parameters: tuple[float, ...] | None = None
    plant_parameters: tuple[float, ...] | None = None

    def row(self) -> dict[str, object]:
        """The case's fields for the CSV: the parameter vectors only by whether they are set."""
        fields = asdict(self)
        for name in ("parameters", "plant_parameters"):
            fields[name] = "nominal" if fields[name] is None else "given"
        return fields


def _run(method: str, config: SimulationConfig) -> tuple[dict[str, np.ndarray], int]:
    """(log columns, saturated ticks) of ``config`` under ``method``."""
    if method not in METHODS:
        raise ValueError(f"method {method!r}: expected one of {METHODS}")
    # the rigid hand, or a device that differs from the model: the device-object loop
    if config.hand.model == "rigid" or config.plant_parameters is not None:
        if method in _ESTIMATORS:
            config = replace(config, estimator=_ESTIMATORS[method])
        elif method == "paper_dobc":
            config = replace(config, controller=replace(config.controller, law="literal",
                                                        observer="printed"))
        result = simulate(config)
    elif method == "ekf_fc18":
        result = simulate_estimator(config, EstimatorConfig(compensation_cutoff_hz=18.0))
    elif method.startswith("ekf"):
        model = "integrated" if method == "ekf_integrated" else "random_walk"
        result = simulate_estimator(config, EstimatorConfig(force_model=model))
    elif method == "default" and config.hand_trajectory is not None:
        result = simulate_fast(config)
    elif method == "default":  # the clamp: the device-object loop (no hand-force latch)
        result = simulate(config)
    elif method == "paper_dobc":
        result = simulate(replace(config, controller=replace(
            config.controller, law="literal", observer="printed")))
    else:
        raise ValueError(f"method {method!r}: expected one of {METHODS}")
    log = result.log
    columns = {name: np.asarray(log[name]) for name in ("time", "position", "felt_force",
                                                          "force_reference")}
    return columns, int(result.fault_counts.get("current_saturation", 0))


def _base(case: Case, duration_s: float) -> SimulationConfig:
    controller = ControllerConfig(rate_hz=case.rate_hz)
    config = SimulationConfig(
        duration_s=duration_s, start_position_m=HOME_M, controller=controller,
        plant_step_s=controller.period_s / FAST_PLANT_SUBSTEPS,
        encoder=EncoderConfig(quadrature_x4=case.counts_per_turn == 400_000),
        plant_parameters=case.plant_parameters)
    return config if case.parameters is None else replace(config, parameters=case.parameters)


def run_case(case: Case, duration_s: float = 3.0) -> dict[str, object]:
    """TRUE felt force of one force-feeling run, SI units in the keys.

    Returns:
        The case's fields, ``felt_rms_N`` and ``felt_peak_N`` (|F_h - F_ref| after the first
        second), ``saturated_ticks``.
    """
    config = replace(
        _base(case, duration_s),
        hand_trajectory=Sinusoid(np.array(HOME_M), np.array([_AMPLITUDE_M, 0.0]),
                                 case.frequency_hz),
        hand=(HandConfig(model="rigid") if case.hand == "rigid"
              else HandConfig(grasp_stiffness_n_per_m=case.grasp_n_per_m)),
        force_reference=lambda _t, _e: np.array([_FORCE_REFERENCE_N, 0.0]))
    log, saturated = _run(case.method, config)
    settled = log["time"] >= _SETTLE_S
    error = np.linalg.norm(log["felt_force"][settled] - log["force_reference"][settled], axis=1)
    return {**case.row(), "felt_rms_N": float(np.sqrt(np.mean(error**2))),
            "felt_peak_N": float(np.max(error)), "saturated_ticks": saturated}


def _steps(time: float, _position: np.ndarray | None) -> np.ndarray:
    index = min(int(time / _CLAMP_HOLD_S), len(_CLAMP_LEVELS_N) - 1)
    return np.array([_CLAMP_LEVELS_N[index], 0.0])


def clamp_case(case: Case) -> dict[str, object]:
    """Experiment A (Nano17 clamp) under ``case.method`` and its hardware.

    Returns:
        ``clamp_error_mean_N`` (mean over the steps of the mean |F_contact,x - F_ref|, second
        half of each step), ``clamp_ripple_N`` (largest standard deviation of F_contact,x in
        those windows), ``saturated_ticks``, ``stable`` and ``limit_cycle``.
    """
    base = _base(case, _CLAMP_HOLD_S * len(_CLAMP_LEVELS_N))
    config = replace(base, hand_trajectory=None, sensor_contact=True, force_reference=_steps)
    log, saturated = _run(case.method, config)
    sensor, anchor = config.force_sensor, np.array(HOME_M)
    velocity = np.gradient(log["position"][:, 0], log["time"])
    contact = (sensor.stiffness_n_per_m * (log["position"][:, 0] - anchor[0])
               + sensor.damping_n_s_per_m * velocity)
    errors, ripples = [], []
    for index in range(1, len(_CLAMP_LEVELS_N)):
        start = index * _CLAMP_HOLD_S
        window = (log["time"] >= start + 0.5 * _CLAMP_HOLD_S) & (log["time"] < start
                                                                  + _CLAMP_HOLD_S)
        errors.append(float(np.mean(np.abs(contact[window] - _CLAMP_LEVELS_N[index]))))
        ripples.append(float(np.std(contact[window])))
    error = float(np.mean(errors)) if np.all(np.isfinite(errors)) else math.inf
    return {**case.row(), "clamp_error_mean_N": error, "clamp_ripple_N": max(ripples),
            "saturated_ticks": saturated, "stable": bool(error < 0.007 and saturated == 0),
            "limit_cycle": bool(error < 0.007 and saturated == 0 and max(ripples) > 1e-3)}


def cases(quick: bool = False, hands: Sequence[str] = HAND_MODELS
          ) -> tuple[list[Case], list[Case]]:
    """(force-feeling cases, clamp cases) of the study (module docstring).

    ``quick``: the 2 kN/m grasp at 1 kHz, 100k CPR only (and the rigid hand). ``hands``: the
    hand models of the force-feeling runs.
    """
    methods, feel = METHODS, []
    grasps = (2000.0,) if quick else GRASPS_N_PER_M
    for method in methods:
        for frequency in FREQUENCIES_HZ:
            if "grasp" in hands:
                feel += [Case(method, frequency, grasp) for grasp in grasps]
            if "grasp" in hands and not quick:
                feel += [Case(method, frequency, 2000.0, 1000.0, 400_000),
                         Case(method, frequency, 2000.0, 10_000.0, 100_000)]
            if "rigid" in hands:
                feel.append(Case(method, frequency, 0.0, hand="rigid"))
    hardware = [(1000.0, 100_000)] if quick else [(1000.0, 100_000), (1000.0, 400_000),
                                                  (10_000.0, 100_000)]
    clamp = [Case(method, 0.0, 0.0, rate, counts) for method in methods
             for rate, counts in hardware]
    return feel, clamp


def _one(item: tuple[str, Case]) -> dict[str, object]:
    kind, case = item
    row = run_case(case) if kind == "feel" else clamp_case(case)
    return {"kind": kind, **row}


def hand_models(value: str) -> tuple[str, ...]:
    """An argparse ``type`` for ``--hand``: ``grasp``, ``rigid`` or both, comma-separated."""
    names = tuple(dict.fromkeys(part.strip() for part in value.split(",")))
    if not names or any(name not in HAND_MODELS for name in names):
        raise argparse.ArgumentTypeError(
            f"{value!r}: expected one of {', '.join(HAND_MODELS)} or both separated by a "
            "comma (e.g. --hand grasp,rigid)")
    return names


def _side_by_side(rows: list[dict[str, object]]) -> dict[str, dict[str, dict[str, float]]]:
    """Felt RMS [N] per method and frequency: the 2 kN/m grasp and the rigid hand."""
    table: dict[str, dict[str, dict[str, float]]] = {}
    for row in rows:
        if row["kind"] != "feel" or row["rate_hz"] != 1000.0 or row[
                "counts_per_turn"] != 100_000 or row["grasp_n_per_m"] not in (0.0, 2000.0):
            continue
        hand = "rigid" if row["hand"] == "rigid" else "grasp_2kN_per_m"
        cell = table.setdefault(str(row["method"]), {}).setdefault(
            f"{row['frequency_hz']:g}Hz", {})
        cell[hand] = float(row["felt_rms_N"])  # type: ignore[arg-type]
    return table


def run_study(out: Path, quick: bool = False, jobs: int = 2,
              hands: Sequence[str] = HAND_MODELS,
              parameters: tuple[float, ...] | None = None,
              plant_parameters: tuple[float, ...] | None = None) -> list[dict[str, object]]:
    """Run every case (``jobs`` processes); write the CSV, the summary and the figure.

    Args:
        out: Output folder.
        quick: The reduced grid of :func:`cases`.
        jobs: Local processes.
        hands: The hand models of the force-feeling runs (``grasp``, ``rigid``).
        parameters: The model's (18,) parameter vector (controller, estimator), e.g. an
            identified one (docs/identification.md); None for TABLE II's.
        plant_parameters: The TRUE device's, where it differs from the model; None for the
            model's.

    Returns:
        One row per run (the CSV's).
    """
    feel, clamp = ([replace(case, parameters=parameters, plant_parameters=plant_parameters)
                    for case in group] for group in cases(quick, hands))
    work = [("feel", case) for case in feel] + [("clamp", case) for case in clamp]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            rows = list(pool.map(_one, work))
    else:
        rows = [_one(item) for item in work]
    out.mkdir(parents=True, exist_ok=True)
    columns = sorted({key for row in rows for key in row})
    with (out / "transparency.csv").open("w", newline="") as stream:
        writer = csv.DictWriter(stream, columns)
        writer.writeheader()
        writer.writerows(rows)
    summary = {"headline": "felt force RMS [N], 1 kHz, 100k CPR: the grasp 2 kN/m (the "
                           "README's hand model) and the rigid hand side by side",
               "felt_rms_N": _side_by_side(rows),
               "clamp_stable": {f"{row['method']} {row['rate_hz']:g} Hz {row['counts_per_turn']}":
                                row["stable"] for row in rows if row["kind"] == "clamp"}}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    from haptic_codegen.runtime.pantograph.transparency_figure import draw

    draw(rows, out / "felt_force_vs_frequency.png")
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """``--out DIR [--overwrite] [--quick] [--jobs N]``: 0, or 2 for a bad option."""
    parser = argparse.ArgumentParser(prog="python -m haptic_codegen.runtime.pantograph."
                                     "transparency",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=options.text, required=True, help="output folder")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this command's earlier output in --out")
    parser.add_argument("--quick", action="store_true",
                        help="the 2 kN/m grasp only (and the rigid hand)")
    parser.add_argument("--hand", type=hand_models, default=HAND_MODELS,
                        help="hand models of the force-feeling runs: grasp, rigid or "
                             "grasp,rigid (default both)")
    parser.add_argument("--jobs", type=options.number("processes", 1, 64, strict=False,
                                                      integer=True),
                        default=2, help="local processes (default 2)")
    arguments = parser.parse_args(argv)
    out = options.prepare_output(parser, Path(arguments.out), "pantograph transparency",
                                 arguments.overwrite)
    rows = run_study(out, arguments.quick, int(arguments.jobs), arguments.hand)
    print(f"{len(rows)} runs in {out / 'transparency.csv'}")
    print(format_table(rows))
    return 0


def format_table(rows: list[dict[str, object]]) -> str:
    """The summary's felt force RMS [mN] as a text table, grasp and rigid hand side by side."""
    table = _side_by_side(rows)
    frequencies = [f"{f:g}Hz" for f in FREQUENCIES_HZ]
    lines = ["felt force RMS [mN] (grasp 2 kN/m | rigid hand), 1 kHz, 100k CPR",
             f"{'method':<16}" + "".join(f"{f:>18}" for f in frequencies)]
    for method, cells in table.items():
        shown = []
        for frequency in frequencies:
            cell = cells.get(frequency, {})
            pair = [cell.get(hand) for hand in ("grasp_2kN_per_m", "rigid")]
            shown.append(" | ".join("-" if v is None else f"{1e3 * v:.1f}" for v in pair))
        lines.append(f"{method:<16}" + "".join(f"{text:>18}" for text in shown))
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
