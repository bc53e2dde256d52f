"""Experiment (iv) of paper T: pick and place with the operator in the loop.

See docs/experiments.md#paper-t.

The full teleoperation loop, per control tick of the team (1 kHz, paper T section V-A), with
the operator side at its own rates:

    Operator (true fingertips, :mod:`haptic_codegen.runtime.team.operator`)
      -> MotionCapture (100 Hz, latency, noise, dropouts) -> HoldThenStop (docs/hardware.md#safety)
      -> CommandMapping (paper T eqs. 16-20: v_c^d, v_r^d, held between frames)
      -> TeamSimulation.tick (arms, box; its ``config.command`` reads the held references)
      -> estimated wrenches [h_c; h_r] (the tick's log row) -> FeedbackMapping (paper T eqs. 21-24,
         the group's type; the study renders the relative part only, section V-C)
      -> Allocator (QP, docs/models.md#allocator) -> platform poses -> ThimbleDevice (100 Hz link,
      servos,
         pad) -> the force rendered on the index pad -> the operator's grasp reaction.

The feedback chain runs at the link's 100 Hz (one packet slot per 10 ms; computing it at
1 kHz would only be discarded by the link). The per-robot wrenches the feedback mapping takes
are rebuilt from the tick's [h_c; h_r] as h = P_s^-T [h_c; h_r] with the team inertia and the
flange offsets after the tick (the tick's own values are one period older: a difference of
one plant step's motion). The teleoperation engages at the end of the operator's reach (a
clutch: commanding during the reach would move the empty pads); the motion capture and the
hold-then-stop policy run from t = 0.

:func:`pick_and_place` is experiment (iv) (paper: mean |v_c - v_c^d| = [2.54, 9.94, 11]e-4
m/s, Figs. 10-11); :func:`study_trial` runs one trial of the user study and returns the
series its measures need (:mod:`haptic_codegen.runtime.study.trial`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError, DomainError, NonFiniteInputError
from haptic_codegen.generated.native import team
from haptic_codegen.runtime.core.faults import FaultSchedule
from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.team.allocator import Allocator, AllocatorConfig
from haptic_codegen.runtime.team.command_mapping import (
    CommandMapping,
    CommandMappingConfig,
    normals_from_positions,
)
from haptic_codegen.runtime.team.feedback_mapping import (
    FeedbackMapping,
    FeedbackMappingConfig,
    FeedbackType,
    thimble_rotations,
)
from haptic_codegen.runtime.team.mocap import HoldConfig, HoldThenStop, MocapConfig, MotionCapture
from haptic_codegen.runtime.team.operator import Operator, OperatorConfig, Phase, SubjectParameters
from haptic_codegen.runtime.team.simulation import (
    TeamSimulation,
    TeamSimulationConfig,
    new_team_log,
)
from haptic_codegen.runtime.team.thimble_device import (
    LinkConfig,
    ThimbleDevice,
    WirelessLink,
    pose_from_push_direction,
    saturate_pose,
)

__all__ = ["PAPER_COOP_VELOCITY_ERROR_MPS", "LoopConfig", "LoopResult", "TrialSeries",
           "pick_and_place", "run_loop", "save_figures", "study_trial"]

#: Paper T section V-B (iv): mean cooperative velocity errors [x, y, z] [m/s].
PAPER_COOP_VELOCITY_ERROR_MPS = (2.54e-4, 9.94e-4, 11e-4)
#: A reference subject (the centre of
#: :func:`haptic_codegen.runtime.study.runner.subject_parameters`).
REFERENCE_SUBJECT = SubjectParameters(reaction_time_s=0.25, grip_gain=1.0,
                                      motor_noise_m=1.5e-3, speed_mps=0.08, learning_rate=0.2)
Progress = Callable[[int, int], None] | None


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
        hold: The hold-then-stop policy (100 ms timeout, docs/hardware.md#safety).
        mapping: The command mapping (s_r = 2: ASSUMED, see the operator's radius_scale).
        link: The wireless link to each thimble (its seed derived from ``seed``).
        include_external: Render paper T eq. 22's external part too (False: the study's relative
            feedback only, paper T section V-C).
        operator: The task and motor model of the operator.
        thimble_every: Control ticks per thimble-device step (1: the device at 1 kHz).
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
    hold: HoldConfig = field(default_factory=HoldConfig)
    mapping: CommandMappingConfig = field(
        default_factory=lambda: CommandMappingConfig(radius_scale=2.0))
    link: LinkConfig = field(default_factory=LinkConfig)
    include_external: bool = False
    operator: OperatorConfig = field(default_factory=OperatorConfig)
    thimble_every: int = 1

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
        log: One row per control tick (the team's columns, see :mod:`simulation`, and
            ``operator_phase`` [1], ``aperture`` [m], ``virtual_object_radius`` [m],
            ``commanding`` [1], ``thimble_force_index`` [N], ``thimble_force_desired_index``
            [N], ``fingertips`` [m] (6), ``grip_force`` [N] (the squeeze, positive)).
        phase_times: Phase name -> start time [s] (the phases reached).
        fault_counts: mocap_holds, mocap_stops, mocap_dropouts, link_losses (both thimbles),
            link_packets_lost, allocator_fallbacks, thimble_saturations, object_drop,
            torque_limit, joint_limit, pad_slip_ticks, diverged.
        fingers_connected: The operator's aperture reached its minimum while closing.
        goal_grip_n: The operator's goal grip F_goal [N].
        stopped_early: The team simulation diverged (a non-finite state).
    """

    log: RunLog
    phase_times: dict[str, float]
    fault_counts: dict[str, int]
    fingers_connected: bool
    goal_grip_n: float
    stopped_early: bool


