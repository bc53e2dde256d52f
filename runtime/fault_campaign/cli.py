"""``haptic-codegen faults --out DIR``: the fault campaign of both systems, as a table.

Writes ``DIR/faults.csv`` (one row per injected fault: device, fault, magnitude, the tick of
detection after the onset, the kinds counted, the largest measured motor current and felt
force after the onset, whether the current stayed within the limit and never reversed the
command, the log's length, the outcome) and ``DIR/summary.json``, and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections.abc import Callable
from pathlib import Path

from haptic_codegen.runtime.fault_campaign import pantograph as pantograph_campaign

__all__ = ["add_arguments", "main", "run_campaign"]

Row = dict[str, object]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``haptic-codegen faults``."""
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--system", choices=("pantograph", "team", "all"), default="all",
                        help="which system's faults to inject (default: %(default)s)")


def _team_rows() -> list[Row]:
    from haptic_codegen.runtime.fault_campaign import team as team_campaign

    return [team_campaign.run_case(case) for case in team_campaign.team_cases()]


def run_campaign(system: str) -> list[Row]:
    """The rows of the campaign of ``system`` (``pantograph``, ``team`` or ``all``)."""
    runners: dict[str, Callable[[], list[Row]]] = {
        "pantograph": lambda: [pantograph_campaign.run_case(case)
                               for case in pantograph_campaign.pantograph_cases()],
        "team": _team_rows,
    }
    chosen = ("pantograph", "team") if system == "all" else (system,)
    return [dict(row, system=name) for name in chosen for row in runners[name]()]


def _format(rows: list[Row]) -> str:
    columns = ("system", "device", "fault", "magnitude", "detected_tick", "counted",
               "max_motor_current_A", "max_felt_force_N", "outcome")
    lines = [" | ".join(columns), " | ".join("---" for _ in columns)]
    for row in rows:
        cells = []
        for column in columns:
            value = row.get(column)
            cells.append(f"{value:.3g}" if isinstance(value, float) else
                         "-" if value is None or value == "" else str(value))
        lines.append(" | ".join(cells))
    return "\n".join(lines)


def main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen faults``."""
    rows = run_campaign(arguments.system)
    out: Path = arguments.out
    out.mkdir(parents=True, exist_ok=True)
    fields = sorted({key for row in rows for key in row})
    with (out / "faults.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    def holds(key: str) -> bool:
        """The promise ``key`` over the rows it applies to (the team has no motor currents)."""
        return all(bool(row[key]) for row in rows if row[key] is not None)

    promises = {"cases": len(rows),
                "all_detected_or_tolerated": all(row["outcome"] != "no effect" for row in rows),
                "current_within_limit": holds("current_within_limit"),
                "no_reversed_force": holds("no_reversed_force")}
    (out / "summary.json").write_text(json.dumps({"promises": promises, "rows": rows},
                                                 indent=2, sort_keys=True) + "\n")
    print(_format(rows))
    print(f"\n{promises}\n{out / 'faults.csv'}")
    return 0 if all(promises.values()) else 1
