"""Experiment (iv) of paper T: pick and place with the operator in the loop.

See docs/experiments.md#paper-t.

The reference operator
(:data:`~haptic_codegen.runtime.team.experiments.teleoperation.REFERENCE_SUBJECT`)
picks the box up, carries it and puts it down through the teleoperation loop of
:mod:`haptic_codegen.runtime.team.experiments.teleoperation`, with a chosen feedback type.
:func:`pick_and_place` runs it and summarises it (paper: mean |v_c - v_c^d| = [2.54, 9.94,
11]e-4 m/s); :func:`save_figures` draws it in the style of paper T Figs. 10-11.

The rotated variant (``place_yaw_rad`` != 0, docs/experiments.md#rotated-pick-and-place):
the operator turns the hand by that yaw during the transport; the motion capture then
tracks the hand-back rigid body (orientation noise included) and the command mapping maps
the hand's angular velocity to the cooperative rotation (paper T eqs. 16-17), so the box is
placed turned.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.team.experiments.teleoperation import LoopConfig, Progress, run_loop
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.operator.mocap import MocapConfig
from haptic_codegen.runtime.team.operator.subject import OperatorConfig
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig

__all__ = ["PAPER_COOP_VELOCITY_ERROR_MPS", "pick_and_place", "save_figures"]

#: Paper T section V-B (iv): mean cooperative velocity errors [x, y, z] [m/s].
PAPER_COOP_VELOCITY_ERROR_MPS = (2.54e-4, 9.94e-4, 11e-4)


def _mean_abs_error(log: RunLog, start_s: float, stop_s: float) -> list[float]:
    time = log["time"]
    window = (time >= start_s) & (time <= stop_s)
    error = log["coop_velocity"][window] - log["coop_velocity_desired"][window]
    return np.mean(np.abs(error), axis=0).tolist()


def pick_and_place(base: TeamSimulationConfig | None = None, feedback: str = "DF",
                   progress: Progress = None, place_yaw_rad: float = 0.0) -> ExperimentResult:
    """Experiment (iv): pick and place by the reference operator with feedback ``feedback``.

    Metrics: ``coop_velocity_error_mean_mps`` (mean |v_c - v_c^d| per axis [x, y, z] from
    the start of the lift to the end of the place, the operator commanding; compare
    ``paper_coop_velocity_error_mean_mps``), ``coop_velocity_error_engaged_mean_mps`` (the
    same over the whole engaged run), ``grip_force_plateau_N`` (mean estimated grip during
    the transport), ``grip_force_max_N``, ``box_lift_m``, ``box_displacement_m`` (3), the
    phase times and the fault counters (mocap holds/stops, link losses, allocator
    fallbacks, object drop, torque/joint limits). The rotated variant adds
    ``place_yaw_rad`` (the hand's turn), ``box_yaw_final_rad`` (the box's yaw about world z
    at the end, from its start), ``box_yaw_error_rad`` (box minus hand) and
    ``coop_angular_velocity_error_mean_radps`` [x, y, z] (lift to place).

    Args:
        base: Arms, gains, contacts, period and step (default TeamSimulationConfig: 1 kHz,
            0.5 ms plant step).
        feedback: "NF", "DF", "CF" or "BF".
        progress: Called as progress(done_ticks, max_ticks).
        place_yaw_rad: The rotated variant's hand turn about world z [rad], in
            [-pi/2, pi/2]; 0 = paper T's task (the hand's orientation is not tracked).

    Returns:
        The result with the run's log under "pick_and_place".

    Raises:
        ConfigurationError: an unknown feedback type or a yaw out of range (named).
    """
    if feedback not in FeedbackType.__members__:
        raise ConfigurationError("feedback", feedback, "one of NF, DF, CF, BF")
    config = LoopConfig(feedback=FeedbackType[feedback],
                        base=base or TeamSimulationConfig(duration_s=1.0),
                        seed=(base.seed if base else 0))
    if place_yaw_rad != 0.0:
        config = replace(config, operator=OperatorConfig(place_yaw_rad=place_yaw_rad),
                         mocap=MocapConfig(track_hand=True))
    run = run_loop(config, progress)
    result = ExperimentResult("pick-and-place")
    result.logs["pick_and_place"] = run.log
    result.fault_counts["pick_and_place"] = run.fault_counts
    log, phases = run.log, run.phase_times
    time = log["time"]
    lift = phases.get("LIFT", math.nan)
    placed = phases.get("SETTLE", float(time[-1]))
    engaged = phases.get("CLOSE", 0.0)
    transport = (time >= phases.get("TRANSPORT", math.inf)) & (time < phases.get("PLACE",
                                                                                  math.inf))
    grip = log["grip_force"]
    box = log["box_position"]
    result.summary.update({
        "feedback": feedback,
        "coop_velocity_error_mean_mps": (_mean_abs_error(log, lift, placed)
                                         if math.isfinite(lift) else [math.nan] * 3),
        "coop_velocity_error_engaged_mean_mps": _mean_abs_error(log, engaged, float(time[-1])),
        "paper_coop_velocity_error_mean_mps": list(PAPER_COOP_VELOCITY_ERROR_MPS),
        "grip_force_plateau_N": float(np.mean(grip[transport])) if transport.any() else math.nan,
        "grip_force_max_N": float(np.max(grip)),
        "goal_grip_N": run.goal_grip_n,
        "box_lift_m": float(np.max(box[:, 2]) - box[0, 2]),
        "box_displacement_m": (box[-1] - box[0]).tolist(),
        "phase_times_s": run.phase_times,
        "duration_s": float(time[-1]),
        "fingers_connected": run.fingers_connected,
        "stopped_early": run.stopped_early,
        **run.fault_counts, **run.timing()})
    if place_yaw_rad != 0.0:
        box_yaw = float(log["box_yaw"][-1] - log["box_yaw"][0])
        window = (time >= lift) & (time <= placed) if math.isfinite(lift) else time < 0.0
        error = log["coop_angular_velocity"][window] - log["coop_angular_velocity_desired"][
            window]
        result.summary.update({
            "place_yaw_rad": place_yaw_rad, "box_yaw_final_rad": box_yaw,
            "box_yaw_error_rad": box_yaw - place_yaw_rad,
            "coop_angular_velocity_error_mean_radps": np.mean(np.abs(error), axis=0).tolist()})
    return result


def save_figures(result: ExperimentResult, folder: Path) -> list[Path]:
    """Paper T Figs. 10-11 style: v_c desired/actual per axis; f_r,y and the index thimble force.

    Args:
        result: A :func:`pick_and_place` result.
        folder: Output folder (created).

    Returns:
        The PNG's path, in a list.
    """
    folder.mkdir(parents=True, exist_ok=True)
    log = result.logs["pick_and_place"]
    time = log["time"]
    figure, axes = plt.subplots(2, 2, figsize=(10, 6))
    for index, (axis, name) in enumerate(zip(axes.ravel()[:3], "xyz", strict=True)):
        axis.plot(time, log["coop_velocity_desired"][:, index], "k--", lw=1.0, label="desired")
        axis.plot(time, log["coop_velocity"][:, index], "C0", lw=0.8, label="actual")
        axis.set(xlabel="t [s]", ylabel=f"v_c,{name} [m/s]")
        axis.legend(fontsize=7)
    axes[1, 1].plot(time, log["grip_force"], "C0", label="f_r,y (grip, robots)")
    axes[1, 1].plot(time, log["thimble_force_index"] / (0.5 * 4.7 / 30.0), "C3", lw=0.8,
                    label="index thimble force / (s_h / 2)")
    axes[1, 1].set(xlabel="t [s]", ylabel="f_r [N]")
    axes[1, 1].legend(fontsize=7)
    figure.suptitle(f"(iv) Pick and place, operator in the loop, {result.summary['feedback']}"
                    " (cf. paper T Figs. 10, 11)")
    paths = [save_figure(figure, folder / "pick_and_place.png")]
    if "place_yaw_rad" in result.summary:
        paths.append(_yaw_figure(result, folder))
    return paths


def _yaw_figure(result: ExperimentResult, folder: Path) -> Path:
    """The rotated variant: hand and box yaw, and omega_c,z desired and actual."""
    log = result.logs["pick_and_place"]
    time = log["time"]
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    axes[0].plot(time, np.degrees(log["hand_yaw"]), "k--", lw=1.0, label="hand (true)")
    axes[0].plot(time, np.degrees(log["box_yaw"] - log["box_yaw"][0]), "C0", label="box")
    axes[0].set(xlabel="t [s]", ylabel="yaw about world z [deg]")
    axes[0].legend(fontsize=7)
    axes[1].plot(time, log["coop_angular_velocity_desired"][:, 2], "k--", lw=1.0,
                 label="desired (mapped from the hand)")
    axes[1].plot(time, log["coop_angular_velocity"][:, 2], "C0", lw=0.8, label="actual")
    axes[1].set(xlabel="t [s]", ylabel="omega_c,z [rad/s]")
    axes[1].legend(fontsize=7)
    summary = result.summary
    figure.suptitle(f"Rotated pick and place: hand turned {summary['place_yaw_rad']:.3f} rad, "
                    f"box placed at {summary['box_yaw_final_rad']:.3f} rad")
    return save_figure(figure, folder / "pick_and_place_yaw.png")