class _HeldCommand:
    """The latest (v_c^d, v_r^d), zero-order held between motion-capture frames."""

    def __init__(self) -> None:
        self.cooperative = np.zeros(6)
        self.relative = np.zeros(6)

    def __call__(self, _time: float) -> tuple[np.ndarray, np.ndarray]:
        return self.cooperative, self.relative


def _add_operator_columns(log: RunLog) -> None:
    for name, unit, width in (("operator_phase", "1", 1), ("aperture", "m", 1),
                              ("virtual_object_radius", "m", 1), ("commanding", "1", 1),
                              ("thimble_force_index", "N", 1),
                              ("thimble_force_desired_index", "N", 1),
                              ("fingertips", "m", 6), ("grip_force", "N", 1)):
        log.add(name, unit, width)


def _seeds(seed: int) -> list[int]:
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(5) % (2**31)]


def run_loop(config: LoopConfig, progress: Progress = None) -> LoopResult:
    """Run the teleoperation loop of the module docstring once.

    Args:
        config: The run.
        progress: Called as progress(done_ticks, max_ticks) every 1000 ticks.

    Returns:
        The log, the phase times and the fault counts.
    """
    seeds = _seeds(config.seed)
    op_config = replace(config.operator, pad_gap_m=config.operator.pad_gap_m,
                        relative_stiffness_n_per_m=config.base.relative.stiffness_n_per_m)
    operator = Operator(config.parameters, config.feedback, config.trial, seeds[0], op_config)
    command = _HeldCommand()
    period = config.base.control_period_s
    sim_config = replace(config.base, duration_s=config.max_duration_s, command=command,
                         box_position_m=(0.0, 0.0, 0.30), pad_gap_m=op_config.pad_gap_m,
                         grip_force_n=0.0, held=False, settle_s=0.2, seed=seeds[1])
    simulation = TeamSimulation(sim_config)
    mocap = MotionCapture(replace(config.mocap, seed=seeds[2]), config.mocap_faults)
    hold = HoldThenStop(mocap.markers, config.hold)
    mapping = CommandMapping(config.mapping)
    feedback = FeedbackMapping(FeedbackMappingConfig(
        feedback_type=config.feedback, include_external=config.include_external,
        wrenches_act_on="robot"))
    allocator = Allocator(AllocatorConfig(n_thimbles=2))
    devices = [ThimbleDevice(link=WirelessLink(replace(config.link, seed=seeds[3 + i])))
               for i in range(2)]
    compliance = feedback.config.compliance_m_per_n
    for k in range(round(sim_config.settle_s / period)):  # the team settles, unlogged
        simulation.tick((k - round(sim_config.settle_s / period)) * period)
    ticks = round(config.max_duration_s / period)
    feedback_every = max(1, round(1.0 / (config.link.rate_hz * period)))
    log = new_team_log(ticks, 2)
    _add_operator_columns(log)
    felt, desired_index, radius, commanding = 0.0, 0.0, math.nan, 0.0
    held_positions: np.ndarray | None = None
    robots = _flange_positions(simulation)
    normals = normals_from_positions(robots)  # refreshed with the feedback (100 Hz)
    end_row, stopped_early = ticks, False
    done_at = math.inf
    for row in range(ticks):
        time = row * period
        truth = operator.step(time, felt)
        for frame in mocap.step(time, truth):
            view = hold.update(frame)
            if np.all(np.isfinite(view.positions)):
                held_positions = np.array(view.positions)
            commanding = float(view.commanding)
            if operator.engaged:
                result = mapping.follow(view, normals)
                command.cooperative = np.array(result.cooperative_twist)
                command.relative = np.array(result.relative_twist)
                radius = result.radius_m
        try:
            simulation.tick(time, log, row)
        except (NonFiniteInputError, DomainError, np.linalg.LinAlgError):
            simulation.counts["diverged"] += 1
            stopped_early, end_row = True, row
            break
        if row % feedback_every == 0 and held_positions is not None:
            robots = _flange_positions(simulation)
            normals = normals_from_positions(robots)
            desired_index = _feedback(simulation, robots, log, row, held_positions, feedback,
                                      allocator, devices, time, compliance)
        if row % config.thimble_every == 0:
            states = [device.step(time) for device in devices]
            felt = states[1].contact_force_n
        log["operator_phase"][row] = int(operator.phase)
        log["aperture"][row] = operator.aperture_m
        log["virtual_object_radius"][row] = radius
        log["commanding"][row] = commanding
        log["thimble_force_index"][row] = felt
        log["thimble_force_desired_index"][row] = desired_index
        log["fingertips"][row] = truth.ravel()
        if operator.phase is Phase.DONE and math.isinf(done_at):
            done_at = time
        if time >= done_at + config.tail_s:
            end_row = row + 1
            break
        if progress is not None and row % 1000 == 0:
            progress(row, ticks)
    log.truncate(end_row)
    log["grip_force"][:] = log["grip_force_estimate"]
    counts = simulation.counts
    faults = {
        "mocap_holds": hold.counts["holds"], "mocap_stops": hold.counts["stops"],
        "mocap_dropouts": mocap.counts["marker_dropouts"],
        "link_losses": sum(d.counts["link_loss"] for d in devices),
        "link_packets_lost": sum(d.link.counts["lost"] + d.link.counts["outage"]
                                 for d in devices),
        "allocator_fallbacks": allocator.fallbacks,
        "thimble_saturations": sum(d.counts["command_saturated"] for d in devices),
        **{name: int(counts[name]) for name in ("object_drop", "torque_limit", "joint_limit",
                                                "pad_slip_ticks", "diverged")}}
    log.metadata.update({"experiment": "pick-and-place", "feedback": config.feedback.name,
                         "trial": config.trial, "seed": config.seed,
                         "control_period_s": period, "plant_step_s": config.base.plant_step_s,
                         "goal_grip_n": operator.goal_grip_n})
    return LoopResult(log, {phase.name: t for phase, t in operator.phase_times.items()},
                      faults, operator.fingers_connected, operator.goal_grip_n, stopped_early)


