"""``haptic-codegen team ...``: paper T's experiments (i)-(iii) from the command line.

Usage::

    haptic-codegen team coop-translation --out DIR [--duration 16] [--seed 0]
    haptic-codegen team coop-rotation --out DIR [--duration 6]
    haptic-codegen team relative-approach --out DIR [--duration 4]
    haptic-codegen team pick-and-place --out DIR [--feedback DF] [--place-yaw 0]  (exp. (iv))
    haptic-codegen team three-arm-carry --out DIR [--duration 6.5]   (N = 3 robots)
    options: --backend generated|numpy, --plant-step 5e-4, --servo-bandwidth 12,
             --torque-noise 0.02, --servo-law pd|lwr_joint_impedance,
             --no-acceleration-compensation, --no-progress

``--backend`` chooses how the team is computed (``TeamSimulationConfig.backend``):
``generated`` (the default) runs the generated closed loop, one C call a control period;
``numpy`` the numpy reference. The generated loop runs the ``pd`` servo law with the default
0.5 ms plant step; another ``--servo-law`` or ``--plant-step`` needs ``--backend numpy``
(refused with the flag named otherwise).

Each writes ``DIR/summary.json`` (metrics with SI units in their names, the paper's numbers,
the run's ``real_time_factor`` (simulated time / wall time), the fault counts, the figure
names; the backend under ``configuration``), ``DIR/logs/<run>/log.npz`` and ``log.csv`` (the run-log
format of :mod:`haptic_codegen.runtime.core.log`) and the figures ``DIR/*.png``.
``--duration`` is the logged motion of (i) and (ii) and the manipulation phase of (iii) [s].
Wire it into a parent parser with :func:`add_arguments` (which adds the ``experiment``
positional) and :func:`main`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from haptic_codegen.runtime.core import options, results
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.progress import ProgressBar
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.team.control.arms import facing_pair
from haptic_codegen.runtime.team.control.joint_servo import SERVO_LAWS, ServoConfig
from haptic_codegen.runtime.team.experiments import autonomous, pick_and_place, three_arm
from haptic_codegen.runtime.team.simulation import BACKENDS, TeamSimulationConfig

__all__ = ["DEFAULT_DURATIONS_S", "EXPERIMENTS", "add_arguments", "base_config", "main",
           "run_experiment", "write_result"]

EXPERIMENTS: dict[str, Callable[..., ExperimentResult]] = {
    "coop-translation": autonomous.cooperative_translation,
    "coop-rotation": autonomous.cooperative_rotation,
    "relative-approach": autonomous.relative_approach,
    "pick-and-place": pick_and_place.pick_and_place,
    "three-arm-carry": three_arm.three_arm_carry,
}
#: Default --duration of each experiment [s] (paper T Figs. 7-9).
DEFAULT_DURATIONS_S = {"coop-translation": 16.0, "coop-rotation": 6.0, "relative-approach": 4.0,
                       "pick-and-place": 0.0,  # (iv): the operator's task sets its duration
                       "three-arm-carry": 6.5}


#: Longest --duration [s]: the numpy reference runs near real time, so an hour of it takes
#: about an hour; longer runs are refused rather than left to exhaust the memory.
MAX_DURATION_S = 3600.0
#: Flags by destination, for messages; and the options each experiment uses.
FLAGS = {"duration": "--duration", "seed": "--seed", "plant_step": "--plant-step",
         "servo_bandwidth": "--servo-bandwidth", "torque_noise": "--torque-noise",
         "no_acceleration_compensation": "--no-acceleration-compensation",
         "feedback": "--feedback", "plant_step_s": "--plant-step",
         "bandwidth_hz": "--servo-bandwidth", "torque_noise_std_nm": "--torque-noise",
         "duration_s": "--duration", "place_yaw": "--place-yaw", "place_yaw_rad": "--place-yaw",
         "servo_law": "--servo-law", "law": "--servo-law", "backend": "--backend",
         **{f"arms[{i}].servo.law": "--servo-law" for i in range(2)}}
_COMMON = {"out", "overwrite", "no_progress", "seed", "plant_step", "servo_bandwidth",
           "torque_noise", "no_acceleration_compensation", "servo_law", "backend"}
APPLICABLE = {"coop-translation": _COMMON | {"duration"}, "coop-rotation": _COMMON | {"duration"},
              "relative-approach": _COMMON | {"duration"},
              "pick-and-place": _COMMON | {"feedback", "place_yaw"},
              "three-arm-carry": _COMMON | {"duration"}}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``experiment`` positional and the options of the team experiments."""
    servo, defaults = ServoConfig(), TeamSimulationConfig(duration_s=1.0)
    parser.add_argument("experiment", choices=tuple(EXPERIMENTS))
    parser.add_argument("--out", type=options.text, required=True,
                        help="output folder (new or empty)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this experiment's earlier output in --out")
    parser.add_argument("--duration", type=options.number("s", 0.0, MAX_DURATION_S),
                        default=None,
                        help="logged duration [s] (not pick-and-place: the operator's task "
                             "sets it): the motion of coop-translation (default 16) and "
                             "coop-rotation (6), the manipulation phase of relative-approach (4), "
                             "three-arm-carry (6.5, at least 6)")
    parser.add_argument("--backend", choices=BACKENDS, default=defaults.backend,
                        help="how the team is computed: generated (default; the generated "
                             "closed loop, one C call a control period, the pd servo law and "
                             "the 0.5 ms plant step) or numpy (the reference, any servo law "
                             "and step)")
    parser.add_argument("--seed", type=options.number("", 0, 2**63 - 1, strict=False,
                                                      integer=True),
                        default=defaults.seed, help="seed of the joint-torque noise")
    parser.add_argument("--plant-step", type=options.number("s", 1e-5, 1e-3, strict=False),
                        default=defaults.plant_step_s,
                        help="integration step [s], a divisor of the 1 ms control period")
    parser.add_argument("--servo-bandwidth", type=options.number("Hz", 0.0, 100.0),
                        default=servo.bandwidth_hz,
                        help="joint servo bandwidth [Hz] (a joint position servo of the LWR "
                             "4+ is far below 100 Hz)")
    parser.add_argument("--torque-noise", type=options.number("N m", 0.0, 10.0, strict=False),
                        default=servo.torque_noise_std_nm,
                        help="joint-torque sensor noise, standard deviation [N m]")
    parser.add_argument("--servo-law", choices=SERVO_LAWS, default=servo.law,
                        help="joint servo law: pd (a joint PD at --servo-bandwidth) or "
                             "lwr_joint_impedance (the LWR 4+'s joint impedance law, "
                             "docs/models.md#arms)")
    parser.add_argument("--place-yaw", type=options.number("rad", -math.pi / 2, math.pi / 2,
                                                           strict=False),
                        default=0.0,
                        help="pick-and-place only: the operator turns the hand by this yaw "
                             "[rad] during the transport (the rotated variant; 0 = paper T's "
                             "task)")
    parser.add_argument("--no-acceleration-compensation", action="store_true",
                        help="neglect M qddot in the wrench estimate")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--feedback", choices=("NF", "DF", "CF", "BF"), default="DF",
                        help="feedback type of pick-and-place (experiment (iv)) only")


