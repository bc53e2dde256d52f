"""A measure-level model of the study, fitted to physical trials (docs/experiments.md#paper-t).

A physical trial (:mod:`haptic_codegen.runtime.study.trial`) costs 10-25 s of wall time here;
the calibration and the power analysis need tens of thousands. This module replaces the
physics, not the operator: every simulated trial still builds the
:class:`~haptic_codegen.runtime.team.operator.human.Operator` of its subject, group, trial index and
seed (cheap), and maps the operator's own quantities to the five measures of paper T eqs.
25-28 by a linear model fitted on a bank of physical trials:

* features (:func:`trial_features`): the grip the operator's closure aims at f_t [N] (F_goal
  for NF, DF, BF; for CF the cue plus the closure during the reaction,
  F_cue + k s_r (v - 2 b) tau, the same internal model the operator uses), f_t times the
  preferred speed [N m/s], the nominal manipulation time T_m (lift, transport and place at
  the preferred speed, each at least ``min_move_s``) [s], the lift height times T_m [m s] and
  the closing speed v [m/s] (the command mapping's dead band b eats 2 b of it: a slow closer
  reaches less grip than it plans, the strongest single predictor in the physical bank);
* model (:class:`MeasureModel`): per output, y = a + b . x_used + u_subject + e_trial, by
  least squares on the features that the output physically depends on (:data:`USED`: the
  forces and the work on f_t and v, the power on f_t times speed and v, the absement and
  the duration on the manipulation time and lift), the same for every group: the groups differ only
  through their operators (a bank of a few dozen trials cannot carry more coefficients; a
  per-group intercept was tried and over-fitted); the residual is split into a
  between-subject and a within-subject variance (one-way random-effects ANOVA on the
  residuals);
* exclusions arise as in the physics: fingers connected when the hand's opening minus the
  closure the grip needs, (2 g + f_t / k) / (s_r (1 - 2 b / v)), falls below the fingers-touching
  aperture; lost tracking with the probability that a subject's marker occlusions
  (Poisson, ``occlusion_rate_hz`` per marker) include one longer than the hold timeout within
  the trial's duration (:func:`lost_tracking_probability`).

The check of the model against the physical bank (per-measure R^2, residual spread, the
connected-fingers flags) is :meth:`MeasureModel.validation`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.study.runner import GROUPS, MEASURE_COLUMNS, TrialRecord, TrialSpec
from haptic_codegen.runtime.study.trial import TRIAL_BASE
from haptic_codegen.runtime.team.experiments.teleoperation import LoopConfig
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.operator.dropout import HoldConfig
from haptic_codegen.runtime.team.operator.human import Operator
from haptic_codegen.runtime.team.operator.mocap import MocapConfig
from haptic_codegen.runtime.team.operator.subject import OperatorConfig, SubjectParameters

__all__ = ["FEATURE_NAMES", "OUTPUTS", "MeasureModel", "TrialFeatures", "fit_measure_model",
           "lost_tracking_probability", "match_specs", "trial_features"]

#: The modelled outputs: the five measures' columns and the trial duration.
OUTPUTS: tuple[str, ...] = (*MEASURE_COLUMNS.values(), "duration_s")
FEATURE_NAMES = ("target_grip_n", "grip_times_speed_n_m_s", "manipulation_time_s",
                 "lift_times_time_m_s", "closing_speed_m_s")
#: Per output (in :data:`OUTPUTS` order), the features it is regressed on.
USED: tuple[tuple[str, ...], ...] = (
    ("target_grip_n", "closing_speed_m_s"), ("target_grip_n", "closing_speed_m_s"),
    ("grip_times_speed_n_m_s", "closing_speed_m_s"), ("target_grip_n", "closing_speed_m_s"),
    ("manipulation_time_s", "lift_times_time_m_s"), ("manipulation_time_s",))
_COLLAPSE = 1.1  # the study's collapse margin (haptic_codegen.runtime.team.experiments.study_trial)
_LOOP = LoopConfig(feedback=FeedbackType.NF, parameters=SubjectParameters(0.25, 1.0, 1e-3,
                                                                           0.08, 0.1))


@dataclass(frozen=True)
class TrialFeatures:
    """What the measure model needs from one trial's operator (SI units).

    Attributes:
        x: (5,) the features of :data:`FEATURE_NAMES`.
        connected: The closure the grip needs exceeds the hand's opening (fingers touch).
        occlusion_rate_hz: The subject's occlusion onsets per marker and second [1/s].
    """

    x: np.ndarray
    connected: bool
    occlusion_rate_hz: float


def _operator_seed(trial_seed: int) -> int:
    """The operator's seed inside the teleoperation loop of a trial seeded ``trial_seed``."""
    return int(np.random.SeedSequence(trial_seed).generate_state(5)[0] % (2**31))


