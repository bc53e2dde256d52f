"""``haptic-codegen pantograph ...``: paper P's experiments from the command line.

Each experiment writes ``DIR/summary.json`` (metrics with units in their names, the
configuration, the fault counts), ``DIR/logs/<run>/log.npz`` and ``log.csv`` (the run-log
format of :mod:`haptic_codegen.runtime.core.log`) and the figures ``DIR/*.png``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path

from haptic_codegen.generated.layouts import PANTOGRAPH_PARAMETERS as PARAMETERS
from haptic_codegen.runtime.campaign import cli as campaign_cli
from haptic_codegen.runtime.core import options, results
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.parameter_file import read_parameter_file
from haptic_codegen.runtime.core.progress import ProgressBar
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.device.hardware.drive import EncoderConfig
from haptic_codegen.runtime.device.hardware.force_sensor import ForceSensorConfig
from haptic_codegen.runtime.device.hardware.hand import HAND_MODELS
from haptic_codegen.runtime.pantograph import experiments
from haptic_codegen.runtime.pantograph.controller import LAWS, OBSERVERS, ControllerConfig
from haptic_codegen.runtime.pantograph.figures import save_figures
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig
from haptic_codegen.runtime.pantograph.transparency import hand_models

__all__ = ["EXPERIMENTS", "add_arguments", "base_config", "run_experiment", "write_result"]

EXPERIMENTS: dict[str, Callable[..., ExperimentResult]] = {
    "force-generation": experiments.force_generation,
    "observer": experiments.observer_without_operator,
    "force-feeling": experiments.force_feeling,
    "positioning": experiments.positioning,
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options shared by every Pantograph experiment (each validated with its unit)."""
    defaults = ControllerConfig()
    parser.add_argument("--out", type=options.text, required=True,
                        help="output folder (new or empty; the sweep's results store)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this experiment's earlier output in --out (not sweep)")
    parser.add_argument("--rate", type=options.number("Hz", 100.0, 20000.0, strict=False),
                        default=defaults.rate_hz, help="control rate [Hz] (a haptic loop)")
    parser.add_argument("--gain", type=options.number("rad/s", 0.0, 5000.0),
                        default=defaults.observer_gain_radps,
                        help="observer gain g [rad/s], below the Nyquist rate pi * --rate")
    parser.add_argument("--law", choices=LAWS, default=defaults.law,
                        help="compensation law (force-generation also runs 'none', "
                             "force-feeling also 'none' and 'literal', as paper P does)")
    parser.add_argument("--observer", choices=OBSERVERS, default=defaults.observer,
                        help="disturbance observer ('printed' = paper P eq. 22 as printed)")
    parser.add_argument("--velocity-cutoff", type=options.number("Hz", 0.0, 10000.0),
                        default=defaults.velocity_cutoff_hz,
                        help="low-pass of the velocity estimate [Hz], below --rate / 2")
    parser.add_argument("--acceleration-cutoff", type=options.number("Hz", 0.0, 10000.0),
                        default=defaults.acceleration_cutoff_hz,
                        help="low-pass of the acceleration estimate [Hz], below --rate / 2")
    parser.add_argument("--hand-frequency", type=options.number("Hz", 0.0, 20.0),
                        default=2.0, help="fast hand motion of force-feeling [Hz]")
    parser.add_argument("--plant-step", type=options.number("s", 1e-6, 1e-3, strict=False),
                        default=50e-6, help="RK4 step of the plant [s], a divisor of 1/--rate")
    parser.add_argument("--x4", action="store_true", help="x4 quadrature encoders")
    parser.add_argument("--sensor-noise", type=options.number("N", 0.0, 1.0, strict=False),
                        default=0.0, help="force-generation: Nano17 noise, std [N]")
    parser.add_argument("--seed", type=options.number("", 0, 2**63 - 1, strict=False,
                                                      integer=True),
                        default=0, help="force-generation: seed of the sensor noise")
    parser.add_argument("--hand", type=hand_models, default=HAND_MODELS,
                        help="transparency: the hand models of the force-feeling runs, grasp, "
                             "rigid or grasp,rigid (default both, reported side by side)")
    parser.add_argument("--parameters", type=options.text, default=None,
                        help="transparency: the model's parameter file (e.g. from haptic-codegen "
                             "identify); default TABLE II of paper P")
    parser.add_argument("--plant-parameters", type=options.text, default=None,
                        help="transparency: the TRUE device's parameter file, where it differs "
                             "from the model's; default the model's")
    campaign_cli.add_arguments(parser, jobs=2, scope="sweep: ")


