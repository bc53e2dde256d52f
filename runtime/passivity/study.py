"""The passivity layer measured: clamp at encoder offsets, virtual wall, felt force.

See docs/results.md#passivity and docs/models.md#passivity.
``python -m haptic_codegen.runtime.passivity.study --out DIR`` runs, for the EKF with its
``inertia`` law (random-walk force model, f_c of ``--cutoff``) without the layer and with it
(``passivity="tank"``, E_max ``--tank``, f_p ``--band``, alpha_max ``--damping-limit``), every
run in the device-object loop (the per-tick
:class:`~haptic_codegen.runtime.pantograph.ekf.Estimator` fed the measured current) at 1 kHz
with 100k CPR encoders:

* experiment A on the Nano17 clamp (F_ref steps 0, 30, 70, 120, 50, 0 mN, 0.5 s each) at
  ``--offsets`` encoder offsets k / N of one count (k = 0 .. N - 1, the counter's zero moved
  by a fraction of a count: where the counts fall on the handle's clamped pose): per offset
  the largest mean |F_contact,x - F_ref| of a step (second half of each step), the ripple
  (largest standard deviation there) and the saturated ticks; ``stable`` when every step's
  mean error is under 7 mN and no tick saturates;
* a virtual wall F_ref,x = -k (x - x_w) for x > x_w (x_w 2 mm right of home), the rigid hand's
  reference moving 5 mm either side of x_w - 3 mm at 1 Hz (it presses at most 2 mm past the
  wall, 0.4 N at 200 N/m), 4 s: the oscillation (RMS of F_ref,x minus its 50 ms moving
  average, the last 2 s) and the saturated ticks; ``stable`` when the oscillation is under
  5 mN and no tick saturates;
* force feeling (F_ref = 50 mN along x, 20 mm hand motion along x about home, 3 s, the first
  second discarded) at 0.5, 2 and 3 Hz with the 2 kN/m grasp and the rigid hand: the TRUE
  felt force RMS.

Writes ``passivity.json`` and prints the tables.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.core import options
from haptic_codegen.runtime.device.hardware.hand import HandConfig, Sinusoid
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.ekf import EstimatorConfig
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

__all__ = ["FREQUENCIES_HZ", "WALL_STIFFNESSES_N_PER_M", "clamp_run", "feel_run", "main",
           "methods", "run_study", "wall_run"]

HOME_M = (-0.0125, 0.080)
FREQUENCIES_HZ = (0.5, 2.0, 3.0)
WALL_STIFFNESSES_N_PER_M = (1000.0, 2000.0, 5000.0, 10_000.0, 20_000.0)
_LEVELS_N, _HOLD_S = (0.0, 0.03, 0.07, 0.12, 0.05, 0.0), 0.5
_WALL_OFFSET_M = 0.002


def methods(cutoff_hz: float, tank_j: float, band_hz: float, damping_limit: float,
            refill: float) -> dict[str, EstimatorConfig]:
    """The two estimators compared: ``ekf`` (no layer) and ``ekf_passive`` (the tank).

    Args:
        cutoff_hz: f_c of the law's filter H [Hz].
        tank_j: E_max [J].
        band_hz: f_p [Hz].
        damping_limit: alpha_max [N s/m].
        refill: b_r [N s/m].
    """
    plain = EstimatorConfig(compensation_cutoff_hz=cutoff_hz)
    return {"ekf": plain,
            "ekf_passive": replace(plain, passivity="tank", passivity_tank_j=tank_j,
                                   passivity_band_hz=band_hz,
                                   passivity_damping_limit_n_s_per_m=damping_limit,
                                   passivity_refill_n_s_per_m=refill)}


def _base(estimator: EstimatorConfig, duration_s: float, offset_counts: float = 0.0
          ) -> SimulationConfig:
    controller = ControllerConfig()
    base = SimulationConfig(duration_s=duration_s, start_position_m=HOME_M,
                            controller=controller, plant_step_s=controller.period_s / 4,
                            estimator=estimator)
    step = 2.0 * math.pi / base.encoder.counts_per_turn
    return replace(base, encoder=replace(base.encoder, offset_rad=offset_counts * step))


def _steps(time: float, _position: np.ndarray | None) -> np.ndarray:
    return np.array([_LEVELS_N[min(int(time / _HOLD_S), len(_LEVELS_N) - 1)], 0.0])


def clamp_run(estimator: EstimatorConfig, offset_counts: float) -> dict[str, float | bool]:
    """Experiment A on the clamp with the encoders' zero moved by ``offset_counts`` counts.

    Returns:
        ``step_error_max_N`` (the largest step's mean |F_contact,x - F_ref|),
        ``error_mean_N`` (the mean over the steps), ``ripple_N``, ``saturated_ticks`` and
        ``stable`` (module docstring).
    """
    config = replace(_base(estimator, _HOLD_S * len(_LEVELS_N), offset_counts),
                     hand_trajectory=None, sensor_contact=True, force_reference=_steps)
    result = simulate(config)
    log, sensor = result.log, config.force_sensor
    time, x = np.asarray(log["time"]), np.asarray(log["position"])[:, 0]
    contact = (sensor.stiffness_n_per_m * (x - HOME_M[0])
               + sensor.damping_n_s_per_m * np.gradient(x, time))
    errors, ripples = [], []
    for index in range(1, len(_LEVELS_N)):
        start = index * _HOLD_S
        window = (time >= start + 0.5 * _HOLD_S) & (time < start + _HOLD_S)
        errors.append(float(np.mean(np.abs(contact[window] - _LEVELS_N[index]))))
        ripples.append(float(np.std(contact[window])))
    worst = max(errors) if np.all(np.isfinite(errors)) else math.inf
    saturated = int(result.fault_counts.get("current_saturation", 0))
    return {"step_error_max_N": worst, "error_mean_N": float(np.mean(errors)),
            "ripple_N": max(ripples), "saturated_ticks": saturated,
            "stable": bool(worst < 0.007 and saturated == 0)}


def _wall(stiffness: float) -> Callable[[float, np.ndarray | None], np.ndarray]:
    wall = HOME_M[0] + _WALL_OFFSET_M

    def force(_time: float, position: np.ndarray | None) -> np.ndarray:
        if position is None or position[0] <= wall:
            return np.zeros(2)
        return np.array([-stiffness * (position[0] - wall), 0.0])

    return force


def wall_run(estimator: EstimatorConfig, stiffness: float) -> dict[str, float | bool]:
    """The rigid hand pressing into a virtual wall of ``stiffness`` [N/m] (module docstring).

    Returns:
        ``oscillation_N``, ``penetration_max_m``, ``saturated_ticks`` and ``stable``.
    """
    centre = np.array([HOME_M[0] + _WALL_OFFSET_M - 0.003, HOME_M[1]])
    config = replace(_base(estimator, 4.0), hand=HandConfig(model="rigid"),
                     hand_trajectory=Sinusoid(centre, np.array([0.005, 0.0]), 1.0),
                     force_reference=_wall(stiffness))
    result = simulate(config)
    log = result.log
    time = np.asarray(log["time"])
    force = np.asarray(log["force_reference"])[:, 0]
    window = 50
    average = np.convolve(force, np.ones(window) / window, mode="same")
    late = time >= time[-1] - 2.0
    oscillation = float(np.sqrt(np.mean((force - average)[late][window:-window] ** 2)))
    penetration = float(np.max(np.asarray(log["position"])[:, 0]) - HOME_M[0] - _WALL_OFFSET_M)
    saturated = int(result.fault_counts.get("current_saturation", 0))
    if not math.isfinite(oscillation):
        oscillation = math.inf
    return {"oscillation_N": oscillation, "penetration_max_m": penetration,
            "saturated_ticks": saturated, "stable": bool(oscillation < 0.005 and saturated == 0)}


def feel_run(estimator: EstimatorConfig, frequency_hz: float, hand: str
             ) -> dict[str, float]:
    """TRUE felt force RMS [N] of force feeling at ``frequency_hz`` with ``hand``."""
    config = replace(_base(estimator, 3.0), hand_trajectory=Sinusoid(
        np.array(HOME_M), np.array([0.02, 0.0]), frequency_hz),
        hand=(HandConfig(model="rigid") if hand == "rigid"
              else HandConfig(grasp_stiffness_n_per_m=2000.0)),
        force_reference=lambda _t, _e: np.array([0.05, 0.0]))
    log = simulate(config).log
    settled = np.asarray(log["time"]) >= 1.0
    error = np.linalg.norm(np.asarray(log["felt_force"])[settled]
                           - np.asarray(log["force_reference"])[settled], axis=1)
    return {"felt_rms_N": float(np.sqrt(np.mean(error**2)))}


def _one(item: tuple[str, str, EstimatorConfig, float | str]) -> dict[str, object]:
    kind, method, estimator, value = item
    if kind == "clamp":
        return {"kind": kind, "method": method, "offset_counts": value,
                **clamp_run(estimator, float(value))}
    if kind == "wall":
        return {"kind": kind, "method": method, "stiffness_n_per_m": value,
                **wall_run(estimator, float(value))}
    frequency, hand = str(value).split("@")
    return {"kind": kind, "method": method, "frequency_hz": float(frequency), "hand": hand,
            **feel_run(estimator, float(frequency), hand)}


def run_study(out: Path, estimators: dict[str, EstimatorConfig], offsets: int = 8,
              jobs: int = 2) -> list[dict[str, object]]:
    """Every run of the module docstring for each of ``estimators``; writes passivity.json.

    Args:
        out: Output folder.
        estimators: Method name -> estimator settings.
        offsets: Number N of encoder offsets k / N of a count on the clamp.
        jobs: Local processes.

    Returns:
        One row per run.
    """
    work: list[tuple[str, str, EstimatorConfig, float | str]] = []
    for method, estimator in estimators.items():
        work += [("clamp", method, estimator, k / offsets) for k in range(offsets)]
        work += [("wall", method, estimator, k) for k in WALL_STIFFNESSES_N_PER_M]
        work += [("feel", method, estimator, f"{f}@{hand}") for hand in ("grasp", "rigid")
                 for f in FREQUENCIES_HZ]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            rows = list(pool.map(_one, work))
    else:
        rows = [_one(item) for item in work]
    out.mkdir(parents=True, exist_ok=True)
    settings = {method: {key: getattr(config, key) for key in (
        "compensation_cutoff_hz", "passivity", "passivity_tank_j", "passivity_band_hz",
        "passivity_damping_limit_n_s_per_m", "passivity_refill_n_s_per_m")}
        for method, config in estimators.items()}
    (out / "passivity.json").write_text(json.dumps({"settings": settings, "rows": rows},
                                                   indent=2) + "\n")
    return rows


def format_tables(rows: list[dict[str, object]]) -> str:
    """The rows as text tables [mN]: clamp per offset, wall per stiffness, felt force."""
    def mn(value: object) -> str:
        return f"{1e3 * float(value):.1f}"  # type: ignore[arg-type]

    lines = ["clamp: largest step mean error / ripple [mN] (saturated ticks) per offset"]
    for method in dict.fromkeys(str(row["method"]) for row in rows):
        mine = [row for row in rows if row["method"] == method]
        cells = [f"{mn(r['step_error_max_N'])}/{mn(r['ripple_N'])}({r['saturated_ticks']})"
                 for r in mine if r["kind"] == "clamp"]
        lines.append(f"  {method:<12} " + " ".join(cells))
        walls = [f"{r['stiffness_n_per_m']:g}:{mn(r['oscillation_N'])}({r['saturated_ticks']})"
                 for r in mine if r["kind"] == "wall"]
        lines.append(f"  {method:<12} wall k [N/m]: oscillation [mN] " + " ".join(walls))
        felt = [f"{r['hand']}@{r['frequency_hz']:g}Hz:{mn(r['felt_rms_N'])}"
                for r in mine if r["kind"] == "feel"]
        lines.append(f"  {method:<12} felt RMS [mN] " + " ".join(felt))
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``--out DIR [--cutoff HZ] [--tank J] [--band HZ] [--damping-limit] [--refill]``: 0 or 2."""
    parser = argparse.ArgumentParser(prog="python -m haptic_codegen.runtime.passivity.study",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=options.text, required=True, help="output folder")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this command's earlier output in --out")
    parser.add_argument("--cutoff", type=options.number("Hz", 1.0, 499.0), default=18.0,
                        help="f_c of the law's filter H [Hz] (default 18)")
    parser.add_argument("--tank", type=options.number("J", 0.0, 1.0, strict=False),
                        default=1e-3, help="E_max of the tank [J] (default 1e-3)")
    parser.add_argument("--band", type=options.number("Hz", 0.0, 499.0, strict=False),
                        default=0.0, help="f_p, the layer acts above it [Hz] (default 0)")
    parser.add_argument("--damping-limit", type=options.number(
        "N s/m", 0.0, 1e3, strict=False), default=20.0,
                        help="alpha_max [N s/m] (default 20)")
    parser.add_argument("--refill", type=options.number("N s/m", 0.0, 1e3, strict=False),
                        default=0.0, help="b_r, the tank's refill damping [N s/m] (default 0)")
    parser.add_argument("--offsets", type=options.number("", 1, 64, strict=False, integer=True),
                        default=8, help="encoder offsets on the clamp (default 8)")
    parser.add_argument("--jobs", type=options.number("", 1, 64, strict=False, integer=True),
                        default=2, help="local processes (default 2)")
    arguments = parser.parse_args(argv)
    out = options.prepare_output(parser, Path(arguments.out), "passivity study",
                                 arguments.overwrite)
    estimators = methods(float(arguments.cutoff), float(arguments.tank),
                         float(arguments.band), float(arguments.damping_limit),
                         float(arguments.refill))
    rows = run_study(out, estimators, int(arguments.offsets), int(arguments.jobs))
    print(f"{len(rows)} runs in {out / 'passivity.json'}")
    print(format_tables(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
