"""The team's control tick as one generated call, and the fault-free closed loop as one scan.

See docs/models.md#team-loop.

:class:`GeneratedController` runs the control tick of a :class:`TeamSimulation` through the
generated ``team_loop.n{N}_controller_tick`` (projections, impedances, resolved-rate IK,
joint servo and wrench estimation fused in one C function) instead of the numpy steps of
:meth:`TeamSimulation.tick`, which stays the reference (the tests compare the two to 1e-9
over 1000 ticks). The simulation's objects keep the state: each tick packs it into the
kernel's vectors and unpacks the result, so the numpy plant, the box and the fault counts
work unchanged; the torque-sensor noise is drawn from the simulation's own seeded generator.

The whole period (tick and plant) as one generated call, and a run as one scan, are in
:mod:`haptic_codegen.runtime.team.fused_loop`.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Protocol

import numpy as np

from haptic_codegen.generated import layouts
from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.native import team_loop
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.team.control.arms import Arm
from haptic_codegen.runtime.team.control.impedance import SubtaskImpedance
from haptic_codegen.runtime.team.plant.grasped_object import (
    BoxConfig,
    ContactConfig,
    ContactReport,
    GraspedObject,
    TableConfig,
)
from haptic_codegen.runtime.team.tick_result import TickResult

__all__ = ["ControlOutputs", "GeneratedController", "TeamState", "controller_gains",
           "controller_state", "load_controller_state"]

JOINTS = 7


class _Switches(Protocol):
    """The settings read here of a (frozen, so read-only) ``TeamSimulationConfig``."""

    @property
    def wrench_feedback(self) -> bool: ...
    @property
    def acceleration_compensation(self) -> bool: ...
    @property
    def box(self) -> BoxConfig | None: ...
    @property
    def pads(self) -> ContactConfig: ...
    @property
    def table(self) -> TableConfig | None: ...


class TeamState(Protocol):
    """What this module reads and writes of a team simulation (``TeamSimulation``)."""

    arms: list[Arm]
    period: float
    q: list[np.ndarray]
    qdot: list[np.ndarray]
    tau: list[np.ndarray]
    qdot_previous: list[np.ndarray]
    p_ref: list[np.ndarray]
    R_ref: list[np.ndarray]
    q_ref: list[np.ndarray]
    cooperative: SubtaskImpedance
    #: One relative impedance per consecutive pair (i, i+1), N - 1 of them.
    relatives: list[SubtaskImpedance]
    counts: dict[str, int]
    box: GraspedObject | None

    @property
    def config(self) -> _Switches:
        """The simulation's configuration (read only)."""


def layouts_of(robots: int) -> tuple[Layout, Layout]:
    try:
        return (getattr(layouts, f"TEAM_LOOP_N{robots}_CONTROLLER_STATE"),
                getattr(layouts, f"TEAM_LOOP_N{robots}_GAINS"))
    except AttributeError:
        raise ConfigurationError("arms", robots, "a team of "
                                 f"{' or '.join(str(int(n)) for n in team_loop.ROBOT_COUNTS)} "
                                 "arms (the generated team_loop functions)") from None


def _zero_order_hold(impedance: SubtaskImpedance) -> tuple[np.ndarray, np.ndarray]:
    maps = []
    for Phi, Gamma in (impedance._translation, impedance._rotation):
        maps.append(np.array([Phi[0, 0], Phi[0, 1], Phi[1, 0], Phi[1, 1], Gamma[0], Gamma[1]]))
    return maps[0], maps[1]


