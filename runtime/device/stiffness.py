"""How many RK4 steps per control period a device's plant needs to stay stable.

See docs/devices.md#simulating-a-device: a light device (a wrist of a few grams) held through
a stiff grasp, or clamped to a stiff sensor, has plant modes far above the control rate; the
fixed-step RK4 of the generated plant must resolve them.
"""

from __future__ import annotations

import math

import numpy as np

from haptic_codegen.runtime.device.package import DevicePackage

__all__ = ["stable_substeps"]


def stable_substeps(package: DevicePackage, environment_vector: np.ndarray,
                    start: np.ndarray, hand_engaged: bool, period_s: float) -> int:
    """The fewest RK4 steps per period (at least 4) that keep the plant stable at the start.

    The springs and dampers on the handle (the grasp, or the rigid hand's pull and mass,
    and the clamp), mapped to the joints, K_q = J^T K J and B_q = J^T B J, with M(q) (and
    J^T m_h J for the rigid hand) give the linearised plant's eigenvalues lambda; RK4 is
    stable for |lambda h| below about 2.8 on the real and the imaginary axes (Hairer and
    Wanner, "Solving Ordinary Differential Equations II", section IV.2): h is chosen with
    max |lambda| h <= 2.

    Args:
        package: The device.
        environment_vector: Its plant environment (layout ``<name>.plant_environment``).
        start: The start position on the task axes (m,) [m or rad].
        hand_engaged: Whether the operator holds the handle.
        period_s: The control period [s].
    """
    environment = package.layouts["plant_environment"]
    values = {name: environment_vector[part] for name, part in environment.slices().items()}
    q = package.joint_coordinates(start)
    jacobian = package.task_jacobian(q)
    engaged = float(values["hand_engaged"][0]) if hand_engaged else 0.0
    rigid = float(values["hand_rigid"][0])
    stiffness = (engaged * ((1 - rigid) * values["grasp_stiffness"]
                            + rigid * values["hand_stiffness"])
                 + float(values["sensor_engaged"][0]) * values["sensor_stiffness"])
    damping = (engaged * ((1 - rigid) * values["grasp_damping"]
                          + rigid * values["hand_damping"])
               + float(values["sensor_engaged"][0]) * values["sensor_damping"])
    mass = (np.asarray(package.native.mass_matrix(q))
            + jacobian.T @ np.diag(engaged * rigid * values["hand_mass"]) @ jacobian)
    n = package.n
    system = np.zeros((2 * n, 2 * n))
    system[:n, n:] = np.eye(n)
    system[n:, :n] = -np.linalg.solve(mass, jacobian.T @ np.diag(stiffness) @ jacobian)
    system[n:, n:] = -np.linalg.solve(mass, jacobian.T @ np.diag(damping) @ jacobian)
    fastest = float(np.max(np.abs(np.linalg.eigvals(system))))
    return max(4, math.ceil(fastest * period_s / 2.0))
