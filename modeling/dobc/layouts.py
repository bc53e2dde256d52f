"""The named layouts of a DOBC control tick's state and gains, for any n-joint device.

One definition for every device, built-in or user (docs/models.md#dobc): the fused tick of
:mod:`haptic_codegen.modeling.dobc.tick` reads its state and gains through these layouts, and
``make codegen`` (or ``haptic-codegen codegen --dobc``) writes them out with the device's
other layouts. The sizes follow the device: n joint coordinates, m task coordinates (m = n;
a redundant device, m < n, has its own state layout and the null-space damping gain,
docs/models.md#rotational-and-redundant-task-spaces).
"""

from __future__ import annotations

from dataclasses import dataclass

from haptic_codegen.generated._layout import Field, Layout
from haptic_codegen.generated.exceptions import ConfigurationError

__all__ = ["JointWords", "control_gains_layout", "control_state_layout",
           "redundant_control_state_layout"]


@dataclass(frozen=True)
class JointWords:
    """How the layouts describe the joint coordinates (revolute motors, or mixed joints).

    Attributes:
        coordinates: What theta is, e.g. ``"motor angles"``.
        rates: What thetadot is, e.g. ``"motor rates"``.
        coordinate_unit: Unit of theta, e.g. ``"rad"`` (``"rad or m"`` with prismatic joints).
        rate_unit: Unit of thetadot, e.g. ``"rad/s"``.
        torque_constant_unit: Unit of K_t, e.g. ``"N m/A"`` (``"N m/A or N/A"``).
        frame: The frame of the task coordinates, e.g. ``"base frame"``.
        force_unit: Unit of the task forces, ``"N"`` (``"N or N m"`` with rotational axes).
        velocity_unit: Unit of the task velocity, ``"m/s"`` (``"m/s or rad/s"``).
        acceleration_unit: Unit of the task acceleration, ``"m/s^2"``.
        force_rate_unit: Unit of the task force rate, ``"N/s"``.
    """

    coordinates: str = "motor angles"
    rates: str = "motor rates"
    coordinate_unit: str = "rad"
    rate_unit: str = "rad/s"
    torque_constant_unit: str = "N m/A"
    frame: str = "base frame"
    force_unit: str = "N"
    velocity_unit: str = "m/s"
    acceleration_unit: str = "m/s^2"
    force_rate_unit: str = "N/s"


def _sizes(n: int, m: int) -> None:
    if not (isinstance(n, int) and isinstance(m, int) and n >= 1 and m >= 1):
        raise ConfigurationError("n, m", (n, m), "joint and task dimensions >= 1")


def control_state_layout(system: str, n: int, m: int,
                         words: JointWords | None = None) -> Layout:
    """Layout ``<system>.control_state`` of the fused DOBC tick, size 2 n + 6 m.

    Args:
        system: System name, the layout's prefix (``"pantograph"``).
        n: Number of joint coordinates theta.
        m: Number of task coordinates x.
        words: Descriptions and units of the joint entries (motor angles in rad by default).

    Returns:
        theta_previous (n), thetadot_estimate (n), then velocity_previous,
        acceleration_estimate, observer_state, applied_force_previous,
        inertia_force_previous and force_estimate_previous (m each).
    """
    _sizes(n, m)
    w = words or JointWords()
    return Layout(f"{system}.control_state", (
        Field("theta_previous", n, w.coordinate_unit, f"last measured {w.coordinates}"),
        Field("thetadot_estimate", n, w.rate_unit, f"filtered {w.rates}"),
        Field("velocity_previous", m, w.velocity_unit, f"last task velocity estimate, {w.frame}"),
        Field("acceleration_estimate", m, w.acceleration_unit,
              f"filtered task acceleration, {w.frame}"),
        Field("observer_state", m, w.force_unit,
              "z of paper P eq. 22, or sigma [N s] of the momentum form"),
        Field("applied_force_previous", m, w.force_unit,
              f"J^-T K_t I of the last tick, {w.frame}"),
        Field("inertia_force_previous", m, w.force_unit,
              "F_inertia of the last tick (literal law)"),
        Field("force_estimate_previous", m, w.force_unit, "F_hat_h of the last tick"),
    ))


def redundant_control_state_layout(system: str, n: int, m: int,
                                   words: JointWords | None = None) -> Layout:
    """Layout ``<system>.control_state`` of a redundant device's tick (m < n), size 5 n + 3 m.

    The observer runs in joint space (:mod:`haptic_codegen.modeling.dobc.redundant`), so its
    state and the applied and estimated torques have n entries.

    Returns:
        theta_previous, thetadot_estimate (n each), velocity_previous, acceleration_estimate
        (m each), observer_state, torque_applied_previous, torque_estimate_previous (n
        each) and force_estimate_previous (m).
    """
    _sizes(n, m)
    w = words or JointWords()
    return Layout(f"{system}.control_state", (
        Field("theta_previous", n, w.coordinate_unit, f"last measured {w.coordinates}"),
        Field("thetadot_estimate", n, w.rate_unit, f"filtered {w.rates}"),
        Field("velocity_previous", m, w.velocity_unit, f"last task velocity estimate, {w.frame}"),
        Field("acceleration_estimate", m, w.acceleration_unit,
              f"filtered task acceleration, {w.frame}"),
        Field("observer_state", n, "N m or N",
              "z of the joint-space observer, or sigma [N m s] of the momentum form"),
        Field("torque_applied_previous", n, "N m or N", "K_t I of the last tick"),
        Field("torque_estimate_previous", n, "N m or N",
              "tau_hat_h = J^T F_h estimated at the last tick"),
        Field("force_estimate_previous", m, w.force_unit,
              "F_hat_h = Jbar^T tau_hat_h of the last tick"),
    ))


def control_gains_layout(system: str, n: int, per_joint_motors: bool,
                         words: JointWords | None = None, null_space: bool = False) -> Layout:
    """Layout ``<system>.control_gains`` of the fused DOBC tick.

    Args:
        system: System name, the layout's prefix.
        n: Number of joints (motors).
        per_joint_motors: True for one K_t and one I_max per motor (n entries each), False
            for one K_t and one I_max shared by all motors (the Pantograph's two RE 25).
        words: Unit of K_t.
        null_space: A redundant device's gains: then null_space_damping (n), D of the
            null-space torque tau_0 = g - D thetadot [N m s/rad or N s/m].

    Returns:
        control_period_s, observer_gain_radps, velocity_cutoff_hz, acceleration_cutoff_hz,
        torque_constant_nm_per_a (1 or n) and current_limit_a (1 or n) [, null_space_damping
        (n)].
    """
    _sizes(n, 1)
    w = words or JointWords()
    motors = n if per_joint_motors else 1
    each = " of each motor" if per_joint_motors else ""
    damping = (Field("null_space_damping", n, "N m s/rad or N s/m",
                     "D of each joint, null-space torque tau_0 = g - D thetadot"),
               ) if null_space else ()
    return Layout(f"{system}.control_gains", (
        Field("control_period_s", 1, "s", "T, the control period"),
        Field("observer_gain_radps", 1, "rad/s", "g, the observer bandwidth"),
        Field("velocity_cutoff_hz", 1, "Hz", "f_v, low-pass of the velocity estimate"),
        Field("acceleration_cutoff_hz", 1, "Hz", "f_a, low-pass of the acceleration estimate"),
        Field("torque_constant_nm_per_a", motors, w.torque_constant_unit,
              f"K_t of the motors{each}"),
        Field("current_limit_a", motors, "A",
              f"I_max, continuous current limit{each} (by magnitude)"),
        *damping,
    ))
