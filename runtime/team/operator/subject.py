"""Who the simulated operator is: a subject's parameters and the task as the operator sees it.

See docs/models.md#operator, docs/experiments.md#paper-t.

:class:`SubjectParameters` (drawn per subject by
:func:`haptic_codegen.runtime.study.population.draw_subject`) and :class:`OperatorConfig` (the
task, the motor model, the margin dynamics) parametrise
:class:`~haptic_codegen.runtime.team.operator.human.Operator`. ASSUMPTIONS (none of these are
in the paper): every number of both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.team.haptics.feedback_config import SCALE_HAND, FeedbackType

__all__ = ["OperatorConfig", "SubjectParameters"]


@dataclass(frozen=True)
class SubjectParameters:
    """A simulated operator (assumptions, not data: drawn around plausible human values).

    The population they are drawn from is
    :func:`haptic_codegen.runtime.study.population.draw_subject` (docs/models.md#operator).
    The defaults of the later fields are the reference subject's.

    Attributes:
        reaction_time_s: Delay of the reaction to a rendered cue [s].
        grip_gain: How strongly the subject closes the fingers per unit of missing cue [-]
            (the DF reflex gain factor).
        motor_noise_m: Standard deviation of the hand's positional noise [m].
        speed_mps: Preferred transport speed [m/s].
        learning_rate: Per-trial adaptation of the safety margin, in (0, 1) [-].
        safety_margin_initial: DF margin m_0 over F_safe at trial 0 [-].
        safety_margin_final: DF asymptotic margin m_inf [-].
        no_feedback_margin: NF/BF margin m_nf at trial 0 [-].
        margin_drift: NF/BF margin increase per trial [-].
        cf_approach_final: CF approach speed after learning, ratio to the first [-]
            (> 1: practice makes the approach faster).
        initial_aperture_m: Mean thumb-index opening before the closure [m] (None: the
            :class:`OperatorConfig` value).
        closing_speed_m_s: Aperture closing speed [m/s] (None: the config's).
        occlusion_rate_hz: Random marker-occlusion onsets per marker and second [1/s].
        lift_m: Lift height (and place depth) [m] (None: the config's).
    """

    reaction_time_s: float
    grip_gain: float
    motor_noise_m: float
    speed_mps: float
    learning_rate: float
    safety_margin_initial: float = 0.35
    safety_margin_final: float = 0.0
    no_feedback_margin: float = 0.7
    margin_drift: float = 0.0
    cf_approach_final: float = 0.7
    initial_aperture_m: float | None = None
    closing_speed_m_s: float | None = None
    occlusion_rate_hz: float = 0.0
    lift_m: float | None = None

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        for name in ("reaction_time_s", "grip_gain", "speed_mps", "initial_aperture_m",
                     "closing_speed_m_s", "lift_m"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite value > 0")
        for name in ("motor_noise_m", "safety_margin_initial", "safety_margin_final",
                     "no_feedback_margin", "margin_drift", "occlusion_rate_hz"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(name, value, "a finite value >= 0")
        for name, high in (("learning_rate", 1.0), ("cf_approach_final", 2.5)):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= high):
                raise ConfigurationError(name, value, f"in [0, {high}]")

    def safety_margin(self, feedback: FeedbackType, trial: int) -> float:
        """Mean safety margin m_k of trial ``trial`` (module docstring) [-].

        Args:
            feedback: The group's feedback type (CF: the NF margin, unused by the closure).
            trial: Trial index k >= 0.
        """
        if feedback is FeedbackType.DF:
            retention = (1.0 - self.learning_rate) ** trial
            return self.safety_margin_final + (self.safety_margin_initial
                                               - self.safety_margin_final) * retention
        return self.no_feedback_margin + self.margin_drift * trial


@dataclass(frozen=True)
class OperatorConfig:
    """The task as the operator sees it and its motor model (ASSUMED values, SI units).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    start_m: tuple[float, float, float] = (0.0, 0.0, 0.30)  # [m] virtual object at engagement
    reach_m: tuple[float, float, float] = (0.0, 0.0, 0.05)  # [m] reach: from start - reach_m
    reach_s: float = 0.4  # [s] reach duration
    initial_aperture_m: float = 0.10  # [m] mean A_0 (thumb-index distance)
    aperture_std_m: float = 0.004  # [m] trial-to-trial spread of A_0
    min_aperture_m: float = 0.02  # [m] fingers (with thimbles) touching
    pad_gap_m: float = 0.008  # [m] true gap of each pad to its box face at the start
    gap_estimate_std_m: float = 0.002  # [m] visual error of the gap (NF, BF)
    relative_stiffness_n_per_m: float = 500.0  # [N/m] k of the relative impedance (TABLE I)
    radius_scale: float = 2.0  # [1] s_r of the command mapping (paper T eq. 20)
    safe_grip_n: float = 20.0  # [N] "20 N lifts it safely" (paper T section V-C)
    excess_std: float = 0.08  # [1] trial-to-trial spread of the excess
    closing_speed_m_s: float = 0.025  # [m/s] aperture closing speed
    radius_dead_band_m_s: float = 0.005  # [m/s] the mapping's dead band on dr_vo/dt (known)
    reflex_gain_m_s_per_n: float = 0.03  # [m/s/N] DF: closing rate per felt-force error
    reflex_min_rate_m_s: float = 0.013  # [m/s] DF: smallest corrective rate (past the band)
    settle_s: float = 0.3  # [s] DF: felt force within tolerance for this long -> HOLD
    settle_tolerance_n: float = 0.15  # [N] DF: felt-force tolerance
    max_close_s: float = 2.5  # [s] give up closing (go on) after this
    hold_s: float = 0.2  # [s] HOLD duration
    lift_m: float = 0.04  # [m] lift height (and place depth)
    transport_m: tuple[float, float, float] = (0.02, 0.10, 0.0)  # [m] transport vector
    min_move_s: float = 0.5  # [s] shortest lift / transport / place
    settle_after_place_s: float = 0.2  # [s] SETTLE duration
    release_m: float = 0.03  # [m] aperture opening at the release
    release_s: float = 0.4  # [s] release duration
    force_scale: float = SCALE_HAND  # [1] s_h (paper T eq. 21), for the felt targets
    felt_share: float = 1.0  # [1] grip share rendered per finger (eq. 23; 0.5: printed 1/M)
    constant_cue_n: float = 20.0  # [N] CF threshold (section V-C)
    binary_cue_n: float = 7.0  # [N] BF threshold (section V-C)
    cue_detection_n: float = 0.3  # [N] felt force that counts as "cue felt"
    place_yaw_rad: float = 0.0  # [rad] hand turn about world z during TRANSPORT
    # [m] virtual-object centre -> hand-back frame {b} origin, in {b} (paper T Fig. 3)
    hand_back_offset_m: tuple[float, float, float] = (-0.04, 0.0, 0.05)

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        for name in ("reach_s", "initial_aperture_m", "min_aperture_m",
                     "relative_stiffness_n_per_m", "radius_scale", "safe_grip_n",
                     "closing_speed_m_s", "settle_s", "max_close_s", "min_move_s",
                     "release_s", "force_scale", "felt_share", "cue_detection_n"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite value > 0")
        if not (math.isfinite(self.place_yaw_rad) and abs(self.place_yaw_rad) <= math.pi / 2):
            raise ConfigurationError("place_yaw_rad", self.place_yaw_rad,
                                     "in [-pi/2, pi/2] rad (a turn of the wrist)")
        if self.min_aperture_m >= self.initial_aperture_m:
            raise ConfigurationError("min_aperture_m", self.min_aperture_m,
                                     f"< initial_aperture_m = {self.initial_aperture_m} m")
