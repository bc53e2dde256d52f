"""What one control tick of the team computed: the typed output of :meth:`TeamSimulation.tick`.

See docs/models.md#team.

The tick (:mod:`haptic_codegen.runtime.team.simulation`) returns a :class:`TickResult`
(:func:`fused_tick_result` builds it from the generated kernel's outputs); the
team's log (:func:`haptic_codegen.runtime.team.team_log.record_tick`) records it and the
teleoperation loop's feedback step reads its wrenches from it, never from the log. Every
array is a read-only snapshot taken during the tick (world components; shapes given for
N = 2 robots, 6(N-1) relative rows and 7N joints for N robots).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.team.plant.grasped_object import ContactReport

__all__ = ["TickResult", "fused_tick_result"]


@dataclass(frozen=True, eq=False)
class TickResult:
    """One control period of the team (see the simulation's module docstring for the steps).

    Attributes:
        time_s: Time of the tick [s] (negative while settling).
        subtask_twist: Measured [v_c; v_r] = P_s^-1 v, (12,) [m/s | rad/s] (paper T eq. 11).
        desired_cooperative: v_c^d, (6,) [m/s | rad/s], the command of this tick.
        desired_relative: v_r^d, (6,) [m/s | rad/s].
        reference_cooperative: v_c,ref = v_c^d + edot_c, (6,) [m/s | rad/s] (paper T eq. 15).
        reference_relative: v_r,ref = v_r^d + R_1 edot_r, (6,) [m/s | rad/s] (paper T eq. 15).
        flange_wrenches: Estimated flange wrenches [h_hat_1; h_hat_2] from the joint torques,
            (12,) [N | N m], the wrench the environment applies on each flange.
        cooperative_wrench: h_c of [h_c; h_r] = P_s^T h_hat, (6,) [N | N m] (paper T eq. 14).
        relative_wrench: h_r, (6,) [N | N m] (paper T eq. 14).
        flange_offset: r_12 = p_1 - p_2 at the start of the tick, (3,) [m].
        grip_force_n: The squeeze f_r . r_12 / |r_12| [N] (positive when the force on robot 1
            points from robot 2 to robot 1).
        reference_relative_velocity: Translation part of J_sr v_ref, (3,) [m/s] (the
            reference flanges' relative velocity, J_sr of paper T eq. 12).
        cooperative_reference_relative_twist: J_sr P_s,c v_c,ref, (6,) [m/s | rad/s]: the
            relative motion that the cooperative reference alone commands (zero for an exact
            projection).
        contact: The contacts' report of the last plant step, or None (no box).
        box_position: Box centre after the tick, (3,) [m], or None (no box).
        box_velocity: Its velocity, (3,) [m/s], or None.
        joint_positions: [q_1; q_2] after the tick, (14,) [rad].
        joint_torques: [tau_1; tau_2] held over the next period, (14,) [N m].
        fault_counts: The run's fault counts after the tick (``torque_limit``,
            ``joint_limit``, ``object_drop``, ``pad_slip_ticks``, ``diverged``), read-only.
        pair_grip_forces_n: For N > 2, the squeeze of every consecutive pair (i, i+1),
            (N-1,) [N] (``grip_force_n`` is the first); None for N = 2. ``flange_offset``
            is r_12 and ``reference_relative_velocity`` stacks the translation rows of every
            pair, (3(N-1),).
    """

    time_s: float
    subtask_twist: np.ndarray
    desired_cooperative: np.ndarray
    desired_relative: np.ndarray
    reference_cooperative: np.ndarray
    reference_relative: np.ndarray
    flange_wrenches: np.ndarray
    cooperative_wrench: np.ndarray
    relative_wrench: np.ndarray
    flange_offset: np.ndarray
    grip_force_n: float
    reference_relative_velocity: np.ndarray
    cooperative_reference_relative_twist: np.ndarray
    contact: ContactReport | None
    box_position: np.ndarray | None
    box_velocity: np.ndarray | None
    joint_positions: np.ndarray
    joint_torques: np.ndarray
    fault_counts: Mapping[str, int]
    pair_grip_forces_n: np.ndarray | None = None

    @property
    def subtask_wrench(self) -> np.ndarray:
        """[h_c; h_r], (12,) [N | N m] (paper T eq. 14)."""
        return np.concatenate([self.cooperative_wrench, self.relative_wrench])


def _frozen(array: np.ndarray) -> np.ndarray:
    """A kernel's fresh output made read-only (no other reference to it is kept)."""
    array.flags.writeable = False
    return array


def fused_tick_result(time: float, command: tuple[np.ndarray, np.ndarray], torques: np.ndarray,
                      recorded: list[np.ndarray], report: ContactReport | None,
                      box: tuple[np.ndarray, np.ndarray] | None, joint_positions: np.ndarray,
                      counts: Mapping[str, int]) -> TickResult:
    """The TickResult of one generated period (``team_loop.n{N}_closed_loop_tick``).

    The fields are the numpy tick's, for N = 2 and 3 (``pair_grip_forces_n`` and every
    pair's rows of ``reference_relative_velocity`` for N = 3).

    Args:
        time: Time of the tick [s].
        command: v_c^d (6,), v_r^d (6(N-1),) [m/s | rad/s], world.
        torques: Torques held over the next period, (7N,) [N m].
        recorded: The kernel's outputs after ``contact``, in port order: v_s (paper T
            eq. 11), h_hat, h_c, h_r (eq. 14), v_c,ref, v_r,ref (eq. 15), the flange
            offsets, the pair grips, J_sr v_ref, J_sr P_sc v_c,ref, the clipping flags.
        report: The contacts of the last plant step, or None (no box).
        box: The box's position (3,) [m] and velocity (3,) [m/s] after the period, or None.
        joint_positions: [q_1; ...; q_N] after the period, (7N,) [rad].
        counts: The run's fault counts after the period.
    """
    (v_s, h_hat, h_c, h_r, v_c_ref, v_r_ref, offsets, grips, reference_relative,
     cooperative_relative, _) = recorded
    robots = len(torques) // 7
    translations = (reference_relative[:3] if robots == 2
                    else reference_relative.reshape(-1, 6)[:, :3].ravel())
    grips = np.ravel(grips)
    return TickResult(
        time_s=time, subtask_twist=_frozen(v_s),
        desired_cooperative=snapshot(command[0]), desired_relative=snapshot(command[1]),
        reference_cooperative=_frozen(v_c_ref), reference_relative=_frozen(v_r_ref),
        flange_wrenches=_frozen(h_hat), cooperative_wrench=_frozen(h_c),
        relative_wrench=_frozen(h_r), flange_offset=_frozen(offsets[:3]),
        grip_force_n=float(grips[0]),
        reference_relative_velocity=snapshot(translations),
        cooperative_reference_relative_twist=_frozen(cooperative_relative),
        contact=report,
        box_position=snapshot(box[0]) if box is not None else None,
        box_velocity=snapshot(box[1]) if box is not None else None,
        joint_positions=snapshot(joint_positions), joint_torques=_frozen(torques),
        fault_counts=MappingProxyType(dict(counts)),
        pair_grip_forces_n=None if robots == 2 else snapshot(grips))
