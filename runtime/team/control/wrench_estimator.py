"""The flange wrench of one arm estimated from its joint-torque sensors.

See docs/models.md#arms.

Paper T section V-A: the wrenches are "estimated from the internal torque sensors";
here

    h_hat = J^{#T} (M qddot_m + c + g - tau_measured),

tau_measured = tau + Gaussian noise (drawn by the team simulation), J^# the generated
dynamically consistent inverse, qddot_m the joint acceleration of the model term (the team
simulation passes the backward difference of the measured joint rates over the last control
period, or None to neglect the term as a quasi-static estimate does). Feeding the servo's
*reference* acceleration instead would close an algebraic loop of gain Lambda / m_desired,
> 1 for the 10 kg desired inertia (two arms are ~15 kg along x): it diverges.
"""

from __future__ import annotations

import numpy as np

from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.team.plant.arm import ArmPlant

__all__ = ["WrenchEstimator"]


class WrenchEstimator:
    """h_hat of the module docstring for the arm ``plant`` (world components).

    Args:
        plant: The arm whose base rotation turns the estimate into world components.
    """

    def __init__(self, plant: ArmPlant) -> None:
        self.plant = plant

    def estimate(self, q: np.ndarray, qdot: np.ndarray, tau_measured: np.ndarray,
                 qddot_model: np.ndarray | None = None) -> np.ndarray:
        """Flange wrench from the joint torques, h_hat = J^{#T} (M qddot_m + c + g - tau_measured).

        Args:
            q: Joint angles, shape (7,) [rad].
            qdot: Joint rates, shape (7,) [rad/s].
            tau_measured: Joint-torque sensor readings, shape (7,) [N m].
            qddot_model: Acceleration of the model term M qddot_m (e.g. the servo's reference
                acceleration), shape (7,) [rad/s^2], or None to neglect the inertial term.

        Returns:
            h_hat, the wrench on the flange by the environment, world, shape (6,) [N | N m]
            (exact for a static arm; in motion it errs by J^{#T} M (qddot - qddot_m)).
        """
        external = lwr4.bias_forces(q, qdot) - tau_measured
        if qddot_model is not None:
            external += lwr4.mass_matrix(q) @ qddot_model
        return self.plant.base_twist_rotation @ (
            lwr4.dynamically_consistent_inverse(q).T @ external)
