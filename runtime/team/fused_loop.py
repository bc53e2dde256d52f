"""The team's whole control period as one generated call: the ``backend="generated"`` path.

See docs/models.md#team-loop.

``team_loop.n{N}_closed_loop_tick`` is the generated control tick (paper T eqs. 11-15: the
projections, the impedances, the resolved-rate IK, the joint servo, the wrench estimates)
followed by two steps of the generated team plant (arms, box, pads, table;
``team_plant.n{N}_step``), the state of both in one vector [plant, tau, controller]:

* :meth:`FusedLoop.run` is :func:`~haptic_codegen.runtime.team.simulation.simulate` with
  ``TeamSimulationConfig(backend="generated")``: one kernel call a period, the state kept in
  the kernel's vector, the log filled from the stacked outputs at the end; the run's faults
  (encoder faults, a diverging servo, a non-finite state) are checked between calls as the
  numpy path checks them;
* :meth:`FusedLoop.tick` is one period of :meth:`TeamSimulation.tick` with that backend (the
  teleoperation loop's tick): the joint and box state written back into the simulation's
  objects after each call, a :class:`TickResult` returned;
* :func:`scan_closed_loop` runs a fault-free run with precomputed commands in one C call
  (``n{N}_closed_loop_tick_scan``), bit-identical to the object-by-object loop
  :func:`step_closed_loop`, which calls the generated controller tick and plant step one by
  one from Python. The scan returns the per-tick outputs but not the per-tick plant state
  (joint angles, torques, box pose), which the run's log needs, so :meth:`FusedLoop.run`
  calls the per-period kernel.

The numpy tick of :class:`TeamSimulation` stays the reference (``backend="numpy"``); the
tests compare the two to 1e-9.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise
from typing import Protocol

import numpy as np

from haptic_codegen.generated.native import team_loop, team_plant
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import DomainError, InputShapeError, NonFiniteInputError
from haptic_codegen.runtime.core.faults import SampleStream
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.team.generated_loop import (
    JOINTS,
    TeamState,
    controller_gains,
    controller_state,
    layouts_of,
)
from haptic_codegen.runtime.team.generated_plant import plant_layouts, plant_parameters
from haptic_codegen.runtime.team.plant.grasped_object import ContactReport
from haptic_codegen.runtime.team.team_config import SafeStopError, TeamSimulationConfig, hold_still
from haptic_codegen.runtime.team.team_log import new_team_log
from haptic_codegen.runtime.team.tick_result import TickResult, fused_tick_result

__all__ = ["FusedLoop", "plant_state", "scan_closed_loop", "step_closed_loop"]

#: The kernel's outputs after next_state, max_joint_speed and contact, in port order.
_RECORDED = ("subtask_twist", "flange_wrenches", "cooperative_wrench", "relative_wrench",
             "reference_cooperative", "reference_relative", "flange_offsets", "grip_forces",
             "reference_relative_twist", "cooperative_reference_relative_twist", "clipped")


class Simulation(TeamState, Protocol):
    """What the fused loop reads and writes of a ``TeamSimulation`` (besides :class:`TeamState`).

    A protocol, so that this module does not import the simulation that imports it.
    """

    rng: np.random.Generator
    _encoders: SampleStream[np.ndarray] | None
    _zero_command: tuple[np.ndarray, np.ndarray]

    @property
    def config(self) -> TeamSimulationConfig:
        """The run's configuration (read only, as in :class:`TeamState`)."""

    def _desired(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """v_c^d, v_r^d of the tick at ``time`` [s] (zero before t = 0)."""
        ...

    def _check_joint_encoders(self, time: float) -> None:
        """Raise SafeStopError on a non-finite measured joint angle of arm 1."""
        ...


def plant_state(simulation: TeamState) -> np.ndarray:
    """The team plant's state (layout team_plant.n{N}_state) of a simulation, slip latch 0.

    Returns:
        Joint angles and rates, the box's pose and velocities, the contacts' anchors and
        the drop flags, shape (layout size,), SI units (a resting box when there is none).
    """
    state, _ = plant_layouts(len(simulation.arms))
    box = simulation.box
    values: dict[str, object] = {"joint_positions": np.concatenate(simulation.q),
                                 "joint_rates": np.concatenate(simulation.qdot),
                                 "slipped": 0.0}
    if box is None:
        values.update(box_position=np.zeros(3), box_velocity=np.zeros(3),
                      box_rotation=np.eye(3).ravel(), box_angular_velocity=np.zeros(3),
                      pad_anchors=np.zeros(state.field("pad_anchors").size),
                      table_anchors=np.zeros(state.field("table_anchors").size),
                      falling=0.0, drops=0.0)
    else:
        values.update(box_position=box.position, box_velocity=box.velocity,
                      box_rotation=box.rotation.ravel(),
                      box_angular_velocity=box.angular_velocity,
                      pad_anchors=box._pad_anchors.ravel(),
                      table_anchors=box._table_anchors.ravel(),
                      falling=1.0 if box._falling else 0.0, drops=float(box.drops))
    return state.pack(values)


class FusedLoop:
    """A simulation's periods by ``n{N}_closed_loop_tick`` (module docstring).

    Args:
        simulation: The run; its state, gains and plant parameters are read once.

    Attributes:
        state: [plant (layout team_plant.n{N}_state), tau (7N) [N m], controller (layout
            team_loop.n{N}_controller_state)], the authoritative copy during the run.
        gains: The controller gains (layout team_loop.n{N}_gains), read once.
        parameters: The plant parameters (layout team_plant.n{N}_parameters), read once.
    """

    def __init__(self, simulation: TeamState) -> None:
        n = self.robots = len(simulation.arms)
        self.period = simulation.period
        self.state, self.gains, self.parameters = _loop_inputs(simulation)
        layout = plant_layouts(n)[0]
        self._plant_size = layout.size
        self._slices = layout.slices()
        self._kernel = getattr(team_loop, f"n{n}_closed_loop_tick")

    def _call(self, command: tuple[np.ndarray, np.ndarray], noise: np.ndarray
              ) -> tuple[np.ndarray, ...]:
        """One kernel call from :attr:`state`; returns (next_state, speed, contact, *recorded)."""
        return tuple(self._kernel(self.state, noise.ravel(), command[0], command[1], self.gains,
                                  self.parameters))

    def _count(self, counts: dict[str, int], contact: np.ndarray, clipped: np.ndarray,
               box: bool) -> None:
        """Add one period's clipping, drops and slip to the run's fault counts."""
        n = self.robots
        counts["joint_limit"] += int(clipped[:n].sum())
        counts["torque_limit"] += int(clipped[n:].sum())
        if box:
            counts["object_drop"] = int(self.state[self._slices["drops"].start])
            counts["pad_slip_ticks"] += int(contact[-1] != 0.0)

    def tick(self, simulation: Simulation, time: float) -> TickResult:
        """One period of ``simulation`` at ``time`` [s] (:meth:`TeamSimulation.tick`).

        The joint angles, rates and torques, the box's pose, velocities, anchors and drops
        and the fault counts are written back into the simulation's objects (the
        teleoperation loop and the log read them); the controller state stays in
        :attr:`state`.

        Returns:
            What the tick computed, the fields of the numpy tick's :class:`TickResult`.

        Raises:
            SafeStopError: a non-finite measured joint angle or a diverging servo.
            NonFiniteInputError, DomainError: the state diverged.
        """
        n, parts = self.robots, self._slices
        simulation._check_joint_encoders(time)
        command = simulation._desired(time)
        noise = simulation.rng.normal(0.0, 1.0, (n, JOINTS))
        state, speed, contact, *recorded = self._call(command, noise)
        self.state = state
        q, qdot = state[parts["joint_positions"]], state[parts["joint_rates"]]
        # a copy: the log and the teleoperation loop keep the tick's torques
        torques = state[self._plant_size: self._plant_size + JOINTS * n].copy()
        for i in range(n):
            part = slice(JOINTS * i, JOINTS * (i + 1))
            simulation.q[i], simulation.qdot[i], simulation.tau[i] = q[part], qdot[part], \
                torques[part]
        box = simulation.box
        self._count(simulation.counts, contact, recorded[-1], box is not None)
        report = None
        if box is not None:
            box.position, box.velocity = state[parts["box_position"]], state[parts["box_velocity"]]
            box.rotation = state[parts["box_rotation"]].reshape(3, 3)
            box.angular_velocity = state[parts["box_angular_velocity"]]
            box._pad_anchors = state[parts["pad_anchors"]].reshape(box._pad_anchors.shape)
            box._table_anchors = state[parts["table_anchors"]].reshape(8, 3)
            box._falling = bool(state[parts["falling"]][0])
            box.drops = int(state[parts["drops"]][0])
            report = ContactReport(snapshot(contact[:n]), contact[n: 2 * n] != 0.0,
                                   float(contact[2 * n]), box._falling)
        if not float(speed) <= simulation.config.max_joint_speed_radps:  # NaN included
            raise SafeStopError("servo_divergence")
        moved = (box.position, box.velocity) if box is not None else None
        return fused_tick_result(time, command, torques, recorded, report, moved,
                                 np.concatenate(simulation.q), simulation.counts)

    def run(self, simulation: Simulation, settle: int, ticks: int,
            progress: Callable[[int, int], None] | None = None
            ) -> tuple[RunLog, str | None, int]:
        """``settle`` unlogged and ``ticks`` logged periods from :attr:`state` (module docstring).

        The faults end the run as :meth:`tick` would (the counts of ``simulation.counts``
        updated, the log kept up to the tick before); the simulation's objects are not
        updated (the state stays in :attr:`state`).

        Args:
            simulation: The run (its config, seeded generator, encoder faults and counts).
            settle: Unlogged periods with zero commands before t = 0.
            ticks: Logged periods from t = 0.
            progress: Called as progress(done, total) every 1000 periods.

        Returns:
            The team log (:func:`~haptic_codegen.runtime.team.team_log.new_team_log`, one
            row per logged period, truncated at a stop), the stop cause (or None) and the
            number of periods completed (settling included).
        """
        n, period = self.robots, simulation.period
        limit = simulation.config.max_joint_speed_radps
        encoders = simulation._encoders
        total = k = settle + ticks
        # the draws of one (N, 7) call a period, in one call (the same stream)
        noise = simulation.rng.normal(0.0, 1.0, (total, n * JOINTS))
        profile = simulation.config.command
        moving = profile is not hold_still
        # every completed period's [v_c^d, v_r^d, next_state, contact, recorded] as one row,
        # settling included (the kernel's max_joint_speed is checked, not kept)
        rows = np.empty(0)
        widths: list[int] = []
        stop: str | None = None
        for k in range(total):
            time = (k - settle) * period
            try:
                if encoders is not None and not np.all(np.isfinite(
                        encoders.publish(self.state[:JOINTS].copy(), time).value)):
                    raise SafeStopError("joint_encoder_nonfinite")
                if time < 0.0 or not moving:
                    command = simulation._zero_command
                elif k == settle:  # the profile's shapes checked once, with a clear message
                    command = simulation._desired(time)
                else:
                    command = profile(time)
                state, speed, *outputs = self._call(command, noise[k])
            except SafeStopError as fault:
                stop = fault.kind
            except (NonFiniteInputError, DomainError):
                stop = "diverged"
            if stop is not None:
                break
            parts = (*command, state, *outputs)
            if not widths:
                widths = [np.size(part) for part in parts]
                rows = np.empty((total, sum(widths)))
            np.concatenate(parts, out=rows[k])
            self.state = state
            if not float(speed) <= limit:  # NaN included; the period's faults count
                stop = "servo_divergence"
                break
            if progress is not None and k % 1000 == 0:
                progress(k, total)
        log = new_team_log(ticks, n)
        logged = max(k - settle, 0) if stop is not None else ticks
        if stop is not None:
            log.truncate(logged)
        if widths:
            completed = k + 1 if stop == "servo_divergence" else (k if stop else total)
            edges = np.cumsum([0, *widths])
            columns = [rows[:completed, start:end] for start, end in pairwise(edges)]
            self._fill(log, columns, settle, logged, simulation.counts,
                       simulation.box is not None)
        return log, stop, k if stop is not None else total

    def _fill(self, log: RunLog, columns: list[np.ndarray], settle: int, logged: int,
              counts: dict[str, int], box: bool) -> None:
        """Count the faults of the periods and write the logged ones into the log.

        Args:
            log: The team log, ``logged`` rows.
            columns: v_c^d, v_r^d and the kernel's outputs but max_joint_speed
                (next_state, contact, :data:`_RECORDED`) of every completed period,
                settling included, each (periods, width).
            settle: The unlogged periods at the start of ``columns``.
            logged: The periods after them that the log keeps (as ``record_tick`` would).
            counts: The run's fault counts, updated.
            box: The run has a box (contact columns and drop and slip counts).
        """
        n, parts = self.robots, self._slices
        states, contact, clipped = columns[2], columns[3], columns[-1]
        joint_limits = np.cumsum(clipped[:, :n].sum(axis=1)) + counts["joint_limit"]
        torque_limits = np.cumsum(clipped[:, n:].sum(axis=1)) + counts["torque_limit"]
        drops = (states[:, parts["drops"].start] if box
                 else np.full(len(states), float(counts["object_drop"])))
        counts["joint_limit"], counts["torque_limit"] = int(joint_limits[-1]), \
            int(torque_limits[-1])
        if box:
            counts["object_drop"] = int(drops[-1])
            counts["pad_slip_ticks"] += int(np.count_nonzero(contact[:, -1]))
        if logged == 0:
            return
        part = slice(settle, settle + logged)
        count = logged
        columns = [column[part] for column in columns]
        states, contact = columns[2], columns[3]

        def put(name: str, values: np.ndarray) -> None:
            column = log[name]
            column[:count] = values.reshape(column[:count].shape)

        def translations(values: np.ndarray) -> np.ndarray:
            return values.reshape(count, -1, 6)[:, :, :3].reshape(count, -1)

        def rotations(values: np.ndarray) -> np.ndarray:
            return values.reshape(count, -1, 6)[:, :, 3:].reshape(count, -1)

        recorded = dict(zip(_RECORDED, columns[4:], strict=True))
        measured = recorded["subtask_twist"]
        put("time", np.arange(count) * self.period)
        for suffix, (coop, rel) in (
                ("_desired", (columns[0], columns[1])),
                ("", (measured[:, :6], measured[:, 6:])),
                ("_reference", (recorded["reference_cooperative"],
                                recorded["reference_relative"]))):
            put(f"coop_velocity{suffix}", coop[:, :3])
            put(f"coop_angular_velocity{suffix}", coop[:, 3:])
            put(f"relative_velocity{suffix}", translations(rel))
            put(f"relative_angular_velocity{suffix}", rotations(rel))
        put("reference_relative_velocity", translations(recorded["reference_relative_twist"]))
        cooperative_part = recorded["cooperative_reference_relative_twist"]
        put("cooperative_reference_relative_velocity", translations(cooperative_part))
        put("cooperative_reference_relative_angular_velocity", rotations(cooperative_part))
        put("coop_force_estimate", recorded["cooperative_wrench"][:, :3])
        put("coop_torque_estimate", recorded["cooperative_wrench"][:, 3:])
        put("relative_force_estimate", translations(recorded["relative_wrench"]))
        put("relative_torque_estimate", rotations(recorded["relative_wrench"]))
        put("grip_force_estimate", recorded["grip_forces"])
        if box:
            put("pad_normal_force", contact[:, :n])
            put("pad_slipping", (contact[:, n: 2 * n] != 0.0).astype(float))
            put("table_force", contact[:, 2 * n])
            put("box_position", states[:, parts["box_position"]])
            put("box_velocity", states[:, parts["box_velocity"]])
        put("joint_positions", states[:, parts["joint_positions"]])
        put("joint_torques", states[:, self._plant_size: self._plant_size + JOINTS * n])
        put("torque_limit_count", torque_limits[part])
        put("joint_limit_count", joint_limits[part])
        put("object_drop_count", drops[part])


def _loop_inputs(simulation: TeamState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    state = np.concatenate([plant_state(simulation), *simulation.tau,
                            controller_state(simulation)])
    config = simulation.config
    parameters = plant_parameters([arm.config for arm in simulation.arms], config.box,
                                  config.pads, config.table)
    return state, controller_gains(simulation), parameters


def step_closed_loop(simulation: TeamState, noise: np.ndarray, cooperative: np.ndarray,
                     relative: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """The object-by-object loop: the generated kernels called one by one, tick by tick.

    Each tick: ``team_loop.n{N}_controller_tick``, then ``team_plant.n{N}_step`` twice with
    the new torques (the slip latch cleared first), as ``n{N}_closed_loop_tick`` composes them.

    Args:
        simulation: The run's initial state, gains and plant (read, not advanced).
        noise: Standard-normal torque-sensor draws, shape (ticks, 7N) [1].
        cooperative: v_c^d per tick, shape (ticks, 6) [m/s | rad/s], world.
        relative: v_r^d per tick, shape (ticks, 6(N-1)) [m/s | rad/s], world.

    Returns:
        The final loop state [plant, tau, controller] and the outputs of
        ``n{N}_closed_loop_tick`` after its state, stacked per tick (ticks, n).
    """
    n = len(simulation.arms)
    state, gains, parameters = _loop_inputs(simulation)
    plant_layout, _ = plant_layouts(n)
    size, joints = plant_layout.size, JOINTS * n
    tick = getattr(team_loop, f"n{n}_controller_tick")
    step = getattr(team_plant, f"n{n}_step")
    period = float(layouts_of(n)[1].get(gains, "period_s"))
    substeps = int(team_loop.PLANT_SUBSTEPS[0])
    latch = plant_layout.index("slipped")
    rates = plant_layout.slice("joint_rates")
    x, tau, controller = state[:size], state[size: size + joints], state[size + joints:]
    rows = []
    for k in range(_ticks(noise, cooperative, relative)):
        controller, torques, *recorded = tick(
            controller, x[plant_layout.slice("joint_positions")], x[rates], tau, noise[k],
            cooperative[k], relative[k], gains)
        x = x.copy()
        x[latch] = 0.0
        for _ in range(substeps):
            x, _, pad_forces, pad_slipping, table_force, _ = step(x, torques, period / substeps,
                                                                   parameters)
        tau = torques
        contact = np.concatenate([pad_forces, pad_slipping, [table_force, x[latch]]])
        rows.append([float(np.max(np.abs(x[rates]))), contact, *recorded])
    final = np.concatenate([x, tau, controller])
    return final, tuple(np.array([row[j] for row in rows]) for j in range(len(rows[0])))


def scan_closed_loop(simulation: TeamState, noise: np.ndarray, cooperative: np.ndarray,
                     relative: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """The same run as :func:`step_closed_loop` in one C call (``n{N}_closed_loop_tick_scan``).

    Arguments and result as :func:`step_closed_loop` (scalar outputs as (ticks,) arrays).
    """
    state, gains, parameters = _loop_inputs(simulation)
    scan = getattr(team_loop, f"n{len(simulation.arms)}_closed_loop_tick_scan")
    ticks = _ticks(noise, cooperative, relative)
    state, *outputs = scan(ticks, state, noise, cooperative, relative, gains, parameters)
    return state, tuple(outputs)


def _ticks(noise: np.ndarray, cooperative: np.ndarray, relative: np.ndarray) -> int:
    ticks = len(noise)
    for name, array in (("cooperative", cooperative), ("relative", relative)):
        if len(array) != ticks:
            raise InputShapeError("closed loop", name, np.shape(array), (ticks, "n"))
    if ticks < 1:
        raise InputShapeError("closed loop", "noise", np.shape(noise), ("ticks >= 1", "7N"))
    return ticks