def controller_gains(simulation: TeamState) -> np.ndarray:
    """The gains vector (layout team_loop.n{N}_gains) of a simulation's arms and impedances.

    Args:
        simulation: The team simulation (its arms' bases, servos, IK, the impedances' exact
            one-period maps (paper T eq. 15), the period and switches).

    Returns:
        The vector, shape (layout size,), SI units.
    """
    arms, config = simulation.arms, simulation.config
    _, gains = layouts_of(len(arms))
    cooperative, relative = simulation.cooperative, simulation.relatives[0]
    cooperative_maps, relative_maps = _zero_order_hold(cooperative), _zero_order_hold(relative)
    return gains.pack(
        base_position_m=np.concatenate([arm.plant.base_position for arm in arms]),
        base_yaw_rad=[arm.config.base_yaw_rad for arm in arms],
        servo_stiffness=np.concatenate([arm.servo.stiffness for arm in arms]),
        servo_damping=np.concatenate([arm.servo.damping for arm in arms]),
        torque_noise_std_nm=[arm.config.servo.torque_noise_std_nm for arm in arms],
        ik_pose_gain_per_s=[arm.config.ik.pose_gain_per_s for arm in arms],
        ik_posture_gain_per_s=[arm.config.ik.posture_gain_per_s for arm in arms],
        ik_damping=[arm.config.ik.damping for arm in arms],
        home_rad=np.concatenate([arm.home for arm in arms]),
        cooperative_translation=cooperative_maps[0], cooperative_rotation=cooperative_maps[1],
        cooperative_kappa=cooperative.gains.rotational_stiffness_nm_per_rad,
        relative_translation=relative_maps[0], relative_rotation=relative_maps[1],
        relative_kappa=relative.gains.rotational_stiffness_nm_per_rad,
        period_s=simulation.period,
        wrench_feedback=1.0 if config.wrench_feedback else 0.0,
        acceleration_compensation=1.0 if config.acceleration_compensation else 0.0)


def _frozen(array: np.ndarray) -> np.ndarray:
    """A kernel's fresh output made read-only (no other reference to it is kept)."""
    array.flags.writeable = False
    return array


def _impedance_state(impedance: SubtaskImpedance) -> np.ndarray:
    return np.concatenate([impedance.position_error, impedance.velocity_error,
                           impedance.rotation_error, impedance.angular_velocity_error])


def controller_state(simulation: TeamState) -> np.ndarray:
    """The controller state (layout team_loop.n{N}_controller_state) of a simulation.

    Returns:
        [qdot_previous, p_ref, R_ref (row-major), q_ref, cooperative, relative impedance
        errors], shape (layout size,), SI units.
    """
    state, _ = layouts_of(len(simulation.arms))
    return state.pack(
        qdot_previous=np.concatenate(simulation.qdot_previous),
        p_ref=np.concatenate(simulation.p_ref),
        R_ref=np.concatenate([R.ravel() for R in simulation.R_ref]),
        q_ref=np.concatenate(simulation.q_ref),
        cooperative=_impedance_state(simulation.cooperative),
        relative=np.concatenate([_impedance_state(r) for r in simulation.relatives]))


def load_controller_state(simulation: TeamState, vector: np.ndarray) -> None:
    """Write a controller state vector back into the simulation's objects (the inverse)."""
    robots = len(simulation.arms)
    layout, _ = layouts_of(robots)
    # Every field has several entries here (unpack() gives floats only for size-1 fields).
    parts = {name: np.atleast_1d(value)
             for name, value in layout.unpack(np.asarray(vector, dtype=float)).items()}
    for i in range(robots):
        simulation.qdot_previous[i] = parts["qdot_previous"][JOINTS * i: JOINTS * (i + 1)]
        simulation.p_ref[i] = parts["p_ref"][3 * i: 3 * i + 3]
        simulation.R_ref[i] = parts["R_ref"][9 * i: 9 * i + 9].reshape(3, 3)
        simulation.q_ref[i] = parts["q_ref"][JOINTS * i: JOINTS * (i + 1)]
    impedances = [simulation.cooperative, *simulation.relatives]
    errors = np.concatenate([parts["cooperative"], parts["relative"]])
    for k, impedance in enumerate(impedances):
        block = errors[12 * k: 12 * k + 12]
        impedance.position_error, impedance.velocity_error = block[0:3], block[3:6]
        impedance.rotation_error, impedance.angular_velocity_error = block[6:9], block[9:12]


