"""The haptic feedback chain of the teleoperation: team wrenches -> platform poses on the thimbles.

See docs/models.md#operator, docs/models.md#allocator.

Per feedback update (the links' 100 Hz, paper T section V-A):

1. the per-robot wrenches h = P_s^-T [h_c; h_r] (paper T eq. 14 inverted), rebuilt from the
   tick's subtask wrenches with the team inertia and the flange positions after the tick (the
   tick's own values are one period older: a difference of one plant step's motion);
2. :class:`~haptic_codegen.runtime.team.haptics.feedback_mapping.FeedbackMapping` (paper T eqs.
   21-24): the desired thimble forces of the group's feedback type;
3. :class:`~haptic_codegen.runtime.team.haptics.allocator.Allocator` (QP, docs/models.md#allocator):
   the forces each thimble can render;
4. per thimble: a pushing force (F_z > 0) becomes the platform pose that tilts along it with
   the displacement k_t F_z (paper T eq. 24), saturated to the device's range, sent over the
   device's link; a pulling or zero force sends the rest pose.
"""

from __future__ import annotations

import numpy as np

from haptic_codegen.generated.native import team
from haptic_codegen.runtime.team.haptics.allocator import Allocator
from haptic_codegen.runtime.team.haptics.feedback_mapping import FeedbackMapping
from haptic_codegen.runtime.team.haptics.platform_pose import (
    pose_from_push_direction,
    saturate_pose,
)
from haptic_codegen.runtime.team.haptics.thimble import ThimbleDevice
from haptic_codegen.runtime.team.tick_result import TickResult

__all__ = ["ThimbleFeedback"]


class ThimbleFeedback:
    """The chain of the module docstring for N = 2 robots and M thimbles.

    Args:
        mapping: Wrenches -> desired thimble forces (its compliance k_t sets the displacement).
        allocator: The QP allocator of the thimble forces.
        devices: The thimbles, in fingertip order (the index finger second).
    """

    def __init__(self, mapping: FeedbackMapping, allocator: Allocator,
                 devices: list[ThimbleDevice]) -> None:
        self.mapping = mapping
        self.allocator = allocator
        self.devices = devices
        self._compliance = mapping.config.compliance_m_per_n

    def render(self, time_s: float, tick: TickResult, positions: np.ndarray, inertia: np.ndarray,
               fingertips: np.ndarray) -> np.ndarray:
        """Command the thimbles from one tick's wrenches (module docstring).

        Args:
            time_s: Master time [s] (the links send at their own slots).
            tick: The team tick whose subtask wrenches [h_c; h_r] are rendered.
            positions: Flange positions p_i after the tick, (2, 3) [m], world.
            inertia: Team inertia blockdiag(Lambda_1, Lambda_2) after the tick, (12, 12).
            fingertips: Fingertip positions (held ones included), (M, 3) [m], world.

        Returns:
            The allocated thimble forces, (M, 3) [N], each in its thimble frame {t}.
        """
        centre = positions.mean(axis=0)
        P_s = team.n2_subtask_projection(inertia, positions[0] - centre, positions[1] - centre)
        h = np.linalg.solve(P_s.T, tick.subtask_wrench)  # [h_c; h_r] = P_s^T h (paper T eq. 14)
        rendered = self.mapping.update(h, positions, fingertips, inertia=inertia)
        rotations = rendered.thimble_frames  # the mapping's frames (default: thimble_rotations)
        contact_points = fingertips - fingertips.mean(axis=0)
        allocation = self.allocator.solve(np.array(rendered.thimble_forces), rotations,
                                          contact_points)
        for device, force in zip(self.devices, allocation.forces, strict=True):
            pose = np.zeros(3)
            if force[2] > 0.0:
                roll, pitch = pose_from_push_direction(force)
                pose, _ = saturate_pose(np.array([roll, pitch, self._compliance * force[2]]))
            device.command(time_s, pose)
        forces: np.ndarray = allocation.forces
        return forces
