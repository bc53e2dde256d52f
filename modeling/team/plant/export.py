"""Registration of the team plant step (docs/models.md#team-plant) in the codegen choke point.

The system ``team_plant`` carries :func:`haptic_codegen.modeling.team.plant.step.team_plant_step`
for N = 2 and N = 3 arms as ``n{N}_step`` with a C ``n{N}_step_repeat`` (the substeps of one
control period in one call), and the layouts of its state and parameter vectors
(``TEAM_PLANT_N2_STATE``, ``TEAM_PLANT_N2_PARAMETERS``, ... in
``haptic_codegen.generated.layouts``).
"""

from __future__ import annotations

from haptic_codegen.modeling.registry import (
    ExportedFunction,
    Port,
    SystemExport,
    exported,
    register_system,
)
from haptic_codegen.modeling.team.plant.layouts import JOINTS, parameter_layout, state_layout
from haptic_codegen.modeling.team.plant.step import GRAVITY_MPS2, team_plant_step

__all__ = ["ROBOT_COUNTS", "team_plant_export"]

#: Team sizes N exported; other sizes are built with team_plant_step(N).
ROBOT_COUNTS: tuple[int, ...] = (2, 3)

_HINT = ("a non-finite state for finite inputs: M(q) is positive definite for every q, so the "
         "state diverged (a box size, mass or stiffness out of range, or a step too long for "
         "the contact stiffness: keep sqrt(k_n / m) dt well below 2)")


def _step(robots: int) -> ExportedFunction:
    n = robots
    plant = team_plant_step(n)
    states, parameters = state_layout(n), parameter_layout(n)
    return exported(
        "team_plant", f"n{n}_step",
        f"One semi-implicit Euler step of {n} LWR 4+ arms, the box, its pads and the table.",
        "paper T section V-A (the simulated team); docs/models.md#team-plant and #arms; "
        "haptic_codegen.modeling.team.plant.step",
        ((Port("state", (states.size,), "SI", f"layout {states.name}"), plant.state),
         (Port("joint_torques", (JOINTS * n,), "N m",
               "tau_1, ..., tau_N stacked, held over the step"), plant.joint_torques),
         (Port("step", (), "s", "integration step dt"), plant.step),
         (Port("parameters", (parameters.size,), "SI", f"layout {parameters.name}",
               kind="parameters"), plant.parameters)),
        ((Port("next_state", (states.size,), "SI", "state after the step"), plant.next_state),
         (Port("flange_wrenches", (6 * n,), "N | N m",
               "wrench of the box on each flange at the start of the step, world"),
          plant.flange_wrenches),
         (Port("pad_normal_forces", (n,), "N", "total normal force of each pad"),
          plant.pad_normal_forces),
         (Port("pad_slipping", (n,), "1", "1 where a touching point of the pad slips"),
          plant.pad_slipping),
         (Port("table_normal_force", (), "N", "total normal force of the table"),
          plant.table_normal_force),
         (Port("falling", (), "1", "1 when the box falls in this step"), plant.falling)),
        _HINT, repeatable=True,
    )


@register_system("team_plant")
def team_plant_export() -> SystemExport:
    """The team's plant step for N = 2 and N = 3 arms (docs/models.md#team-plant)."""
    return SystemExport(
        name="team_plant",
        summary="Generated robot-team plant (docs/models.md#team-plant): N LWR 4+ arms, the "
                "box, its pads and the table, one semi-implicit Euler step.",
        functions=tuple(_step(n) for n in ROBOT_COUNTS),
        constants={"ROBOT_COUNTS": tuple(float(n) for n in ROBOT_COUNTS),
                   "GRAVITY_MPS2": (GRAVITY_MPS2,)},
        layouts=tuple(layout for n in ROBOT_COUNTS
                      for layout in (state_layout(n), parameter_layout(n))),
    )
