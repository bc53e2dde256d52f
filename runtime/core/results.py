"""Results of an experiment and their writing: ``summary.json``, run logs and figures.

Every experiment of both systems returns an :class:`ExperimentResult`; :func:`write_result`
writes it into an output folder in one layout: ``summary.json`` (the metrics with SI units in
their names, the fault counts, the figure names and the configuration), ``logs/<run>/`` (the
run-log format of :mod:`~haptic_codegen.runtime.core.log`) and the PNG figures.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from haptic_codegen.runtime.core.log import RunLog

__all__ = ["ExperimentResult", "RecordedRun", "format_summary", "json_default", "timing_metrics",
           "write_result"]


class RecordedRun(Protocol):
    """A finished run: its log and its fault counts by kind."""

    @property
    def log(self) -> RunLog:
        """The run's log."""
        ...

    @property
    def fault_counts(self) -> dict[str, int]:
        """Fault kind -> count."""
        ...


@dataclass
class ExperimentResult:
    """Metrics (SI units in the names), and the logs of the experiment's runs by label."""

    name: str
    summary: dict[str, object] = field(default_factory=dict)
    logs: dict[str, RunLog] = field(default_factory=dict)
    fault_counts: dict[str, dict[str, int]] = field(default_factory=dict)

    def record(self, label: str, run: RecordedRun) -> RunLog:
        """Keep a run's log and faults under ``label``; return the log."""
        self.logs[label] = run.log
        self.fault_counts[label] = dict(run.fault_counts)
        return run.log


def timing_metrics(simulated_s: float, wall_time_s: float) -> dict[str, float]:
    """A run's speed as summary metrics: simulated and wall time, their ratio.

    Args:
        simulated_s: Simulated time of the run [s] (settling included).
        wall_time_s: Wall time it took [s].

    Returns:
        ``simulated_time_s`` [s], ``wall_time_s`` [s] and ``real_time_factor`` [1] (simulated
        time / wall time; inf for a zero wall time).
    """
    factor = simulated_s / wall_time_s if wall_time_s > 0.0 else math.inf
    return {"simulated_time_s": simulated_s, "wall_time_s": wall_time_s,
            "real_time_factor": factor}


def json_default(value: object) -> object:
    """JSON form of numpy scalars and arrays (for ``json.dumps(default=...)``)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def write_result(result: ExperimentResult, out: Path,
                 figures: Callable[[ExperimentResult, Path], Sequence[Path]],
                 configuration: dict[str, object] | None = None) -> Path:
    """Write the summary, the logs and the figures of ``result`` into ``out``.

    Args:
        result: The experiment's result.
        out: Output folder (created).
        figures: Draws the experiment's figures into a folder; returns their paths.
        configuration: The settings the run used, recorded under ``"configuration"``.

    Returns:
        The path of ``summary.json``.
    """
    out.mkdir(parents=True, exist_ok=True)
    for label, log in result.logs.items():
        log.save(out / "logs" / label)
    drawn = [path.name for path in figures(result, out)]
    summary = {"experiment": result.name, "metrics": result.summary,
               "fault_counts": result.fault_counts, "figures": drawn,
               "configuration": configuration or {}}
    path = out / "summary.json"
    path.write_text(json.dumps(summary, indent=2, sort_keys=True, default=json_default) + "\n")
    return path


def _shown(value: object) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, int | float | np.floating | np.integer):
        return f"{float(value):.4g}"
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(_shown(item) for item in value) + "]"
    return str(value)


def format_summary(summary: dict[str, object], path: Path | None = None) -> str:
    """The metrics as a terminal table: name (SI unit in it), ours, the paper's beside.

    A metric ``x`` and a ``paper_x`` at the same level share a row; nested results (one per
    run) are flattened as ``run.metric``.
    """
    rows: list[tuple[str, str, str]] = []

    def walk(prefix: str, node: dict[str, object]) -> None:
        papers = {key.removeprefix("paper_"): value for key, value in node.items()
                  if key.startswith("paper_")}
        for key, value in node.items():
            if key.startswith("paper_") and key.removeprefix("paper_") in node:
                continue
            name = f"{prefix}{key}"
            if isinstance(value, dict):
                walk(f"{name}.", value)
            else:
                paper = papers.get(key)
                rows.append((name, _shown(value), "" if paper is None else _shown(paper)))

    walk("", summary)
    width = max([len(name) for name, _, _ in rows] + [6])
    lines = [f"{'metric':<{width}}  {'ours':>14}  paper", "-" * (width + 24)]
    lines += [f"{name:<{width}}  {ours:>14}  {paper}" for name, ours, paper in rows]
    if path is not None:
        lines.append(f"\nwritten to {path}")
    return "\n".join(lines)
