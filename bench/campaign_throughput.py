"""Campaign throughput (issue 13 item 5): the study's real trial on 1 and 2 local processes and
on a 2-worker Dask LocalCluster, measured in one run, and the per-job cost behind the README's
estimate of a 1,000-subject study on N machines.

Each executor runs the same 8 trials (2 groups x 4 subjects x 1 trial of the pick-and-place)
into a fresh folder; the wall time includes starting the executor (the cluster's start-up is
part of what a user pays). ``python -m bench.campaign_throughput`` runs it alone.
"""

from __future__ import annotations

import functools
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from haptic_codegen.runtime.campaign.executors import (
    DaskExecutor,
    Executor,
    InlineExecutor,
    ProcessExecutor,
)
from haptic_codegen.runtime.study.runner import StudyConfig, run_trials
from haptic_codegen.runtime.study.trial import TRIAL_SETTINGS, run_trial

__all__ = ["estimate_hours", "measure"]

CONFIG = StudyConfig(subjects=4, trials=1, seed=0, jobs=1, groups=("NF", "DF"))
#: paper T's design: 10 trials per subject.
TRIALS_PER_SUBJECT = 10


def _timed(out: Path, make: Callable[[], Executor]) -> float:
    start = time.perf_counter()
    with make() as executor:
        run_trials(out, CONFIG, run_trial, show_progress=False, executor=executor,
                   settings=TRIAL_SETTINGS)
    return time.perf_counter() - start


def measure() -> list[dict[str, object]]:
    """Rows: executor, workers, jobs, wall time, jobs per second, speed-up vs 1 process."""
    runs: list[tuple[str, int, Callable[[], Executor]]] = [
        ("1 local process", 1, InlineExecutor),
        ("2 local processes", 2, functools.partial(ProcessExecutor, 2)),
        ("Dask LocalCluster, 2 workers", 2, functools.partial(DaskExecutor, workers=2)),
    ]
    jobs = len(CONFIG.specs())
    rows: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as folder:
        for index, (name, workers, make) in enumerate(runs):
            wall = _timed(Path(folder) / str(index), make)
            rows.append({"executor": name, "workers": workers, "jobs": jobs, "wall_s": wall,
                         "jobs_per_s": jobs / wall})
    for row in rows:
        row["speedup_vs_1"] = float(row["jobs_per_s"]) / float(rows[0]["jobs_per_s"])  # type: ignore[arg-type]
        row["core_s_per_job"] = float(row["wall_s"]) * int(row["workers"]) / jobs  # type: ignore[arg-type, call-overload]
    return rows


def estimate_hours(core_s_per_job: float, machines: int, cores: int = 2,
                   subjects_per_group: int = 250, groups: int = 4) -> float:
    """Wall hours of a 1,000-subject study (4 groups x 250 x 10 trials) on ``machines``."""
    trials = subjects_per_group * groups * TRIALS_PER_SUBJECT
    return trials * core_s_per_job / (machines * cores) / 3600.0


def main() -> list[dict[str, object]]:
    """Print the table and the estimate (and the machine's load, which the ratios depend on)."""
    before = os.getloadavg()[0]
    rows = measure()
    print(f"load average (1 min) before / after: {before:.2f} / {os.getloadavg()[0]:.2f} "
          f"on {os.cpu_count()} cores")
    print("| executor | jobs | wall | jobs/s | speed-up vs 1 process | core-s per job |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in rows:
        print(f"| {row['executor']} | {row['jobs']} | {float(row['wall_s']):.1f} s | "  # type: ignore[arg-type]
              f"{float(row['jobs_per_s']):.3f} | {float(row['speedup_vs_1']):.2f}x | "  # type: ignore[arg-type]
              f"{float(row['core_s_per_job']):.2f} s |")  # type: ignore[arg-type]
    # the per-job cost on one core: the 1-process run (the parallel runs share the machine)
    cost = float(rows[0]["core_s_per_job"])  # type: ignore[arg-type]
    print(f"\n| 1,000 subjects x 10 trials, {cost:.1f} core-s per trial, on N 2-core machines "
          f"| 1 | 10 | 50 |")
    print("|---|---:|---:|---:|")
    print("| wall time (linear in machines) | "
          + " | ".join(f"{estimate_hours(cost, n):.1f} h" for n in (1, 10, 50)) + " |")
    return rows


if __name__ == "__main__":
    main()
