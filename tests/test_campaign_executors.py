"""Local executors of a campaign (issue 13): Ctrl-C within 1 s without a traceback keeping
every finished job, workers that die with their parent, the progress bar."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from campaign_jobs import SYNTHETIC, synthetic_trial
from timing import bound_s, signal_exit_baseline_s

from haptic_codegen.runtime.campaign.errors import JobFailedError
from haptic_codegen.runtime.campaign.executors import InlineExecutor, ProcessExecutor
from haptic_codegen.runtime.campaign.progress import CampaignProgress
from haptic_codegen.runtime.campaign.spec import Job
from haptic_codegen.runtime.study.runner import StudyConfig, run_trials

SCRIPT = Path(__file__).with_name("campaign_jobs.py")
#: The study of campaign_jobs.main: 4 groups x 3 subjects x 4 trials.
TOTAL = 48


def _start(out: Path, kind: str, sleep_s: float = 0.3) -> tuple[subprocess.Popen[str], list[int]]:
    process = subprocess.Popen([sys.executable, str(SCRIPT), str(out), kind, str(sleep_s)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    assert process.stdout is not None
    line = process.stdout.readline().split()
    assert line and line[0] == "pids", process.stderr.read() if process.stderr else ""
    return process, [int(pid) for pid in line[1:]]


def _stored(out: Path) -> int:
    path = out / "trials.csv"
    return path.read_text().count("\n") - 1 if path.exists() else 0


def _wait_for_rows(out: Path, rows: int, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while _stored(out) < rows:
        assert time.monotonic() < deadline, "the campaign stored no rows"
        time.sleep(0.02)


def _gone(pids: list[int], timeout_s: float) -> list[int]:
    deadline = time.monotonic() + timeout_s
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = [pid for pid in pids if psutil.pid_exists(pid)
                 and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE]
    return alive


#: What the workers' and the campaign's processes import before they are interrupted.
CAMPAIGN_IMPORTS = ("from haptic_codegen.runtime.campaign import executors\n"
                    "from haptic_codegen.runtime.study import runner")


def interrupt_and_resume(tmp_path: Path, kind: str, limit_s: float) -> None:
    """Ctrl-C (SIGINT to the process group, as a terminal sends it), then the same command.

    The campaign must stop within ``limit_s`` plus three times what an idle process with the
    same imports takes to exit on Ctrl-C on this machine now (tests/timing.py): the
    requirement on a quiet machine, the machine's own latency on a loaded one.
    """
    baseline = signal_exit_baseline_s(CAMPAIGN_IMPORTS)
    out = tmp_path / kind
    process, workers = _start(out, kind)
    _wait_for_rows(out, 4)
    start = time.perf_counter()
    os.killpg(process.pid, signal.SIGINT)
    status = process.wait(timeout=30)
    elapsed = time.perf_counter() - start
    assert process.stderr is not None
    error = process.stderr.read()
    assert status == 130, error
    assert "Traceback" not in error and error.startswith("interrupted: "), error
    stored = _stored(out)
    assert f"interrupted: {stored} of {TOTAL} jobs stored" in error
    bound = bound_s(limit_s, baseline)
    assert elapsed < bound, f"Ctrl-C took {elapsed:.2f} s (bound {bound:.2f} s)"
    assert _gone(workers, bound_s(3.0, baseline)) == []
    resumed = subprocess.run([sys.executable, str(SCRIPT), str(out), kind, "0.01"],
                             capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    clean = tmp_path / "clean"
    run_trials(clean, StudyConfig(subjects=3, trials=4, seed=0, jobs=1), synthetic_trial,
               show_progress=False, trial_name=SYNTHETIC)
    assert (out / "trials.csv").read_bytes() == (clean / "trials.csv").read_bytes()


@pytest.mark.timing
def test_ctrl_c_stops_local_processes_within_1_s_and_the_next_run_resumes(
        tmp_path: Path) -> None:
    interrupt_and_resume(tmp_path, "local", limit_s=1.0)


@pytest.mark.timing
def test_local_workers_die_with_their_parent_after_sigkill(tmp_path: Path) -> None:
    baseline = signal_exit_baseline_s(CAMPAIGN_IMPORTS)
    process, workers = _start(tmp_path, "local", sleep_s=5.0)
    assert len(workers) == 2 and all(psutil.pid_exists(pid) for pid in workers)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert _gone(workers, bound_s(2.0, baseline)) == []


def test_progress_shows_done_total_and_eta() -> None:
    stream = io.StringIO()
    bar = CampaignProgress("study", total=8, done=3, enabled=True, stream=stream)
    time.sleep(0.25)
    bar.advance()
    time.sleep(0.25)
    bar.advance()
    bar.close()
    shown = stream.getvalue()
    assert "study" in shown and "5/8" in shown and "<" in shown  # [elapsed<eta, rate]
    quiet = io.StringIO()
    CampaignProgress("study", total=8, enabled=None, stream=quiet).close()
    assert quiet.getvalue() == ""  # not a terminal: no bar


def _fails(payload: int) -> int:
    if payload == 2:
        raise ValueError("bad payload 2")
    return payload


@pytest.mark.parametrize("executor", [InlineExecutor, lambda: ProcessExecutor(2)])
def test_a_failing_job_names_its_key(executor: object) -> None:
    jobs = [Job((index,), index) for index in range(4)]
    with executor() as running, pytest.raises(JobFailedError, match=r"job \(2,\) failed with "  # type: ignore[operator]
                                                                     r"ValueError: bad payload 2"):
        list(running.map_unordered(_fails, jobs))
