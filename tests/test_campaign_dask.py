"""The Dask path of a campaign (issue 13), on LocalClusters bound to 127.0.0.1 that the tests
start and stop themselves: the same rows byte for byte as the local run, a running scheduler
by address, Ctrl-C, and workers that die with their parent."""

from __future__ import annotations

import logging
import os
import signal
from pathlib import Path

import pytest
from campaign_jobs import SYNTHETIC, synthetic_trial
from test_campaign_executors import CAMPAIGN_IMPORTS, _gone, _start, interrupt_and_resume
from timing import bound_s, signal_exit_baseline_s

from haptic_codegen.runtime.campaign.errors import ExecutorError
from haptic_codegen.runtime.campaign.executors import DaskExecutor
from haptic_codegen.runtime.study.runner import StudyConfig, run_trials

distributed = pytest.importorskip("distributed")


def test_a_study_on_a_local_cluster_gives_the_local_rows_byte_for_byte(tmp_path: Path) -> None:
    config = StudyConfig(subjects=3, trials=3, seed=4, jobs=1)
    local = run_trials(tmp_path / "local", config, synthetic_trial, show_progress=False,
                       trial_name=SYNTHETIC)
    with DaskExecutor(workers=2, processes=False) as executor:
        dask = run_trials(tmp_path / "dask", config, synthetic_trial, show_progress=False,
                          executor=executor, trial_name=SYNTHETIC)
    assert dask == local
    assert ((tmp_path / "dask" / "trials.csv").read_bytes()
            == (tmp_path / "local" / "trials.csv").read_bytes())


def test_a_running_scheduler_is_used_by_its_address(tmp_path: Path) -> None:
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                       host="127.0.0.1", protocol="tcp://",
                                       dashboard_address=None,
                                       silence_logs=logging.CRITICAL)
    try:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        config = StudyConfig(subjects=2, trials=2, seed=1, jobs=1)
        with DaskExecutor(scheduler=address) as executor:
            assert executor.workers == 2 and address in executor.description
            records = run_trials(tmp_path / "remote", config, synthetic_trial,
                                 show_progress=False, executor=executor, trial_name=SYNTHETIC)
        assert records == run_trials(tmp_path / "local", config, synthetic_trial,
                                     show_progress=False, trial_name=SYNTHETIC)
    finally:
        cluster.close()


def test_an_unreachable_or_malformed_scheduler_names_the_flag() -> None:
    with pytest.raises(ExecutorError, match=r"cannot reach tcp://127\.0\.0\.1:9") as refusal:
        DaskExecutor(scheduler="tcp://127.0.0.1:9", timeout_s=1.0)
    assert refusal.value.flag == "--scheduler"
    with pytest.raises(ExecutorError, match="expected tcp://HOST:PORT"):
        DaskExecutor(scheduler="localhost")
    with pytest.raises(ExecutorError, match=r"expected an integer >= 1") as bad:
        DaskExecutor(workers=0)
    assert bad.value.flag == "--workers"


@pytest.mark.timing
def test_ctrl_c_stops_a_local_cluster_and_the_next_run_resumes(tmp_path: Path) -> None:
    interrupt_and_resume(tmp_path, "dask", limit_s=1.0)


@pytest.mark.timing
def test_local_cluster_workers_die_with_their_parent_after_sigkill(tmp_path: Path) -> None:
    baseline = signal_exit_baseline_s(CAMPAIGN_IMPORTS)
    process, workers = _start(tmp_path, "dask", sleep_s=5.0)
    assert len(workers) == 2
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert _gone(workers, bound_s(5.0, baseline)) == []


def test_the_real_study_trial_on_a_2_process_cluster_matches_this_process() -> None:
    """One small end-to-end check with the pick-and-place trial (2 trials, NF and DF)."""
    import functools

    from haptic_codegen.runtime.campaign.spec import Job
    from haptic_codegen.runtime.study.runner import SCHEMA, _trial_row
    from haptic_codegen.runtime.study.trial import run_trial

    specs = [spec for spec in StudyConfig(subjects=2, trials=1, seed=0).specs()
             if spec.subject == 0 and spec.group in ("NF", "DF")]
    jobs = [Job((spec.group, spec.subject, spec.trial), spec) for spec in specs]
    function = functools.partial(_trial_row, run_trial)
    here = {job.key: SCHEMA.encode(function(job.payload)) for job in jobs}
    with DaskExecutor(workers=2) as executor:
        there = {job.key: SCHEMA.encode(row) for job, row in
                 executor.map_unordered(function, jobs)}
    assert there == here and len(here) == 2
