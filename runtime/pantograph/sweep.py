"""``haptic-codegen pantograph sweep``: settings that reproduce paper P, and the best ones.

Which settings reproduce paper P's claims, and which give the lowest TRUE felt-force error.

Grid: observer gain g x control rate x law x observer x encoder resolution. For each
setting, force-feeling runs (F_ref = 50 mN, 20 mm hand motion) at 0.5, 2 and 3 Hz give
the TRUE felt-force RMS and the estimate's mean error; the estimation response time is the
observer's exact 90 % time ln(10)/g (tested in tests/test_pantograph_runtime.py). The paper's
claims: response < 0.2 s, mean estimate error < 7 mN at 0.5 Hz, 10 mN discrimination (felt
RMS < 10 mN at 0.5 Hz). The plant step is 200 us (felt forces equal those at 50 us to
1e-6 N, measured).

The sweep is a campaign (:mod:`haptic_codegen.runtime.campaign`): one job per setting, keyed
by its five fields, stored in ``DIR/sweep.csv`` (a CRC-32 per row, ``DIR/campaign.json`` the
spec); it resumes, refuses another spec (``--new`` starts over) and runs on local processes
or Dask (``--workers``, ``--scheduler``).

``--quick`` measures the same quantities as the full sweep on fewer settings (g = 23 rad/s,
the corrected observer, 1 kHz, three laws) with shorter runs: 2 s instead of 3 s, the first
second discarded in both, so every frequency is averaged over whole periods of the inertial
force's magnitude (1 s at 0.5 Hz is one period of |sin|). Stated tolerance: every metric
within :data:`QUICK_TOLERANCE_N` + :data:`QUICK_TOLERANCE_RELATIVE` x the full run's value
(measured: <= 0.29 mN, 1.3 %, on five settings; tested on two in
tests/test_pantograph_sweep.py). Before release 2 the quick sweep ran 2 Hz only and
reported the 2 Hz estimate error as the "slow" one (73.7 mN against 4.5 mN at 0.5 Hz for
none/corrected/g = 23); the slow error is now the 0.5 Hz run's in both.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.campaign import cli as campaign_cli
from haptic_codegen.runtime.campaign.executors import Executor
from haptic_codegen.runtime.campaign.runner import run_campaign
from haptic_codegen.runtime.campaign.spec import CampaignSpec, Job
from haptic_codegen.runtime.campaign.store import ResultStore, Schema
from haptic_codegen.runtime.device.hardware.drive import EncoderConfig
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

__all__ = ["FREQUENCIES_HZ", "FULL_DURATION_S", "QUICK_DURATION_S", "QUICK_TOLERANCE_N",
           "QUICK_TOLERANCE_RELATIVE", "SCHEMA", "Setting", "evaluate", "grid", "run_sweep",
           "sweep_main", "sweep_spec"]

FREQUENCIES_HZ = (0.5, 2.0, 3.0)
#: Run lengths [s]; the first SETTLE_S of each run is discarded.
FULL_DURATION_S, QUICK_DURATION_S, SETTLE_S = 3.0, 2.0, 1.0
#: --quick agrees with the full sweep within this [N] plus the relative part, per metric.
QUICK_TOLERANCE_N, QUICK_TOLERANCE_RELATIVE = 5e-4, 0.02
_HOME = (-0.0125, 0.080)
_FORCE_REFERENCE_N, _AMPLITUDE_M = 0.05, 0.02
SWEEP_FILE = "sweep.csv"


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

    @property
    def key(self) -> tuple[float, float, str, str, int]:
        """The store key: the five fields."""
        return (self.gain_radps, self.rate_hz, self.law, self.observer, self.counts_per_turn)

    @property
    def plant_step_s(self) -> float:
        """RK4 step [s]: 100 us at 10 kHz, 200 us otherwise."""
        return 1e-4 if self.rate_hz > 5000 else 2e-4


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


def _felt_column(frequency: float) -> str:
    return f"felt_rms_{frequency:g}Hz_N"


SCHEMA = Schema(columns=(
    ("gain_radps", float), ("rate_hz", float), ("law", str), ("observer", str),
    ("counts_per_turn", int), ("response_time_90_s", float),
    *((_felt_column(frequency), float) for frequency in FREQUENCIES_HZ),
    ("estimate_error_mean_slow_N", float), ("reproduces_claims", bool)),
    key=("gain_radps", "rate_hz", "law", "observer", "counts_per_turn"))


def evaluate(setting: Setting, duration_s: float = FULL_DURATION_S) -> dict[str, object]:
    """Metrics of one setting (SI units in the keys), at every frequency of the sweep.

    Args:
        setting: The controller, rate and encoder.
        duration_s: Length of each force-feeling run [s] (> SETTLE_S; the first second is
            discarded).

    Returns:
        One row of ``sweep.csv`` (:data:`SCHEMA`).
    """
    row: dict[str, object] = {
        "gain_radps": setting.gain_radps, "rate_hz": setting.rate_hz, "law": setting.law,
        "observer": setting.observer, "counts_per_turn": setting.counts_per_turn,
        "response_time_90_s": math.log(10) / setting.gain_radps,
    }
    for frequency in FREQUENCIES_HZ:
        config = SimulationConfig(
            duration_s=duration_s, start_position_m=_HOME, controller=setting.controller(),
            plant_step_s=setting.plant_step_s,
            hand_trajectory=Sinusoid(np.array(_HOME), np.array([_AMPLITUDE_M, 0.0]), frequency),
            force_reference=lambda _t, _e: np.array([_FORCE_REFERENCE_N, 0.0]),
            encoder=EncoderConfig(quadrature_x4=setting.counts_per_turn == 400_000))
        log = simulate(config).log
        settled = log["time"] >= SETTLE_S
        felt = log["felt_force"][settled] - log["force_reference"][settled]
        estimate = np.nan_to_num(log["force_estimate"][settled] - log["force_reference"][settled])
        row[_felt_column(frequency)] = float(np.sqrt(np.mean(np.sum(felt**2, axis=1))))
        if frequency == min(FREQUENCIES_HZ):
            row["estimate_error_mean_slow_N"] = float(np.mean(np.linalg.norm(estimate, axis=1)))
    row["reproduces_claims"] = bool(
        row["response_time_90_s"] < 0.2  # type: ignore[operator]
        and row["estimate_error_mean_slow_N"] < 0.007  # type: ignore[operator]
        and row[_felt_column(min(FREQUENCIES_HZ))] < 0.010)  # type: ignore[operator]
    return row


def _job(payload: tuple[Setting, float]) -> dict[str, object]:
    """One job: evaluate a setting (module-level: it pickles for the workers)."""
    setting, duration_s = payload
    return evaluate(setting, duration_s)


def sweep_spec(quick: bool) -> CampaignSpec:
    """The sweep's campaign spec: the grid, the frequencies, the run lengths and steps."""
    return CampaignSpec("pantograph-sweep", {
        "grid": "quick" if quick else "full", "frequencies_hz": list(FREQUENCIES_HZ),
        "duration_s": QUICK_DURATION_S if quick else FULL_DURATION_S, "settle_s": SETTLE_S,
        "force_reference_N": _FORCE_REFERENCE_N, "hand_amplitude_m": _AMPLITUDE_M,
        "plant_step_s": {"1kHz": 2e-4, "10kHz": 1e-4}})


