"""``make demo`` for the Pantograph: the four experiments and paper P's claims table.

The table puts each claim beside the simulated estimate (what the paper plots) and the
simulated TRUE felt force.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.pantograph.cli import run_experiment, write_result
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig

__all__ = ["claims_table", "run_demo"]


def _mn(value: Any) -> str:
    return f"{float(value) * 1e3:.2f} mN"


def claims_table(results: dict[str, ExperimentResult]) -> list[tuple[str, str, str, str]]:
    """Rows (claim, paper, simulated estimate, simulated TRUE) of paper P's headline claims."""
    generation: dict[str, Any] = results["force-generation"].summary
    observer: dict[str, Any] = results["observer"].summary
    feeling: dict[str, Any] = results["force-feeling"].summary
    positioning: dict[str, Any] = results["positioning"].summary
    rows = [
        ("A. force generation error (mean)", "< 7 mN", "-", _mn(generation["force_error_mean_N"])),
        ("A. response time (90 %)", "~0.1 s", "-", f"{generation['response_time_90_s']:.3f} s"),
    ]
    for key, entries in observer.items():
        corrected = next(value for name, value in entries.items() if name != "printed")
        rows.append((f"B. bias of F_hat_h, no operator, {key}", "-> 0",
                     f"{_mn(corrected['observer_bias_N'])} (paper P eq. 22: "
                     f"{_mn(entries['printed']['observer_bias_N'])})", "true F_h = 0"))
    for speed in ("slow", "fast"):
        for label, values in feeling[speed].items():
            paper = "F_h != F_ref" if label == "without_compensation" else "F_h = F_ref"
            rows.append((f"C. {speed} ({values['hand_frequency_hz']} Hz), {label}", paper,
                         f"RMS {_mn(values['estimate_error_rms_N'])}",
                         f"RMS {_mn(values['felt_force_rms_N'])}"))
    for speed, values in positioning.items():
        rows.append((f"D. positioning {speed}: within 5 mN of F_ref", "10 mN felt",
                     f"{100 * values['estimate_within_5mN_fraction']:.0f} %",
                     f"{100 * values['within_5mN_fraction']:.0f} %"))
    return rows


def run_demo(out: Path) -> str:
    """Run the experiments with defaults into ``out``; return the printed table."""
    base = SimulationConfig(duration_s=1.0)
    results = {}
    for name in ("force-generation", "observer", "force-feeling", "positioning"):
        results[name] = run_experiment(name, base)
        write_result(results[name], base, out / name)
    rows = claims_table(results)
    header = ("claim", "paper", "simulated F_hat_h (estimate)", "simulated TRUE felt")
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(4)]
    lines = ["  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True))
             for row in [header, *rows]]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)
