"""Identification of a perturbed simulated Pantograph, and the felt force before and after.

docs/identification.md#cli and docs/results.md#identification-of-a-perturbed-device.
``haptic-codegen identification study --out DIR --seed S``:

1. the TRUE device: TABLE II's parameters (paper P) with every inertial entry (masses,
   centres of mass, centroidal inertias, rotor inertia) scaled by 1 +/- U(15 %, 30 %), signs
   and sizes drawn with ``seed`` (:func:`perturbed_parameters`);
2. an excitation designed on the nominal model (:func:`~.excitation.design_excitation`),
   tracked on the true device (:func:`~.tracking.track_excitation`), logged;
3. the identification of that log (:func:`~.fit.identify`), written as a parameter file;
4. the transparency runs of the EKF (force feeling, F_ref = 50 mN, the hand 20 mm along x at
   2 and 3 Hz, the 2 kN/m grasp and the rigid hand: :func:`haptic_codegen.runtime.pantograph.
   transparency.run_case`) on the true device with the model's parameters nominal, identified
   and true; the felt-force RMS of each and the base-parameter errors.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_PARAMETERS as PARAMETERS
from haptic_codegen.generated.native import pantograph, pantograph_identification
from haptic_codegen.runtime.core.parameter_file import write_parameter_file
from haptic_codegen.runtime.identification.excitation import FourierTrajectory, design_excitation
from haptic_codegen.runtime.identification.fit import Identification, identify
from haptic_codegen.runtime.identification.tracking import track_excitation
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig
from haptic_codegen.runtime.pantograph.transparency import Case, run_case

__all__ = ["INERTIAL_NAMES", "excitation_config", "felt_force_rms", "format_table",
           "perturbed_parameters", "run_identification_study"]

#: The inertial entries of the parameter vector (the geometry l1..l5 is kept).
INERTIAL_NAMES = tuple(name for name in PARAMETERS.names if not name.startswith("l"))
#: Targets of the felt-force RMS [N] (docs/results.md): 5 mN at 2 Hz, 10 mN at 3 Hz.
TARGETS_N = {2.0: 0.005, 3.0: 0.010}


def perturbed_parameters(nominal: np.ndarray, seed: int, low: float = 0.15,
                         high: float = 0.30) -> np.ndarray:
    """A device whose inertial entries are ``nominal``'s scaled by 1 +/- U(low, high).

    Args:
        nominal: (18,) parameter vector.
        seed: numpy Generator seed of the signs and sizes.
        low: Smallest relative change (0.15: 15 %).
        high: Largest relative change (0.30: 30 %).

    Returns:
        (18,) parameter vector, validated (centres of mass stay on their links).
    """
    rng = np.random.default_rng(seed)
    perturbed = np.asarray(nominal, dtype=np.float64).copy()
    for name in INERTIAL_NAMES:
        index = PARAMETERS.index(name)
        perturbed[index] *= 1.0 + rng.choice((-1.0, 1.0)) * rng.uniform(low, high)
    PARAMETERS.validate(perturbed)
    return perturbed


def excitation_config(model: np.ndarray, true: np.ndarray) -> SimulationConfig:
    """The simulated hardware of the excitation run: 1 kHz, 100k CPR, 16-bit DAC, 50 us RK4."""
    return SimulationConfig(duration_s=1.0, controller=ControllerConfig(),
                            parameters=tuple(model.tolist()),
                            plant_parameters=tuple(true.tolist()))


def _base_errors(estimate: np.ndarray, true: np.ndarray) -> np.ndarray:
    """|beta(estimate) - beta(true)| / |beta(true)| per base parameter."""
    reference = pantograph_identification.base_parameters(true)
    return np.abs(pantograph_identification.base_parameters(estimate) - reference) / np.abs(
        reference)


def felt_force_rms(method: str, model: np.ndarray, true: np.ndarray, frequency: float,
                   hand: str) -> float:
    """TRUE felt-force RMS [N] of a transparency run on the device ``true``.

    Args:
        method: A transparency method (``ekf``, ``ekf_fc18``, ...).
        model: The model's (18,) parameters (controller, estimator).
        true: The device's (18,) parameters (plant).
        frequency: Hand frequency [Hz] (20 mm along x, F_ref = 50 mN).
        hand: ``grasp`` (2 kN/m) or ``rigid``.
    """
    case = Case(method, frequency, 0.0 if hand == "rigid" else 2000.0, hand=hand,
                parameters=tuple(model.tolist()), plant_parameters=tuple(true.tolist()))
    return float(run_case(case)["felt_rms_N"])  # type: ignore[arg-type]


def run_identification_study(out: Path, seed: int = 27, periods: int = 4,
                             frequencies: Sequence[float] = (2.0, 3.0),
                             hands: Sequence[str] = ("grasp", "rigid"),
                             methods: Sequence[str] = ("ekf", "ekf_fc18"),
                             trajectory: FourierTrajectory | None = None
                             ) -> dict[str, object]:
    """Run the study (module docstring) and write ``out``.

    Args:
        out: Output folder: ``excitation/log.npz``, ``identified.json`` (parameter file),
            ``summary.json``.
        seed: Of the perturbation.
        periods: Excitation periods.
        frequencies: Hand frequencies of the transparency runs [Hz].
        hands: Hand models of the transparency runs.
        methods: Transparency methods (``ekf``: f_c = 14 Hz, ``ekf_fc18``: 18 Hz).
        trajectory: The excitation, or None to design one.

    Returns:
        The summary: parameters, base-parameter errors, identification report, felt RMS [N]
        per model, method, hand and frequency.
    """
    nominal = pantograph.DEFAULT_PARAMETERS.copy()
    true = perturbed_parameters(nominal, seed)
    config = excitation_config(nominal, true)
    limit = config.controller.torque_constant_nm_per_a * config.controller.current_limit_a
    trajectory = trajectory or design_excitation(nominal, 0.5 * limit)
    log = track_excitation(config, trajectory, periods)
    log.save(out / "excitation")
    result: Identification = identify(log, nominal)
    write_parameter_file(out / "identified.json", "pantograph", PARAMETERS, result.parameters,
                         {"identification": result.report()})
    models = {"nominal": nominal, "identified": result.parameters, "true": true}
    felt = {name: {method: {hand: {f"{f:g}Hz": felt_force_rms(method, p, true, f, hand)
                                   for f in frequencies} for hand in hands}
                   for method in methods} for name, p in models.items()}
    summary: dict[str, object] = {
        "seed": seed, "parameter_names": list(PARAMETERS.names),
        "nominal": nominal.tolist(), "true": true.tolist(),
        "identified": result.parameters.tolist(),
        "base_parameter_names": list(result.base_names),
        "base_true": pantograph_identification.base_parameters(true).tolist(),
        "base_relative_error": {name: _base_errors(p, true).tolist()
                                for name, p in models.items() if name != "true"},
        "identification": result.report(), "clipped_ticks": log.metadata["clipped_ticks"],
        "trajectory": trajectory.as_dict(), "felt_rms_N": felt}
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def format_table(summary: dict[str, object]) -> str:
    """The summary as a Markdown table: felt RMS [mN] and base-parameter errors per model."""
    felt: dict[str, dict[str, dict[str, dict[str, float]]]] = summary[  # type: ignore[assignment]
        "felt_rms_N"]
    errors: dict[str, list[float]] = summary["base_relative_error"]  # type: ignore[assignment]
    first = next(iter(next(iter(felt.values())).values()))
    columns = [(hand, frequency) for hand, cells in first.items() for frequency in cells]
    header = ("| model | method | " + " | ".join(f"felt, {hand} hand, {f} [mN]"
                                                for hand, f in columns)
              + " | base-parameter error, largest [%] |")
    lines = [header, "|" + "---|" * (len(columns) + 3)]
    for model, methods in felt.items():
        error = f"{100 * max(errors[model]):.2f}" if model in errors else "0"
        for method, cells in methods.items():
            shown = [f"{1e3 * cells[hand][f]:.1f}" for hand, f in columns]
            lines.append(f"| {model} | {method} | " + " | ".join(shown) + f" | {error} |")
    return "\n".join(lines)