@dataclass(frozen=True)
class ControlOutputs:
    """What one generated control tick returned (ports of ``n{N}_controller_tick``).

    Attributes:
        command: (v_c^d (6,), v_r^d (6(N-1),)) [m/s | rad/s], world.
        outputs: The kernel's outputs after the state: torques (7N) [N m], then the
            recorded quantities in port order (docs/models.md#team-loop).
    """

    command: tuple[np.ndarray, np.ndarray]
    outputs: tuple[np.ndarray, ...]


class GeneratedController:
    """The control tick of ``simulation`` by the generated kernel (module docstring).

    Args:
        simulation: The simulation whose tick this replaces; its gains are read once.

    Attributes:
        state: The controller state (layout team_loop.n{N}_controller_state), the
            authoritative copy while the generated tick runs: the simulation's reference
            poses, joint references and impedance errors are written back only by
            :meth:`write_back` (nothing else reads them during a run).
        gains: The gains vector (layout team_loop.n{N}_gains), read once.
    """

    def __init__(self, simulation: TeamState) -> None:
        self.robots = len(simulation.arms)
        self.gains = controller_gains(simulation)
        self.state = controller_state(simulation)
        self._kernel = getattr(team_loop, f"n{self.robots}_controller_tick")

    def write_back(self, simulation: TeamState) -> None:
        """Write :attr:`state` into the simulation's objects (reference poses, impedances)."""
        load_controller_state(simulation, self.state)

    def control(self, simulation: TeamState, command: tuple[np.ndarray, np.ndarray],
                noise: np.ndarray) -> ControlOutputs:
        """Steps 1-5 of the tick (docs/models.md#team-loop); the plant is the caller's.

        Args:
            simulation: Its joint state is read, its torques and fault counts updated.
            command: v_c^d (6,) and v_r^d (6(N-1),) [m/s | rad/s], world.
            noise: Standard-normal torque-sensor draws, shape (N, 7) [1].

        Returns:
            The command and the kernel's outputs.

        Raises:
            NonFiniteInputError, DomainError: the state diverged.
        """
        n = self.robots
        v_c_d, v_r_d = (np.asarray(part, dtype=float) for part in command)
        self.state, *outputs = self._kernel(
            self.state, np.concatenate(simulation.q), np.concatenate(simulation.qdot),
            np.concatenate(simulation.tau), np.asarray(noise, dtype=float).ravel(), v_c_d, v_r_d,
            self.gains)
        torques, clipped = outputs[0], outputs[-1]
        simulation.tau = [torques[JOINTS * i: JOINTS * (i + 1)].copy() for i in range(n)]
        simulation.counts["joint_limit"] += int(clipped[:n].sum())
        simulation.counts["torque_limit"] += int(clipped[n:].sum())
        return ControlOutputs((v_c_d, v_r_d), tuple(outputs))

    @staticmethod
    def result(simulation: TeamState, time: float, control: ControlOutputs,
               report: ContactReport | None) -> TickResult:
        """The TickResult of a generated tick after the plant (fields as the numpy tick's)."""
        (torques, v_s, h_hat, h_c, h_r, v_c_ref, v_r_ref, offsets, grips, reference_relative,
         cooperative_relative, _) = control.outputs
        box = simulation.box if report is not None else None
        return TickResult(
            time_s=time, subtask_twist=_frozen(v_s),
            desired_cooperative=snapshot(control.command[0]),
            desired_relative=snapshot(control.command[1]),
            reference_cooperative=_frozen(v_c_ref), reference_relative=_frozen(v_r_ref),
            flange_wrenches=_frozen(h_hat), cooperative_wrench=_frozen(h_c),
            relative_wrench=_frozen(h_r), flange_offset=_frozen(offsets[:3]),
            grip_force_n=float(np.ravel(grips)[0]),
            reference_relative_velocity=_frozen(reference_relative[:3]),
            cooperative_reference_relative_twist=_frozen(cooperative_relative),
            contact=report,
            box_position=snapshot(box.position) if box is not None else None,
            box_velocity=snapshot(box.velocity) if box is not None else None,
            joint_positions=snapshot(np.concatenate(simulation.q)),
            joint_torques=_frozen(torques),
            fault_counts=MappingProxyType(dict(simulation.counts)))
