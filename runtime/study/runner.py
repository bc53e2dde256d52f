"""The simulated user study of paper T (issue 6 item 3): resumable and parallel.

See docs/experiments.md#paper-t.

4 feedback groups (NF, DF, CF, BF) x subjects x trials. Every subject's parameters are drawn
from a seeded distribution (:class:`SubjectParameters`), every trial gets its own seed from
``numpy.random.SeedSequence([seed, group, subject, trial])``, so a result depends only on
its key, never on the order, the number of processes or an interruption. Each finished trial
is appended (and flushed) to ``trials.csv``; a rerun reads the file and runs only the
missing keys, so a killed study resumes without losing or repeating trials.

The trial itself is a callable ``TrialSpec -> TrialRecord`` (the pick-and-place of
``haptic_codegen.runtime.team``), so the runner, the exclusions and the statistics do not depend on
how a
trial is simulated.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.runtime.core.progress import ProgressBar
from haptic_codegen.runtime.study.measures import MEASURE_NAMES
from haptic_codegen.runtime.team.operator import SubjectParameters

__all__ = [
    "GROUPS",
    "StudyConfig",
    "SubjectParameters",
    "TrialRecord",
    "TrialSpec",
    "completed_keys",
    "load_trials",
    "run_trials",
    "subject_parameters",
]

GROUPS: tuple[str, ...] = ("NF", "DF", "CF", "BF")
_FIELDS_FILE = "trials.csv"


def subject_parameters(seed: int, group: str, subject: int) -> SubjectParameters:
    """The parameters of one subject, a pure function of (seed, group, subject)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, GROUPS.index(group), subject]))
    return SubjectParameters(
        reaction_time_s=float(np.clip(rng.normal(0.25, 0.05), 0.12, 0.45)),
        grip_gain=float(np.clip(rng.lognormal(0.0, 0.25), 0.4, 2.5)),
        motor_noise_m=float(np.clip(rng.normal(1.5e-3, 0.4e-3), 0.5e-3, 3e-3)),
        speed_mps=float(np.clip(rng.normal(0.08, 0.015), 0.04, 0.14)),
        learning_rate=float(np.clip(rng.beta(2.0, 8.0), 0.02, 0.6)),
    )


@dataclass(frozen=True)
class TrialSpec:
    """What a trial function receives."""

    group: str
    subject: int
    trial: int
    seed: int  # the trial's own seed (from the key)
    parameters: SubjectParameters


@dataclass(frozen=True)
class TrialRecord:
    """One row of ``trials.csv``: the key, exclusions, and the measures (paper forms).

    Attributes:
        group, subject, trial: The key.
        excluded: "" for a valid trial, else the reason ("lost_tracking",
            "closed_before_lifting", "dropped").
        mean_relative_force_N, max_relative_force_N, power_effort_W, work_J,
        absement_m_s: Eqs. 25-28 of paper T (literal forms).
        duration_s: Trial duration [s].
    """

    group: str
    subject: int
    trial: int
    excluded: str
    mean_relative_force_N: float  # noqa: N815 (unit suffix)
    max_relative_force_N: float  # noqa: N815
    power_effort_W: float  # noqa: N815
    work_J: float  # noqa: N815
    absement_m_s: float
    duration_s: float


MEASURE_COLUMNS: dict[str, str] = dict(zip(MEASURE_NAMES, (
    "mean_relative_force_N", "max_relative_force_N", "power_effort_W", "work_J",
    "absement_m_s"), strict=True))


