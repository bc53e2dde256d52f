"""Pick and place with the simulated operator in the loop (paper T section V).

See docs/experiments.md#paper-t.
"""

from __future__ import annotations

import math
import time
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.study.runner import TrialRecord, TrialSpec
from haptic_codegen.runtime.study.trial import TRIAL_BASE, record_from_series, run_trial
from haptic_codegen.runtime.team.experiments.pick_and_place import pick_and_place
from haptic_codegen.runtime.team.experiments.study_trial import study_trial
from haptic_codegen.runtime.team.experiments.teleoperation import REFERENCE_SUBJECT
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.operator.human import Operator, Phase


def _spec(group: str, subject: int = 0, trial: int = 0) -> TrialSpec:
    """One operator (the reference subject) in every group: the groups' comparison below is
    the feedback's effect, not the spread of the population (docs/models.md#operator)."""
    return TrialSpec(group, subject, trial, 1234 + subject * 10 + trial, REFERENCE_SUBJECT)


@pytest.fixture(scope="module")
def records() -> dict[str, tuple[TrialRecord, float]]:
    out = {}
    for group in ("NF", "DF", "CF", "BF"):
        start = time.perf_counter()
        record = run_trial(_spec(group))
        out[group] = (record, time.perf_counter() - start)
    return out


@pytest.mark.slow
def test_operator_phases_in_order_without_the_team() -> None:
    # a synthetic felt force: contact after 1 s, rising 1 N/s (DF target ~2 N is reached)
    operator = Operator(REFERENCE_SUBJECT, FeedbackType.DF, trial=0, seed=3)
    seen: list[Phase] = []
    apertures: list[float] = []
    for k in range(12000):
        t = k * 1e-3
        operator.step(t, max(t - 1.0, 0.0) * 1.0 if operator.phase <= Phase.CLOSE else 2.0)
        if not seen or seen[-1] != operator.phase:
            seen.append(operator.phase)
        apertures.append(operator.aperture_m)
    assert seen == list(Phase)  # every phase, each once, in order
    times = [operator.phase_times[phase] for phase in Phase]
    assert times == sorted(times)
    assert min(apertures) < apertures[int(0.4e3)]  # closed after the reach
    assert apertures[-1] > min(apertures)  # opened at the release


@pytest.mark.slow
def test_feedback_lowers_the_grip_against_no_feedback(
        records: dict[str, tuple[TrialRecord, float]]) -> None:
    # H1 direction, same subject parameters and seed: measured DF ~12 N vs NF ~17 N mean
    nf, df = records["NF"][0], records["DF"][0]
    assert df.mean_relative_force_N < nf.mean_relative_force_N - 2.0
    assert df.max_relative_force_N < nf.max_relative_force_N - 5.0


@pytest.mark.slow
def test_run_trial_gives_a_complete_record_per_group(
        records: dict[str, tuple[TrialRecord, float]]) -> None:
    for group, (record, _wall) in records.items():
        assert record.group == group and record.subject == 0 and record.trial == 0
        assert record.excluded == ""  # this operator lifts the box (below): nothing to exclude
        for item in fields(TrialRecord):
            value = getattr(record, item.name)
            if isinstance(value, float):
                assert math.isfinite(value), (group, item.name)
        assert 4.0 < record.duration_s < 10.0
        assert record.max_relative_force_N > 9.0  # above the slip force: it lifted


@pytest.mark.slow
def test_same_spec_same_record(records: dict[str, tuple[TrialRecord, float]]) -> None:
    assert run_trial(_spec("DF")) == records["DF"][0]


@pytest.mark.slow
def test_dropout_longer_than_the_timeout_is_lost_tracking() -> None:
    spec = _spec("DF")
    schedule = FaultSchedule([Fault(FaultKind.DROPOUT, 3.0, 3.25)])  # 250 ms > 100 ms timeout
    series = study_trial(spec.parameters, FeedbackType.DF, spec.trial, spec.seed,
                         base=TRIAL_BASE, mocap_faults=schedule, thimble_every=2)
    assert series.faults["mocap_stops"] >= 1
    assert record_from_series(spec, series).excluded == "lost_tracking"
    short = FaultSchedule([Fault(FaultKind.DROPOUT, 3.0, 3.05)])  # 50 ms: held, not stopped
    series = study_trial(spec.parameters, FeedbackType.DF, spec.trial, spec.seed,
                         base=TRIAL_BASE, mocap_faults=short, thimble_every=2)
    assert series.faults["mocap_holds"] >= 1 and series.faults["mocap_stops"] == 0
    assert record_from_series(spec, series).excluded != "lost_tracking"


@pytest.mark.slow
def test_experiment_iv_summary_keys() -> None:
    result = pick_and_place(TRIAL_BASE, feedback="DF")
    summary = result.summary
    for key in ("coop_velocity_error_mean_mps", "paper_coop_velocity_error_mean_mps",
                "grip_force_plateau_N", "mocap_holds", "mocap_stops", "link_losses",
                "allocator_fallbacks", "object_drop", "torque_limit", "joint_limit"):
        assert key in summary, key
    error = np.asarray(summary["coop_velocity_error_mean_mps"])
    assert error.shape == (3,) and np.all(np.isfinite(error))
    assert 15.0 < float(summary["grip_force_plateau_N"]) < 35.0  # type: ignore[arg-type]
    log = result.logs["pick_and_place"]
    assert log.units["grip_force"] == "N" and log.units["aperture"] == "m"


@pytest.mark.slow
def test_a_reduced_study_of_real_trials_runs_end_to_end(tmp_path: Path) -> None:
    """4 groups x 3 subjects x 1 trial of the real pick-and-place, in 2 processes (3, not 2:
    the population's exclusions, ~10 % of the trials, can leave a group of 2 with 1)."""
    from haptic_codegen.runtime.study.analysis import analyse
    from haptic_codegen.runtime.study.runner import StudyConfig, run_trials
    from haptic_codegen.runtime.study.trial import run_trial

    records = run_trials(tmp_path, StudyConfig(subjects=3, trials=1, seed=0, jobs=2), run_trial,
                         show_progress=False)
    assert len(records) == 12 and {r.group for r in records} == {"NF", "DF", "CF", "BF"}
    summary = analyse(records)
    assert summary["trials"] == 12
    excluded = sum(summary["excluded"].values())  # type: ignore[attr-defined]
    assert summary["valid_trials"] + excluded == 12
    # The statistics run on the valid trials' subject means: 4 groups, one subject lost
    # per excluded trial at most, so df_within = subjects - 4.
    grip = summary["measures"]["mean_relative_force"]  # type: ignore[index]
    subjects = len({(r.group, r.subject) for r in records if not r.excluded})
    assert (grip["df_between"], grip["df_within"]) == (3, subjects - 4)
