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

from haptic_codegen.runtime.campaign import cli as campaign_cli
from haptic_codegen.runtime.core import results
from haptic_codegen.runtime.core.progress import ProgressBar
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.pantograph import experiments
from haptic_codegen.runtime.pantograph.controller import LAWS, OBSERVERS, ControllerConfig
from haptic_codegen.runtime.pantograph.figures import save_figures
from haptic_codegen.runtime.pantograph.hardware import EncoderConfig, ForceSensorConfig
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig

__all__ = ["EXPERIMENTS", "add_arguments", "base_config", "run_experiment", "write_result"]

EXPERIMENTS: dict[str, Callable[..., ExperimentResult]] = {
    "force-generation": experiments.force_generation,
    "observer": experiments.observer_without_operator,
    "force-feeling": experiments.force_feeling,
    "positioning": experiments.positioning,
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options shared by every Pantograph experiment."""
    defaults = ControllerConfig()
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--rate", type=float, default=defaults.rate_hz, help="control rate [Hz]")
    parser.add_argument("--gain", type=float, default=defaults.observer_gain_radps,
                        help="observer gain g [rad/s]")
    parser.add_argument("--law", choices=LAWS, default=defaults.law)
    parser.add_argument("--observer", choices=OBSERVERS, default=defaults.observer)
    parser.add_argument("--velocity-cutoff", type=float, default=defaults.velocity_cutoff_hz,
                        help="[Hz]")
    parser.add_argument("--acceleration-cutoff", type=float,
                        default=defaults.acceleration_cutoff_hz, help="[Hz]")
    parser.add_argument("--hand-frequency", type=float, default=2.0,
                        help="fast hand motion of force-feeling [Hz]")
    parser.add_argument("--plant-step", type=float, default=50e-6, help="RK4 step [s]")
    parser.add_argument("--x4", action="store_true", help="x4 quadrature encoders")
    parser.add_argument("--sensor-noise", type=float, default=0.0, help="Nano17 noise [N]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    campaign_cli.add_arguments(parser, jobs=2, scope="sweep: ")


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


def main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen pantograph <experiment>``."""
    base = base_config(arguments)
    if arguments.experiment == "sweep":
        from haptic_codegen.runtime.pantograph.sweep import sweep_main

        return sweep_main(arguments)
    result = run_experiment(arguments.experiment, replace(base), arguments.hand_frequency)
    print(write_result(result, base, arguments.out))
    return 0
