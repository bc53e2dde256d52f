"""The study runner (issue 6 item 3): deterministic per key, parallel, resumable after a kill,
exclusions counted; the analysis gives F(3, 44) for 4 x 12 subjects. The store's refusals are
in tests/test_campaign_store.py, the executors in tests/test_campaign_executors.py."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.runtime.study.analysis import analyse, save_figures
from haptic_codegen.runtime.study.runner import (
    GROUPS,
    StudyConfig,
    TrialRecord,
    TrialSpec,
    load_trials,
    run_trials,
    subject_parameters,
)


def synthetic_trial(spec: TrialSpec) -> TrialRecord:
    """A test double of the pick-and-place: measures from the trial's own seed, with a group
    effect on the grip force and a few exclusions (module-level: picklable)."""
    rng = np.random.default_rng(spec.seed)
    effect = {"NF": 0.0, "DF": -3.0, "CF": -2.0, "BF": -2.5}[spec.group]
    grip = 24.0 + effect + 2.0 * spec.parameters.grip_gain + rng.normal(0.0, 1.0)
    excluded = "lost_tracking" if rng.uniform() < 0.05 else ""
    return TrialRecord(spec.group, spec.subject, spec.trial, excluded, grip, grip + 5.0,
                       1.0 + rng.uniform(), 5.0 + rng.uniform(), 0.1 * rng.uniform(), 8.0)


def test_subject_parameters_are_a_function_of_the_key() -> None:
    assert subject_parameters(3, "DF", 4) == subject_parameters(3, "DF", 4)
    assert subject_parameters(3, "DF", 4) != subject_parameters(3, "DF", 5)
    assert subject_parameters(3, "DF", 4) != subject_parameters(4, "DF", 4)


def test_results_do_not_depend_on_processes_or_order(tmp_path: Path) -> None:
    config = StudyConfig(subjects=3, trials=2, seed=5, jobs=1)
    serial = run_trials(tmp_path / "serial", config, synthetic_trial, show_progress=False)
    parallel = run_trials(tmp_path / "parallel", StudyConfig(subjects=3, trials=2, seed=5, jobs=2),
                          synthetic_trial, show_progress=False)
    assert serial == parallel
    assert len(serial) == 4 * 3 * 2


def test_a_killed_study_resumes_without_losing_or_repeating_trials(tmp_path: Path) -> None:
    config = StudyConfig(subjects=3, trials=2, seed=1, jobs=1)
    complete = run_trials(tmp_path / "complete", config, synthetic_trial, show_progress=False)
    partial = tmp_path / "partial"
    run_trials(partial, config, synthetic_trial, show_progress=False)
    lines = (partial / "trials.csv").read_text().splitlines(keepends=True)
    # kill after 9 trials, in the middle of writing the tenth
    (partial / "trials.csv").write_text("".join(lines[:10]) + lines[10][:40])
    calls: list[tuple[str, int, int]] = []

    def counting(spec: TrialSpec) -> TrialRecord:
        calls.append((spec.group, spec.subject, spec.trial))
        return synthetic_trial(spec)

    resumed = run_trials(partial, config, counting, show_progress=False,
                         trial_name=f"{__name__}.synthetic_trial")
    assert resumed == complete
    assert len(calls) == len(complete) - 9 and len(set(calls)) == len(calls)
    with (partial / "trials.csv").open() as handle:
        keys = [(row["group"], row["subject"], row["trial"]) for row in csv.DictReader(handle)]
    assert len(keys) == len(set(keys)) == len(complete)


@pytest.mark.slow
def test_analysis_gives_f_3_44_and_counts_exclusions(tmp_path: Path) -> None:
    records = run_trials(tmp_path, StudyConfig(subjects=12, trials=3, seed=2, jobs=1),
                         synthetic_trial, show_progress=False)
    summary = analyse(records)
    grip = summary["measures"]["mean_relative_force"]  # type: ignore[index]
    assert (grip["df_between"], grip["df_within"]) == (3, 44)
    assert grip["p_value"] < 1e-6  # the synthetic group effect (3 N on a 1 N noise)
    assert summary["excluded"]["lost_tracking"] == sum(  # type: ignore[index]
        1 for r in records if r.excluded)
    assert summary["hypotheses"]["H1"]["supported"]  # type: ignore[index]
    assert [path.name for path in save_figures(records, tmp_path)] == ["measures.png",
                                                                       "learning.png"]
    assert load_trials(tmp_path) == records


def test_bad_study_sizes_name_the_field() -> None:
    with pytest.raises(ConfigurationError, match="'subjects'"):
        StudyConfig(subjects=1)
    with pytest.raises(ConfigurationError, match="'groups'"):
        StudyConfig(groups=("NF", "XX"))
    assert set(GROUPS) == {"NF", "DF", "CF", "BF"}


@pytest.mark.slow
def test_paper_comparison_lists_the_printed_f_tests(tmp_path: Path) -> None:
    from haptic_codegen.runtime.study.cli import paper_comparison

    records = run_trials(tmp_path, StudyConfig(subjects=4, trials=2, seed=3, jobs=1),
                         synthetic_trial, show_progress=False)
    rows = paper_comparison(analyse(records))
    assert [row["measure"] for row in rows] == ["mean_relative_force", "max_relative_force",
                                                "power_effort", "work", "absement"]
    assert rows[0]["paper_F"] == 4.2416 and rows[0]["paper_p_consistent_with_F"]
    assert rows[0]["simulated_df"] == [3, 12]