@dataclass(frozen=True)
class StudyConfig:
    """Size and seed of a study (paper T: 4 groups x 12 subjects x 10 trials)."""

    subjects: int = 12
    trials: int = 10
    seed: int = 0
    jobs: int = 2
    groups: tuple[str, ...] = field(default=GROUPS)

    def __post_init__(self) -> None:
        """Reject sizes that cannot give an ANOVA, naming the field."""
        for name in ("subjects", "trials", "jobs"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise ConfigurationError(name, getattr(self, name), "an integer >= 1")
        if self.subjects < 2:
            raise ConfigurationError("subjects", self.subjects, ">= 2 per group (ANOVA)")
        if not set(self.groups) <= set(GROUPS) or len(self.groups) < 2:
            raise ConfigurationError("groups", self.groups, f"at least two of {GROUPS}")

    def specs(self) -> list[TrialSpec]:
        """Every trial of the study, in a fixed order."""
        specs = []
        for group in self.groups:
            for subject in range(self.subjects):
                parameters = subject_parameters(self.seed, group, subject)
                for trial in range(self.trials):
                    sequence = np.random.SeedSequence(
                        [self.seed, GROUPS.index(group), subject, trial])
                    specs.append(TrialSpec(group, subject, trial,
                                           int(sequence.generate_state(1)[0]), parameters))
        return specs


def _complete(row: dict[str, str | None]) -> bool:
    """A row written whole: every field present and the numeric ones parseable."""
    try:
        for item in fields(TrialRecord):
            value = row.get(item.name)
            if value is None:
                return False
            if item.name not in ("group", "excluded"):
                float(value)
    except ValueError:
        return False
    return row["group"] in GROUPS


def _read_rows(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return [row for row in csv.DictReader(handle) if _complete(row)]  # type: ignore[arg-type]


def _repair(path: Path) -> None:
    """Rewrite ``trials.csv`` with its complete rows only (a run killed mid-line)."""
    if not path.exists():
        return
    text = path.read_text()
    if not text or (text.endswith("\n") and len(_read_rows(path)) == text.count("\n") - 1):
        return
    rows = _read_rows(path)
    names = [item.name for item in fields(TrialRecord)]
    temporary = path.with_suffix(".csv.tmp")
    with temporary.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        writer.writerows(rows)
    temporary.replace(path)


def completed_keys(out: Path) -> set[tuple[str, int, int]]:
    """Keys (group, subject, trial) already in ``out/trials.csv``."""
    return {(row["group"], int(row["subject"]), int(row["trial"]))
            for row in _read_rows(out / _FIELDS_FILE)}


def load_trials(out: Path) -> list[TrialRecord]:
    """The records of ``out/trials.csv`` (sorted by key)."""
    records = []
    for row in _read_rows(out / _FIELDS_FILE):
        values: dict[str, object] = {}
        for item in fields(TrialRecord):
            raw = row[item.name]
            values[item.name] = (raw if item.name in ("group", "excluded") else
                                 int(raw) if item.name in ("subject", "trial") else float(raw))
        records.append(TrialRecord(**values))  # type: ignore[arg-type]
    return sorted(records, key=lambda r: (GROUPS.index(r.group), r.subject, r.trial))


def run_trials(out: Path, config: StudyConfig, trial: Callable[[TrialSpec], TrialRecord],
               show_progress: bool = True) -> list[TrialRecord]:
    """Run every trial not yet in ``out/trials.csv``, appending each as it finishes.

    Args:
        out: Study folder.
        config: Study size, seed and processes.
        trial: The trial function (picklable, for the processes).
        show_progress: Draw a progress bar on a terminal.

    Returns:
        All records of the study (old and new).
    """
    out.mkdir(parents=True, exist_ok=True)
    path = out / _FIELDS_FILE
    _repair(path)
    done = completed_keys(out)
    pending = [spec for spec in config.specs()
               if (spec.group, spec.subject, spec.trial) not in done]
    bar = ProgressBar("study", enabled=None if show_progress else False)
    names = [item.name for item in fields(TrialRecord)]
    new_file = not path.exists() or path.stat().st_size == 0
    with path.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        if new_file:
            writer.writeheader()
            handle.flush()
        for index, record in enumerate(_map(trial, pending, config.jobs), start=1):
            writer.writerow(_csv_row(record))
            handle.flush()
            bar(index, len(pending))
    bar.close()
    return load_trials(out)


def _csv_row(record: TrialRecord) -> dict[str, object]:
    row = asdict(record)
    return {key: (repr(value) if isinstance(value, float) else value) for key, value in row.items()}


def _map(trial: Callable[[TrialSpec], TrialRecord], specs: list[TrialSpec], jobs: int
         ) -> Iterable[TrialRecord]:
    if jobs == 1 or len(specs) <= 1:
        yield from (trial(spec) for spec in specs)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        yield from pool.map(trial, specs, chunksize=max(1, len(specs) // (8 * jobs)))


def finite_or_nan(value: float) -> float:
    """A measure value, NaN when not finite (an excluded trial)."""
    return value if math.isfinite(value) else math.nan