def trial_features(parameters: SubjectParameters, group: str, trial: int, seed: int,
                   config: OperatorConfig | None = None) -> TrialFeatures:
    """The features of one trial (module docstring), from its operator.

    Args:
        parameters: The subject.
        group: "NF", "DF", "CF" or "BF".
        trial: Trial index k >= 0.
        seed: The trial's seed (:meth:`~haptic_codegen.runtime.study.runner.StudyConfig.specs`).
        config: The operator's task (default: the study's, stiffness of TRIAL_BASE).

    Returns:
        The trial's features.
    """
    if config is None:
        config = OperatorConfig(relative_stiffness_n_per_m=TRIAL_BASE.relative.stiffness_n_per_m)
    operator = Operator(parameters, FeedbackType[group], trial, _operator_seed(seed), config)
    k, band = config.relative_stiffness_n_per_m, config.radius_dead_band_m_s
    speed = operator.closing_speed_m_s
    if group == "CF":
        target = config.constant_cue_n + k * config.radius_scale * max(
            speed - 2.0 * band, 0.0) * operator.reaction_s
    else:
        target = operator.goal_grip_n
    needed = (operator.planned_closure_m if group == "NF" else
              (2.0 * config.pad_gap_m + target / k) / operator.transmission)
    # the study flags a measured radius within 10 % of the fingers-touching one
    connected = operator.initial_aperture_m - needed <= _COLLAPSE * config.min_aperture_m
    lift = parameters.lift_m if parameters.lift_m is not None else config.lift_m
    moves = (lift, float(np.linalg.norm(config.transport_m)), lift)
    manipulation = sum(max(d / parameters.speed_mps, config.min_move_s) for d in moves)
    x = np.array([target, target * parameters.speed_mps, manipulation, lift * manipulation,
                  speed])
    return TrialFeatures(x, bool(connected), parameters.occlusion_rate_hz)


def lost_tracking_probability(occlusion_rate_hz: float, duration_s: float,
                              mocap: MocapConfig | None = None,
                              hold: HoldConfig | None = None) -> float:
    """P(at least one occlusion outlasts the hold timeout within a trial) [-].

    Onsets per marker are Poisson at ``occlusion_rate_hz`` (plus the system's own dropout
    rate); a dropout lasts a geometric number of frames (end probability period / mean
    duration per frame, :class:`~haptic_codegen.runtime.team.operator.mocap.MotionCapture`); the
    policy stops once the held value is older than the timeout, i.e. after m = ceil((timeout -
    latency) / period) lost frames: P(long) = (1 - period / mean)^(m - 1).

    Args:
        occlusion_rate_hz: The subject's onsets per marker and second [1/s], >= 0.
        duration_s: Trial duration [s] (the capture runs from t = 0), >= 0.
        mocap: The capture (markers, rate, latency, mean dropout length).
        hold: The hold-then-stop policy (timeout).
    """
    mocap = mocap or _LOOP.mocap
    hold = hold or _LOOP.hold
    period = mocap.period_s
    frames = max(math.ceil((hold.timeout_s - mocap.latency_s) / period - 1e-9), 1)
    long = (1.0 - min(period / mocap.dropout_mean_duration_s, 1.0)) ** (frames - 1)
    rate = (occlusion_rate_hz + mocap.dropout_rate_hz) * len(mocap.marker_names)
    return 1.0 - math.exp(-rate * long * max(duration_s, 0.0))


@dataclass(frozen=True)
class MeasureModel:
    """The fitted measure-level model (module docstring).

    Attributes:
        outputs: The modelled columns (:data:`OUTPUTS`).
        groups: The groups, in the order of the intercepts.
        coefficients: (len(outputs), 6): the intercept, then the slopes of
            :data:`FEATURE_NAMES` (0 where :data:`USED` leaves a feature out).
        subject_std: (len(outputs),) between-subject residual standard deviation.
        trial_std: (len(outputs),) within-subject residual standard deviation.
        r_squared: (len(outputs),) on the bank's valid trials.
        bank_trials: Valid physical trials the model was fitted on.
        connected_agreement: Fraction of the bank's trials whose connected-fingers flag the
            feature model predicts correctly.
    """

    outputs: tuple[str, ...]
    groups: tuple[str, ...]
    coefficients: np.ndarray
    subject_std: np.ndarray
    trial_std: np.ndarray
    r_squared: np.ndarray
    bank_trials: int
    connected_agreement: float

    def mean(self, group: str, features: np.ndarray) -> np.ndarray:
        """Expected outputs (len(outputs),) of a trial of ``group`` with ``features``."""
        result: np.ndarray = self.coefficients @ np.concatenate([[1.0], features])
        return result

    def validation(self) -> dict[str, object]:
        """The model's check against the bank: R^2 and residual spreads per output."""
        return {"bank_trials": self.bank_trials,
                "connected_agreement": self.connected_agreement,
                "outputs": {name: {"r_squared": float(self.r_squared[i]),
                                   "subject_std": float(self.subject_std[i]),
                                   "trial_std": float(self.trial_std[i])}
                            for i, name in enumerate(self.outputs)}}

    def as_dict(self) -> dict[str, object]:
        """JSON-serialisable form (``from_dict`` reads it back)."""
        return {"outputs": list(self.outputs), "groups": list(self.groups),
                "features": list(FEATURE_NAMES),
                "coefficients": self.coefficients.tolist(),
                "subject_std": self.subject_std.tolist(), "trial_std": self.trial_std.tolist(),
                "r_squared": self.r_squared.tolist(), "bank_trials": self.bank_trials,
                "connected_agreement": self.connected_agreement}

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> MeasureModel:
        """The model of :meth:`as_dict`."""
        return cls(tuple(data["outputs"]), tuple(data["groups"]),  # type: ignore[arg-type]
                   np.array(data["coefficients"]), np.array(data["subject_std"]),
                   np.array(data["trial_std"]), np.array(data["r_squared"]),
                   int(data["bank_trials"]),  # type: ignore[call-overload]
                   float(data["connected_agreement"]))  # type: ignore[arg-type]