def _flange_positions(simulation: TeamSimulation) -> np.ndarray:
    """(2, 3) flange positions p_i of the team now [m], world."""
    return np.array([arm.flange_pose(q)[0]
                     for arm, q in zip(simulation.arms, simulation.q, strict=True)])


def _feedback(simulation: TeamSimulation, positions: np.ndarray, log: RunLog, row: int,
              fingertips: np.ndarray, feedback: FeedbackMapping, allocator: Allocator,
              devices: list[ThimbleDevice], time: float, compliance: float) -> float:
    """Wrenches -> thimble forces -> QP -> platform poses over the link; F*_z of the index."""
    M = np.zeros((12, 12))
    for i, arm in enumerate(simulation.arms):
        M[6 * i:6 * i + 6, 6 * i:6 * i + 6] = arm.cartesian_inertia(simulation.q[i])
    centre = positions.mean(axis=0)
    P_s = team.n2_subtask_projection(M, positions[0] - centre, positions[1] - centre)
    h_s = np.concatenate([log["coop_force_estimate"][row], log["coop_torque_estimate"][row],
                          log["relative_force_estimate"][row],
                          log["relative_torque_estimate"][row]])
    h = np.linalg.solve(P_s.T, h_s)  # [h_c; h_r] = P_s^T h (paper T eq. 14)
    rendered = feedback.update(h, positions, fingertips, inertia=M)
    rotations = thimble_rotations(fingertips)
    contact_points = fingertips - fingertips.mean(axis=0)
    allocation = allocator.solve(np.array(rendered.thimble_forces), rotations, contact_points)
    for device, force in zip(devices, allocation.forces, strict=True):
        pose = np.zeros(3)
        if force[2] > 0.0:
            roll, pitch = pose_from_push_direction(force)
            pose, _ = saturate_pose(np.array([roll, pitch, compliance * force[2]]))
        device.command(time, pose)
    return float(allocation.forces[1, 2])


