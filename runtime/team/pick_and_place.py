"""Experiment (iv) of paper T: pick and place with the operator in the loop.

See docs/experiments.md#paper-t.

The reference operator (:data:`~haptic_codegen.runtime.team.teleoperation.REFERENCE_SUBJECT`)
picks the box up, carries it and puts it down through the teleoperation loop of
:mod:`haptic_codegen.runtime.team.teleoperation`, with a chosen feedback type.
:func:`pick_and_place` runs it and summarises it (paper: mean |v_c - v_c^d| = [2.54, 9.94,
11]e-4 m/s); :func:`save_figures` draws it in the style of paper T Figs. 10-11.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.team.feedback_mapping import FeedbackType
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig
from haptic_codegen.runtime.team.teleoperation import LoopConfig, Progress, run_loop

__all__ = ["PAPER_COOP_VELOCITY_ERROR_MPS", "pick_and_place", "save_figures"]

#: Paper T section V-B (iv): mean cooperative velocity errors [x, y, z] [m/s].
PAPER_COOP_VELOCITY_ERROR_MPS = (2.54e-4, 9.94e-4, 11e-4)


def _mean_abs_error(log: RunLog, start_s: float, stop_s: float) -> list[float]:
    time = log["time"]
    window = (time >= start_s) & (time <= stop_s)
    error = log["coop_velocity"][window] - log["coop_velocity_desired"][window]
    return np.mean(np.abs(error), axis=0).tolist()


def pick_and_place(base: TeamSimulationConfig | None = None, feedback: str = "DF",
                   progress: Progress = None) -> ExperimentResult:
    """Experiment (iv): pick and place by the reference operator with feedback ``feedback``.

    Metrics: ``coop_velocity_error_mean_mps`` (mean |v_c - v_c^d| per axis [x, y, z] from
    the start of the lift to the end of the place, the operator commanding; compare
    ``paper_coop_velocity_error_mean_mps``), ``coop_velocity_error_engaged_mean_mps`` (the
    same over the whole engaged run), ``grip_force_plateau_N`` (mean estimated grip during
    the transport), ``grip_force_max_N``, ``box_lift_m``, ``box_displacement_m`` (3), the
    phase times and the fault counters (mocap holds/stops, link losses, allocator
    fallbacks, object drop, torque/joint limits).

    Args:
        base: Arms, gains, contacts, period and step (default TeamSimulationConfig: 1 kHz,
            0.5 ms plant step).
        feedback: "NF", "DF", "CF" or "BF".
        progress: Called as progress(done_ticks, max_ticks).

    Returns:
        The result with the run's log under "pick_and_place".
    """
    if feedback not in FeedbackType.__members__:
        raise ConfigurationError("feedback", feedback, "one of NF, DF, CF, BF")
    config = LoopConfig(feedback=FeedbackType[feedback],
                        base=base or TeamSimulationConfig(duration_s=1.0),
                        seed=(base.seed if base else 0))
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
        **run.fault_counts})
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
    return [save_figure(figure, folder / "pick_and_place.png")]
