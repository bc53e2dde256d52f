"""``haptic-codegen pantograph sweep``: settings that reproduce paper P, and the best ones.

Which settings reproduce paper P's claims, and which give the lowest TRUE felt-force error
(issue 3 item 6).

Grid: observer gain g x control rate x law x observer x encoder resolution. For each
setting, force-feeling runs (F_ref = 50 mN, 20 mm hand motion) at 0.5, 2 and 3 Hz give
the TRUE felt-force RMS and the estimate's mean error; the estimation response time is the
observer's exact 90 % time ln(10)/g (tested in tests/test_pantograph_runtime.py). The paper's
claims: response < 0.2 s, mean estimate error < 7 mN, 10 mN discrimination (felt RMS < 10 mN).
Runs are spread over processes; the plant step is 200 us (felt forces equal those at 50 us
to 1e-6 N, measured).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.core.progress import ProgressBar
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.hand import Sinusoid
from haptic_codegen.runtime.pantograph.hardware import EncoderConfig
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

__all__ = ["FREQUENCIES_HZ", "Setting", "evaluate", "grid", "run_sweep"]

FREQUENCIES_HZ = (0.5, 2.0, 3.0)
_HOME = (-0.0125, 0.080)


@dataclass(frozen=True)
class Setting:
    """One point of the sweep."""

    gain_radps: float
    rate_hz: float
    law: str
    observer: str
    counts_per_turn: int

    def controller(self) -> ControllerConfig:
        """The controller of this setting (other fields at their defaults)."""
        return ControllerConfig(law=self.law, observer=self.observer,  # type: ignore[arg-type]
                                rate_hz=self.rate_hz, observer_gain_radps=self.gain_radps)


def grid(quick: bool = False) -> list[Setting]:
    """The settings: the full grid at 1 kHz, and the default observer's at 10 kHz."""
    if quick:
        return [Setting(23.0, 1000.0, law, "corrected", 100_000)
                for law in ("none", "literal", "inertia")]
    settings = [Setting(g, 1000.0, law, observer, counts)
                for g, law, observer, counts in itertools.product(
                    (10.0, 23.0, 50.0, 100.0), ("none", "coriolis", "literal", "inertia"),
                    ("printed", "corrected", "momentum"), (100_000, 400_000))]
    settings += [Setting(g, 10000.0, law, "corrected", 100_000)
                 for g, law in itertools.product((23.0, 100.0), ("none", "literal", "inertia"))]
    return settings


def evaluate(setting: Setting, frequencies: tuple[float, ...] = FREQUENCIES_HZ
             ) -> dict[str, object]:
    """Metrics of one setting (SI units in the keys)."""
    row: dict[str, object] = {
        "gain_radps": setting.gain_radps, "rate_hz": setting.rate_hz, "law": setting.law,
        "observer": setting.observer, "counts_per_turn": setting.counts_per_turn,
        "response_time_90_s": math.log(10) / setting.gain_radps,
    }
    errors = []
    for frequency in frequencies:
        config = SimulationConfig(
            duration_s=3.0, start_position_m=_HOME, controller=setting.controller(),
            plant_step_s=1e-4 if setting.rate_hz > 5000 else 2e-4,
            hand_trajectory=Sinusoid(np.array(_HOME), np.array([0.02, 0.0]), frequency),
            force_reference=lambda _t, _e: np.array([0.05, 0.0]),
            encoder=EncoderConfig(quadrature_x4=setting.counts_per_turn == 400_000))
        log = simulate(config).log
        settled = log["time"] >= 1.0
        felt = log["felt_force"][settled] - log["force_reference"][settled]
        estimate = np.nan_to_num(log["force_estimate"][settled] - log["force_reference"][settled])
        row[f"felt_rms_{frequency:g}Hz_N"] = float(np.sqrt(np.mean(np.sum(felt**2, axis=1))))
        errors.append(float(np.mean(np.linalg.norm(estimate, axis=1))))
        if frequency == frequencies[0]:
            row["estimate_error_mean_slow_N"] = errors[-1]
    row["reproduces_claims"] = bool(
        row["response_time_90_s"] < 0.2  # type: ignore[operator]
        and row["estimate_error_mean_slow_N"] < 0.007  # type: ignore[operator]
        and row[f"felt_rms_{frequencies[0]:g}Hz_N"] < 0.010)  # type: ignore[operator]
    return row


def run_sweep(out: Path, quick: bool = False, jobs: int = 2) -> list[dict[str, object]]:
    """Evaluate the grid in ``jobs`` processes; write ``sweep.csv`` and ``summary.json``."""
    settings = grid(quick)
    frequencies = (2.0,) if quick else FREQUENCIES_HZ
    bar = ProgressBar("sweep")
    rows: list[dict[str, object]] = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(evaluate, setting, frequencies) for setting in settings]
        for done, future in enumerate(futures, start=1):
            rows.append(future.result())
            bar(done, len(futures))
    bar.close()
    out.mkdir(parents=True, exist_ok=True)
    with (out / "sweep.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    best = {}
    for frequency in frequencies:
        key = f"felt_rms_{frequency:g}Hz_N"
        best[f"{frequency:g}Hz"] = min(rows, key=lambda row: float(row[key]))  # type: ignore[arg-type]
    summary = {"settings": len(rows),
               "reproducing_claims": sum(bool(r["reproduces_claims"]) for r in rows),
               "lowest_true_felt_error": best}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return rows
