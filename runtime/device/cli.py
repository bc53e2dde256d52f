"""``haptic-codegen device ...``: any generated device simulated with its hardware.

::

    haptic-codegen device simulate PACKAGE --experiment NAME --out DIR
    haptic-codegen device faults PACKAGE --out DIR

``PACKAGE`` is a folder written by ``haptic-codegen codegen ... --dobc`` (``--estimator`` adds
the EKF to the transparency table) from a description with the device's hardware
(docs/devices.md#simulating-a-device). Each command writes ``DIR/summary.json`` (the metrics
with SI units in their names, the configuration, the fault counts), ``DIR/logs/<run>/`` and
the figures, and prints the metrics table (``faults``: the campaign table, also
``DIR/faults.csv``).
"""

from __future__ import annotations

import argparse
import csv
from dataclasses import asdict
from pathlib import Path
from typing import cast

from haptic_codegen.runtime.core import options, results
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.device import experiments
from haptic_codegen.runtime.device.controller import LAWS, OBSERVERS, ControllerSettings
from haptic_codegen.runtime.device.faults import fault_campaign
from haptic_codegen.runtime.device.figures import save_figures
from haptic_codegen.runtime.device.hardware.hand import HAND_MODELS
from haptic_codegen.runtime.device.package import DevicePackage, load_device
from haptic_codegen.runtime.device.simulation import DeviceRun

__all__ = ["EXPERIMENTS", "add_arguments", "main"]

EXPERIMENTS = ("force-generation", "observer", "force-feeling", "transparency")
FLAGS = {"law": "--law", "observer": "--observer", "rate_hz": "--rate", "rate": "--rate",
         "observer_gain_radps": "--gain", "gain": "--gain", "hand": "--hand",
         "package": "PACKAGE", "out": "--out", "experiment": "--experiment"}


