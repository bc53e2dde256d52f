"""The team's whole control period as one generated call, and a fault-free run as one scan.

See docs/models.md#team-loop.

``team_loop.n{N}_closed_loop_tick`` is the generated control tick followed by two steps of
the generated team plant (arms, box, pads, table; ``team_plant.n{N}_step``):

* :class:`FusedLoop` runs a :class:`TeamSimulation` period by period through it
  (``TeamSimulationConfig.fused_loop``): one C call a tick, the joint and box state written
  back into the simulation's objects after each call (the teleoperation loop and the log
  read them), the controller state kept in the kernel's vector;
* :func:`scan_closed_loop` runs a whole fault-free run with precomputed commands in one C
  call (``n{N}_closed_loop_tick_scan``), bit-identical to the object-by-object loop
  :func:`step_closed_loop`, which calls the generated controller tick and plant step one by
  one from Python.
"""

from __future__ import annotations

import numpy as np

from haptic_codegen.generated import layouts
from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.native import team_loop, team_plant
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import InputShapeError
from haptic_codegen.runtime.team.generated_loop import (
    JOINTS,
    ControlOutputs,
    GeneratedController,
    TeamState,
    controller_gains,
    controller_state,
    layouts_of,
)
from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig, ContactConfig, ContactReport
from haptic_codegen.runtime.team.tick_result import TickResult

__all__ = ["FusedLoop", "plant_parameters", "plant_state", "scan_closed_loop",
           "step_closed_loop"]


def _plant_layouts(robots: int) -> tuple[Layout, Layout]:
    return (getattr(layouts, f"TEAM_PLANT_N{robots}_STATE"),
            getattr(layouts, f"TEAM_PLANT_N{robots}_PARAMETERS"))


def plant_state(simulation: TeamState) -> np.ndarray:
    """The team plant's state (layout team_plant.n{N}_state) of a simulation, slip latch 0.

    Returns:
        Joint angles and rates, the box's pose and velocities, the contacts' anchors and
        the drop flags, shape (layout size,), SI units (a resting box when there is none).
    """
    state, _ = _plant_layouts(len(simulation.arms))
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


def plant_parameters(simulation: TeamState) -> np.ndarray:
    """The team plant's parameters (layout team_plant.n{N}_parameters) of a simulation."""
    arms = simulation.arms
    _, parameters = _plant_layouts(len(arms))
    config = simulation.config
    box, pads = config.box, config.pads
    table = config.table
    values: dict[str, object] = {
        "box_present": 0.0 if box is None else 1.0,
        "table_present": 0.0 if table is None else 1.0,
        "pad_patch_half_width_m": pads.patch_half_width_m,
        "table_height_m": table.height_m if table is not None else 0.0}
    box = box if box is not None else BoxConfig()
    values.update(box_mass_kg=box.mass_kg, box_size_m=box.size_m,
                  box_drop_speed_mps=box.drop_speed_mps)
    table_contact = table.contact if table is not None else ContactConfig()
    for prefix, contact in (("pad", pads), ("table", table_contact)):
        for name in ("normal_stiffness_n_per_m", "normal_damping_n_s_per_m",
                     "tangential_stiffness_n_per_m", "tangential_damping_n_s_per_m",
                     "friction_coefficient"):
            values[f"{prefix}_{name}"] = getattr(contact, name)
    for i, arm in enumerate(arms, start=1):
        values[f"arm{i}_base_position_m"] = arm.plant.base_position
        values[f"arm{i}_base_yaw_rad"] = arm.config.base_yaw_rad
    return parameters.pack(values)


class FusedLoop:
    """A simulation's periods by ``n{N}_closed_loop_tick`` (module docstring).

    Args:
        simulation: The run; its state, gains and plant parameters are read once.

    Attributes:
        state: [plant, tau, controller], the authoritative copy during the run.
    """

    def __init__(self, simulation: TeamState) -> None:
        n = self.robots = len(simulation.arms)
        self.state, self.gains, self.parameters = _loop_inputs(simulation)
        layout = _plant_layouts(n)[0]
        self._plant_size = layout.size
        self._slices = layout.slices()
        self._kernel = getattr(team_loop, f"n{n}_closed_loop_tick")

    def tick(self, simulation: TeamState, time: float, command: tuple[np.ndarray, np.ndarray],
             noise: np.ndarray) -> tuple[TickResult, float]:
        """One period: the kernel call, then the simulation's joints, box and counts updated.

        Args:
            simulation: Its objects receive the new joint and box state and fault counts.
            time: Time of the tick [s].
            command: v_c^d (6,), v_r^d (6(N-1),) [m/s | rad/s], world.
            noise: Standard-normal torque-sensor draws, (N, 7) [1].

        Returns:
            The tick's result and max |qdot| after the period [rad/s] (the caller's
            servo-divergence check).

        Raises:
            NonFiniteInputError, DomainError: the state diverged.
        """
        n, parts = self.robots, self._slices
        v_c_d, v_r_d = (np.asarray(part, dtype=float) for part in command)
        state, speed, contact, *recorded = self._kernel(
            self.state, np.asarray(noise, dtype=float).ravel(), v_c_d, v_r_d, self.gains,
            self.parameters)
        self.state = state
        q, qdot = state[parts["joint_positions"]], state[parts["joint_rates"]]
        # a copy: the log and the teleoperation loop keep the tick's torques
        torques = state[self._plant_size: self._plant_size + JOINTS * n].copy()
        for i in range(n):
            part = slice(JOINTS * i, JOINTS * (i + 1))
            simulation.q[i], simulation.qdot[i], simulation.tau[i] = q[part], qdot[part], \
                torques[part]
        clipped = recorded[-1]
        counts = simulation.counts
        counts["joint_limit"] += int(clipped[:n].sum())
        counts["torque_limit"] += int(clipped[n:].sum())
        report = None
        box = simulation.box
        if box is not None:
            box.position, box.velocity = state[parts["box_position"]], state[parts["box_velocity"]]
            box.rotation = state[parts["box_rotation"]].reshape(3, 3)
            box.angular_velocity = state[parts["box_angular_velocity"]]
            box._pad_anchors = state[parts["pad_anchors"]].reshape(box._pad_anchors.shape)
            box._table_anchors = state[parts["table_anchors"]].reshape(8, 3)
            box._falling = bool(state[parts["falling"]][0])
            box.drops = int(state[parts["drops"]][0])
            counts["object_drop"] = box.drops
            counts["pad_slip_ticks"] += int(contact[-1] != 0.0)
            report = ContactReport(snapshot(contact[:n]), contact[n: 2 * n] != 0.0,
                                   float(contact[2 * n]), box._falling)
        control = ControlOutputs((v_c_d, v_r_d), (torques, *recorded))
        return GeneratedController.result(simulation, time, control, report), float(speed)


def _loop_inputs(simulation: TeamState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    state = np.concatenate([plant_state(simulation), *simulation.tau,
                            controller_state(simulation)])
    return state, controller_gains(simulation), plant_parameters(simulation)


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
    plant_layout, _ = _plant_layouts(n)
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
