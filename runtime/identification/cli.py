"""``haptic-codegen identify`` and ``haptic-codegen identification``: docs/identification.md#cli.

* ``identify PACKAGE --log LOG --out PARAMS``: least squares on the base parameters of the
  log (``log.npz`` of a run log with ``time``, ``theta_measured``, ``motor_current`` and K_t in
  its metadata), physically consistent; writes the parameter file PARAMS (JSON) and prints
  the estimates with their standard errors and the residual. PACKAGE is ``pantograph`` (the
  built-in device).
* ``identification excite --out DIR``: designs the excitation on the nominal model and
  tracks it on the simulated Pantograph, whose true parameters are nominal, perturbed with
  ``--perturbation-seed``, or read from ``--plant-parameters``; writes DIR/log.npz and
  DIR/log.csv (and DIR/true.json).
* ``identification study --out DIR``: the whole experiment of docs/results.md
  (:mod:`haptic_codegen.runtime.identification.study`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_PARAMETERS as PARAMETERS
from haptic_codegen.generated.native import pantograph, pantograph_identification
from haptic_codegen.runtime.core import options
from haptic_codegen.runtime.core.errors import ConfigurationError, InputShapeError
from haptic_codegen.runtime.core.log import RunLog, load
from haptic_codegen.runtime.core.parameter_file import read_parameter_file, write_parameter_file

__all__ = ["add_identification_arguments", "add_identify_arguments", "identification_main",
           "identify_main"]

SYSTEMS = ("pantograph",)


def add_identify_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``haptic-codegen identify``, each validated with its unit."""
    parser.add_argument("package", type=options.text,
                        help="the device: 'pantograph' (the built-in Pantograph) or a device "
                             "package folder generated with --identification")
    parser.add_argument("--log", type=options.text, required=True,
                        help="run log (log.npz) with time, theta_measured, motor_current")
    parser.add_argument("--out", type=options.text, required=True,
                        help="parameter file to write (JSON)")
    parser.add_argument("--parameters", type=options.text, default=None,
                        help="nominal parameter file (geometry and start of the fit); "
                             "default TABLE II of paper P")
    parser.add_argument("--cutoff", type=options.number("Hz", 0.0, 500.0), default=20.0,
                        help="zero-phase low-pass of the differentiation [Hz], below half "
                             "the log's rate")
    parser.add_argument("--trim", type=options.number("s", 0.0, 10.0, strict=False),
                        default=0.25, help="time discarded at each end of the log [s]")


def _parameters(parser: argparse.ArgumentParser, flag: str, path: str | None) -> np.ndarray:
    if path is None:
        return pantograph.DEFAULT_PARAMETERS.copy()
    try:
        return read_parameter_file(Path(path), "pantograph", PARAMETERS)
    except ConfigurationError as error:
        options.fail(parser, flag, f"{path}: {error}")
        raise


