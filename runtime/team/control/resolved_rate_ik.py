"""Resolved-rate inverse kinematics of one arm's reference joint vector.

See docs/models.md#arms.

Closed-loop inverse kinematics on the reference joint vector q_ref:

    qdot_ref = J^+ (v_ref + k_ik e) + (I - J^+ J) k_posture (q_home - q_ref),

J^+ = J^T (J J^T + lambda^2 I)^-1 the damped pseudo-inverse, e = [p_ref - p; log(R_ref R^T)]
the pose error (world components); q_ref is clipped to the joint limits (counted by the
caller). :meth:`ResolvedRateIK.solve` iterates the same step to a pose (the initial IK).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.validation import require_above
from haptic_codegen.runtime.team.plant.arm import ArmPlant, spd_solve
from haptic_codegen.runtime.team.rotations import rotation_vector

__all__ = ["IKConfig", "ResolvedRateIK"]


@dataclass(frozen=True)
class IKConfig:
    """Resolved-rate inverse kinematics of the reference joint vector.

    Attributes:
        pose_gain_per_s: k_ik, gain of the pose error feedback [1/s].
        posture_gain_per_s: k_posture, null-space gain towards the home posture [1/s].
        damping: lambda of J^+ = J^T (J J^T + lambda^2 I)^-1 [m].
    """

    pose_gain_per_s: float = 100.0
    posture_gain_per_s: float = 1.0
    damping: float = 1e-4

    def __post_init__(self) -> None:
        """Reject non-positive gains, naming the field."""
        require_above("pose_gain_per_s", self.pose_gain_per_s)
        if not (math.isfinite(self.posture_gain_per_s) and self.posture_gain_per_s >= 0.0):
            raise ConfigurationError("posture_gain_per_s", self.posture_gain_per_s, ">= 0 1/s")
        require_above("damping", self.damping)


class ResolvedRateIK:
    """The resolved-rate IK of the module docstring for the arm ``plant``.

    Args:
        config: Gains and damping.
        plant: The arm (its flange pose, Jacobian and joint limits).
        home: Home posture q_home, (7,) [rad]: the null-space target and the default seed.
    """

    def __init__(self, config: IKConfig, plant: ArmPlant, home: np.ndarray) -> None:
        self.config = config
        self.plant = plant
        self.home = home
        self._damping = config.damping**2 * np.eye(6)

    def step(self, q_ref: np.ndarray, position: np.ndarray, rotation: np.ndarray,
             twist: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """One step of the resolved-rate IK towards a reference flange pose and twist.

        Args:
            q_ref: Current reference angles, shape (7,) [rad].
            position: Reference flange position at the end of the step, world, (3,) [m].
            rotation: Reference flange orientation at the end of the step, world, (3, 3).
            twist: Reference flange twist [v; omega], world, shape (6,) [m/s | rad/s].
            dt: Step [s].

        Returns:
            The next q_ref (7,) [rad], qdot_ref (7,) [rad/s] and whether a joint limit
            clipped it.
        """
        ik = self.config
        p, R = self.plant.flange_pose(q_ref)
        J = self.plant.jacobian(q_ref)
        error = np.empty(6)
        error[:3] = position - p
        error[3:] = rotation_vector(rotation @ R.T)
        # J^+ = J^T (J J^T + lambda^2 I)^-1; the null-space projector uses the same J^+
        pseudo_inverse = spd_solve(J @ J.T + self._damping, J, "J J^T").T
        qdot = pseudo_inverse @ (twist + ik.pose_gain_per_s * error)
        if ik.posture_gain_per_s > 0.0:
            posture = ik.posture_gain_per_s * (self.home - q_ref)
            qdot += posture - pseudo_inverse @ (J @ posture)
        q_next = q_ref + dt * qdot
        clipped = bool(np.any(np.abs(q_next) > self.plant.limits))
        if clipped:
            q_next = np.clip(q_next, -self.plant.limits, self.plant.limits)
            qdot = (q_next - q_ref) / dt
        return q_next, qdot, clipped

    def solve(self, position: np.ndarray, rotation: np.ndarray,
              seed: np.ndarray | None = None, iterations: int = 2000,
              tolerance: float = 1e-7) -> np.ndarray:
        """Joint angles of a flange pose, by resolved-rate iterations from ``seed``.

        Args:
            position: Flange position, world, shape (3,) [m].
            rotation: Flange orientation, world, shape (3, 3).
            seed: Start (default the home posture), shape (7,) [rad].
            iterations: Largest number of iterations.
            tolerance: Stop when the pose error norm is below this [m | rad].

        Returns:
            q, shape (7,) [rad], within the joint limits.

        Raises:
            ConfigurationError: the pose is not reached (unreachable or beyond a limit).
        """
        q = self.home.copy() if seed is None else np.array(seed, dtype=float)
        zero = np.zeros(6)
        gain = self.config.pose_gain_per_s
        for _ in range(iterations):
            q, _, _ = self.step(q, position, rotation, zero, 0.5 / gain)
            p, R = self.plant.flange_pose(q)
            error = math.hypot(float(np.linalg.norm(position - p)),
                               float(np.linalg.norm(rotation_vector(rotation @ R.T))))
            if error < tolerance:
                return q
        raise ConfigurationError(
            "flange pose", f"p = {np.round(position, 4).tolist()} m",
            f"a pose the arm at {self.plant.base_position.tolist()} m reaches within its joint "
            f"limits (IK error {error:.2e} after {iterations} iterations); move the grasp or "
            "the base")
