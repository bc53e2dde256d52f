"""A simulated human operator for paper T's pick-and-place (section V-B (iv), V-C).

See docs/experiments.md#paper-t.

The operator wears two thimbles (thumb, index) tracked by the motion capture and commands the
team through the virtual object (:mod:`haptic_codegen.runtime.team.operator.command_mapping`):
the centre of the fingertips moves the box (v_c^d), the aperture A = |p_index - p_thumb| closes
and opens the grasp (v_r^d; d/dt(p_1 - p_2) = s_r dA/dt along the grip axis). :class:`Operator`
produces the TRUE fingertip positions over time, phase by phase (:class:`Phase`):

1. REACH: the hand moves (minimum jerk) from its rest to the virtual object, the fingers
   open to the trial's initial aperture A_0; the teleoperation engages at its end;
2. CLOSE: the fingers close, how depends on the rendered cue (section V-C):

   * NF: no force cue; the operator closes at its closing speed to a fixed internal target
     aperture A_0 - dA, dA = (2 g + F_goal / k) / (s_r (1 - 2 b / v)) (the visually
     estimated pad gaps g, with an error, plus the squeeze its internal model links to the
     goal grip F_goal; b the mapping's radius dead band and v the closing speed: the
     operator's trained model of how much of its closure reaches the robots);
   * DF: the grip follows the felt thimble force: the closing rate is
     grip_gain x gain x (f_felt* - f_felt(t - reaction)) (a delayed proportional reflex,
     opening too), its magnitude at least ``reflex_min_rate_m_s`` (a human pushes past the
     mapping's dead band) and at most the closing speed, zero within the tolerance; it stops
     when the felt force has stayed near f_felt* (the goal grip as rendered,
     ``felt_share`` s_h F_goal: 1 per finger with the default reading of paper T eq. 23,
     1/2 with the printed 1/M, docs/deviations.md) for ``settle_s``;
   * CF: closes at the closing speed until the cue (20 N, rendered s_h 20 N) is felt, then
     stops after the reaction time (the fingers keep closing during it);
   * BF: the cue (7 N) only signals contact; after it is felt (+ reaction time) the
     operator adds the NF internal squeeze for the rest of the goal grip;

   a finger aperture cannot go below ``min_aperture_m`` (thumb and index touching: the
   "connected fingers" of the paper's exclusions);
3. HOLD: keeps the aperture for ``hold_s``; 4. LIFT up by ``lift_m``; 5. TRANSPORT by
   ``transport_m``, turning the hand by ``place_yaw_rad`` about the vertical through the
   virtual object's centre on the same minimum-jerk profile (the rotated pick-and-place;
   0 = paper T's task); 6. PLACE down by ``lift_m`` (each a minimum-jerk path of duration
   max(distance / speed, ``min_move_s``) at the preferred speed); 7. SETTLE; 8. RELEASE:
   the fingers open by ``release_m`` (minimum jerk); 9. DONE.

Human variability (seeded): motor noise is a smooth tremor-like drift (a sum of sinusoids at
0.2-1.0 Hz with random phases, standard deviation ``motor_noise_m`` per hand axis and a
quarter of it on the aperture; white noise at the sample rate would make the 100 Hz velocity
of the command mapping meaningless); per trial, A_0, the visual gap estimate (NF, BF), the
goal-grip excess and the reaction time are drawn around the subject's values.

Grip-load coupling and safety-margin adaptation (docs/models.md#operator): the goal grip is
the load reference times one plus a safety margin, F_goal = F_safe (1 + m_k), the form of the
grip-load coupling of precision lifting (Westling and Johansson 1984, "Factors influencing the
force control during precision grip", Exp. Brain Res. 53:277-284: grip = slip force plus a
safety margin). The margin adapts across trials k = 0, 1, ... from what the hand is told about
the force (Johansson and Westling 1984, "Roles of glabrous skin receptors and sensorimotor
memory in automatic control of precision grip...", Exp. Brain Res. 56:550-564: with the
fingertips anaesthetised the margin is larger and no longer adapts):

* DF (the force itself is felt): m_k = m_inf + (m_0 - m_inf) (1 - learning_rate)^k, an
  exponential approach to the subject's asymptote (``safety_margin_final``);
* CF: the cue ends the closure, and the operator's approach speed to it changes with
  practice, speed x (f_cf + (1 - f_cf) (1 - learning_rate)^k), f_cf = ``cf_approach_final``
  (< 1: a cautious approach, > 1: a confident one);
* NF, BF (no force information): m_k = m_nf + drift k: nothing tells the operator that the
  grip is more than enough, so the margin creeps up (paper T Fig. 13: their maximum force
  keeps rising).

Exclusions arise from the model (paper T section V-C "Data analysis"): a subject who opens
the hand little (``initial_aperture_m``) and needs a large closure for its grip connects the
fingers (``fingers_connected``) before the lift; a subject's markers are occluded at
``occlusion_rate_hz`` (the motion capture's random dropouts, set per subject by the
teleoperation loop), and a dropout longer than the hold timeout stops the commanding.

ASSUMPTIONS (none of these are in the paper): every number of :class:`OperatorConfig` and
:class:`SubjectParameters`, the form of the DF reflex, the margin dynamics above, the
operator's knowledge of k and s_r (its internal model after the training trials), the noise
model.
"""

