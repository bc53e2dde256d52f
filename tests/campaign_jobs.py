"""Tiny job functions for the campaign tests (module-level: they pickle for processes and
Dask), and a command-line entry that runs a small study campaign in a subprocess:

    python tests/campaign_jobs.py OUT {local,dask} [SLEEP_S]

It prints ``pids <worker pids>`` once its workers run (for the orphan tests), and exits as
``haptic-codegen study run`` does: 0, 2 for a refusal, 130 after Ctrl-C.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from haptic_codegen.runtime.study.runner import TrialRecord, TrialSpec

#: The spec name of the synthetic trials, whichever wrapper runs them.
SYNTHETIC = "campaign_jobs.synthetic_trial"


def synthetic_trial(spec: TrialSpec) -> TrialRecord:
    """Measures from the trial's own seed, a group effect on the grip force, few exclusions."""
    rng = np.random.default_rng(spec.seed)
    effect = {"NF": 0.0, "DF": -3.0, "CF": -2.0, "BF": -2.5}[spec.group]
    grip = 24.0 + effect + 2.0 * spec.parameters.grip_gain + rng.normal(0.0, 1.0)
    excluded = "lost_tracking" if rng.uniform() < 0.05 else ""
    return TrialRecord(spec.group, spec.subject, spec.trial, excluded, grip, grip + 5.0,
                       1.0 + rng.uniform(), 5.0 + rng.uniform(), 0.1 * rng.uniform(), 7.22)


def slow_trial(spec: TrialSpec) -> TrialRecord:
    """:func:`synthetic_trial` after ``CAMPAIGN_SLEEP_S`` seconds (default 0.3)."""
    time.sleep(float(os.environ.get("CAMPAIGN_SLEEP_S", "0.3")))
    return synthetic_trial(spec)


def worker_pid(_payload: object) -> int:
    """The pid of the process that runs the job (after 0.2 s, so that every worker takes one)."""
    time.sleep(0.2)
    return os.getpid()


def main(argv: list[str]) -> int:
    """Run a 4 x 3 x 4 study of slow synthetic trials into OUT on 2 workers."""
    from haptic_codegen.runtime.campaign import cli as campaign_cli
    from haptic_codegen.runtime.campaign.executors import DaskExecutor, ProcessExecutor
    from haptic_codegen.runtime.study.runner import StudyConfig, run_trials

    out, kind = Path(argv[0]), argv[1]
    if len(argv) > 2:
        os.environ["CAMPAIGN_SLEEP_S"] = argv[2]

    def body() -> int:
        executor = ProcessExecutor(2) if kind == "local" else DaskExecutor(workers=2)
        with executor:
            if kind == "local":
                pids = {pid for _, pid in executor.map_unordered(
                    worker_pid, [_job(index) for index in range(8)])}
            else:
                pids = set(executor._client.run(os.getpid).values())  # type: ignore[attr-defined]
            print("pids", *sorted(pids), flush=True)
            run_trials(out, StudyConfig(subjects=3, trials=4, seed=0), slow_trial,
                       show_progress=False, executor=executor, trial_name=SYNTHETIC)
        return 0

    return campaign_cli.run_command(body)


def _job(index: int) -> object:
    from haptic_codegen.runtime.campaign.spec import Job

    return Job((index,), index)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
