"""One trial of the user study of paper T: the teleoperation loop and the series it yields.

See docs/experiments.md#paper-t.

:func:`study_trial` runs the loop of :mod:`haptic_codegen.runtime.team.experiments.teleoperation`
for one
subject, feedback group and trial, and returns the uniformly sampled series the study's
measures (paper T eqs. 25-28) and exclusions need (:mod:`haptic_codegen.runtime.study.trial`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.faults import FaultSchedule
from haptic_codegen.runtime.team.experiments.teleoperation import LoopConfig, run_loop
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.operator.subject import SubjectParameters
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig

__all__ = ["TrialSeries", "study_trial"]


@dataclass(frozen=True)
class TrialSeries:
    """What the study's measures and exclusions need from one trial (uniform samples).

    Attributes:
        time: (n,) [s], the control ticks (decimated by ``decimation``).
        relative_force: (n,) f_r,y [N]: the grip along the grasp axis, squeeze positive
            (the sign of paper T Fig. 11).
        velocity: (n, 3) object (cooperative) velocity v_c [m/s], world.
        measured_force: (n, 6) measured forces [f_c; f_r] [N] (the robots' force estimates
            in subtask coordinates, paper T eq. 14).
        position: (n, 3) box centre [m], world (z: height above the floor, paper T eq. 28).
        lifting_window: (start of CLOSE, end of LIFT) [s], or None if not reached.
        manipulation_window: (start of LIFT, end of PLACE) [s], or None if not reached.
        lost_tracking: The hold-then-stop policy stopped commanding at least once.
        closed_before_lifting: The measured virtual-object radius collapsed to the
            fingers-touching radius (or the fingers touched) before the lift.
        dropped: The box dropped.
        faults: The loop's fault counts.
    """

    time: np.ndarray
    relative_force: np.ndarray
    velocity: np.ndarray
    measured_force: np.ndarray
    position: np.ndarray
    lifting_window: tuple[float, float] | None
    manipulation_window: tuple[float, float] | None
    lost_tracking: bool
    closed_before_lifting: bool
    dropped: bool
    faults: dict[str, int]


def study_trial(parameters: SubjectParameters, feedback: FeedbackType, trial: int, seed: int,
                base: TeamSimulationConfig | None = None, decimation: int = 5,
                mocap_faults: FaultSchedule | None = None, thimble_every: int = 5
                ) -> TrialSeries:
    """One trial of the user study: the teleoperation loop, its series and exclusions.

    The loop is :func:`~haptic_codegen.runtime.team.experiments.teleoperation.run_loop`.

    Args:
        parameters: The subject.
        feedback: The group's feedback type.
        trial: Trial index k (0-based).
        seed: The trial's seed.
        base: The team configuration (see :mod:`haptic_codegen.runtime.study.trial` for the fast
            one).
        decimation: Keep every ``decimation``-th tick in the series (5: 200 Hz at 1 kHz,
            well above the 6 Hz filter of the measures).
        mocap_faults: Scheduled marker dropouts (tests, robustness runs).
        thimble_every: Control ticks per thimble-device step.

    Returns:
        The trial's series.
    """
    config = LoopConfig(feedback=feedback, parameters=parameters, trial=trial, seed=seed,
                        base=base or TeamSimulationConfig(duration_s=1.0),
                        mocap_faults=mocap_faults, thimble_every=thimble_every)
    run = run_loop(config)
    log, phases = run.log, run.phase_times
    keep = slice(None, None, decimation)

    def window(first: str, after: str) -> tuple[float, float] | None:
        if first not in phases or after not in phases:
            return None
        return phases[first], phases[after]

    lift_s = phases.get("LIFT", math.inf)
    before_lift = log["time"] < lift_s
    collapse_m = 0.5 * config.operator.min_aperture_m * 1.1
    radius = log["virtual_object_radius"][before_lift]
    collapsed = bool(np.any(radius[np.isfinite(radius)] <= collapse_m))
    return TrialSeries(
        time=np.array(log["time"][keep]),
        relative_force=np.array(log["grip_force"][keep]),
        velocity=np.array(log["coop_velocity"][keep]),
        measured_force=np.hstack([log["coop_force_estimate"][keep],
                                  log["relative_force_estimate"][keep]]),
        position=np.array(log["box_position"][keep]),
        lifting_window=window("CLOSE", "TRANSPORT"),
        manipulation_window=window("LIFT", "SETTLE"),
        lost_tracking=run.fault_counts["mocap_stops"] > 0,
        closed_before_lifting=collapsed or run.fingers_connected,
        dropped=run.fault_counts["object_drop"] > 0,
        faults=run.fault_counts)