# ------------------------------------------------------------------------ experiment (iv)


def _mean_abs_error(log: RunLog, start_s: float, stop_s: float) -> list[float]:
    time = log["time"]
    window = (time >= start_s) & (time <= stop_s)
    error = log["coop_velocity"][window] - log["coop_velocity_desired"][window]
    return np.mean(np.abs(error), axis=0).tolist()


def pick_and_place(base: TeamSimulationConfig | None = None, feedback: str = "DF",
                   progress: Progress = None) -> ExperimentResult:
    """Experiment (iv): pick and place by the reference operator with feedback ``feedback``.

    Metrics: ``coop_velocity_error_mean_mps`` (mean |v_c - v_c^d| per axis [x, y, z] from
    the start of the lift to the end of the place, the operator commanding; compare
    ``paper_coop_velocity_error_mean_mps``), ``coop_velocity_error_engaged_mean_mps`` (the
    same over the whole engaged run), ``grip_force_plateau_N`` (mean estimated grip during
    the transport), ``grip_force_max_N``, ``box_lift_m``, ``box_displacement_m`` (3), the
    phase times and the fault counters (mocap holds/stops, link losses, allocator
    fallbacks, object drop, torque/joint limits).

    Args:
        base: Arms, gains, contacts, period and step (default TeamSimulationConfig: 1 kHz,
            0.5 ms plant step).
        feedback: "NF", "DF", "CF" or "BF".
        progress: Called as progress(done_ticks, max_ticks).

    Returns:
        The result with the run's log under "pick_and_place".
    """
    if feedback not in FeedbackType.__members__:
        raise ConfigurationError("feedback", feedback, "one of NF, DF, CF, BF")
    config = LoopConfig(feedback=FeedbackType[feedback],
                        base=base or TeamSimulationConfig(duration_s=1.0),
                        seed=(base.seed if base else 0))
    run = run_loop(config, progress)
    result = ExperimentResult("pick-and-place")
    result.logs["pick_and_place"] = run.log
    result.fault_counts["pick_and_place"] = run.fault_counts
    log, phases = run.log, run.phase_times
    time = log["time"]
    lift = phases.get("LIFT", math.nan)
    placed = phases.get("SETTLE", float(time[-1]))
    engaged = phases.get("CLOSE", 0.0)
    transport = (time >= phases.get("TRANSPORT", math.inf)) & (time < phases.get("PLACE",
                                                                                  math.inf))
    grip = log["grip_force"]
    box = log["box_position"]
    result.summary.update({
        "feedback": feedback,
        "coop_velocity_error_mean_mps": (_mean_abs_error(log, lift, placed)
                                         if math.isfinite(lift) else [math.nan] * 3),
        "coop_velocity_error_engaged_mean_mps": _mean_abs_error(log, engaged, float(time[-1])),
        "paper_coop_velocity_error_mean_mps": list(PAPER_COOP_VELOCITY_ERROR_MPS),
        "grip_force_plateau_N": float(np.mean(grip[transport])) if transport.any() else math.nan,
        "grip_force_max_N": float(np.max(grip)),
        "goal_grip_N": run.goal_grip_n,
        "box_lift_m": float(np.max(box[:, 2]) - box[0, 2]),
        "box_displacement_m": (box[-1] - box[0]).tolist(),
        "phase_times_s": run.phase_times,
        "duration_s": float(time[-1]),
        "fingers_connected": run.fingers_connected,
        "stopped_early": run.stopped_early,
        **run.fault_counts})
    return result


def save_figures(result: ExperimentResult, folder: Path) -> list[Path]:
    """Paper T Figs. 10-11 style: v_c desired/actual per axis; f_r,y and the index thimble force.

    Args:
        result: A :func:`pick_and_place` result.
        folder: Output folder (created).

    Returns:
        The PNG's path, in a list.
    """
    folder.mkdir(parents=True, exist_ok=True)
    log = result.logs["pick_and_place"]
    time = log["time"]
    figure, axes = plt.subplots(2, 2, figsize=(10, 6))
    for index, (axis, name) in enumerate(zip(axes.ravel()[:3], "xyz", strict=True)):
        axis.plot(time, log["coop_velocity_desired"][:, index], "k--", lw=1.0, label="desired")
        axis.plot(time, log["coop_velocity"][:, index], "C0", lw=0.8, label="actual")
        axis.set(xlabel="t [s]", ylabel=f"v_c,{name} [m/s]")
        axis.legend(fontsize=7)
    axes[1, 1].plot(time, log["grip_force"], "C0", label="f_r,y (grip, robots)")
    axes[1, 1].plot(time, log["thimble_force_index"] / (0.5 * 4.7 / 30.0), "C3", lw=0.8,
                    label="index thimble force / (s_h / 2)")
    axes[1, 1].set(xlabel="t [s]", ylabel="f_r [N]")
    axes[1, 1].legend(fontsize=7)
    figure.suptitle(f"(iv) Pick and place, operator in the loop, {result.summary['feedback']}"
                    " (cf. paper T Figs. 10, 11)")
    return [save_figure(figure, folder / "pick_and_place.png")]


