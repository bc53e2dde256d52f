"""The user study's trial function: one simulated pick-and-place trial (paper T section V-C).

:func:`run_trial` maps a :class:`~haptic_codegen.runtime.study.runner.TrialSpec` to a
:class:`~haptic_codegen.runtime.study.runner.TrialRecord`: it runs
:func:`haptic_codegen.runtime.team.experiments.study_trial.study_trial` for the group's feedback
type with the subject's parameters and the trial's seed, computes the measures of paper T eqs. 25-28
(:func:`haptic_codegen.runtime.study.measures.summary.trial_measures`,
the paper forms, 6 Hz Butterworth) and applies the paper's exclusions (section V-C, "Data
analysis"), in this order of precedence:

* ``lost_tracking``: the marker tracking was lost (the hold-then-stop policy stopped
  commanding, docs/hardware.md#safety);
* ``closed_before_lifting``: thumb and index were too close (connected) before the lift: the
  measured virtual-object radius collapsed to the fingers-touching radius, or the operator's
  fingers touched while closing;
* ``dropped``: the box dropped (the slip force ~9 N was undershot).

An excluded trial keeps its measures when they can be computed (NaN otherwise) and names its
reason; the statistics skip it.

Speed and fidelity: the trial runs the team at the experiments' 1 kHz control period with
0.5 ms plant steps (the defaults of TeamSimulationConfig), each period one call of the
generated closed loop (``backend="generated"``, the default: control tick and plant of arms,
box, pads and table, docs/models.md#team-loop), and the thimble devices at 250 Hz
(``thimble_every=4``). An earlier release ran the study at 2 ms with one 2 ms plant step to
fit its time budget; that shortcut made the pads chatter between stick and slip (pad-slip
ticks ~54 % of the ticks against 1.6 % at 0.5 ms) and raised the transport grip by ~13 %; it
is gone. The measures are computed on the series decimated to 100 Hz (every 10th tick), well
above the 6 Hz filter.
"""

from __future__ import annotations

import math

from haptic_codegen.runtime.study.measures.summary import trial_measures
from haptic_codegen.runtime.study.runner import TrialRecord, TrialSpec
from haptic_codegen.runtime.team.experiments.study_trial import TrialSeries, study_trial
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig

__all__ = ["TRIAL_BASE", "TRIAL_SETTINGS", "exclusion", "record_from_series", "run_trial"]

#: The study's team configuration (module docstring: 1 kHz, 0.5 ms steps, generated loop).
TRIAL_BASE = TeamSimulationConfig(duration_s=1.0, backend="generated")
_DECIMATION = 10  # 1 ms ticks -> 100 Hz series
_THIMBLE_EVERY = 4  # thimble device at 250 Hz
#: What a trial's result depends on besides its key: part of the study's campaign spec.
TRIAL_SETTINGS: dict[str, object] = {
    "control_period_s": TRIAL_BASE.control_period_s, "plant_step_s": TRIAL_BASE.plant_step_s,
    "decimation": _DECIMATION, "thimble_every": _THIMBLE_EVERY,
    "backend": TRIAL_BASE.backend}


def exclusion(series: TrialSeries) -> str:
    """The exclusion reason of a trial ("" when valid), in the order of the module docstring."""
    if series.lost_tracking:
        return "lost_tracking"
    if series.closed_before_lifting:
        return "closed_before_lifting"
    if series.dropped:
        return "dropped"
    return ""


def record_from_series(spec: TrialSpec, series: TrialSeries) -> TrialRecord:
    """The TrialRecord of a trial's series: measures (paper forms) and exclusion.

    Args:
        spec: The trial's key and parameters.
        series: Its series
            (:func:`haptic_codegen.runtime.team.experiments.study_trial.study_trial`).

    Returns:
        The record; NaN measures where a window was not reached.
    """
    reason = exclusion(series)
    duration = float(series.time[-1] - series.time[0]) if series.time.size > 1 else math.nan
    values = [math.nan] * 5
    if series.lifting_window is not None and series.manipulation_window is not None:
        measures = trial_measures(series.time, series.relative_force, series.velocity,
                                  series.measured_force, series.position,
                                  lifting_window=series.lifting_window,
                                  manipulation_window=series.manipulation_window)
        values = [measures.mean_relative_force, measures.max_relative_force,
                  measures.power_effort, measures.work, measures.absement]
    return TrialRecord(group=spec.group, subject=spec.subject, trial=spec.trial,
                       excluded=reason, mean_relative_force_N=values[0],
                       max_relative_force_N=values[1], power_effort_W=values[2],
                       work_J=values[3], absement_m_s=values[4], duration_s=duration)


def run_trial(spec: TrialSpec) -> TrialRecord:
    """One trial of the study (module docstring); module-level so that it pickles.

    Args:
        spec: Group (feedback type), subject, trial index, seed and subject parameters.

    Returns:
        The trial's record.
    """
    series = study_trial(spec.parameters, FeedbackType[spec.group], spec.trial, spec.seed,
                         base=TRIAL_BASE, decimation=_DECIMATION, thimble_every=_THIMBLE_EVERY)
    return record_from_series(spec, series)
