"""Closed-loop simulation of the robot team holding the box (paper T section III).

See docs/conventions.md#team.

One 1 kHz control tick (paper T section V-A):

1. measure: flange poses and twists v = [J_1 qdot_1; ...] (world), the Cartesian inertias
   stacked block-diagonally, M = blockdiag(Lambda_1, ..., Lambda_N), and the wrench estimates
   h_hat_i from the joint-torque sensors (:class:`WrenchEstimator`, seeded noise, the
   inertial term from the backward difference of the joint rates);
2. project (generated team functions): [v_c; v_r] = P_s^-1 v (paper T eq. 11) and [h_c; h_r] =
   P_s^T h_hat (paper T eq. 14), with r_i = p_i - p_c, p_c the centroid of the flanges;
3. impedance (paper T eq. 15, :class:`SubtaskImpedance`): the compliant reference twists
   v_c,ref = v_c^d + edot_c (world) and v_r,ref = v_r^d + R_i edot_r for each pair (i, i+1)
   (the relative error lives in the frame of robot i's reference flange);
4. compose: v_ref = P_s [v_c,ref; v_r,ref] (paper T eq. 11, P_sr inertia-weighted, paper T
   eq. 12), with the offsets of the reference flanges; integrate the reference flange poses;
5. resolved-rate IK to joint references (clipped to the joint limits, counted), joint servo
   torques (clipped to the torque limits, counted), held over the period;
6. plant: ``substeps`` semi-implicit Euler steps of the arms' rigid-body dynamics
   M qddot + c + g = tau + J^T h_contact coupled to the box (:class:`GraspedObject`), the
   contact wrenches evaluated at the start of each step.

Backend (``TeamSimulationConfig.backend``): the steps above are the numpy reference
(``"numpy"``); the default ``"generated"`` runs steps 1-6 as one generated C call a period
(``team_loop.n{N}_closed_loop_tick``, :mod:`haptic_codegen.runtime.team.fused_loop`), the
same operations to 1e-9 (tests/test_team_loop.py), for the configurations it supports (the
config refuses the others, naming the field).

The team has N = 2 or 3 robots (the generated ``n2_*`` and ``n3_*`` team functions, the
grasp of each arm in its :class:`ArmConfig`: :func:`facing_pair` by default,
:func:`~haptic_codegen.runtime.team.control.arms.carrying_trio` for three); the arms, the box and
the impedances are written per arm, pad and subtask, with one relative impedance per consecutive
pair (i, i+1) in the frame of robot i's reference flange. For N = 2 every operation is the
one of the two-arm code it generalises (tests/test_team_regression.py holds it bit for bit).

Integrator choice: semi-implicit (symplectic) Euler at 0.5 ms, two steps a control period.
The fastest modes are the box between the pads (sqrt(2 k_n / m) = 200 rad/s), the box on the
table (316 rad/s) and the servoed joints (75 rad/s): omega dt <= 0.16, far inside the
stability bound omega dt < 2, and the contact damping c dt / m <= 0.2. RK4 would cost four
model evaluations a step for accuracy the stick-slip switching cannot use; the test suite
checks the energy of a free arm and the step-size convergence.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from haptic_codegen.generated.native import team
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import (
    DomainError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.faults import SampleStream
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.core.results import timing_metrics
from haptic_codegen.runtime.team.control.arms import Arm, pad_rotation
from haptic_codegen.runtime.team.control.impedance import SubtaskImpedance
from haptic_codegen.runtime.team.fused_loop import FusedLoop
from haptic_codegen.runtime.team.plant.grasped_object import (
    GRAVITY_MPS2,
    BoxConfig,
    ContactReport,
    GraspedObject,
)
from haptic_codegen.runtime.team.rotations import rotation_from_vector
from haptic_codegen.runtime.team.team_config import (
    BACKENDS,
    FAULTS,
    Backend,
    CommandProfile,
    SafeStopError,
    TeamSimulationConfig,
    hold_still,
)
from haptic_codegen.runtime.team.team_log import new_team_log, record_tick
from haptic_codegen.runtime.team.tick_result import TickResult

__all__ = ["BACKENDS", "Backend", "CommandProfile", "SafeStopError", "SimulationResult",
           "TeamSimulation", "TeamSimulationConfig", "hold_still", "simulate"]


@dataclass(frozen=True)
class SimulationResult:
    """The log, the fault counts (docs/hardware.md#safety) and whether the run stopped early.

    Fault counts: ``torque_limit`` and ``joint_limit`` (control ticks x arms whose torque or
    joint reference was clipped), ``object_drop`` (drops of the box), ``pad_slip_ticks``
    (control ticks in which a pad point slipped), ``joint_encoder_nonfinite`` (a NaN or inf
    joint angle measured: the run stops safely), ``servo_divergence`` (a joint rate beyond
    ``max_joint_speed_radps``: the run stops safely), ``diverged`` (1 when a non-finite state
    stopped the run). ``stop_cause`` names the fault that ended the run early, else None.
    ``simulated_s`` is the simulated time [s] (settling and the periods up to a stop
    included) and ``wall_time_s`` the wall time of :func:`simulate` [s] (set-up included).
    """

    log: RunLog
    fault_counts: dict[str, int]
    stopped_early: bool
    stop_cause: str | None = None
    simulated_s: float = 0.0
    wall_time_s: float = 0.0

    @property
    def real_time_factor(self) -> float:
        """Simulated time (settling included) per wall time of the run [1]."""
        return float(self.timing()["real_time_factor"])

    def timing(self) -> dict[str, float]:
        """``simulated_time_s`` [s], ``wall_time_s`` [s], ``real_time_factor`` [1].

        As :func:`~haptic_codegen.runtime.core.results.timing_metrics` returns them.
        """
        return timing_metrics(self.simulated_s, self.wall_time_s)


class _TeamFunctions:
    """The generated team functions of N robots (``team.n{N}_*``), r_i as separate arguments."""

    def __init__(self, robots: int) -> None:
        prefix = f"n{robots}_"
        self.subtask_projection = getattr(team, prefix + "subtask_projection")
        self.subtask_projection_inverse = getattr(team, prefix + "subtask_projection_inverse")
        self.subtask_wrenches = getattr(team, prefix + "subtask_wrenches")
        self.relative_jacobian = getattr(team, prefix + "relative_jacobian")


class TeamSimulation:
    """The state of a run and its control tick (module docstring).

    Args:
        config: The run; ``config.backend`` chooses the tick (:meth:`tick`).

    Attributes:
        fused: The generated closed loop of ``backend="generated"`` (it holds the
            controller state during the run), or None for the numpy tick.
    """

    def __init__(self, config: TeamSimulationConfig) -> None:
        """Place the box, solve the arms' initial IK and initialise the impedances."""
        self.config = config
        self.arms = [Arm(arm) for arm in config.arms]
        self.period = config.control_period_s
        for arm in self.arms:  # the servo's backward difference of qdot_ref
            arm.servo.period_s = self.period
        self.rng = np.random.default_rng(config.seed)
        self.counts = dict.fromkeys(FAULTS, 0)
        self.robots = robots = len(self.arms)
        self._functions = _TeamFunctions(robots)
        size = np.array(config.box.size_m if config.box else BoxConfig().size_m)
        centre = np.array(config.box_position_m, dtype=float)
        # pad i presses on the box face whose inward normal is its grasp axis (tool axis)
        axes = tuple(np.array(arm.grasp_axis, dtype=float) for arm in config.arms)
        self.q, self.qdot, self.tau = [], [], []
        self.p_ref, self.R_ref = [], []
        for arm, axis in zip(self.arms, axes, strict=True):
            # a pressed-in start (negative gap) presses each pad by its share of the grip
            gap = config.pad_gap_m * (arm.config.grip_fraction if config.pad_gap_m < 0.0
                                      else 1.0)
            position = centre - (0.5 * float(abs(size @ axis)) + gap) * axis
            if any(arm.config.grasp_offset_m):
                position = position + np.array(arm.config.grasp_offset_m)
            rotation = pad_rotation(axis)
            q = arm.ik.solve(position, rotation)
            self.q.append(q)
            self.qdot.append(np.zeros(7))
            self.tau.append(arm.servo.torque(q, np.zeros(7), q, np.zeros(7))[0])
            self.p_ref.append(position)
            self.R_ref.append(rotation)
        self.q_ref = [q.copy() for q in self.q]
        self.qdot_previous = [np.zeros(7) for _ in range(robots)]
        self.box = (GraspedObject(config.box, config.pads, config.table, robots, centre)
                    if config.box else None)
        self._encoders: SampleStream[np.ndarray] | None = (
            SampleStream(config.joint_encoder_faults, channels=7)
            if config.joint_encoder_faults is not None else None)
        self.cooperative = SubtaskImpedance(config.cooperative, self.period)
        #: One relative impedance per consecutive pair (i, i+1), in robot i's reference frame.
        self.relatives = [SubtaskImpedance(config.relative, self.period)
                          for _ in range(robots - 1)]
        self._zero_command = (np.zeros(6), np.zeros(6 * (robots - 1)))
        self._initial_equilibrium(axes)
        #: The generated closed loop (``backend="generated"``), or None (the numpy tick).
        self.fused = FusedLoop(self) if config.backend == "generated" else None

    @property
    def relative(self) -> SubtaskImpedance:
        """The relative impedance of the pair (1, 2) (the only one for N = 2)."""
        return self.relatives[0]

    def _initial_equilibrium(self, axes: tuple[np.ndarray, ...]) -> None:
        """Start the impedances at the equilibrium of the initial grip and weight."""
        config, robots = self.config, self.robots
        weight = config.box.mass_kg * GRAVITY_MPS2 if (config.box and config.held) else 0.0
        share = 0.5 * weight if robots == 2 else weight / robots
        h = np.zeros(6 * robots)
        for i, (arm, axis) in enumerate(zip(self.arms, axes, strict=True)):
            grip = (config.grip_force_n if arm.config.grip_fraction == 1.0
                    else config.grip_force_n * arm.config.grip_fraction)
            h[6 * i: 6 * i + 3] = -grip * axis - np.array([0, 0, share])
        M = self.team_inertia()
        h_c, h_r = self._functions.subtask_wrenches(M, *self._offsets(self.p_ref), h)
        self.cooperative.set_equilibrium(h_c)
        for pair, impedance in enumerate(self.relatives):
            R, wrench = self.R_ref[pair], h_r[6 * pair: 6 * pair + 6]
            impedance.set_equilibrium(np.concatenate([R.T @ wrench[:3], R.T @ wrench[3:]]))

    def team_inertia(self) -> np.ndarray:
        """M = blockdiag(Lambda_1, ..., Lambda_N) at the current joint angles, (6N, 6N), world."""
        M = np.zeros((6 * self.robots, 6 * self.robots))
        for i, arm in enumerate(self.arms):
            M[6 * i: 6 * i + 6, 6 * i: 6 * i + 6] = arm.plant.cartesian_inertia(self.q[i])
        return M

    def flange_positions(self) -> np.ndarray:
        """The flange positions p_i at the current joint angles, (N, 3) [m], world."""
        return np.array([arm.plant.flange_pose(q)[0]
                         for arm, q in zip(self.arms, self.q, strict=True)])

    @staticmethod
    def _offsets(positions: list[np.ndarray]) -> tuple[np.ndarray, ...]:
        """r_i = p_i - p_c, p_c the centroid of the positions, (3,) each [m]."""
        if len(positions) == 2:
            centre = 0.5 * (positions[0] + positions[1])
        else:
            centre = sum(positions[1:], positions[0]) / len(positions)
        return tuple(position - centre for position in positions)

    def tick(self, time: float) -> TickResult:
        """One control period at ``time`` [s] (module docstring), by ``config.backend``.

        With ``backend="generated"`` one call of the fused kernel
        (:meth:`~haptic_codegen.runtime.team.fused_loop.FusedLoop.tick`, the objects' joint
        and box state written back); with ``"numpy"`` the steps of the module docstring.

        Returns:
            What the tick computed (the estimated and subtask wrenches (paper T eq. 14), the
            measured, desired and reference subtask twists (paper T eqs. 11, 15), the grip,
            the contacts, the joint state after the period and the fault counts).

        Raises:
            SafeStopError: a non-finite measured joint angle or a diverging servo.
            NonFiniteInputError, DomainError, numpy.linalg.LinAlgError: the state diverged.
        """
        if self.fused is not None:
            return self.fused.tick(self, time)
        config, dt, arms, functions = self.config, self.period, self.arms, self._functions
        self._check_joint_encoders(time)
        poses, jacobians, twists = [], [], []
        v, h_hat = np.empty(6 * self.robots), np.zeros(6 * self.robots)
        noise = self.rng.normal(0.0, 1.0, (self.robots, 7))
        for i, arm in enumerate(arms):
            poses.append(arm.plant.flange_pose(self.q[i]))
            jacobians.append(arm.plant.jacobian(self.q[i]))
            twists.append(jacobians[i] @ self.qdot[i])
            v[6 * i: 6 * i + 6] = twists[i]
            measured = self.tau[i] + arm.config.servo.torque_noise_std_nm * noise[i]
            acceleration = ((self.qdot[i] - self.qdot_previous[i]) / dt
                            if config.acceleration_compensation else None)
            h_hat[6 * i: 6 * i + 6] = arm.estimator.estimate(self.q[i], self.qdot[i], measured,
                                                             acceleration)
            self.qdot_previous[i] = self.qdot[i]
        M = self.team_inertia()
        offsets = self._offsets([pose[0] for pose in poses])
        v_s = functions.subtask_projection_inverse(M, *offsets) @ v
        h_c, h_r = functions.subtask_wrenches(M, *offsets, h_hat)
        v_c_d, v_r_d = self._desired(time)
        feedback = 1.0 if config.wrench_feedback else 0.0
        v_c_ref = v_c_d + self.cooperative.step(feedback * h_c)
        v_r_ref = v_r_d + self._relative_deviations(feedback, h_r)
        references = self._offsets(self.p_ref)
        P_s = functions.subtask_projection(M, *references)
        cooperative_flanges = P_s[:, :6] @ v_c_ref
        v_ref = cooperative_flanges + P_s[:, 6:] @ v_r_ref
        J_sr = functions.relative_jacobian(*(references[i] - references[i + 1]
                                             for i in range(self.robots - 1)))
        for i, arm in enumerate(arms):
            twist = v_ref[6 * i: 6 * i + 6]
            self.p_ref[i] = self.p_ref[i] + dt * twist[:3]
            self.R_ref[i] = rotation_from_vector(dt * twist[3:]) @ self.R_ref[i]
            self.q_ref[i], qdot_ref, clipped = arm.ik.step(
                self.q_ref[i], self.p_ref[i], self.R_ref[i], twist, dt)
            self.counts["joint_limit"] += clipped
            self.tau[i], clipped = arm.servo.torque(self.q[i], self.qdot[i], self.q_ref[i],
                                                    qdot_ref)
            self.counts["torque_limit"] += clipped
        report = self._plant(poses, jacobians, twists)
        speed = max(float(np.abs(qdot).max()) for qdot in self.qdot)
        if not speed <= config.max_joint_speed_radps:  # NaN included
            raise SafeStopError("servo_divergence")
        pair_offsets = [offsets[i] - offsets[i + 1] for i in range(self.robots - 1)]
        grips = [float(h_r[6 * i: 6 * i + 3] @ r / np.linalg.norm(r))
                 for i, r in enumerate(pair_offsets)]
        relative_reference = J_sr @ v_ref
        box = self.box if report is not None else None
        return TickResult(
            time_s=time, subtask_twist=snapshot(v_s),
            desired_cooperative=snapshot(v_c_d), desired_relative=snapshot(v_r_d),
            reference_cooperative=snapshot(v_c_ref), reference_relative=snapshot(v_r_ref),
            flange_wrenches=snapshot(h_hat), cooperative_wrench=snapshot(h_c),
            relative_wrench=snapshot(h_r), flange_offset=snapshot(pair_offsets[0]),
            # the grip squeezes when the force on robot i points from robot i+1 to robot i
            grip_force_n=grips[0],
            reference_relative_velocity=snapshot(
                relative_reference[:3] if self.robots == 2
                else relative_reference.reshape(-1, 6)[:, :3].ravel()),
            cooperative_reference_relative_twist=snapshot(J_sr @ cooperative_flanges),
            contact=report,
            box_position=snapshot(box.position) if box is not None else None,
            box_velocity=snapshot(box.velocity) if box is not None else None,
            joint_positions=snapshot(np.concatenate(self.q)),
            joint_torques=snapshot(np.concatenate(self.tau)),
            fault_counts=MappingProxyType(dict(self.counts)),
            pair_grip_forces_n=None if self.robots == 2 else snapshot(np.array(grips)))

    def _desired(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """v_c^d (6,), v_r^d (6(N-1),) of the tick at ``time`` [s]: zero before t = 0."""
        if time >= 0.0 and self.config.command is not hold_still:
            return self._command(time)
        return self._zero_command

    def _command(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """The configured command at ``time`` [s], its shapes checked for this N."""
        v_c_d, v_r_d = self.config.command(time)
        pairs = 6 * (self.robots - 1)
        if np.shape(v_c_d) != (6,) or np.shape(v_r_d) != (pairs,):
            raise InputShapeError("TeamSimulationConfig.command", "(v_c^d, v_r^d)",
                                  (np.shape(v_c_d), np.shape(v_r_d)), ((6,), (pairs,)))
        return v_c_d, v_r_d

    def _relative_deviations(self, feedback: float, h_r: np.ndarray) -> np.ndarray:
        """R_i edot_r,i of every pair (i, i+1), world, (6(N-1),) [m/s | rad/s] (eq. 15)."""
        if self.robots == 2:  # the two-arm expression, operation for operation
            R = self.R_ref[0]
            deviation = self.relatives[0].step(
                feedback * np.concatenate([R.T @ h_r[:3], R.T @ h_r[3:]]))
            return np.concatenate([R @ deviation[:3], R @ deviation[3:]])
        parts = []
        for pair, impedance in enumerate(self.relatives):
            R, wrench = self.R_ref[pair], h_r[6 * pair: 6 * pair + 6]
            deviation = impedance.step(feedback * np.concatenate([R.T @ wrench[:3],
                                                                  R.T @ wrench[3:]]))
            parts += [R @ deviation[:3], R @ deviation[3:]]
        return np.concatenate(parts)

    def _check_joint_encoders(self, time: float) -> None:
        """Stop safely on a non-finite joint angle measured on arm 1 (injected faults)."""
        if self._encoders is None:
            return
        measured = self._encoders.publish(self.q[0].copy(), time).value
        if not np.all(np.isfinite(measured)):
            raise SafeStopError("joint_encoder_nonfinite")

    def _plant(self, poses: list[tuple[np.ndarray, np.ndarray]], jacobians: list[np.ndarray],
               twists: list[np.ndarray]) -> ContactReport | None:
        """Advance the arms and the box over one control period (module docstring)."""
        step, arms = self.config.plant_step_s, self.arms
        report: ContactReport | None = None
        slipped = False
        for substep in range(self.config.substeps):
            if substep > 0:
                poses = [arm.plant.flange_pose(q) for arm, q in zip(arms, self.q, strict=True)]
                jacobians = [arm.plant.jacobian(q) for arm, q in zip(arms, self.q, strict=True)]
                twists = [J @ qdot for J, qdot in zip(jacobians, self.qdot, strict=True)]
            wrenches: list[np.ndarray | None] = [None] * len(arms)
            if self.box is not None:
                contact, report = self.box.step(np.array([p for p, _ in poses]),
                                                np.array([R for _, R in poses]),
                                                np.array(twists), step)
                wrenches = list(contact)
                slipped |= bool(report.pad_slipping.any())
            for i, arm in enumerate(arms):
                qddot = arm.plant.acceleration(self.q[i], self.qdot[i], self.tau[i],
                                               wrenches[i], jacobians[i])
                self.qdot[i] = self.qdot[i] + step * qddot
                self.q[i] = self.q[i] + step * self.qdot[i]
        if self.box is not None:
            self.counts["object_drop"] = self.box.drops
            self.counts["pad_slip_ticks"] += slipped
        return report


def simulate(config: TeamSimulationConfig, progress: Callable[[int, int], None] | None = None
             ) -> SimulationResult:
    """Run the closed loop (module docstring) and log every control tick from t = 0.

    ``config.backend`` chooses the computation: ``"generated"`` runs
    :meth:`~haptic_codegen.runtime.team.fused_loop.FusedLoop.run` (one generated C call a
    period), ``"numpy"`` the reference tick :meth:`TeamSimulation.tick`, period by period.

    Args:
        config: The run.
        progress: Called as progress(done_ticks, total_ticks) every 1000 ticks.

    Returns:
        The log (one row per logged tick), the fault counts, whether the run stopped
        early (a non-finite state, counted as ``diverged``) and its wall time.
    """
    started = time.perf_counter()
    simulation = TeamSimulation(config)
    period = config.control_period_s
    settle, ticks = round(config.settle_s / period), round(config.duration_s / period)
    stop_cause: str | None = None
    if simulation.fused is not None:
        log, stop_cause, periods = simulation.fused.run(simulation, settle, ticks, progress)
        if stop_cause is not None:
            simulation.counts[stop_cause] += 1
    else:
        log = new_team_log(ticks, len(config.arms))
        periods = settle + ticks
        for k in range(settle + ticks):
            row = k - settle
            try:
                tick = simulation.tick(row * period)
            except SafeStopError as stop:
                stop_cause = stop.kind
            except (NonFiniteInputError, DomainError, np.linalg.LinAlgError):
                stop_cause = "diverged"
            if stop_cause is not None:
                simulation.counts[stop_cause] += 1
                log.truncate(max(row, 0))
                periods = k
                break
            if row >= 0:
                record_tick(log, row, tick)
            if progress is not None and k % 1000 == 0:
                progress(k, settle + ticks)
    wall = time.perf_counter() - started
    log.metadata.update({"control_period_s": period, "plant_step_s": config.plant_step_s,
                         "settle_s": config.settle_s, "seed": config.seed,
                         "box": config.box is not None,
                         "wrench_feedback": config.wrench_feedback, "stop_cause": stop_cause,
                         "backend": config.backend, "simulated_s": periods * period,
                         "wall_time_s": wall})
    return SimulationResult(log, dict(simulation.counts), stop_cause is not None, stop_cause,
                            periods * period, wall)
