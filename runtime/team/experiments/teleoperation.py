"""The teleoperation loop of paper T: the operator, the robot team and the thimbles, closed.

See docs/experiments.md#paper-t.

Per control tick of the team (1 kHz, paper T section V-A), with the operator side at its own
rates, :func:`run_loop` runs six named steps, each returning a typed result to the next:

1. operator (:meth:`Teleoperation.sense`): the true fingertips
   (:mod:`haptic_codegen.runtime.team.operator.human`, reacting to the force felt on the index
   pad) -> MotionCapture (100 Hz, latency, noise, dropouts) -> HoldThenStop
   (docs/hardware.md#safety): an :class:`OperatorSample`;
2. command (:meth:`Teleoperation.command`): CommandMapping (paper T eqs. 16-20: v_c^d, v_r^d,
   held between frames) -> a :class:`CommandState`;
3. team tick (:meth:`TeamSimulation.tick`, arms and box; its ``config.command`` reads the
   held references) -> a :class:`~haptic_codegen.runtime.team.tick_result.TickResult`;
4. feedback (:meth:`Teleoperation.feedback`, at the link's 100 Hz: one packet slot per
   10 ms, computing it at 1 kHz would only be discarded by the link): the tick's wrenches ->
   :class:`~haptic_codegen.runtime.team.haptics.feedback_chain.ThimbleFeedback` (paper T eqs.
   21-24, the group's type; the study renders the relative part only, section V-C; QP
   allocator; platform poses over the links) -> a :class:`HapticState`;
5. thimbles (:meth:`Teleoperation.thimbles`): the devices step (servos, pad) -> the force
   rendered on the index pad, which the operator feels at the next tick;
6. logging (:meth:`Teleoperation.record`): the tick's and the operator side's columns.

The teleoperation engages at the end of the operator's reach (a clutch: commanding during
the reach would move the empty pads); the motion capture and the hold-then-stop policy run
from t = 0.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError, DomainError, NonFiniteInputError
from haptic_codegen.runtime.core.faults import FaultSchedule
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import timing_metrics
from haptic_codegen.runtime.team.haptics.allocator import Allocator, AllocatorConfig
from haptic_codegen.runtime.team.haptics.feedback_chain import ThimbleFeedback
from haptic_codegen.runtime.team.haptics.feedback_config import (
    FeedbackMappingConfig,
    FeedbackType,
    InternalShare,
)
from haptic_codegen.runtime.team.haptics.feedback_mapping import FeedbackMapping
from haptic_codegen.runtime.team.haptics.thimble import ThimbleDevice
from haptic_codegen.runtime.team.haptics.virtual_object import normals_from_positions
from haptic_codegen.runtime.team.haptics.wireless_link import LinkConfig, WirelessLink
from haptic_codegen.runtime.team.operator.command_mapping import (
    CommandMapping,
    CommandMappingConfig,
)
from haptic_codegen.runtime.team.operator.dropout import HeldFrame, HoldConfig, HoldThenStop
from haptic_codegen.runtime.team.operator.human import Operator, Phase
from haptic_codegen.runtime.team.operator.mocap import MocapConfig, MotionCapture
from haptic_codegen.runtime.team.operator.subject import OperatorConfig, SubjectParameters
from haptic_codegen.runtime.team.simulation import (
    SafeStopError,
    TeamSimulation,
    TeamSimulationConfig,
)
from haptic_codegen.runtime.team.team_log import new_team_log, record_tick
from haptic_codegen.runtime.team.tick_result import TickResult

__all__ = ["REFERENCE_SUBJECT", "CommandState", "HapticState", "LoopConfig", "LoopResult",
           "OperatorSample", "Progress", "Teleoperation", "run_loop"]

#: A reference subject (the centre of
#: :func:`haptic_codegen.runtime.study.runner.subject_parameters`).
REFERENCE_SUBJECT = SubjectParameters(reaction_time_s=0.25, grip_gain=1.0,
                                      motor_noise_m=1.5e-3, speed_mps=0.08, learning_rate=0.2)
#: A progress callback progress(done_ticks, max_ticks), or None.
Progress = Callable[[int, int], None] | None
#: The operator side's log columns: name, SI unit, width.
_OPERATOR_COLUMNS = (("operator_phase", "1", 1), ("aperture", "m", 1),
                     ("virtual_object_radius", "m", 1), ("commanding", "1", 1),
                     ("thimble_force_index", "N", 1), ("thimble_force_desired_index", "N", 1),
                     ("fingertips", "m", 6), ("grip_force", "N", 1), ("hand_yaw", "rad", 1),
                     ("box_yaw", "rad", 1))
_SETTLE_S = 0.2  # [s] unlogged settling of the team before t = 0


@dataclass(frozen=True)
class LoopConfig:
    """One run of the teleoperation loop (SI units; ASSUMED values marked in the modules).

    Attributes:
        feedback: The feedback type rendered on the thimbles.
        parameters: The simulated subject.
        trial: Trial index (learning), 0-based.
        seed: Seed of the operator, the motion capture, the link and the torque noise.
        base: Arms, gains, contacts, period and plant step of the team (its command, box
            placement and durations are set here).
        max_duration_s: Longest logged run [s]; the run ends ``tail_s`` after the operator's
            DONE phase.
        tail_s: Logged time after DONE [s].
        mocap: Motion capture (its seed is replaced by one derived from ``seed``).
        mocap_faults: Scheduled marker dropouts (e.g. a dropout longer than the timeout).
        link_faults: Scheduled outages of every thimble's wireless link (``DROPOUT``), or
            None.
        hold: The hold-then-stop policy (100 ms timeout, docs/hardware.md#safety).
        mapping: The command mapping (s_r = 2: ASSUMED, see the operator's radius_scale).
        link: The wireless link to each thimble (its seed derived from ``seed``).
        include_external: Render paper T eq. 22's external part too (False: the study's
            relative feedback only, paper T section V-C).
        operator: The task and motor model of the operator.
        thimble_every: Control ticks per thimble-device step (1: the device at 1 kHz).
        internal_share: Paper T eq. 23's share of the grip per finger (default: the force
            its own pad carries; ``LITERAL``: the printed 1/M); the operator's felt DF
            target follows it (docs/deviations.md).
    """

    feedback: FeedbackType = FeedbackType.DF
    parameters: SubjectParameters = REFERENCE_SUBJECT
    trial: int = 0
    seed: int = 0
    base: TeamSimulationConfig = field(default_factory=lambda: TeamSimulationConfig(1.0))
    max_duration_s: float = 10.0
    tail_s: float = 0.3
    mocap: MocapConfig = field(default_factory=MocapConfig)
    mocap_faults: FaultSchedule | None = None
    link_faults: FaultSchedule | None = None
    hold: HoldConfig = field(default_factory=HoldConfig)
    mapping: CommandMappingConfig = field(
        default_factory=lambda: CommandMappingConfig(radius_scale=2.0))
    link: LinkConfig = field(default_factory=LinkConfig)
    include_external: bool = False
    operator: OperatorConfig = field(default_factory=OperatorConfig)
    thimble_every: int = 1
    internal_share: InternalShare = InternalShare.PER_PAD

    def __post_init__(self) -> None:
        """Reject durations and rates that cannot run, naming the field."""
        for name in ("max_duration_s", "tail_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite time > 0 s")
        if not (isinstance(self.thimble_every, int) and self.thimble_every >= 1):
            raise ConfigurationError("thimble_every", self.thimble_every, "an integer >= 1")
        if self.mapping.radius_scale != self.operator.radius_scale:
            raise ConfigurationError("operator.radius_scale", self.operator.radius_scale,
                                     f"the mapping's s_r = {self.mapping.radius_scale}")


@dataclass(frozen=True)
class LoopResult:
    """The run's log (team columns and the operator-side columns), events and faults.

    Attributes:
        log: One row per control tick (the team's columns, see
            :mod:`haptic_codegen.runtime.team.team_log`, and ``operator_phase`` [1],
            ``aperture`` [m], ``virtual_object_radius`` [m], ``commanding`` [1],
            ``thimble_force_index`` [N], ``thimble_force_desired_index`` [N], ``fingertips``
            [m] (6), ``grip_force`` [N] (the squeeze, positive)).
        phase_times: Phase name -> start time [s] (the phases reached).
        fault_counts: mocap_holds, mocap_stops, mocap_dropouts, link_losses (both thimbles),
            link_packets_lost, allocator_fallbacks, thimble_saturations, object_drop,
            torque_limit, joint_limit, pad_slip_ticks, diverged.
        fingers_connected: The operator's aperture reached its minimum while closing.
        goal_grip_n: The operator's goal grip F_goal [N].
        stopped_early: The team simulation diverged (a non-finite state).
        simulated_s: Simulated time [s] (the team's settling included).
        wall_time_s: Wall time of :func:`run_loop` [s] (set-up included).
    """

    log: RunLog
    phase_times: dict[str, float]
    fault_counts: dict[str, int]
    fingers_connected: bool
    goal_grip_n: float
    stopped_early: bool
    simulated_s: float = 0.0
    wall_time_s: float = 0.0

    def timing(self) -> dict[str, float]:
        """``simulated_time_s`` [s], ``wall_time_s`` [s], ``real_time_factor`` [1].

        As :func:`~haptic_codegen.runtime.core.results.timing_metrics` returns them.
        """
        return timing_metrics(self.simulated_s, self.wall_time_s)


@dataclass(frozen=True, eq=False)
class OperatorSample:
    """The operator step of one tick.

    Attributes:
        fingertips: (2, 3) true thumb and index fingertip positions [m], world.
        frames: The hold-then-stop policy's view after each motion-capture frame delivered
            in this tick (often none: the capture runs at 100 Hz).
    """

    fingertips: np.ndarray
    frames: tuple[HeldFrame, ...]


@dataclass(frozen=True, eq=False)
class CommandState:
    """What the command step holds between ticks.

    Attributes:
        held_positions: (2, 3) the latest all-finite fingertip positions of the policy [m],
            or None before the first (the feedback waits for them).
        commanding: 1 while the policy commands, 0 stopped [1].
        radius_m: Virtual-object radius r_vo of the latest mapped frame [m] (NaN before).
    """

    held_positions: np.ndarray | None = None
    commanding: float = 0.0
    radius_m: float = math.nan


@dataclass(frozen=True, eq=False)
class HapticState:
    """The thimble side between ticks.

    Attributes:
        normals: (2, 3) outward contact normals n_i of the robots (paper T eq. 20), refreshed
            with the feedback (100 Hz).
        desired_index_n: Allocated normal force F*_z of the index thimble [N].
        felt_n: Normal force the index thimble renders on the pad [N].
    """

    normals: np.ndarray
    desired_index_n: float = 0.0
    felt_n: float = 0.0


class _HeldCommand:
    """The latest (v_c^d, v_r^d), zero-order held between motion-capture frames."""

    def __init__(self) -> None:
        self.cooperative = np.zeros(6)
        self.relative = np.zeros(6)

    def __call__(self, _time: float) -> tuple[np.ndarray, np.ndarray]:
        return self.cooperative, self.relative


def _seeds(seed: int) -> list[int]:
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(5) % (2**31)]


class Teleoperation:
    """The components of one run and the steps of the module docstring.

    Args:
        config: The run.
    """

    def __init__(self, config: LoopConfig) -> None:
        self.config = config
        seeds = _seeds(config.seed)
        op_config = replace(config.operator, pad_gap_m=config.operator.pad_gap_m,
                            relative_stiffness_n_per_m=config.base.relative.stiffness_n_per_m,
                            felt_share=(1.0 if config.internal_share is InternalShare.PER_PAD
                                        else 0.5))
        self.operator = Operator(config.parameters, config.feedback, config.trial, seeds[0],
                                 op_config)
        self._command = _HeldCommand()
        self.period = config.base.control_period_s
        self.team = TeamSimulation(replace(
            config.base, duration_s=config.max_duration_s, command=self._command,
            box_position_m=(0.0, 0.0, 0.30), pad_gap_m=op_config.pad_gap_m, grip_force_n=0.0,
            held=False, settle_s=_SETTLE_S, seed=seeds[1]))
        # the subject's marker occlusions add to the system's random dropouts (independent)
        dropout_hz = config.mocap.dropout_rate_hz + config.parameters.occlusion_rate_hz
        self.mocap = MotionCapture(replace(config.mocap, seed=seeds[2], dropout_rate_hz=dropout_hz),
                                   config.mocap_faults)
        self.hold = HoldThenStop(self.mocap.markers, config.hold)
        self.mapping = CommandMapping(config.mapping)
        self.devices = [ThimbleDevice(link=WirelessLink(replace(config.link, seed=seeds[3 + i]),
                                                        config.link_faults))
                        for i in range(2)]
        self.haptics = ThimbleFeedback(
            FeedbackMapping(FeedbackMappingConfig(feedback_type=config.feedback,
                                                  include_external=config.include_external,
                                                  internal_share=config.internal_share,
                                                  wrenches_act_on="robot")),
            Allocator(AllocatorConfig(n_thimbles=2)), self.devices)
        self.feedback_every = max(1, round(1.0 / (config.link.rate_hz * self.period)))

    def settle(self) -> None:
        """The team's unlogged ticks before t = 0 (zero commands)."""
        ticks = round(self.team.config.settle_s / self.period)
        for k in range(ticks):
            self.team.tick((k - ticks) * self.period)

    def sense(self, time_s: float, felt_n: float) -> OperatorSample:
        """Step 1: the operator at ``time_s`` [s], felt force ``felt_n`` [N], and the capture."""
        fingertips = self.operator.step(time_s, felt_n)
        frames = tuple(self.hold.update(frame) for frame in self.mocap.step(
            time_s, fingertips, self.operator.hand if self.mocap.config.track_hand else None))
        return OperatorSample(fingertips, frames)

    def command(self, sample: OperatorSample, state: CommandState,
                normals: np.ndarray) -> CommandState:
        """Step 2: map each policy frame to the held references v_c^d, v_r^d (once engaged).

        Args:
            sample: The operator step of this tick.
            state: The command state after the previous tick.
            normals: (2, 3) outward contact normals at the robots, world.

        Returns:
            The command state after this tick.
        """
        held, commanding, radius = state.held_positions, state.commanding, state.radius_m
        for view in sample.frames:
            if np.all(np.isfinite(view.positions)):
                held = np.array(view.positions)
            commanding = float(view.commanding)
            if self.operator.engaged:
                result = self.mapping.follow(view, normals)
                self._command.cooperative = np.array(result.cooperative_twist)
                self._command.relative = np.array(result.relative_twist)
                radius = result.radius_m
        return CommandState(held, commanding, radius)

    def feedback(self, time_s: float, tick: TickResult, fingertips: np.ndarray,
                 state: HapticState) -> HapticState:
        """Step 4: refresh the contact normals and render ``tick``'s wrenches on the thimbles.

        Args:
            time_s: Time of the tick [s].
            tick: The team tick of this control period.
            fingertips: (2, 3) the policy's held fingertip positions [m], world.
            state: The thimble side before this step.

        Returns:
            The new normals and the index thimble's allocated force (the felt force as before).
        """
        positions = self.team.flange_positions()
        forces = self.haptics.render(time_s, tick, positions, self.team.team_inertia(),
                                     fingertips)
        return replace(state, normals=normals_from_positions(positions),
                       desired_index_n=float(forces[1, 2]))

    def thimbles(self, time_s: float, state: HapticState) -> HapticState:
        """Step 5: step both devices to ``time_s`` [s]; the index pad's force is felt."""
        states = [device.step(time_s) for device in self.devices]
        return replace(state, felt_n=states[1].contact_force_n)

    def record(self, log: RunLog, row: int, tick: TickResult, sample: OperatorSample,
               command: CommandState, haptic: HapticState) -> None:
        """Step 6: the team's columns of ``tick`` and the operator side's, into ``row``."""
        record_tick(log, row, tick)
        log["operator_phase"][row] = int(self.operator.phase)
        log["aperture"][row] = self.operator.aperture_m
        log["virtual_object_radius"][row] = command.radius_m
        log["commanding"][row] = command.commanding
        log["thimble_force_index"][row] = haptic.felt_n
        log["thimble_force_desired_index"][row] = haptic.desired_index_n
        log["fingertips"][row] = sample.fingertips.ravel()
        log["grip_force"][row] = tick.grip_force_n
        log["hand_yaw"][row] = self.operator.yaw_rad
        if self.team.box is not None:
            rotation = self.team.box.rotation
            log["box_yaw"][row] = math.atan2(rotation[1, 0], rotation[0, 0])

    def fault_counts(self) -> dict[str, int]:
        """The run's fault counts (see :class:`LoopResult`)."""
        counts = self.team.counts
        return {
            "mocap_holds": self.hold.counts["holds"], "mocap_stops": self.hold.counts["stops"],
            "mocap_dropouts": self.mocap.counts["marker_dropouts"],
            "link_losses": sum(d.counts["link_loss"] for d in self.devices),
            "link_packets_lost": sum(d.link.counts["lost"] + d.link.counts["outage"]
                                     for d in self.devices),
            "allocator_fallbacks": self.haptics.allocator.fallbacks,
            "thimble_saturations": sum(d.counts["command_saturated"] for d in self.devices),
            **{name: int(counts[name]) for name in ("object_drop", "torque_limit",
                                                    "joint_limit", "pad_slip_ticks",
                                                    "diverged", "joint_encoder_nonfinite",
                                                    "servo_divergence")}}


def run_loop(config: LoopConfig, progress: Progress = None) -> LoopResult:
    """Run the teleoperation loop of the module docstring once.

    Args:
        config: The run.
        progress: Called as progress(done_ticks, max_ticks) every 1000 ticks.

    Returns:
        The log, the phase times and the fault counts.
    """
    started = _time.perf_counter()
    loop = Teleoperation(config)
    loop.settle()
    period, ticks = loop.period, round(config.max_duration_s / loop.period)
    log = new_team_log(ticks, 2)
    for name, unit, width in _OPERATOR_COLUMNS:
        log.add(name, unit, width)
    command = CommandState()
    haptic = HapticState(normals_from_positions(loop.team.flange_positions()))
    end_row, stopped_early, done_at = ticks, False, math.inf
    for row in range(ticks):
        time = row * period
        sample = loop.sense(time, haptic.felt_n)
        command = loop.command(sample, command, haptic.normals)
        try:
            tick = loop.team.tick(time)
        except SafeStopError as stop:
            loop.team.counts[stop.kind] += 1
            stopped_early, end_row = True, row
            break
        except (NonFiniteInputError, DomainError, np.linalg.LinAlgError):
            loop.team.counts["diverged"] += 1
            stopped_early, end_row = True, row
            break
        if row % loop.feedback_every == 0 and command.held_positions is not None:
            haptic = loop.feedback(time, tick, command.held_positions, haptic)
        if row % config.thimble_every == 0:
            haptic = loop.thimbles(time, haptic)
        loop.record(log, row, tick, sample, command, haptic)
        if loop.operator.phase is Phase.DONE and math.isinf(done_at):
            done_at = time
        if time >= done_at + config.tail_s:
            end_row = row + 1
            break
        if progress is not None and row % 1000 == 0:
            progress(row, ticks)
    log.truncate(end_row)
    simulated_s = loop.team.config.settle_s + end_row * period
    operator = loop.operator
    log.metadata.update({"experiment": "pick-and-place", "feedback": config.feedback.name,
                         "trial": config.trial, "seed": config.seed,
                         "control_period_s": period, "plant_step_s": config.base.plant_step_s,
                         "goal_grip_n": operator.goal_grip_n})
    return LoopResult(log, {phase.name: t for phase, t in operator.phase_times.items()},
                      loop.fault_counts(), operator.fingers_connected, operator.goal_grip_n,
                      stopped_early, simulated_s, _time.perf_counter() - started)