def _variance_components(residual: np.ndarray, subjects: Sequence[str]) -> tuple[float, float]:
    """(between-subject, within-subject) standard deviations of residuals (random effects)."""
    labels = np.array(subjects)
    names = np.unique(labels)
    within_ss, dof_within, means, sizes = 0.0, 0, [], []
    for name in names:
        values = residual[labels == name]
        within_ss += float(np.sum((values - values.mean()) ** 2))
        dof_within += values.size - 1
        means.append(values.mean())
        sizes.append(values.size)
    msw = within_ss / max(dof_within, 1)
    sizes_arr, means_arr = np.array(sizes, float), np.array(means)
    grand = float(np.sum(sizes_arr * means_arr) / sizes_arr.sum())
    msb = float(np.sum(sizes_arr * (means_arr - grand) ** 2)) / max(names.size - 1, 1)
    n0 = (sizes_arr.sum() - np.sum(sizes_arr**2) / sizes_arr.sum()) / max(names.size - 1, 1)
    between = max((msb - msw) / max(n0, 1.0), 0.0)
    return math.sqrt(between), math.sqrt(msw)


def match_specs(records: Sequence[TrialRecord], specs: Sequence[TrialSpec], bank: str = ""
                ) -> list[tuple[TrialRecord, TrialSpec, str]]:
    """(record, its spec, subject label) of one bank: the input of :func:`fit_measure_model`.

    Raises:
        ConfigurationError: a record without a spec.
    """
    by_key = {(s.group, s.subject, s.trial): s for s in specs}
    matched = []
    for record in records:
        spec = by_key.get((record.group, record.subject, record.trial))
        if spec is None:
            raise ConfigurationError("specs", (record.group, record.subject, record.trial),
                                     "a spec for every record of the bank")
        matched.append((record, spec, f"{bank}{record.group}-{record.subject}"))
    return matched


def fit_measure_model(trials: Sequence[tuple[TrialRecord, TrialSpec, str]],
                      groups: tuple[str, ...] = GROUPS) -> MeasureModel:
    """Fit the measure model to a bank of physical trials (module docstring).

    Args:
        trials: (record, spec, subject label) per physical trial (:func:`match_specs`; the
            records of ``trials.csv`` of one or more ``study run`` folders).
        groups: The groups of the bank.

    Returns:
        The fitted model.

    Raises:
        ConfigurationError: fewer valid trials than coefficients.
    """
    rows, targets, subjects, agree = [], [], [], []
    for record, spec, label in trials:
        features = trial_features(spec.parameters, spec.group, spec.trial, spec.seed)
        agree.append(features.connected == (record.excluded == "closed_before_lifting"))
        values = [getattr(record, column) for column in OUTPUTS]
        if record.excluded or not all(math.isfinite(v) for v in values):
            continue
        rows.append(np.concatenate([[1.0], features.x]))
        targets.append(values)
        subjects.append(label)
    design_matrix, y = np.array(rows), np.array(targets)
    if len(rows) < 10:
        raise ConfigurationError("records", len(rows), ">= 10 valid trials in the bank")
    coefficients = np.zeros((len(OUTPUTS), 1 + len(FEATURE_NAMES)))
    residual = np.empty_like(y)
    for i, used in enumerate(USED):
        columns = [0, *(1 + FEATURE_NAMES.index(name) for name in used)]
        solution, *_ = np.linalg.lstsq(design_matrix[:, columns], y[:, i], rcond=None)
        coefficients[i, columns] = solution
        residual[:, i] = y[:, i] - design_matrix[:, columns] @ solution
    spreads = [_variance_components(residual[:, i], subjects) for i in range(y.shape[1])]
    total = np.sum((y - y.mean(axis=0)) ** 2, axis=0)
    r_squared = 1.0 - np.sum(residual**2, axis=0) / np.where(total > 0, total, 1.0)
    return MeasureModel(OUTPUTS, groups, coefficients,
                        np.array([s[0] for s in spreads]), np.array([s[1] for s in spreads]),
                        r_squared, len(rows), float(np.mean(agree)))