from __future__ import annotations

import math
from collections import deque
from enum import IntEnum

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.team.haptics.feedback_config import FeedbackType
from haptic_codegen.runtime.team.operator.mocap import HandPose
from haptic_codegen.runtime.team.operator.subject import OperatorConfig, SubjectParameters

__all__ = ["Operator", "Phase", "minimum_jerk"]


class Phase(IntEnum):
    """Phases of the pick-and-place, in their order."""

    REACH = 0
    CLOSE = 1
    HOLD = 2
    LIFT = 3
    TRANSPORT = 4
    PLACE = 5
    SETTLE = 6
    RELEASE = 7
    DONE = 8


def minimum_jerk(fraction: float) -> float:
    """Minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau clipped to [0, 1]."""
    tau = min(max(fraction, 0.0), 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)


def _given(value: float | None, default: float) -> float:
    """``value`` unless None, else ``default``."""
    return default if value is None else value


class _Tremor:
    """Smooth noise: a sum of sinusoids at 0.2-1.0 Hz with unit total standard deviation."""

    def __init__(self, rng: np.random.Generator, channels: int, components: int = 3) -> None:
        self.frequency = rng.uniform(0.2, 1.0, (components, channels))  # [Hz]
        self.phase = rng.uniform(0.0, 2.0 * math.pi, (components, channels))
        self.amplitude = math.sqrt(2.0 / components)  # each sinusoid has variance a^2 / 2

    def __call__(self, time_s: float) -> np.ndarray:
        """Noise (channels,) at ``time_s`` [s], unit standard deviation per channel."""
        value: np.ndarray = self.amplitude * np.sin(
            2.0 * math.pi * self.frequency * time_s + self.phase).sum(axis=0)
        return value


