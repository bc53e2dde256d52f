"""The named layouts of the EKF estimator tick's state and gains (docs/models.md#estimator).

The tick itself is :func:`haptic_codegen.modeling.dobc.estimator.build_estimator_tick`, which
re-exports everything here; n joint coordinates, m task coordinates, the force model's order.
"""

from __future__ import annotations

from typing import Literal

from haptic_codegen.generated._layout import Field, Layout
from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.dobc.compensation import FILTER_ORDER
from haptic_codegen.modeling.dobc.layouts import JointWords
from haptic_codegen.modeling.dobc.passivity import (
    PASSIVITY_GAIN_FIELDS,
    passivity_state_fields,
)

__all__ = [
    "ESTIMATOR_LAWS",
    "FORCE_MODELS",
    "EstimatorLawName",
    "ForceModelName",
    "estimator_gains_layout",
    "estimator_state_layout",
    "force_model_order",
]

EstimatorLawName = Literal["none", "inertia"]
ForceModelName = Literal["random_walk", "integrated"]
ESTIMATOR_LAWS: tuple[EstimatorLawName, ...] = ("none", "inertia")
FORCE_MODELS: tuple[ForceModelName, ...] = ("random_walk", "integrated")


def force_model_order(force_model: str) -> int:
    """1 for ``random_walk`` (f' white), 2 for ``integrated`` (f'' white).

    Raises:
        ConfigurationError: an unknown force model.
    """
    if force_model not in FORCE_MODELS:
        raise ConfigurationError("force_model", force_model, f"one of {FORCE_MODELS}")
    return FORCE_MODELS.index(force_model) + 1


def estimator_state_layout(system: str, n: int, m: int, force_model: str,
                           words: JointWords | None = None, passivity: bool = False) -> Layout:
    """Layout ``<system>.estimator_state_<force_model>[_passive]`` of the estimator tick.

    Args:
        system: System name, the layout's prefix.
        n: Number of joint coordinates.
        m: Number of task coordinates (m <= n).
        force_model: ``random_walk`` or ``integrated``.
        words: Descriptions and units of the joint entries.
        passivity: The layout of the passive tick (``_passive``): the same, then the states
            of :func:`~haptic_codegen.modeling.dobc.passivity.passivity_state_fields`.

    Returns:
        theta_estimate (n), thetadot_estimate (n), force_estimate (m), [force_rate_estimate
        (m) for ``integrated``], covariance (N^2, row-major, N = 2 n + order m) and
        torque_applied_previous (n) and compensation_filter (FILTER_ORDER m) [, the
        layer's tank_level, kinetic_energy_previous, layer_force_previous,
        compensation_lowpass and velocity_lowpass (m each)].
    """
    order = force_model_order(force_model)
    if not (isinstance(n, int) and isinstance(m, int) and n >= 1 and m >= 1):
        raise ConfigurationError("n, m", (n, m), "joint and task dimensions >= 1")
    w = words or JointWords()
    size = 2 * n + order * m
    fields = [Field("theta_estimate", n, w.coordinate_unit, f"EKF estimate of the {w.coordinates}"),
              Field("thetadot_estimate", n, w.rate_unit, f"EKF estimate of the {w.rates}"),
              Field("force_estimate", m, w.force_unit, f"EKF estimate of F_h, {w.frame}")]
    if order == 2:
        fields.append(Field("force_rate_estimate", m, w.force_rate_unit,
                            f"EKF estimate of dF_h/dt, {w.frame}"))
    fields += [Field("covariance", size * size, "SI", f"P ({size} x {size}, row-major)"),
               Field("torque_applied_previous", n, "N m or N", "K_t I of the last tick"),
               Field("compensation_filter", FILTER_ORDER * m, w.force_unit,
                     "the states of the filter H, per state all axes (transposed direct "
                     "form II)")]
    if passivity:
        fields += passivity_state_fields(m)
    suffix = "_passive" if passivity else ""
    return Layout(f"{system}.estimator_state_{force_model}{suffix}", tuple(fields))


def estimator_gains_layout(system: str, n: int, per_joint_motors: bool,
                           words: JointWords | None = None, passivity: bool = False,
                           null_space: bool = False) -> Layout:
    """Layout ``<system>.estimator_gains[_passive]`` (one for both force models).

    ``passivity``: the layout of the passive tick, the same gains then
    :data:`~haptic_codegen.modeling.dobc.passivity.PASSIVITY_GAIN_FIELDS`. ``null_space``: a
    redundant device's (n > m), then null_space_damping (n) [N m s/rad or N s/m], D of the
    null-space torque tau_0 = g - D thetadot (last).

    Returns:
        control_period_s, encoder_step (1 or n), torque_constant (1 or n), current_limit_a
        (1 or n), torque_constant_tolerance, current_resolution_a, force_noise_intensity
        (q: N^2/s for ``random_walk``, N^2/s^3 for ``integrated``), compensation_cutoff_hz
        (f_c), compensation_damping (zeta) and compensation_lead_s (T_d) of the filter H.
    """
    w = words or JointWords()
    motors = n if per_joint_motors else 1
    each = " of each motor" if per_joint_motors else ""
    return Layout(f"{system}.estimator_gains{'_passive' if passivity else ''}", (
        Field("control_period_s", 1, "s", "T, the control period"),
        Field("encoder_step", motors, w.coordinate_unit,
              f"delta, one encoder count{each}; R = delta^2 / 12"),
        Field("torque_constant_nm_per_a", motors, w.torque_constant_unit,
              f"K_t of the motors{each}"),
        Field("current_limit_a", motors, "A", f"I_max{each} (by magnitude)"),
        Field("torque_constant_tolerance", 1, "1", "epsilon, relative K_t uncertainty"),
        Field("current_resolution_a", 1, "A", "Delta_I, one DAC code through the amplifier"),
        Field("force_noise_intensity", 1, "N^2/s or N^2/s^3",
              "q, white-noise intensity of f' (random walk) or f'' (integrated)"),
        Field("compensation_cutoff_hz", 1, "Hz", "f_c of the compensation filter H"),
        Field("compensation_damping", 1, "1", "zeta of the compensation filter H"),
        Field("compensation_lead_s", 1, "s", "T_d, delay the filter H compensates"),
        *(PASSIVITY_GAIN_FIELDS if passivity else ()),
        *((Field("null_space_damping", n, "N m s/rad or N s/m",
                 "D of each joint, null-space torque tau_0 = g - D thetadot"),)
          if null_space else ()),
    ))