def _hands(value: str) -> tuple[str, ...]:
    names = tuple(part.strip() for part in value.split(",") if part.strip())
    if not names or any(name not in HAND_MODELS for name in names):
        raise argparse.ArgumentTypeError(
            f"{value!r} is not a list of hand models (expected grasp, rigid or grasp,rigid)")
    return tuple(dict.fromkeys(names))


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("package", type=options.text, metavar="PACKAGE",
                        help="package folder written by `haptic-codegen codegen ... --dobc`")
    parser.add_argument("--out", type=options.text, required=True,
                        help="output folder (new or empty)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this command's earlier output in --out")
    defaults = ControllerSettings()
    parser.add_argument("--rate", type=options.number("Hz", 100.0, 20000.0, strict=False),
                        default=defaults.rate_hz, help="control rate [Hz]")
    parser.add_argument("--gain", type=options.number("rad/s", 0.0, 5000.0),
                        default=defaults.observer_gain_radps,
                        help="observer gain g [rad/s], below pi * --rate")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The subcommands ``simulate`` and ``faults`` of ``haptic-codegen device``."""
    commands = parser.add_subparsers(dest="device_command", required=True)
    simulate = commands.add_parser("simulate", help="one experiment on a device package",
                                   formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                   allow_abbrev=False)
    _common(simulate)
    simulate.add_argument("--experiment", choices=EXPERIMENTS, required=True,
                          help="the experiment (docs/devices.md#experiments)")
    simulate.add_argument("--law", choices=LAWS, default=ControllerSettings().law,
                          help="compensation law (force-generation also runs 'none', "
                               "force-feeling 'none' and 'literal')")
    simulate.add_argument("--observer", choices=OBSERVERS,
                          default=ControllerSettings().observer, help="disturbance observer")
    simulate.add_argument("--hand", type=_hands, default=HAND_MODELS,
                          help="force-feeling, transparency: the hand models, grasp, rigid "
                               "or grasp,rigid (reported side by side)")
    simulate.add_argument("--axis", type=options.text, default=None,
                          help="force-feeling, transparency: the task axis of the hand's "
                               "motion and F_ref (default the package's first, e.g. x or rx)")
    simulate.set_defaults(device_run=_simulate, parser=simulate)
    faults = commands.add_parser("faults", help="the fault campaign of a device package",
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                 allow_abbrev=False)
    _common(faults)
    faults.set_defaults(device_run=_faults, parser=faults)


def _package(parser: argparse.ArgumentParser, folder: str) -> DevicePackage:
    try:
        return load_device(Path(folder))
    except ConfigurationError as error:
        options.fail(parser, "PACKAGE", f"{folder}: {error.expected}")
        raise


def _base(arguments: argparse.Namespace, package: DevicePackage) -> DeviceRun:
    try:
        settings = ControllerSettings(
            law=getattr(arguments, "law", "inertia"),
            observer=getattr(arguments, "observer", "corrected"), rate_hz=arguments.rate,
            observer_gain_radps=arguments.gain)
        return experiments.default_run(package, settings)
    except ConfigurationError as error:
        options.report_configuration_error(arguments.parser, error, FLAGS)
        raise


def _write(result: ExperimentResult, base: DeviceRun, out: Path) -> Path:
    configuration: dict[str, object] = {
        "device": base.package.name, "controller": asdict(base.controller),
        "hand": asdict(base.hand), "substeps": base.substeps,
        "task_axes": list(base.package.task_axes)}
    return results.write_result(result, out, save_figures, configuration)


def _simulate(arguments: argparse.Namespace) -> int:
    parser = arguments.parser
    given = options.explicit_flags(parser, arguments.argv)
    if "hand" in given and arguments.experiment not in ("force-feeling", "transparency"):
        options.fail(parser, "--hand", f"does not apply to {arguments.experiment} "
                                       "(force-feeling and transparency only)")
    if "axis" in given and arguments.experiment not in ("force-feeling", "transparency"):
        options.fail(parser, "--axis", f"does not apply to {arguments.experiment} "
                                       "(force-feeling and transparency only)")
    package = _package(parser, arguments.package)
    axis = 0
    if arguments.axis is not None:
        if arguments.axis not in package.task_axes:
            options.fail(parser, "--axis", f"{arguments.axis!r} is not a task axis of "
                                           f"'{package.name}' (expected one of "
                                           f"{', '.join(package.task_axes)})")
        axis = package.task_axes.index(arguments.axis)
    base = _base(arguments, package)
    out = options.prepare_output(parser, Path(arguments.out),
                                 f"device simulate {arguments.experiment}", arguments.overwrite)
    runs = {"force-generation": lambda: experiments.force_generation(base),
            "observer": lambda: experiments.observer_without_operator(base),
            "force-feeling": lambda: experiments.force_feeling(base, hands=arguments.hand,
                                                               axis=axis),
            "transparency": lambda: experiments.transparency(base, hands=arguments.hand,
                                                             axis=axis)}
    result = runs[arguments.experiment]()
    path = _write(result, base, out)
    if arguments.experiment == "transparency":
        _write_table(result, out / "transparency.csv")
    print(results.format_summary(result.summary, path))
    return 0


def _write_table(result: ExperimentResult, path: Path) -> None:
    """The transparency table (:func:`experiments.transparency_table`) as CSV."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["method", "case", "frequency_hz_or_metric", "value_SI"])
        writer.writerows(experiments.transparency_table(result))


def _faults(arguments: argparse.Namespace) -> int:
    parser = arguments.parser
    package = _package(parser, arguments.package)
    base = _base(arguments, package)
    out = options.prepare_output(parser, Path(arguments.out), "device faults",
                                 arguments.overwrite)
    result = fault_campaign(base)
    rows = cast(list[dict[str, object]], result.summary["cases"])
    with (out / "faults.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    path = _write(result, base, out)
    columns = ("channel", "joint", "fault", "magnitude", "detected_tick",
               "max_motor_current_A", "current_within_limit", "no_reversed_force", "outcome")
    print("  ".join(columns))
    for row in rows:
        print("  ".join(str(row[column]) for column in columns))
    print(f"\n{len(rows)} cases; within limit: {result.summary['all_within_limit']}; no "
          f"reversed force: {result.summary['no_reversed_force']}; written to {path}")
    return 0


def main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen device <command>``."""
    status: int = arguments.device_run(arguments)
    return status