class Operator:
    """The simulated operator (module docstring): true fingertips over time.

    Call :meth:`step` at a fixed rate (e.g. the 1 kHz control loop) with the force felt on
    the index thimble; read :attr:`phase` and :attr:`phase_times`.

    Args:
        parameters: The subject (reaction time [s], grip gain, motor noise [m], preferred
            speed [m/s], learning rate).
        feedback: The group's feedback type.
        trial: Trial index k (0-based), for the learning.
        seed: Seed of the trial's variability and noise.
        config: The task and motor model.

    Attributes:
        phase: The current phase.
        phase_times: Phase -> start time [s] (phases reached so far).
        aperture_m: Current true aperture A [m].
        goal_grip_n: F_goal of this trial [N] (NF, DF, BF; CF aims at the cue).
        fingers_connected: The aperture reached ``min_aperture_m`` while closing.
        yaw_rad: The hand's turn about world z [rad] (``place_yaw_rad`` after TRANSPORT).
        hand: The TRUE hand-back pose (p_b, R_b) at the latest :meth:`step`.
        transmission: Relative closure per aperture closure, s_r (1 - 2 b / v) [-].
    """

    def __init__(self, parameters: SubjectParameters, feedback: FeedbackType, trial: int,
                 seed: int, config: OperatorConfig | None = None) -> None:
        if isinstance(trial, bool) or not isinstance(trial, int) or trial < 0:
            raise ConfigurationError("trial", trial, "an integer >= 0")
        self.config = config = config if config is not None else OperatorConfig()
        self.parameters = parameters
        self.feedback = feedback
        rng = np.random.default_rng(seed)
        self._tremor = _Tremor(rng, 4)
        retention = (1.0 - parameters.learning_rate) ** trial
        excess = parameters.safety_margin(feedback, trial)
        excess = max(excess + rng.normal(0.0, config.excess_std), 0.0)
        self.goal_grip_n = config.safe_grip_n * (1.0 + excess)
        self.reaction_s = parameters.reaction_time_s * float(np.clip(rng.normal(1.0, 0.1),
                                                                     0.7, 1.3))
        aperture = _given(parameters.initial_aperture_m, config.initial_aperture_m)
        self.initial_aperture_m = max(aperture + rng.normal(
            0.0, config.aperture_std_m), config.min_aperture_m + 0.01)
        gap_estimate = max(config.pad_gap_m + rng.normal(0.0, config.gap_estimate_std_m), 0.0)
        final = parameters.cf_approach_final
        speed = _given(parameters.closing_speed_m_s, config.closing_speed_m_s)
        self.closing_speed_m_s = speed * (
            final + (1.0 - final) * retention if feedback is FeedbackType.CF else 1.0)
        self._lift_m = _given(parameters.lift_m, config.lift_m)
        # relative closure per aperture closure at the closing speed: s_r (1 - 2 band / speed)
        # (the mapping's dead band eats 2 band of dA/dt), the operator's trained internal model
        k = config.relative_stiffness_n_per_m
        transmission = config.radius_scale * max(
            1.0 - 2.0 * config.radius_dead_band_m_s / self.closing_speed_m_s, 0.1)
        self._nf_closure_m = (2.0 * gap_estimate + self.goal_grip_n / k) / transmission
        self.transmission = transmission
        self._bf_extra_m = max(self.goal_grip_n - config.binary_cue_n, 0.0) / (k * transmission)
        # DF: the goal grip as the mapping renders it on one finger (paper T eq. 23)
        self.felt_target_n = config.felt_share * config.force_scale * self.goal_grip_n
        self._speed = parameters.speed_mps
        self.phase = Phase.REACH
        self.phase_times: dict[Phase, float] = {Phase.REACH: 0.0}
        self.aperture_m = config.min_aperture_m + 0.5 * (self.initial_aperture_m
                                                          - config.min_aperture_m)
        self._aperture_start = self.aperture_m
        self._centre_start = np.array(config.start_m) - np.array(config.reach_m)
        self._centre = self._centre_start.copy()
        self._phase_start_s = 0.0
        self._felt: deque[tuple[float, float]] = deque()
        self._last_perceived = 0.0
        self._cue_aperture_m = math.nan
        self._cue_felt_s = math.inf
        self._settled_since_s = math.inf
        self._time_s = 0.0
        self.fingers_connected = False
        #: Hand yaw about world z [rad] (the rotated pick-and-place), and the hand pose.
        self.yaw_rad = 0.0
        self.hand = HandPose(self._centre.copy(), np.eye(3))

    @property
    def planned_closure_m(self) -> float:
        """NF: the aperture closure [m] the operator's internal model plans (module docstring)."""
        return self._nf_closure_m

    @property
    def engaged(self) -> bool:
        """The reach is over: the teleoperation commands the team."""
        return self.phase > Phase.REACH

    @property
    def centre_m(self) -> np.ndarray:
        """True virtual-object centre (3,) [m], world, without the tremor."""
        return self._centre.copy()

    def _enter(self, phase: Phase, time_s: float) -> None:
        self.phase = phase
        self.phase_times[phase] = time_s
        self._phase_start_s = time_s
        self._centre_start = self._centre.copy()
        self._aperture_start = self.aperture_m

    def _perceived(self, time_s: float, felt_n: float) -> float:
        """The felt force of ``reaction_s`` ago [N] (the delayed perception)."""
        self._felt.append((time_s, felt_n))
        while self._felt and self._felt[0][0] <= time_s - self.reaction_s:
            self._last_perceived = self._felt.popleft()[1]
        return self._last_perceived

    def _move_s(self, distance_m: float) -> float:
        return max(distance_m / self._speed, self.config.min_move_s)

    def step(self, time_s: float, felt_force_n: float) -> np.ndarray:
        """Advance to ``time_s`` [s] with the force felt on the pad; return the fingertips.

        Args:
            time_s: Time [s], increasing, a fixed step after the previous call.
            felt_force_n: Normal force the thimble platform renders on the pad [N].

        Returns:
            (2, 3) TRUE positions of the thumb and index fingertips, world [m] (thumb at
            -y of the centre, index at +y: the grasp axis of the robots).
        """
        config = self.config
        dt = max(time_s - self._time_s, 0.0)
        self._time_s = time_s
        perceived = self._perceived(time_s, felt_force_n)
        elapsed = time_s - self._phase_start_s
        phase = self.phase
        if phase is Phase.REACH:
            fraction = minimum_jerk(elapsed / config.reach_s)
            self._centre = (np.array(config.start_m) - np.array(config.reach_m)
                            + fraction * np.array(config.reach_m))
            self.aperture_m = self._aperture_start + fraction * (
                self.initial_aperture_m - self._aperture_start)
            if elapsed >= config.reach_s:
                self._enter(Phase.CLOSE, time_s)
        elif phase is Phase.CLOSE:
            self._close(time_s, elapsed, dt, perceived)
        elif phase is Phase.HOLD:
            if elapsed >= config.hold_s:
                self._enter(Phase.LIFT, time_s)
        elif phase in (Phase.LIFT, Phase.TRANSPORT, Phase.PLACE):
            offset = {Phase.LIFT: np.array([0.0, 0.0, self._lift_m]),
                      Phase.TRANSPORT: np.array(config.transport_m),
                      Phase.PLACE: np.array([0.0, 0.0, -self._lift_m])}[phase]
            duration = self._move_s(float(np.linalg.norm(offset)))
            self._centre = self._centre_start + minimum_jerk(elapsed / duration) * offset
            if phase is Phase.TRANSPORT and config.place_yaw_rad != 0.0:
                self.yaw_rad = config.place_yaw_rad * minimum_jerk(elapsed / duration)
            if elapsed >= duration:
                self._enter(Phase(phase + 1), time_s)
        elif phase is Phase.SETTLE:
            if elapsed >= config.settle_after_place_s:
                self._enter(Phase.RELEASE, time_s)
        elif phase is Phase.RELEASE:
            self.aperture_m = self._aperture_start + config.release_m * minimum_jerk(
                elapsed / config.release_s)
            if elapsed >= config.release_s:
                self._enter(Phase.DONE, time_s)
        return self._fingertips(time_s)

    def _close(self, time_s: float, elapsed: float, dt: float, perceived: float) -> None:
        """The CLOSE phase by feedback type (module docstring)."""
        config, kind = self.config, self.feedback
        rate = self.closing_speed_m_s  # closing rate -dA/dt [m/s]
        done = False
        if kind is FeedbackType.NF:
            done = self._aperture_start - self.aperture_m >= self._nf_closure_m
        elif kind is FeedbackType.DF:
            error = self.felt_target_n - perceived
            if abs(error) <= config.settle_tolerance_n:
                self._settled_since_s = min(self._settled_since_s, time_s)
                rate = 0.0
            else:
                self._settled_since_s = math.inf
                magnitude = max(self.parameters.grip_gain * config.reflex_gain_m_s_per_n
                                * abs(error), config.reflex_min_rate_m_s)
                rate = math.copysign(min(magnitude, rate), error)
            done = time_s - self._settled_since_s >= config.settle_s
        else:
            if math.isinf(self._cue_felt_s) and perceived >= config.cue_detection_n:
                self._cue_felt_s = time_s  # perceived: already reaction_s after the cue
                self._cue_aperture_m = self.aperture_m
            if kind is FeedbackType.CF:
                done = math.isfinite(self._cue_felt_s)
            elif math.isfinite(self._cue_felt_s):
                done = self._cue_aperture_m - self.aperture_m >= self._bf_extra_m
        if not done:
            self.aperture_m -= rate * dt
        if self.aperture_m <= config.min_aperture_m:
            self.aperture_m = config.min_aperture_m
            self.fingers_connected = True
        if done or elapsed >= config.max_close_s or (
                self.fingers_connected and kind is not FeedbackType.DF):
            self._enter(Phase.HOLD, time_s)

    def _fingertips(self, time_s: float) -> np.ndarray:
        noise = self.parameters.motor_noise_m * self._tremor(time_s)
        centre = self._centre + noise[:3]
        aperture = max(self.aperture_m + 0.25 * noise[3], 0.5 * self.config.min_aperture_m)
        half = np.array([0.0, 0.5 * aperture, 0.0])
        if self.yaw_rad != 0.0:
            c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
            rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            half = rotation @ half
        else:
            rotation = np.eye(3)
        self.hand = HandPose(centre + rotation @ np.array(self.config.hand_back_offset_m),
                             rotation)
        return np.stack([centre - half, centre + half])
