"""The team's plant run by the generated step: one C call per control period.

See docs/models.md#team-plant.

:class:`GeneratedPlant` advances the arms, the box, its pads and the table over one control
period with ``team_plant.n{N}_step_repeat`` (:mod:`haptic_codegen.generated.native.team_plant`):
``substeps`` semi-implicit Euler steps of the plant step in one call, the joint torques held
over the period. It is the same graph as the numpy object loop of
:class:`~haptic_codegen.runtime.team.simulation.TeamSimulation` (its ``_plant`` with
:class:`~haptic_codegen.runtime.team.plant.grasped_object.GraspedObject` and
:class:`~haptic_codegen.runtime.team.plant.arm.ArmPlant`), which stays the reference: the tests
compare the two per step and over 2 s of closed loop.

The state lives in the runtime's objects (the joint vectors of a simulation, the box's
pose, twist, anchors and drop counter); :meth:`GeneratedPlant.advance` packs them into the
generated state vector (layout ``TEAM_PLANT_N{N}_STATE``), calls the step and writes them
back: the per-step comparison with the object loop (tests/test_team_plant.py) and
bench/team_plant.py run it so. The simulation's ``backend="generated"`` runs the same plant
inside the fused period (:mod:`haptic_codegen.runtime.team.fused_loop`), whose plant
parameters are :func:`plant_parameters`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from haptic_codegen.generated import layouts
from haptic_codegen.generated._layout import Layout
from haptic_codegen.generated.native import team_plant
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.team.control.arms import ArmConfig
from haptic_codegen.runtime.team.plant.grasped_object import (
    BoxConfig,
    ContactConfig,
    ContactReport,
    GraspedObject,
    TableConfig,
)

__all__ = ["ROBOT_COUNTS", "GeneratedPlant", "plant_parameters"]

#: Team sizes with a generated plant step.
ROBOT_COUNTS: tuple[int, ...] = tuple(int(n) for n in team_plant.ROBOT_COUNTS)
#: The state's fields in vector order (pack() concatenates them in this order).
_STATE_ORDER = ("joint_positions", "joint_rates", "box_position", "box_velocity", "box_rotation",
                "box_angular_velocity", "pad_anchors", "table_anchors", "falling", "drops",
                "slipped")
_CONTACT_FIELDS = ("normal_stiffness_n_per_m", "normal_damping_n_s_per_m",
                   "tangential_stiffness_n_per_m", "tangential_damping_n_s_per_m",
                   "friction_coefficient")


def plant_layouts(robots: int) -> tuple[Layout, Layout]:
    """The state and parameter layouts of team_plant.n{N}_* for N = ``robots``.

    Raises:
        ConfigurationError: no generated plant step for this N.
    """
    if robots not in ROBOT_COUNTS:
        raise ConfigurationError("arms", robots, f"a team of {ROBOT_COUNTS} arms (the sizes with "
                                 "a generated plant step; add N to "
                                 "modeling/team/plant/export.py and run make codegen)")
    return (getattr(layouts, f"TEAM_PLANT_N{robots}_STATE"),
            getattr(layouts, f"TEAM_PLANT_N{robots}_PARAMETERS"))


def plant_parameters(arms: Sequence[ArmConfig], box: BoxConfig | None, pads: ContactConfig,
                     table: TableConfig | None) -> np.ndarray:
    """The parameter vector of the generated plant step (layout TEAM_PLANT_N{N}_PARAMETERS).

    Args:
        arms: The N arms (base positions [m] and yaws [rad], world).
        box: The box, or None (free arms: the box state is frozen and exerts nothing).
        pads: The pad contact (totals over the 4 points of a patch).
        table: The table, or None.

    Returns:
        The (P,) vector [SI units], validated.

    Raises:
        ConfigurationError: N has no generated step, or an entry is out of its range.
    """
    _, parameters = plant_layouts(len(arms))
    box_values = box or BoxConfig()
    table_values = table or TableConfig()
    values: dict[str, object] = {
        "box_present": float(box is not None), "table_present": float(table is not None),
        "box_mass_kg": box_values.mass_kg, "box_size_m": box_values.size_m,
        "box_drop_speed_mps": box_values.drop_speed_mps,
        "pad_patch_half_width_m": pads.patch_half_width_m,
        "table_height_m": table_values.height_m,
    }
    for prefix, contact in (("pad", pads), ("table", table_values.contact)):
        values.update({f"{prefix}_{name}": getattr(contact, name) for name in _CONTACT_FIELDS})
    for i, arm in enumerate(arms, start=1):
        values[f"arm{i}_base_position_m"] = arm.base_position_m
        values[f"arm{i}_base_yaw_rad"] = arm.base_yaw_rad
    vector = parameters.pack(values)
    parameters.validate(vector)
    return vector


class GeneratedPlant:
    """N arms, the box, its pads and the table over one control period, in one C call.

    Args:
        arms: The N arms (N in :data:`ROBOT_COUNTS`).
        box: The box, or None.
        pads: The pad contact.
        table: The table, or None.
        step_s: The integration step dt [s].
        substeps: Steps per control period (>= 1).

    Raises:
        ConfigurationError: N has no generated step, a parameter is out of range, or the
            step is not a finite time > 0 s.
    """

    def __init__(self, arms: Sequence[ArmConfig], box: BoxConfig | None, pads: ContactConfig,
                 table: TableConfig | None, step_s: float, substeps: int) -> None:
        if not (np.isfinite(step_s) and step_s > 0.0):
            raise ConfigurationError("plant_step_s", step_s, "a finite time > 0 s")
        if substeps < 1:
            raise ConfigurationError("substeps", substeps, "an integer >= 1")
        self.robots = len(arms)
        self.layout, _ = plant_layouts(self.robots)
        self.parameters = plant_parameters(arms, box, pads, table)
        self.step_s, self.substeps = float(step_s), int(substeps)
        self._repeat: Callable[..., tuple[np.ndarray, ...]] = getattr(
            team_plant, f"n{self.robots}_step_repeat")
        if self.layout.names != _STATE_ORDER:
            raise ConfigurationError(self.layout.name, self.layout.names,
                                     f"the fields {_STATE_ORDER} in this order (pack() "
                                     "concatenates them): update generated_plant.py")
        self._parts = self.layout.slices()
        self._no_box = [np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.zeros(3),
                        np.zeros(12 * self.robots), np.zeros(24),
                        np.zeros(3)]  # a finite pose, no box; falling, drops, slipped 0

    def pack(self, q: Sequence[np.ndarray], qdot: Sequence[np.ndarray],
             box: GraspedObject | None) -> np.ndarray:
        """The generated state vector of the runtime's objects (layout TEAM_PLANT_N{N}_STATE).

        Args:
            q: Joint angles of each arm, (7,) each [rad].
            qdot: Joint rates of each arm, (7,) each [rad/s].
            box: The box's state object, or None.

        Returns:
            A new state (S,), slip latch 0.
        """
        if box is None:
            return np.concatenate([*q, *qdot, *self._no_box])
        pad_anchors, table_anchors = box.anchors
        return np.concatenate([
            *q, *qdot, box.position, box.velocity, box.rotation.ravel(), box.angular_velocity,
            pad_anchors.ravel(), table_anchors.ravel(),
            np.array([float(box.falling), box.drops, 0.0])])

    def unpack(self, x: np.ndarray, q: list[np.ndarray], qdot: list[np.ndarray],
               box: GraspedObject | None) -> None:
        """Write a generated state back into the runtime's objects.

        The joint vectors become read-only views of ``x`` (the simulation replaces them every
        period and never writes into them; it keeps references to the previous joint rates);
        the box's pose and twist are copied (the box's own step updates them in place), its
        anchors copied into its arrays.

        Args:
            x: State (S,), not modified afterwards by the caller.
            q: The simulation's joint angles per arm, replaced.
            qdot: Its joint rates per arm, replaced.
            box: The box's state object, or None.
        """
        x = x.view()
        x.setflags(write=False)
        parts, n = self._parts, self.robots
        positions = x[parts["joint_positions"]].reshape(n, 7)
        rates = x[parts["joint_rates"]].reshape(n, 7)
        for i in range(n):
            q[i], qdot[i] = positions[i], rates[i]
        if box is not None:
            pad_anchors, table_anchors = box.anchors
            box.position = x[parts["box_position"]].copy()
            box.velocity = x[parts["box_velocity"]].copy()
            box.rotation = x[parts["box_rotation"]].reshape(3, 3).copy()
            box.angular_velocity = x[parts["box_angular_velocity"]].copy()
            pad_anchors.ravel()[:] = x[parts["pad_anchors"]]
            table_anchors.ravel()[:] = x[parts["table_anchors"]]
            box.falling = x[parts["falling"].start] != 0.0
            box.drops = int(x[parts["drops"].start])

    def advance(self, q: list[np.ndarray], qdot: list[np.ndarray], tau: Sequence[np.ndarray],
                box: GraspedObject | None) -> tuple[ContactReport | None, bool]:
        """One control period: ``substeps`` generated steps with the torques held.

        Args:
            q: Joint angles of each arm, (7,) each [rad], replaced by their next values.
            qdot: Joint rates of each arm, (7,) each [rad/s], replaced.
            tau: Joint torques of each arm, (7,) each [N m].
            box: The box's state object (updated), or None.

        Returns:
            The contact report of the last step (None without a box) and whether a touching
            pad point slipped in any step of the period.

        Raises:
            NonFiniteInputError, DomainError: a non-finite state or torque (the state
                diverged).
        """
        x, _, pad_forces, pad_slipping, table_force, falling = self._repeat(
            self.substeps, self.pack(q, qdot, box), np.concatenate(tau), self.step_s,
            self.parameters)
        self.unpack(x, q, qdot, box)
        if box is None:
            return None, False
        report = ContactReport(pad_forces, pad_slipping != 0.0, float(table_force),
                               bool(falling != 0.0))
        return report, bool(x[self._parts["slipped"].start] != 0.0)