# ------------------------------------------------------------------------ one study trial


@dataclass(frozen=True)
class TrialSeries:
    """What the study's measures and exclusions need from one trial (uniform samples).

    Attributes:
        time: (n,) [s], the control ticks (decimated by ``decimation``).
        relative_force: (n,) f_r,y [N]: the grip along the grasp axis, squeeze positive
            (the sign of paper T Fig. 11).
        velocity: (n, 3) object (cooperative) velocity v_c [m/s], world.
        measured_force: (n, 6) measured forces [f_c; f_r] [N] (the robots' force estimates
            in subtask coordinates, paper T eq. 14).
        position: (n, 3) box centre [m], world (z: height above the floor, paper T eq. 28).
        lifting_window: (start of CLOSE, end of LIFT) [s], or None if not reached.
        manipulation_window: (start of LIFT, end of PLACE) [s], or None if not reached.
        lost_tracking: The hold-then-stop policy stopped commanding at least once.
        closed_before_lifting: The measured virtual-object radius collapsed to the
            fingers-touching radius (or the fingers touched) before the lift.
        dropped: The box dropped.
        faults: The loop's fault counts.
    """

    time: np.ndarray
    relative_force: np.ndarray
    velocity: np.ndarray
    measured_force: np.ndarray
    position: np.ndarray
    lifting_window: tuple[float, float] | None
    manipulation_window: tuple[float, float] | None
    lost_tracking: bool
    closed_before_lifting: bool
    dropped: bool
    faults: dict[str, int]


def study_trial(parameters: SubjectParameters, feedback: FeedbackType, trial: int, seed: int,
                base: TeamSimulationConfig | None = None, decimation: int = 5,
                mocap_faults: FaultSchedule | None = None, thimble_every: int = 5
                ) -> TrialSeries:
    """One trial of the user study: the loop of :func:`run_loop`, its series and exclusions.

    Args:
        parameters: The subject.
        feedback: The group's feedback type.
        trial: Trial index k (0-based).
        seed: The trial's seed.
        base: The team configuration (see :mod:`haptic_codegen.runtime.study.trial` for the fast
            one).
        decimation: Keep every ``decimation``-th tick in the series (5: 200 Hz at 1 kHz,
            well above the 6 Hz filter of the measures).
        mocap_faults: Scheduled marker dropouts (tests, robustness runs).
        thimble_every: Control ticks per thimble-device step.

    Returns:
        The trial's series.
    """
    config = LoopConfig(feedback=feedback, parameters=parameters, trial=trial, seed=seed,
                        base=base or TeamSimulationConfig(duration_s=1.0),
                        mocap_faults=mocap_faults, thimble_every=thimble_every)
    run = run_loop(config)
    log, phases = run.log, run.phase_times
    keep = slice(None, None, decimation)

    def window(first: str, after: str) -> tuple[float, float] | None:
        if first not in phases or after not in phases:
            return None
        return phases[first], phases[after]

    lift_s = phases.get("LIFT", math.inf)
    before_lift = log["time"] < lift_s
    collapse_m = 0.5 * config.operator.min_aperture_m * 1.1
    radius = log["virtual_object_radius"][before_lift]
    collapsed = bool(np.any(radius[np.isfinite(radius)] <= collapse_m))
    return TrialSeries(
        time=np.array(log["time"][keep]),
        relative_force=np.array(log["grip_force"][keep]),
        velocity=np.array(log["coop_velocity"][keep]),
        measured_force=np.hstack([log["coop_force_estimate"][keep],
                                  log["relative_force_estimate"][keep]]),
        position=np.array(log["box_position"][keep]),
        lifting_window=window("CLOSE", "TRANSPORT"),
        manipulation_window=window("LIFT", "SETTLE"),
        lost_tracking=run.fault_counts["mocap_stops"] > 0,
        closed_before_lifting=collapsed or run.fingers_connected,
        dropped=run.fault_counts["object_drop"] > 0,
        faults=run.fault_counts)