def base_config(arguments: argparse.Namespace) -> TeamSimulationConfig:
    """The TeamSimulationConfig the options describe (the experiment sets the rest)."""
    law = arguments.servo_law
    servo = ServoConfig(bandwidth_hz=arguments.servo_bandwidth,
                        torque_noise_std_nm=arguments.torque_noise, law=law,
                        damping_ratio=0.7 if law == "lwr_joint_impedance" else 1.0)
    return TeamSimulationConfig(
        duration_s=1.0, arms=facing_pair(servo), plant_step_s=arguments.plant_step,
        seed=arguments.seed,
        acceleration_compensation=not arguments.no_acceleration_compensation,
        backend=arguments.backend)


def run_experiment(name: str, base: TeamSimulationConfig | None = None,
                   duration_s: float | None = None, show_progress: bool = True,
                   feedback: str = "DF", place_yaw_rad: float = 0.0) -> ExperimentResult:
    """Run one experiment by its CLI name.

    Args:
        name: A key of :data:`EXPERIMENTS`.
        base: Arms, gains, seed and step of the runs (default TeamSimulationConfig()).
        duration_s: --duration [s], or None for :data:`DEFAULT_DURATIONS_S`.
        show_progress: Draw a progress bar on a terminal.
        feedback: Feedback type of pick-and-place (ignored by the others).
        place_yaw_rad: The hand turn of the rotated pick-and-place [rad] (0: paper T's).

    Returns:
        The experiment's result.
    """
    duration = DEFAULT_DURATIONS_S[name] if duration_s is None else duration_s
    bar = ProgressBar(name, enabled=None if show_progress else False)
    if name == "relative-approach":
        result = autonomous.relative_approach(base, manipulation_s=duration, progress=bar)
    elif name == "pick-and-place":
        result = pick_and_place.pick_and_place(base, feedback=feedback, progress=bar,
                                               place_yaw_rad=place_yaw_rad)
    else:
        result = EXPERIMENTS[name](base, duration_s=duration, progress=bar)
    bar.close()
    return result


def _figures(result: ExperimentResult, out: Path) -> list[Path]:
    if result.name == "pick-and-place":
        return pick_and_place.save_figures(result, out)
    if result.name == "three-arm-carry":
        return three_arm.save_figure_three_arm(result, out)
    return autonomous.save_figures(result, out)


def write_result(result: ExperimentResult, out: Path,
                 configuration: dict[str, object] | None = None) -> Path:
    """Write summary.json, the logs and the figures of a result into ``out``; return the JSON."""
    return results.write_result(result, out, _figures, configuration)


def main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen team <experiment>``."""
    parser = arguments.parser
    options.reject_inapplicable(parser, options.explicit_flags(parser, arguments.argv),
                                APPLICABLE[arguments.experiment], arguments.experiment, FLAGS)
    duration = (DEFAULT_DURATIONS_S[arguments.experiment] if arguments.duration is None
                else arguments.duration)
    try:
        if arguments.experiment == "three-arm-carry" and duration < three_arm.CARRY_END_S:
            raise ConfigurationError("duration_s", duration,
                                     f">= {three_arm.CARRY_END_S} s, the end of the set-down")
        base = base_config(arguments)
    except ConfigurationError as error:
        options.report_configuration_error(parser, error, FLAGS)
        raise
    out = options.prepare_output(parser, Path(arguments.out), f"team {arguments.experiment}",
                                 arguments.overwrite)
    result = run_experiment(arguments.experiment, base, duration,
                            show_progress=not arguments.no_progress,
                            feedback=arguments.feedback, place_yaw_rad=arguments.place_yaw)
    configuration = {
        "duration_s": duration, "seed": base.seed, "plant_step_s": base.plant_step_s,
        "control_period_s": base.control_period_s,
        "servo": asdict(base.arms[0].servo), "ik": asdict(base.arms[0].ik),
        "cooperative_gains": asdict(base.cooperative), "relative_gains": asdict(base.relative),
        "pads": asdict(base.pads), "box": asdict(base.box) if base.box else None,
        "acceleration_compensation": base.acceleration_compensation,
        "place_yaw_rad": arguments.place_yaw, "backend": base.backend}
    path = write_result(result, out, configuration)
    print(results.format_summary(result.summary, path))
    return 0
