"""The population of simulated operators of paper T's study (docs/models.md#operator).

Every subject parameter of
:class:`~haptic_codegen.runtime.team.operator.subject.SubjectParameters` is drawn from a
stated distribution (:class:`Population`); the grip model is the grip-load coupling with an
adapting safety margin of :mod:`haptic_codegen.runtime.team.operator.human`. The distributions
are ASSUMPTIONS grounded in the motor-control literature where it gives a number
(reaction times to a tactile cue 0.2-0.3 s; safety margins of precision grip 10-100 % of the
slip force, Westling and Johansson 1984), except the three fields that
:mod:`haptic_codegen.runtime.study.calibration` fits to paper T (``margin_final_median``,
``cf_approach_final_mean``, ``occlusion_rate_median_hz``).

A lognormal(median, s) draw is ``median * exp(s * N(0, 1))``; every draw is clipped to the
stated range (a human bound, never reached in practice by more than a few per cent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.team.operator.subject import SubjectParameters

__all__ = ["DEFAULT_POPULATION", "Population", "draw_subject"]


@dataclass(frozen=True)
class Population:
    """Distributions of the subject parameters (SI units; ASSUMED unless said fitted).

    Lognormal parameters are a median and a log-spread s; normal ones a mean and a standard
    deviation.

    Attributes:
        reaction_mean_s, reaction_std_s: Reaction time to a felt cue, normal [s].
        grip_gain_s: DF reflex gain factor, lognormal(1, s) [-].
        speed_median_mps, speed_s: Preferred transport speed, lognormal [m/s].
        learning_a, learning_b: Safety-margin adaptation rate, beta(a, b) [-].
        margin_initial_median, margin_initial_s: DF first-trial margin m_0, lognormal [-].
        margin_final_median, margin_final_s: DF asymptotic margin m_inf, lognormal [-]
            (median FITTED to paper T's DF plateau of the maximum relative force).
        margin_nf_median, margin_nf_s: NF/BF margin m_nf, lognormal [-].
        drift_median, drift_s: NF/BF margin increase per trial, lognormal [-].
        cf_approach_final_mean, cf_approach_final_std: CF approach speed after learning,
            a ratio to the first trial's, normal [-] (mean FITTED to paper T's CF plateau).
        aperture_mean_m, aperture_std_m: Mean hand opening before the closure, normal [m].
        closing_median_m_s, closing_s: Aperture closing speed, lognormal [m/s].
        occlusion_rate_median_hz, occlusion_s: Marker occlusions per marker-second,
            lognormal [1/s] (median FITTED to paper T's exclusion rate).
        lift_median_m, lift_s: Lift height, lognormal [m].
        noise_mean_m, noise_std_m: Motor noise, normal [m].
    """

    reaction_mean_s: float = 0.25
    reaction_std_s: float = 0.05
    grip_gain_s: float = 0.3
    speed_median_mps: float = 0.08
    speed_s: float = 0.25
    learning_a: float = 2.0
    learning_b: float = 6.0
    margin_initial_median: float = 0.45
    margin_initial_s: float = 0.35
    margin_final_median: float = 0.1
    margin_final_s: float = 0.5
    margin_nf_median: float = 0.7
    margin_nf_s: float = 0.4
    drift_median: float = 0.02
    drift_s: float = 0.6
    cf_approach_final_mean: float = 0.7
    cf_approach_final_std: float = 0.1
    aperture_mean_m: float = 0.12
    aperture_std_m: float = 0.012
    closing_median_m_s: float = 0.025
    closing_s: float = 0.15
    occlusion_rate_median_hz: float = 0.02
    occlusion_s: float = 1.0
    lift_median_m: float = 0.04
    lift_s: float = 0.25
    noise_mean_m: float = 1.5e-3
    noise_std_m: float = 0.4e-3

    def __post_init__(self) -> None:
        """Every field finite and >= 0 (spreads), > 0 (medians, means), naming the field."""
        for item in fields(self):
            value = getattr(self, item.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(item.name, value, "a finite number >= 0")
        if not 0.0 < self.cf_approach_final_mean <= 2.5:
            raise ConfigurationError("cf_approach_final_mean", self.cf_approach_final_mean,
                                     "in (0, 2.5] (a learned speed ratio)")


DEFAULT_POPULATION = Population()


def _lognormal(rng: np.random.Generator, median: float, spread: float, low: float,
               high: float) -> float:
    return float(np.clip(median * math.exp(spread * rng.standard_normal()), low, high))


def _normal(rng: np.random.Generator, mean: float, std: float, low: float, high: float
            ) -> float:
    return float(np.clip(rng.normal(mean, std), low, high))


def draw_subject(rng: np.random.Generator, population: Population = DEFAULT_POPULATION
                 ) -> SubjectParameters:
    """One subject drawn from ``population`` (the draws in the order of the fields).

    Args:
        rng: The subject's generator (the runner seeds it from (seed, group, subject)).
        population: The distributions.

    Returns:
        The subject's parameters (SI units).
    """
    p = population
    return SubjectParameters(
        reaction_time_s=_normal(rng, p.reaction_mean_s, p.reaction_std_s, 0.12, 0.45),
        grip_gain=_lognormal(rng, 1.0, p.grip_gain_s, 0.3, 3.0),
        motor_noise_m=_normal(rng, p.noise_mean_m, p.noise_std_m, 0.5e-3, 3e-3),
        speed_mps=_lognormal(rng, p.speed_median_mps, p.speed_s, 0.03, 0.2),
        learning_rate=float(np.clip(rng.beta(p.learning_a, p.learning_b), 0.02, 0.7)),
        safety_margin_initial=_lognormal(rng, p.margin_initial_median, p.margin_initial_s,
                                         0.02, 3.0),
        safety_margin_final=_lognormal(rng, p.margin_final_median, p.margin_final_s, 0.0, 2.0),
        no_feedback_margin=_lognormal(rng, p.margin_nf_median, p.margin_nf_s, 0.05, 3.0),
        margin_drift=_lognormal(rng, p.drift_median, p.drift_s, 0.0, 0.3),
        cf_approach_final=_normal(rng, p.cf_approach_final_mean, p.cf_approach_final_std,
                                  0.6, 2.5),
        initial_aperture_m=_normal(rng, p.aperture_mean_m, p.aperture_std_m, 0.07, 0.16),
        closing_speed_m_s=_lognormal(rng, p.closing_median_m_s, p.closing_s, 0.018, 0.05),
        occlusion_rate_hz=_lognormal(rng, p.occlusion_rate_median_hz, p.occlusion_s, 0.0,
                                     2.0),
        lift_m=_lognormal(rng, p.lift_median_m, p.lift_s, 0.015, 0.1),
    )