#: Flags by destination and by configuration field, for messages.
FLAGS = {"out": "--out", "overwrite": "--overwrite", "rate": "--rate", "gain": "--gain",
         "law": "--law", "observer": "--observer", "velocity_cutoff": "--velocity-cutoff",
         "acceleration_cutoff": "--acceleration-cutoff", "hand_frequency": "--hand-frequency",
         "plant_step": "--plant-step", "x4": "--x4", "sensor_noise": "--sensor-noise",
         "seed": "--seed", "quick": "--quick", "jobs": "--jobs", "workers": "--workers",
         "scheduler": "--scheduler", "new": "--new", "no_progress": "--no-progress",
         "rate_hz": "--rate", "observer_gain_radps": "--gain",
         "velocity_cutoff_hz": "--velocity-cutoff",
         "acceleration_cutoff_hz": "--acceleration-cutoff", "plant_step_s": "--plant-step",
         "noise_std_n": "--sensor-noise", "noise_seed": "--seed", "hand": "--hand",
         "parameters": "--parameters", "plant_parameters": "--plant-parameters"}
_CONTROLLER = {"out", "overwrite", "rate", "gain", "law", "observer", "velocity_cutoff",
               "acceleration_cutoff", "plant_step", "x4"}
#: The options each experiment uses; anything else given is refused.
APPLICABLE = {
    "force-generation": _CONTROLLER | {"sensor_noise", "seed"},
    "observer": _CONTROLLER,
    "force-feeling": _CONTROLLER | {"hand_frequency"},
    "positioning": _CONTROLLER,
    "sweep": {"out", "quick", "jobs", "workers", "scheduler", "new", "no_progress"},
    "transparency": {"out", "overwrite", "quick", "jobs", "hand", "parameters",
                     "plant_parameters"},
}


def base_config(arguments: argparse.Namespace) -> SimulationConfig:
    """The SimulationConfig the options describe."""
    controller = ControllerConfig(
        law=arguments.law, observer=arguments.observer, rate_hz=arguments.rate,
        observer_gain_radps=arguments.gain, velocity_cutoff_hz=arguments.velocity_cutoff,
        acceleration_cutoff_hz=arguments.acceleration_cutoff)
    return SimulationConfig(
        duration_s=1.0, controller=controller, plant_step_s=arguments.plant_step,
        encoder=EncoderConfig(quadrature_x4=arguments.x4),
        force_sensor=ForceSensorConfig(noise_std_n=arguments.sensor_noise,
                                       noise_seed=arguments.seed))


def run_experiment(name: str, base: SimulationConfig, hand_frequency_hz: float = 2.0,
                   show_progress: bool = True) -> ExperimentResult:
    """Run one experiment by its CLI name."""
    bar = ProgressBar(name, enabled=None if show_progress else False)
    extra = {"fast_hz": hand_frequency_hz} if name == "force-feeling" else {}
    result = EXPERIMENTS[name](base, progress=bar, **extra)
    bar.close()
    return result


def write_result(result: ExperimentResult, base: SimulationConfig, out: Path
                 ) -> Path:
    """Write summary.json, the logs and the figures of a result into ``out``."""
    configuration = {"controller": asdict(base.controller), "plant_step_s": base.plant_step_s,
                     "encoder": asdict(base.encoder)}
    return results.write_result(result, out, save_figures, configuration)


def _parameter_file(parser: argparse.ArgumentParser, flag: str, path: str | None
                    ) -> tuple[float, ...] | None:
    """The parameter vector of a parameter file (docs/identification.md#cli), or None."""
    if path is None:
        return None
    try:
        return tuple(read_parameter_file(Path(path), "pantograph", PARAMETERS).tolist())
    except ConfigurationError as error:
        options.fail(parser, flag, f"{path}: {error}")
        raise


def main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen pantograph <experiment>``."""
    parser, experiment = arguments.parser, arguments.experiment
    options.reject_inapplicable(parser, options.explicit_flags(parser, arguments.argv),
                                APPLICABLE[experiment], experiment, FLAGS)
    arguments.out = Path(arguments.out)
    if experiment == "sweep":
        from haptic_codegen.runtime.pantograph.sweep import sweep_main

        return sweep_main(arguments)
    if experiment == "transparency":
        from haptic_codegen.runtime.pantograph.transparency import format_table, run_study

        if not 1 <= arguments.jobs <= 64:
            options.fail(parser, "--jobs", f"{arguments.jobs} processes: expected an integer "
                         "in [1, 64]")
        model, plant = (_parameter_file(parser, FLAGS[name], getattr(arguments, name))
                        for name in ("parameters", "plant_parameters"))
        out = options.prepare_output(parser, arguments.out, "pantograph transparency",
                                     arguments.overwrite)
        rows = run_study(out, arguments.quick, int(arguments.jobs), arguments.hand, model,
                         plant)
        print(f"{len(rows)} runs in {out / 'transparency.csv'}; figure "
              f"{out / 'felt_force_vs_frequency.png'}")
        print(format_table(rows))
        return 0
    try:
        base = base_config(arguments)
    except ConfigurationError as error:
        options.report_configuration_error(parser, error, FLAGS)
        raise
    out = options.prepare_output(parser, arguments.out, f"pantograph {experiment}",
                                 arguments.overwrite)
    result = run_experiment(experiment, replace(base), arguments.hand_frequency,
                            show_progress=not arguments.no_progress)
    print(results.format_summary(result.summary, write_result(result, base, out)))
    return 0
