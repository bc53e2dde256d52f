"""A three-arm cooperative carry: N = 3 robots lift, carry and set down a long box.

See docs/experiments.md#three-arm-carry.

Paper T's team framework is written for N robots (section III; the subtask projections of
paper T eqs. 11-14 for any N) but its experiments use two. Here the team of
:func:`~haptic_codegen.runtime.team.control.arms.carrying_trio` holds the 0.3 m box (1.5 kg) with
24 N on robot 2's pad and 12 N on each of robots 1 and 3, and the cooperative command moves
it, with the same impedances (TABLE I) and the same servo as experiments (i)-(iii):

* 0-0.5 s hold; 0.5-2.0 s lift by ``lift_m``; 2.0-4.5 s carry by ``carry_m`` along world x;
  4.5-6.0 s set it down by ``lift_m``; then hold to the end. Each move is a raised-cosine
  velocity pulse (no velocity steps), v_r^d = 0 throughout (both pairs keep their grip).

:func:`three_arm_carry` runs it and summarises it; :func:`save_figure_three_arm` draws it.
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

from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.team.control.arms import TRIO_BOX_SIZE_M, carrying_trio
from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig
from haptic_codegen.runtime.team.simulation import (
    CommandProfile,
    TeamSimulationConfig,
    simulate,
)

__all__ = ["TRIO_BOX_MASS_KG", "TRIO_GRIP_N", "carry_profile", "save_figure_three_arm",
           "three_arm_carry"]

TRIO_BOX_MASS_KG = 1.5  # [kg] the long box of the carry
TRIO_GRIP_N = 24.0  # [N] normal force of robot 2's pad (robots 1 and 3: half each)
_HELD_BOX_Z_M = 0.305  # [m] box centre 5 mm above its resting height on the table
#: The moves of the carry: (start [s], duration [s], world axis, sign, which distance).
_MOVES = ((0.5, 1.5, 2, 1.0, "lift"), (2.0, 2.5, 0, 1.0, "carry"),
          (4.5, 1.5, 2, -1.0, "lift"))
CARRY_END_S = 6.0  # [s] end of the last move


def carry_profile(lift_m: float = 0.05, carry_m: float = 0.10) -> CommandProfile:
    """v_c^d of the carry (module docstring), v_r^d = 0 for both pairs, (6,), (12,).

    Each move of distance d over T seconds is v = (d / T) (1 - cos(2 pi (t - t_0) / T)),
    whose integral over the move is d.

    Args:
        lift_m: Lift height (and set-down depth) [m].
        carry_m: Carry distance along world x [m].

    Returns:
        The profile t [s] -> (v_c^d [m/s | rad/s], v_r^d [m/s | rad/s]).
    """
    distances = {"lift": lift_m, "carry": carry_m}

    def profile(time: float) -> tuple[np.ndarray, np.ndarray]:
        v_c = np.zeros(6)
        for start, duration, axis, sign, name in _MOVES:
            if start <= time < start + duration:
                v_c[axis] = sign * distances[name] / duration * (
                    1.0 - math.cos(2.0 * math.pi * (time - start) / duration))
        return v_c, np.zeros(12)

    return profile


def three_arm_carry(base: TeamSimulationConfig | None = None, duration_s: float = 6.5,
                    lift_m: float = 0.05, carry_m: float = 0.10,
                    progress: Callable[[int, int], None] | None = None
                    ) -> ExperimentResult:
    """Run the three-arm carry (module docstring) and summarise it.

    Metrics: ``coop_velocity_error_mean_mps`` [x, y, z] (mean |v_c - v_c^d|, the whole run),
    ``coop_angular_velocity_error_mean_radps`` [x, y, z], ``box_displacement_m`` (3, the
    end minus the start) against ``commanded_displacement_m`` (3), ``box_lift_m`` (highest
    rise), ``pad_normal_force_mean_N`` and ``pad_normal_force_min_N`` (per pad, the true
    contact forces), ``grip_force_estimate_mean_N`` (per pair (i, i+1), the estimated relative
    force along r_i,i+1, which for these diagonal pairs is not a pad force),
    ``relative_velocity_closed_loop_max_mps`` (per pair, the largest norm),
    ``joint_limit_margin_min_deg`` (per arm, the smallest distance of a joint to its limit
    over the run), the fault counts.

    Args:
        base: Servo, gains, contacts, seed and steps (its arms and box are replaced by the
            trio's; default TeamSimulationConfig()).
        duration_s: Logged time [s], at least the end of the last move (6 s).
        lift_m: Lift height [m], in (0, 0.1].
        carry_m: Carry distance along x [m], in [-0.15, 0.15] (at 0.15 m robot 3 comes
            within 4 deg of a joint limit).
        progress: Called as progress(done_ticks, total_ticks), or None.

    Returns:
        The result with the run's log under "three_arm_carry".

    Raises:
        ConfigurationError: a duration, lift or carry out of range (named).
    """
    if not (math.isfinite(duration_s) and duration_s >= CARRY_END_S):
        raise ConfigurationError("duration_s", duration_s,
                                 f">= {CARRY_END_S} s (the end of the set-down)")
    if not (math.isfinite(lift_m) and 0.0 < lift_m <= 0.1):
        raise ConfigurationError("lift_m", lift_m, "in (0, 0.1] m (the arms' workspace)")
    if not (math.isfinite(carry_m) and abs(carry_m) <= 0.15):
        raise ConfigurationError("carry_m", carry_m,
                                 "in [-0.15, 0.15] m (beyond it robot 1 or 3 folds to its "
                                 "joint limits)")
    base = base or TeamSimulationConfig(duration_s=1.0)
    servo = base.arms[0].servo
    config = replace(base, duration_s=duration_s, command=carry_profile(lift_m, carry_m),
                     arms=carrying_trio(servo),
                     box=BoxConfig(mass_kg=TRIO_BOX_MASS_KG, size_m=TRIO_BOX_SIZE_M),
                     box_position_m=(0.0, 0.0, _HELD_BOX_Z_M),
                     pad_gap_m=-TRIO_GRIP_N / base.pads.normal_stiffness_n_per_m,
                     grip_force_n=TRIO_GRIP_N, held=True, settle_s=0.5)
    run = simulate(config, progress=progress)
    result = ExperimentResult("three-arm-carry")
    log = result.record("three_arm_carry", run)
    result.summary.update(run.timing())
    limits = lwr4.POSITION_LIMITS
    joints = log["joint_positions"].reshape(len(log["time"]), 3, 7)
    margin = np.degrees(np.min(limits - np.abs(joints), axis=(0, 2)))
    relative = log["relative_velocity"].reshape(-1, 2, 3)
    box = log["box_position"]
    result.summary.update({
        "robots": 3,
        "coop_velocity_error_mean_mps": np.mean(np.abs(
            log["coop_velocity"] - log["coop_velocity_desired"]), axis=0).tolist(),
        "coop_angular_velocity_error_mean_radps": np.mean(np.abs(
            log["coop_angular_velocity"] - log["coop_angular_velocity_desired"]),
            axis=0).tolist(),
        "box_displacement_m": (box[-1] - box[0]).tolist(),
        "commanded_displacement_m": [carry_m, 0.0, 0.0],
        "box_lift_m": float(np.max(box[:, 2]) - box[0, 2]),
        "pad_normal_force_mean_N": np.mean(log["pad_normal_force"], axis=0).tolist(),
        "pad_normal_force_min_N": np.min(log["pad_normal_force"], axis=0).tolist(),
        "grip_force_estimate_mean_N": np.mean(log["grip_force_estimate"], axis=0).tolist(),
        "relative_velocity_closed_loop_max_mps": np.max(np.linalg.norm(relative, axis=2),
                                                        axis=0).tolist(),
        "joint_limit_margin_min_deg": margin.tolist(),
        "duration_s": duration_s, "lift_m": lift_m, "carry_m": carry_m,
        "stopped_early": run.stopped_early, **run.fault_counts})
    return result


def save_figure_three_arm(result: ExperimentResult, folder: Path) -> list[Path]:
    """v_c desired and actual (x, z), the box's path, the three pad forces, pair velocities.

    Args:
        result: A :func:`three_arm_carry` result.
        folder: Output folder (created).

    Returns:
        The PNG's path, in a list.
    """
    folder.mkdir(parents=True, exist_ok=True)
    log = result.logs["three_arm_carry"]
    time = log["time"]
    figure, axes = plt.subplots(2, 2, figsize=(10, 6))
    for index, name in ((0, "x"), (2, "z")):
        axes[0, 0].plot(time, log["coop_velocity_desired"][:, index], "k--", lw=1.0)
        axes[0, 0].plot(time, log["coop_velocity"][:, index], lw=0.8, label=f"v_c,{name}")
    axes[0, 0].set(xlabel="t [s]", ylabel="v_c [m/s] (dashed: desired)")
    axes[0, 0].legend(fontsize=7)
    box = log["box_position"]
    axes[0, 1].plot(time, (box[:, 0] - box[0, 0]) * 1e3, label="box x")
    axes[0, 1].plot(time, (box[:, 2] - box[0, 2]) * 1e3, label="box z")
    axes[0, 1].set(xlabel="t [s]", ylabel="box displacement [mm]")
    axes[0, 1].legend(fontsize=7)
    for pad in range(3):
        axes[1, 0].plot(time, log["pad_normal_force"][:, pad], lw=0.8, label=f"pad {pad + 1}")
    axes[1, 0].set(xlabel="t [s]", ylabel="pad normal force [N]")
    axes[1, 0].legend(fontsize=7)
    relative = np.linalg.norm(log["relative_velocity"].reshape(-1, 2, 3), axis=2)
    for pair in range(2):
        axes[1, 1].plot(time, relative[:, pair] * 1e3, lw=0.8,
                        label=f"|v_r| pair ({pair + 1}, {pair + 2})")
    axes[1, 1].set(xlabel="t [s]", ylabel="relative velocity [mm/s]")
    axes[1, 1].legend(fontsize=7)
    figure.suptitle("Three-arm cooperative carry (N = 3): lift, carry "
                    f"{result.summary['carry_m']} m along x, set down")
    return [save_figure(figure, folder / "three_arm_carry.png")]
