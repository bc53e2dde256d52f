"""Command-line interface ``haptic-codegen``.

Subcommands::

    demo: the model's figures, paper P's four experiments with defaults (claims table), and
        short runs of paper T's experiments (i)-(iv).
    pantograph EXPERIMENT --out DIR: one experiment of paper P (force-generation, observer,
        force-feeling, positioning), the settings sweep (sweep) or the estimator's transparency
        study (transparency).
    team EXPERIMENT --out DIR: one experiment of paper T (coop-translation, coop-rotation,
        relative-approach, pick-and-place, three-arm-carry), by the generated closed loop
        (``--backend numpy``: the numpy reference); its summary reports the real-time factor.
    study run --out DIR: the simulated user study (4 groups x subjects x trials).
    codegen --urdf PATH --tip LINK --name NAME --out DIR (or --model module:function): a
        self-contained package DIR/NAME for your own device.
    check NAME|DIR: the consistency suite of a device package or built-in device.
    device simulate PACKAGE --experiment NAME --out DIR (and device faults PACKAGE --out DIR):
        a generated device package simulated with its hardware: paper P's experiments, the
        transparency table, the fault campaign.
    faults --out DIR: the fault campaign of both systems, as a table.
    identify pantograph|DIR --log LOG --out PARAMS: identified parameters from an excitation
        log (the Pantograph, or a device package generated with --identification).
    identification excite|study --out DIR: an excitation run on the simulated Pantograph;
        the identification of a perturbed device and its felt force before and after.

Every option is validated when it is parsed: a bad value exits with status 2 and
``--flag: message (expected ...)``; options that do not apply to the chosen experiment are
refused; ``--out`` must be a new or empty folder (or the same command's earlier output with
``--overwrite``). Every command ends with a results table and the output path.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.core import options

__all__ = ["main"]


def _demo(arguments: argparse.Namespace) -> int:
    from haptic_codegen.runtime.pantograph import model_summary
    from haptic_codegen.runtime.pantograph.demo import run_demo

    arguments.out = options.prepare_output(arguments.parser, Path(arguments.out), "demo",
                                           arguments.overwrite)
    table = model_summary.format_table(model_summary.pantograph_summary())
    (arguments.out / "model_summary.txt").write_text(table + "\n")
    print(table)
    print()
    print(run_demo(arguments.out))
    print()
    print(_team_demo(arguments.out / "team"))
    print(f"\nlogs, summaries and figures in {arguments.out}")
    return 0


def _team_demo(out: Path) -> str:
    """Short runs of paper T's experiments (i)-(iv); their headline metrics."""
    from haptic_codegen.runtime.team.cli import run_experiment, write_result

    short = {"coop-translation": 4.0, "coop-rotation": 3.0, "relative-approach": 1.0,
             "pick-and-place": None}
    keys = {"coop-translation": "coop_velocity_error_mean_mps",
            "coop-rotation": "coop_angular_velocity_error_mean_radps",
            "relative-approach": "grip_force_plateau_N",
            "pick-and-place": "coop_velocity_error_mean_mps"}
    lines = ["paper T experiment (short run)   metric                                  simulated"]
    for name, duration in short.items():
        result = run_experiment(name, None, duration)
        write_result(result, out / name)
        value = result.summary.get(keys[name])
        shown = "-" if value is None else np.array2string(
            np.asarray(value, dtype=float), formatter={"float_kind": lambda x: f"{x:.2e}"})
        lines.append(f"{name:<32} {keys[name]:<39} {shown}")
    return "\n".join(lines)


def _pantograph(arguments: argparse.Namespace) -> int:
    from haptic_codegen.runtime.pantograph.cli import main as pantograph_main

    return pantograph_main(arguments)


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Help with the defaults shown and the descriptions as written."""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``haptic-codegen`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # The docstring's reST literal-block marker ("Subcommands::") reads as one colon here.
    description = (__doc__ or "").replace("::\n\n", ":\n")
    parser = argparse.ArgumentParser(prog="haptic-codegen", description=description,
                                     formatter_class=_HelpFormatter, allow_abbrev=False)
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="model figures and both papers' experiments",
                               formatter_class=_HelpFormatter, allow_abbrev=False)
    demo.add_argument("--out", type=options.text, default="out/demo", help="output folder")
    demo.add_argument("--overwrite", action="store_true",
                      help="replace the demo's earlier output in --out")
    demo.set_defaults(run=_demo, parser=demo)
    pantograph = commands.add_parser("pantograph", help="paper P's experiments",
                                     formatter_class=_HelpFormatter, allow_abbrev=False)
    from haptic_codegen.runtime.pantograph.cli import add_arguments

    pantograph.add_argument("experiment", choices=("force-generation", "observer",
                                                   "force-feeling", "positioning", "sweep",
                                                   "transparency"))
    add_arguments(pantograph)
    pantograph.add_argument("--quick", action="store_true",
                            help="sweep: a reduced grid; transparency: the 2 kN/m grasp only")
    pantograph.set_defaults(run=_pantograph, parser=pantograph)
    from haptic_codegen.runtime.team import cli as team_cli

    team = commands.add_parser("team", help="paper T's experiments (i)-(iv)",
                               formatter_class=_HelpFormatter, allow_abbrev=False)
    team_cli.add_arguments(team)
    team.set_defaults(run=team_cli.main, parser=team)
    from haptic_codegen.runtime.study import cli as study_cli

    study = commands.add_parser("study", help="paper T's simulated user study",
                                formatter_class=_HelpFormatter, allow_abbrev=False)
    study_cli.add_arguments(study)
    study.set_defaults(run=study_cli.main, parser=study)
    from haptic_codegen.runtime.fault_campaign import cli as faults_cli

    faults = commands.add_parser("faults", help="fault campaign of both systems, as a table",
                                 formatter_class=_HelpFormatter, allow_abbrev=False)
    faults_cli.add_arguments(faults)
    faults.set_defaults(run=faults_cli.main, parser=faults)
    from haptic_codegen.runtime.device import cli as device_runtime_cli
    device = commands.add_parser("device", help="simulate a generated device package",
                                 formatter_class=_HelpFormatter, allow_abbrev=False)
    device_runtime_cli.add_arguments(device)
    device.set_defaults(run=device_runtime_cli.main, parser=device)
    from haptic_codegen.runtime.identification import cli as identification_cli

    identify = commands.add_parser("identify", help="identify a device's parameters from a log",
                                   formatter_class=_HelpFormatter, allow_abbrev=False)
    identification_cli.add_identify_arguments(identify)
    identify.set_defaults(run=identification_cli.identify_main, parser=identify)
    identification = commands.add_parser(
        "identification", help="excitation runs and the identification study",
        formatter_class=_HelpFormatter, allow_abbrev=False)
    identification_cli.add_identification_arguments(identification)
    identification.set_defaults(run=identification_cli.identification_main,
                                parser=identification)
    from haptic_codegen.modeling.codegen import device_cli

    codegen = commands.add_parser("codegen", help="generate a package for your own device")
    device_cli.add_codegen_arguments(codegen)
    codegen.set_defaults(run=device_cli.codegen_main)
    check = commands.add_parser("check", help="consistency suite of a device package")
    device_cli.add_check_arguments(check)
    check.set_defaults(run=device_cli.check_main)
    arguments = parser.parse_args(argv)
    arguments.argv = argv
    status: int = arguments.run(arguments)
    return status


if __name__ == "__main__":
    sys.exit(main())
