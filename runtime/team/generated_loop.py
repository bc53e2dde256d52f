"""The generated team controller's vectors: a simulation's state and gains packed and unpacked.

See docs/models.md#team-loop.

The generated control tick ``team_loop.n{N}_controller_tick`` (projections, impedances
(paper T eqs. 11-15), resolved-rate IK, joint servo and wrench estimation fused in one C
function) takes the controller state and the gains as flat vectors (layouts
``team_loop.n{N}_controller_state`` and ``team_loop.n{N}_gains``). :func:`controller_state`
and :func:`controller_gains` pack them from a :class:`TeamSimulation`'s objects,
:func:`load_controller_state` writes a state back. The closed loop that runs the tick and the
plant in one call (``TeamSimulationConfig(backend="generated")``) is in
:mod:`haptic_codegen.runtime.team.fused_loop`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from haptic_codegen.generated import layouts
from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.native import team_loop
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.team.control.arms import Arm
from haptic_codegen.runtime.team.control.impedance import SubtaskImpedance
from haptic_codegen.runtime.team.plant.grasped_object import (
    BoxConfig,
    ContactConfig,
    GraspedObject,
    TableConfig,
)

__all__ = ["JOINTS", "TeamState", "controller_gains", "controller_state", "layouts_of",
           "load_controller_state"]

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
    """The controller-state and gains layouts of N = ``robots`` (team_loop.n{N}_*).

    Raises:
        ConfigurationError: no generated team_loop functions for this N.
    """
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
