"""Paper T's experiments (i)-(iii) without the operator (section V-B) and a slip test.

See docs/experiments.md#paper-t.

- (i) cooperative translation v_c^d = a sin(2 pi f t), a = [0, 0.07, 0.07] m/s,
  f = [0, 1/16, 1/8] Hz, the box held (paper: mean error [2.3, 8.0]e-5 m/s, Fig. 7);
- (ii) cooperative rotation omega_c,z^d = -0.07 sin(2 pi t / 6) rad/s (1.8e-5 rad/s, Fig. 8);
- (iii) relative approach v_r,y^d = 0.05 m/s from 25 mm per pad until the virtual spring stores
  the grip, hold (v_r^d = 0), then a manipulation phase with the motion of (i) (overshoot
  3.2e-2 m/s, manipulation-phase error 2.6e-3 m/s, grip plateau ~24 N, Figs. 9-10);

and a slip test: pads held kinematically lift the box at 20 N, then release the grip at 2 N/s
until it slips (docs/models.md#arms: ~9 N).

"Mean error" is ambiguous in the paper; the summaries report the mean of |error| (the
conservative reading, ``*_error_mean_*``) and the mean of the signed error
(``*_error_signed_mean_*``, which an error in phase with the sinusoidal command averages
towards zero over whole periods), each per axis. Every experiment takes a ``base``
:class:`TeamSimulationConfig` (arms, servo, gains, contacts, seed, steps) whose command, box
placement, grip and durations it sets, and returns an :class:`ExperimentResult` (metrics with
SI units in their names, logs, fault counts); :func:`save_figures` draws them in the style of
the paper's Figs. 7-10.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.team.control.arms import pad_rotation
from haptic_codegen.runtime.team.plant.grasped_object import (
    SLIP_ONSET_GRIP_N,
    BoxConfig,
    ContactConfig,
    GraspedObject,
    TableConfig,
)
from haptic_codegen.runtime.team.simulation import (
    CommandProfile,
    SimulationResult,
    TeamSimulationConfig,
    simulate,
)

__all__ = ["ExperimentResult", "cooperative_rotation", "cooperative_translation",
           "relative_approach", "save_figures", "slip_test", "translation_profile"]

Progress = Callable[[int, int], None] | None
AMPLITUDE_MPS = np.array([0.0, 0.07, 0.07])  # a of experiment (i) [m/s]
FREQUENCY_HZ = np.array([0.0, 1.0 / 16.0, 1.0 / 8.0])  # f of experiment (i) [Hz]
GRIP_TARGET_N = 24.0  # grip stored in the relative spring in experiment (iii) [N]
_HELD_BOX_Z_M = 0.305  # box centre 5 mm above its resting height on the table [m]
_PAPER = {"coop_velocity_error_mean_mps": [2.3e-5, 8.0e-5],
          "coop_angular_velocity_error_mean_radps": 1.8e-5,
          "relative_velocity_overshoot_mps": 3.2e-2,
          "relative_velocity_error_manipulation_mps": 2.6e-3, "grip_force_plateau_N": 24.0}


def _record(result: ExperimentResult, label: str, run: SimulationResult) -> RunLog:
    """Keep a run's log and fault counts under ``label``, its speed in the summary; return the log.

    The summary gets ``simulated_time_s``, ``wall_time_s`` and ``real_time_factor``
    (:func:`~haptic_codegen.runtime.core.results.timing_metrics`).
    """
    result.logs[label] = run.log
    result.fault_counts[label] = run.fault_counts
    result.summary.update(run.timing())
    return run.log


def translation_profile(start_s: float = 0.0) -> CommandProfile:
    """v_c^d = a sin(2 pi f (t - start)) of experiment (i) from ``start_s`` [s], v_r^d = 0."""
    def profile(time: float) -> tuple[np.ndarray, np.ndarray]:
        v_c = np.zeros(6)
        if time >= start_s:
            v_c[:3] = AMPLITUDE_MPS * np.sin(2.0 * math.pi * FREQUENCY_HZ * (time - start_s))
        return v_c, np.zeros(6)

    return profile


def _held(base: TeamSimulationConfig | None, duration_s: float, command: CommandProfile,
          box_y_m: float) -> TeamSimulationConfig:
    """``base`` starting with the box held at GRIP_TARGET_N, 5 mm above the table."""
    base = base or TeamSimulationConfig(duration_s=1.0)
    return replace(
        base, duration_s=duration_s, command=command,
        box_position_m=(0.0, box_y_m, _HELD_BOX_Z_M),
        pad_gap_m=-GRIP_TARGET_N / base.pads.normal_stiffness_n_per_m,
        grip_force_n=GRIP_TARGET_N, held=True, settle_s=1.0)


def _errors(actual: np.ndarray, desired: np.ndarray) -> dict[str, list[float]]:
    error = actual - desired
    return {"mean": np.mean(np.abs(error), axis=0).tolist(),
            "signed_mean": np.mean(error, axis=0).tolist(),
            "rms": np.sqrt(np.mean(error**2, axis=0)).tolist(),
            "max": np.max(np.abs(error), axis=0).tolist()}


def _relative_during_cooperative(log: RunLog) -> dict[str, float]:
    """The projection property J_sr P_sc = 0 at the command level, and the closed loop."""
    return {
        "cooperative_command_relative_velocity_max_mps": float(np.max(np.abs(
            log["cooperative_reference_relative_velocity"]))),
        "cooperative_command_relative_angular_velocity_max_radps": float(np.max(np.abs(
            log["cooperative_reference_relative_angular_velocity"]))),
        "relative_velocity_reference_max_mps": float(np.max(np.abs(
            log["reference_relative_velocity"]))),
        "relative_velocity_closed_loop_mean_mps": float(np.mean(np.linalg.norm(
            log["relative_velocity"], axis=1))),
        "relative_velocity_closed_loop_max_mps": float(np.max(np.linalg.norm(
            log["relative_velocity"], axis=1))),
    }


def cooperative_translation(base: TeamSimulationConfig | None = None, duration_s: float = 16.0,
                            progress: Progress = None) -> ExperimentResult:
    """Experiment (i): the held box follows v_c^d = a sin(2 pi f t) (paper T Fig. 7).

    The box starts 0.18 m towards robot 1 so that the 0.36 m sweep along y is centred.
    Metrics: ``coop_velocity_error_mean_mps`` [x, y, z] (mean |v_c - v_c^d|), its signed
    and RMS variants, the relative velocity during the cooperative motion (command level and
    closed loop), grip, fault counts.
    """
    result = ExperimentResult("coop-translation")
    config = _held(base, duration_s, translation_profile(), -0.178)
    run = simulate(config, progress=progress)
    log = _record(result, "coop_translation", run)
    errors = _errors(log["coop_velocity"], log["coop_velocity_desired"])
    result.summary.update({
        "coop_velocity_error_mean_mps": errors["mean"],
        "coop_velocity_error_signed_mean_mps": errors["signed_mean"],
        "coop_velocity_error_rms_mps": errors["rms"],
        "coop_velocity_error_max_mps": errors["max"],
        "coop_angular_velocity_error_mean_radps": _errors(
            log["coop_angular_velocity"], log["coop_angular_velocity_desired"])["mean"],
        **_relative_during_cooperative(log),
        "grip_force_mean_N": float(np.mean(log["pad_normal_force"])),
        "duration_s": duration_s, "stopped_early": run.stopped_early,
        "paper_coop_velocity_error_mean_mps_yz": _PAPER["coop_velocity_error_mean_mps"]})
    return result


def cooperative_rotation(base: TeamSimulationConfig | None = None, duration_s: float = 6.0,
                         progress: Progress = None) -> ExperimentResult:
    """Experiment (ii): the held box turns with omega_c,z^d = -0.07 sin(2 pi t / 6) rad/s.

    Metrics: ``coop_angular_velocity_error_mean_radps`` (z; the [x, y, z] vector under
    ``..._xyz``), signed and RMS variants, the relative velocity during the rotation.
    """
    def profile(time: float) -> tuple[np.ndarray, np.ndarray]:
        v_c = np.zeros(6)
        v_c[5] = -0.07 * math.sin(2.0 * math.pi * time / 6.0)
        return v_c, np.zeros(6)

    result = ExperimentResult("coop-rotation")
    run = simulate(_held(base, duration_s, profile, 0.0), progress=progress)
    log = _record(result, "coop_rotation", run)
    errors = _errors(log["coop_angular_velocity"], log["coop_angular_velocity_desired"])
    result.summary.update({
        "coop_angular_velocity_error_mean_radps": errors["mean"][2],
        "coop_angular_velocity_error_mean_radps_xyz": errors["mean"],
        "coop_angular_velocity_error_signed_mean_radps": errors["signed_mean"][2],
        "coop_angular_velocity_error_rms_radps": errors["rms"][2],
        "coop_angular_velocity_error_max_radps": errors["max"][2],
        "coop_velocity_error_mean_mps": _errors(log["coop_velocity"],
                                                log["coop_velocity_desired"])["mean"],
        **_relative_during_cooperative(log),
        "grip_force_mean_N": float(np.mean(log["pad_normal_force"])),
        "duration_s": duration_s, "stopped_early": run.stopped_early,
        "paper_coop_angular_velocity_error_mean_radps":
            _PAPER["coop_angular_velocity_error_mean_radps"]})
    return result


def relative_approach(base: TeamSimulationConfig | None = None, manipulation_s: float = 4.0,
                      gap_m: float = 0.025, progress: Progress = None) -> ExperimentResult:
    """Experiment (iii): approach at v_r,y^d = 0.05 m/s, grasp, hold, manipulate (Fig. 9).

    The pads start ``gap_m`` from the resting box's faces. The approach lasts
    t_hold = 2 gap / v + GRIP_TARGET_N / (k v): it closes the gap and then drives the desired
    relative pose GRIP_TARGET_N / k past the contact, the spring that holds the grasp (paper:
    "potential energy is stored in the virtual spring"). After 0.5 s of holding, the motion
    of (i) runs for ``manipulation_s`` with v_r^d = 0.

    Metrics: ``relative_velocity_overshoot_mps`` (largest v_r,y - v_r,y^d before the
    contact: the overshoot above the step of v_r,y^d at t = 0),
    ``relative_velocity_error_approach_mean_mps`` (mean |v_r,y - v_r,y^d| from 0.1 s to the
    contact), ``relative_velocity_error_manipulation_mps`` (mean |v_r,y - v_r,y^d| in the
    manipulation phase), ``grip_force_plateau_N`` (mean estimated grip from 0.3 s after the
    hold to the end), the true pad force, slip, ``slip_onset_grip_N`` of :func:`slip_test`.
    """
    if not (math.isfinite(manipulation_s) and manipulation_s > 0.0):
        raise ConfigurationError("manipulation_s", manipulation_s, "a finite time > 0 s")
    if not (math.isfinite(gap_m) and gap_m > 0.0):
        raise ConfigurationError("gap_m", gap_m, "a finite gap > 0 m between pad and box")
    base = base or TeamSimulationConfig(duration_s=1.0)
    speed, stiffness = 0.05, base.relative.stiffness_n_per_m
    hold_s = 2.0 * gap_m / speed + GRIP_TARGET_N / (stiffness * speed)
    manipulation_start_s = hold_s + 0.5
    lift = translation_profile(manipulation_start_s)

    def profile(time: float) -> tuple[np.ndarray, np.ndarray]:
        v_c, v_r = lift(time)
        if time < hold_s:
            v_r[1] = speed
        return v_c, v_r

    result = ExperimentResult("relative-approach")
    config = replace(base, duration_s=manipulation_start_s + manipulation_s, command=profile,
                     box_position_m=(0.0, 0.0, 0.30), pad_gap_m=gap_m, grip_force_n=0.0,
                     held=False, settle_s=0.2)
    run = simulate(config, progress=progress)
    log = _record(result, "relative_approach", run)
    time = log["time"]
    touching = np.flatnonzero(np.any(log["pad_normal_force"] > 0.0, axis=1))
    contact_s = float(time[touching[0]]) if touching.size else float("nan")
    error = log["relative_velocity"][:, 1] - log["relative_velocity_desired"][:, 1]
    free = time < (contact_s if touching.size else hold_s)
    manipulation = time >= manipulation_start_s
    holding = time >= hold_s + 0.3
    result.summary.update({
        "relative_velocity_overshoot_mps": float(np.max(error[free])),
        "relative_velocity_error_approach_mean_mps": float(np.mean(np.abs(
            error[free & (time >= 0.1)]))),
        "relative_velocity_error_manipulation_mps": float(np.mean(np.abs(error[manipulation]))),
        "relative_velocity_error_manipulation_signed_mps": float(np.mean(error[manipulation])),
        "relative_velocity_error_manipulation_mps_xyz": _errors(
            log["relative_velocity"][manipulation],
            log["relative_velocity_desired"][manipulation])["mean"],
        "grip_force_plateau_N": float(np.mean(log["grip_force_estimate"][holding])),
        "grip_force_true_plateau_N": float(np.mean(log["pad_normal_force"][holding])),
        "coop_velocity_error_manipulation_mean_mps": _errors(
            log["coop_velocity"][manipulation], log["coop_velocity_desired"][manipulation])["mean"],
        "contact_time_s": contact_s, "hold_time_s": hold_s,
        "manipulation_start_s": manipulation_start_s,
        "box_lift_m": float(np.max(log["box_position"][:, 2]) - log["box_position"][0, 2]),
        "pad_slip_fraction_manipulation": float(np.mean(np.any(
            log["pad_slipping"][manipulation] > 0, axis=1))),
        "stopped_early": run.stopped_early,
        **{f"paper_{key}": _PAPER[key] for key in ("relative_velocity_overshoot_mps",
                                                   "relative_velocity_error_manipulation_mps",
                                                   "grip_force_plateau_N")}})
    slip = slip_test(pads=base.pads, box=base.box or BoxConfig(), step_s=base.plant_step_s)
    result.summary["slip_onset_grip_N"] = slip.summary["slip_onset_grip_N"]
    result.summary["slip_onset_time_s"] = slip.summary["slip_onset_time_s"]
    result.logs["slip_test"] = slip.logs["slip_test"]
    result.fault_counts["slip_test"] = slip.fault_counts["slip_test"]
    return result


def slip_test(grip_n: float = 20.0, release_rate_n_per_s: float = 2.0, lift_m: float = 0.05,
              slip_speed_mps: float = 1e-3, step_s: float = 5e-4,
              pads: ContactConfig | None = None, box: BoxConfig | None = None
              ) -> ExperimentResult:
    """Lift the box with kinematic pads at ``grip_n``, then release the grip until it slips.

    Phase 1 (0.3 s): the pads squeeze the resting box (penetration grip / k_n). Phase 2: they
    lift it ``lift_m`` (raised-cosine speed, peak 0.1 m/s) and hold 0.3 s. Phase 3: the grip
    falls at ``release_rate_n_per_s``. The onset is the first step at which the box slides down past
    the pads faster than ``slip_speed_mps``. Metrics: ``slip_onset_grip_N`` (mean pad normal
    force at the onset; docs/models.md#arms: ~9 N), ``lift_slip_m`` (largest box motion relative to
    the
    pads while lifting at 20 N, elastic deflection included), ``lift_pads_slipped`` (whether
    a pad point reached the friction limit then: the 20 N grip lifts safely),
    ``object_drops``.

    Args:
        grip_n: Initial grip [N].
        release_rate_n_per_s: Rate of the grip release [N/s].
        lift_m: Lift height [m].
        slip_speed_mps: Slip-detection threshold [m/s].
        step_s: Integration step [s].
        pads: Pad contact (default ContactConfig()).
        box: The box (default BoxConfig()).

    Returns:
        The result with the ``slip_test`` log.
    """
    pads, box_config = pads or ContactConfig(), box or BoxConfig()
    half_width, z0 = 0.5 * box_config.size_m[1], 0.30
    obj = GraspedObject(box_config, pads, TableConfig(), 2, np.array([0.0, 0.0, z0]))
    rotations = np.array([pad_rotation(np.array([0.0, 1.0, 0.0])),
                          pad_rotation(np.array([0.0, -1.0, 0.0]))])
    lift_speed, squeeze_s = 0.1, 0.3
    lift_s = 2.0 * lift_m / lift_speed  # the raised cosine's mean speed is lift_speed / 2
    release_start_s = squeeze_s + lift_s + 0.3
    end_s = release_start_s + grip_n / release_rate_n_per_s + 0.5
    steps = round(end_s / step_s)
    log = RunLog(steps)
    for name, unit, width in (("time", "s", 1), ("grip_command", "N", 1),
                              ("pad_normal_force", "N", 2), ("box_height", "m", 1),
                              ("slip_velocity", "m/s", 1), ("object_drop_count", "1", 1)):
        log.add(name, unit, width)
    onset, onset_s = math.nan, math.inf
    lift_slip = offset = 0.0
    lift_slipping = False
    for k in range(steps):
        t = k * step_s
        grip = grip_n - release_rate_n_per_s * max(0.0, t - release_start_s)
        grip_rate = -release_rate_n_per_s if t > release_start_s else 0.0
        # raised-cosine lift: peak speed lift_speed, no velocity steps
        phase = min(max((t - squeeze_s) / lift_s, 0.0), 1.0)
        height = z0 + lift_m * (phase - math.sin(2.0 * math.pi * phase) / (2.0 * math.pi))
        rising = (0.5 * lift_speed * (1.0 - math.cos(2.0 * math.pi * phase))
                  if 0.0 < phase < 1.0 else 0.0)
        depth = max(grip, 0.0) / pads.normal_stiffness_n_per_m
        y = half_width - depth
        positions = np.array([[0.0, -y, height], [0.0, y, height]])
        opening = -grip_rate / pads.normal_stiffness_n_per_m
        twists = np.array([[0.0, -opening, rising, 0.0, 0.0, 0.0],
                           [0.0, opening, rising, 0.0, 0.0, 0.0]])
        _, report = obj.step(positions, rotations, twists, step_s)
        slip_velocity = rising - obj.velocity[2]
        if k == round(squeeze_s / step_s):
            offset = height - obj.position[2]  # the box's sag in the loaded grip
        if squeeze_s < t < release_start_s:
            lift_slip = max(lift_slip, float(abs(height - obj.position[2] - offset)))
        if t > release_start_s and math.isnan(onset) and slip_velocity > slip_speed_mps:
            onset = float(np.mean(report.pad_normal_forces_n))
        log["time"][k], log["grip_command"][k] = t, grip
        log["pad_normal_force"][k] = report.pad_normal_forces_n
        log["box_height"][k], log["slip_velocity"][k] = obj.position[2], slip_velocity
        log["object_drop_count"][k] = obj.drops
        lift_slipping |= squeeze_s < t < release_start_s and bool(report.pad_slipping.any())
        if t > onset_s + 0.5:  # the box has fallen (or been caught by the table)
            log.truncate(k + 1)
            break
        if not math.isnan(onset) and math.isinf(onset_s):
            onset_s = t
    result = ExperimentResult("slip-test")
    result.logs["slip_test"] = log
    result.fault_counts["slip_test"] = {"object_drop": obj.drops}
    result.summary.update({"slip_onset_grip_N": onset, "slip_onset_time_s": onset_s,
                           "expected_slip_onset_grip_N":
                           SLIP_ONSET_GRIP_N, "lift_slip_m": lift_slip,
                           "lift_pads_slipped": lift_slipping, "object_drops": obj.drops,
                           "grip_n": grip_n, "release_rate_n_per_s": release_rate_n_per_s})
    return result


def _desired_actual(axis: plt.Axes, time: np.ndarray, desired: np.ndarray,
                    actual: np.ndarray, label: str, unit: str) -> None:
    axis.plot(time, desired, "k--", lw=1.2, label="desired")
    axis.plot(time, actual, "C0", lw=1.0, label="actual")
    axis.set(xlabel="t [s]", ylabel=f"{label} [{unit}]")
    axis.legend(fontsize=7)


def _translation_figure(log: RunLog, folder: Path) -> Path:
    """Paper T Fig. 7: desired and actual v_c,y, v_c,z (top) and their errors (bottom)."""
    figure, axes = plt.subplots(2, 2, figsize=(9, 5), sharex=True)
    time = log["time"]
    for column, (index, name) in enumerate(((1, "y"), (2, "z"))):
        desired, actual = log["coop_velocity_desired"][:, index], log["coop_velocity"][:, index]
        _desired_actual(axes[0, column], time, desired, actual, f"v_c,{name}", "m/s")
        axes[1, column].plot(time, (actual - desired) * 1e3, "C3", lw=0.8)
        axes[1, column].set(xlabel="t [s]", ylabel=f"Delta v_c,{name} [mm/s]")
    figure.suptitle("(i) Cooperative translation, no operator (cf. paper T Fig. 7)")
    return save_figure(figure, folder / "coop_translation.png")


def _rotation_figure(log: RunLog, folder: Path) -> Path:
    """Paper T Fig. 8: desired and actual omega_c,z (left) and its error (right)."""
    figure, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    time = log["time"]
    desired = log["coop_angular_velocity_desired"][:, 2]
    actual = log["coop_angular_velocity"][:, 2]
    _desired_actual(axes[0], time, desired, actual, "omega_c,z", "rad/s")
    axes[1].plot(time, (actual - desired) * 1e3, "C3", lw=0.8)
    axes[1].set(xlabel="t [s]", ylabel="Delta omega_c,z [mrad/s]")
    figure.suptitle("(ii) Cooperative rotation, no operator (cf. paper T Fig. 8)")
    return save_figure(figure, folder / "coop_rotation.png")


def _approach_figures(result: ExperimentResult, folder: Path) -> list[Path]:
    """Paper T Fig. 9 (relative velocity by phase, grip), Fig. 10 style (v_c), slip test."""
    log, summary = result.logs["relative_approach"], result.summary
    time, start = log["time"], float(summary["manipulation_start_s"])  # type: ignore[arg-type]
    figure, axes = plt.subplots(2, 2, figsize=(10, 6))
    for axis, phase, title in ((axes[0, 0], time < start, "approaching and grasping"),
                               (axes[0, 1], time >= start, "manipulation phase")):
        _desired_actual(axis, time[phase], log["relative_velocity_desired"][phase, 1],
                        log["relative_velocity"][phase, 1], "v_r,y", "m/s")
        axis.set_title(title, fontsize=9)
    axes[0, 0].axvline(float(summary["contact_time_s"]), color="0.6", lw=0.8)  # type: ignore[arg-type]
    axes[1, 0].plot(time, log["grip_force_estimate"], label="estimated grip (h_r)")
    axes[1, 0].plot(time, np.mean(log["pad_normal_force"], axis=1), "--",
                    label="true pad normal force")
    axes[1, 0].set(xlabel="t [s]", ylabel="grip force [N]")
    axes[1, 0].legend(fontsize=7)
    phase = time >= start
    for index, name in enumerate("xyz"):
        axes[1, 1].plot(time[phase], log["coop_velocity_desired"][phase, index], "--",
                        color=f"C{index}", lw=1.0)
        axes[1, 1].plot(time[phase], log["coop_velocity"][phase, index], color=f"C{index}",
                        lw=0.8, label=f"v_c,{name}")
    axes[1, 1].set(xlabel="t [s]", ylabel="v_c [m/s] (dashed: desired)")
    axes[1, 1].legend(fontsize=7)
    figure.suptitle("(iii) Relative approach, grasp and manipulation (cf. paper T Figs. 9, 10)")
    paths = [save_figure(figure, folder / "relative_approach.png")]
    if "slip_test" in result.logs:
        slip = result.logs["slip_test"]
        figure, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        # the command drawn wide under the pad force: where they coincide both stay visible
        axes[0].plot(slip["time"], slip["grip_command"], color="0.6", lw=3.0,
                     label="grip command")
        axes[0].plot(slip["time"], np.mean(slip["pad_normal_force"], axis=1), "C0", lw=1.0,
                     label="pad force")
        axes[0].axhline(SLIP_ONSET_GRIP_N, color="C3", lw=0.8, label="9 N")
        axes[0].set(xlabel="t [s]", ylabel="grip [N]")
        axes[0].legend(fontsize=7)
        axes[1].plot(slip["time"], slip["slip_velocity"] * 1e3)
        axes[1].set(xlabel="t [s]", ylabel="box slip velocity [mm/s]")
        onset_s = summary.get("slip_onset_time_s", math.nan)
        if math.isfinite(float(onset_s)):  # type: ignore[arg-type]
            for axis in axes[:2]:
                axis.axvline(float(onset_s), color="C3", ls=":", lw=1.2)  # type: ignore[arg-type]
            axes[0].plot([onset_s], [summary["slip_onset_grip_N"]], "o", color="C3",
                         label=f"slip onset ({summary['slip_onset_grip_N']:.2f} N)")
            axes[0].legend(fontsize=7)
        figure.suptitle(f"Slip test: onset at {summary['slip_onset_grip_N']:.2f} N")
        paths.append(save_figure(figure, folder / "slip_test.png"))
    return paths


def save_figures(result: ExperimentResult, folder: Path) -> list[Path]:
    """Draw the figures of an experiment's result into ``folder`` (PNG); return their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    if result.name == "coop-translation":
        return [_translation_figure(result.logs["coop_translation"], folder)]
    if result.name == "coop-rotation":
        return [_rotation_figure(result.logs["coop_rotation"], folder)]
    if result.name == "relative-approach":
        return _approach_figures(result, folder)
    return []
