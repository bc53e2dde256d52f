"""The plant of one simulated KUKA LWR 4+: kinematics and rigid-body dynamics in the world.

See docs/models.md#arms.

The generated rigid-body model (:mod:`haptic_codegen.generated.native.lwr4`) mounted upright
at a base pose (a position and a yaw about the world z axis, so that the generated gravity,
along -z of the base, is along -z of the world):

    M(q) qddot + c(q, qdot) + g(q) = tau + J^T(q) h_contact,

with h_contact = [f; t] (6,) the wrench [N; N m] that the environment applies at the flange,
in world components, and J the geometric flange Jacobian [linear; angular] rotated to world.
Hot paths call the generated native functions only.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.core.errors import DomainError

__all__ = ["ArmPlant", "spd_solve"]


def spd_solve(A: np.ndarray, B: np.ndarray, name: str = "A") -> np.ndarray:
    """Solve A X = B for a symmetric positive definite A (LAPACK dposv, Cholesky).

    Four times faster than ``np.linalg.solve`` on the 6 x 6 and 7 x 7 systems of the loop.

    Args:
        A: SPD matrix, shape (n, n).
        B: Right-hand side, shape (n,) or (n, m).
        name: Name of A in the error message.

    Returns:
        X, shaped like B.

    Raises:
        DomainError: A is not positive definite (a singular inertia or Jacobian).
    """
    _, X, info = lapack.dposv(A, B)
    if info != 0:
        raise DomainError("spd_solve", {name: A.round(6).tolist()},
                          f"{name} is not positive definite (Cholesky pivot {info}); check the "
                          "inertial parameters or move away from the singularity")
    return X


class ArmPlant:
    """Kinematics and forward dynamics of one arm at its base pose, in world components.

    Args:
        base_position_m: Base origin in the world, (3,) [m].
        base_yaw_rad: Rotation of the base about world z [rad].
    """

    def __init__(self, base_position_m: tuple[float, float, float], base_yaw_rad: float) -> None:
        c, s = math.cos(base_yaw_rad), math.sin(base_yaw_rad)
        #: Base rotation R_b, (3, 3), and its twist form blockdiag(R_b, R_b), (6, 6).
        self.base_rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.base_twist_rotation = np.zeros((6, 6))
        self.base_twist_rotation[:3, :3] = self.base_twist_rotation[3:, 3:] = self.base_rotation
        self.base_position = np.array(base_position_m, dtype=float)
        #: Joint position limits (7,) [rad] (symmetric).
        self.limits = lwr4.POSITION_LIMITS

    def flange_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flange position and orientation in the world.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            p, shape (3,) [m], and R, shape (3, 3), world components.
        """
        T = lwr4.forward_kinematics(q)
        return self.base_rotation @ T[:3, 3] + self.base_position, self.base_rotation @ T[:3, :3]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric flange Jacobian in world components, [v; omega] = J qdot.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            J, shape (6, 7) [m/rad | 1].
        """
        return self.base_twist_rotation @ lwr4.jacobian(q)

    def cartesian_inertia(self, q: np.ndarray) -> np.ndarray:
        """Flange Cartesian inertia Lambda = (J M^-1 J^T)^-1 in world components.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            Lambda, shape (6, 6) [kg | kg m | kg m^2].
        """
        Rb = self.base_twist_rotation
        return Rb @ lwr4.cartesian_inertia(q) @ Rb.T

    def acceleration(self, q: np.ndarray, qdot: np.ndarray, tau: np.ndarray,
                     wrench: np.ndarray | None, J: np.ndarray | None = None) -> np.ndarray:
        """Forward dynamics qddot = M^-1 (tau + J^T h - c - g).

        Args:
            q: Joint angles, shape (7,) [rad].
            qdot: Joint rates, shape (7,) [rad/s].
            tau: Joint torques, shape (7,) [N m].
            wrench: h applied at the flange by the environment, world, shape (6,) [N | N m],
                or None for none.
            J: World Jacobian at q if already computed, shape (6, 7).

        Returns:
            qddot, shape (7,) [rad/s^2].
        """
        generalised = tau - lwr4.bias_forces(q, qdot)
        if wrench is not None:
            generalised += (self.jacobian(q) if J is None else J).T @ wrench
        return spd_solve(lwr4.mass_matrix(q), generalised, "M(q)")

    def kinetic_energy(self, q: np.ndarray, qdot: np.ndarray) -> float:
        """T = 1/2 qdot^T M(q) qdot [J]."""
        return 0.5 * float(qdot @ lwr4.mass_matrix(q) @ qdot)