def run_sweep(out: Path, quick: bool = False, jobs: int = 2,
              executor: Executor | Callable[[], Executor] | None = None, fresh: bool = False,
              show_progress: bool = True) -> list[dict[str, object]]:
    """Evaluate the grid's settings not yet stored in ``out``; write ``summary.json``.

    Args:
        out: Sweep folder (the campaign store: ``campaign.json``, ``sweep.csv``).
        quick: The reduced grid with shorter runs (module docstring, stated tolerance).
        jobs: Local processes when no ``executor`` is given.
        executor: Where the settings run (an executor or a function making one).
        fresh: Delete the stored sweep in ``out`` and start over (``--new``).
        show_progress: Draw the progress bar on a terminal.

    Returns:
        The rows of every setting, in grid order.
    """
    from haptic_codegen.runtime.campaign.executors import InlineExecutor, ProcessExecutor

    duration = QUICK_DURATION_S if quick else FULL_DURATION_S
    settings = grid(quick)
    work = [Job(setting.key, (setting, duration)) for setting in settings]
    if executor is None:
        executor = InlineExecutor() if jobs == 1 else functools.partial(ProcessExecutor, jobs)
    with ResultStore.open(out, sweep_spec(quick), SCHEMA, SWEEP_FILE, ("summary.json",),
                          fresh=fresh) as store:
        rows = run_campaign(store, work, _job, executor, label="sweep",
                            show_progress=None if show_progress else False).rows
    best = {}
    for frequency in FREQUENCIES_HZ:
        best[f"{frequency:g}Hz"] = min(rows, key=lambda row: float(row[_felt_column(frequency)]))  # type: ignore[arg-type]
    summary = {"settings": len(rows), "grid": "quick" if quick else "full",
               "duration_s": duration, "campaign": "campaign.json",
               "reproducing_claims": sum(bool(r["reproduces_claims"]) for r in rows),
               "lowest_true_felt_error": best}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return rows


def sweep_main(arguments: argparse.Namespace) -> int:
    """``haptic-codegen pantograph sweep``: 0, 2 for a refusal (``--flag: ...``), 130."""
    def body() -> int:
        campaign_cli.check_arguments(arguments)
        rows = run_sweep(arguments.out, quick=arguments.quick, jobs=max(1, arguments.jobs),
                         executor=lambda: campaign_cli.executor_from(arguments),
                         fresh=arguments.new, show_progress=not arguments.no_progress)
        print(f"{len(rows)} settings in {arguments.out / SWEEP_FILE}, summary in "
              f"{arguments.out / 'summary.json'}")
        return 0

    return campaign_cli.run_command(body)