def identify_main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen identify``: 0, or 2 for a bad option."""
    from haptic_codegen.runtime.identification.fit import identify

    parser = arguments.parser
    if arguments.package not in SYSTEMS:
        return _identify_device(arguments)
    nominal = _parameters(parser, "--parameters", arguments.parameters)
    log = _log(parser, arguments.log)
    try:
        result = identify(log, nominal, float(arguments.cutoff), float(arguments.trim))
    except ConfigurationError as error:
        flag = {"cutoff_hz": "--cutoff"}.get(error.field, "--log")
        options.fail(parser, flag, str(error))
        raise
    out = write_parameter_file(Path(arguments.out), "pantograph", PARAMETERS,
                               result.parameters, {"identification": result.report(),
                                                   "log": str(arguments.log)})
    print(format_report(result.report()))
    print(f"parameters in {out}")
    return 0


def _log(parser: argparse.ArgumentParser, path: str) -> RunLog:
    try:
        return load(Path(path))
    except (OSError, ValueError, KeyError, InputShapeError) as error:
        options.fail(parser, "--log", f"{path} is not a readable run log "
                     f"({error.__class__.__name__}: {error}); expected a log.npz")
        raise


def _identify_device(arguments: argparse.Namespace) -> int:
    """``identify DIR``: a device package folder (docs/identification.md#user-devices)."""
    from haptic_codegen.runtime.identification.device_fit import (
        identify_device,
        load_device_package,
    )

    parser = arguments.parser
    if arguments.parameters is not None:
        options.fail(parser, "--parameters", "applies to 'pantograph' only (a device "
                     "package carries its description's parameters)")
    try:
        package = load_device_package(Path(arguments.package))
    except ConfigurationError as error:
        options.fail(parser, "PACKAGE", f"{arguments.package!r}: expected {error.expected}")
        raise
    log = _log(parser, arguments.log)
    try:
        report = identify_device(package, log, float(arguments.cutoff), float(arguments.trim))
    except ConfigurationError as error:
        options.fail(parser, {"cutoff_hz": "--cutoff"}.get(error.field, "--log"), str(error))
        raise
    out = Path(arguments.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    document = {"system": Path(arguments.package).resolve().name, "bodies": report["bodies"],
                "identification": report, "log": str(arguments.log)}
    out.write_text(json.dumps(document, indent=2) + "\n")
    print(format_report(report))
    print(f"bodies' inertial parameters in {out} (enter them in the description and "
          "regenerate the package)")
    return 0


def format_report(report: dict[str, object]) -> str:
    """The identification report as a text table (values, standard errors, residual)."""
    lines = [f"{'base parameter':<36}{'least squares':>15}{'std error':>12}{'consistent':>15}"]
    consistent: dict[str, float] = report["base_parameters"]  # type: ignore[assignment]
    fitted: dict[str, dict[str, float]] = report[  # type: ignore[assignment]
        "least_squares_base_parameters"]
    for name, entry in fitted.items():
        lines.append(f"{name:<36}{entry['value']:>15.6e}{entry['standard_error']:>12.2e}"
                     f"{consistent[name]:>15.6e}")
    lines.append(f"residual RMS {report['residual_rms_Nm']:.3e} N m (consistent "
                 f"{report['consistent_residual_rms_Nm']:.3e}) of torques RMS "
                 f"{report['torque_rms_Nm']:.3e} N m; condition number "
                 f"{report['condition_number']:.1f}; {report['samples']} samples")
    return "\n".join(lines)


def add_identification_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``haptic-codegen identification {excite,study}``."""
    parser.add_argument("action", choices=("excite", "study"),
                        help="excite: an excitation run logged for identify; study: the "
                             "perturbed-device experiment (docs/results.md)")
    parser.add_argument("--out", type=options.text, required=True, help="output folder")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this command's earlier output in --out")
    parser.add_argument("--perturbation-seed", type=options.number(
        "", 0, 2**63 - 1, strict=False, integer=True), default=None,
        help="excite: perturb the true device's inertial parameters by 15-30 %% with this "
             "seed; study: the seed (default 27)")
    parser.add_argument("--plant-parameters", type=options.text, default=None,
                        help="excite: parameter file of the true device")
    parser.add_argument("--periods", type=options.number("", 1, 100, strict=False,
                                                         integer=True),
                        default=4, help="excitation periods (2 s each)")


def identification_main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen identification``: 0, or 2 for a bad option."""
    from haptic_codegen.runtime.identification.excitation import design_excitation
    from haptic_codegen.runtime.identification.study import (
        excitation_config,
        format_table,
        perturbed_parameters,
        run_identification_study,
    )
    from haptic_codegen.runtime.identification.tracking import track_excitation

    parser, action = arguments.parser, arguments.action
    if arguments.plant_parameters is not None and (
            action == "study" or arguments.perturbation_seed is not None):
        options.fail(parser, "--plant-parameters", "applies to excite only, without "
                     "--perturbation-seed")
    out = options.prepare_output(parser, Path(arguments.out), f"identification {action}",
                                 arguments.overwrite)
    nominal = pantograph.DEFAULT_PARAMETERS.copy()
    if action == "study":
        seed = 27 if arguments.perturbation_seed is None else int(arguments.perturbation_seed)
        summary = run_identification_study(out, seed, int(arguments.periods))
        print(format_table(summary))
        print(f"summary in {out / 'summary.json'}")
        return 0
    if arguments.plant_parameters is not None:
        true = _parameters(parser, "--plant-parameters", arguments.plant_parameters)
    elif arguments.perturbation_seed is not None:
        true = perturbed_parameters(nominal, int(arguments.perturbation_seed))
    else:
        true = nominal
    config = excitation_config(nominal, true)
    limit = config.controller.torque_constant_nm_per_a * config.controller.current_limit_a
    log = track_excitation(config, design_excitation(nominal, 0.5 * limit),
                           int(arguments.periods))
    npz, csv = log.save(out)
    write_parameter_file(out / "true.json", "pantograph", PARAMETERS, true)
    errors = np.abs(log["theta_reference"] - log["theta"])
    print(json.dumps({"ticks": log.rows, "clipped_ticks": log.metadata["clipped_ticks"],
                      "tracking_error_max_rad": float(np.max(errors)),
                      "true_base_parameters": dict(zip(
                          pantograph_identification.BASE_PARAMETER_NAMES,
                          pantograph_identification.base_parameters(true).tolist(),
                          strict=True))}, indent=2))
    print(f"log in {npz} and {csv}; identify it with: haptic-codegen identify pantograph "
          f"--log {npz} --out PARAMS.json")
    return 0
