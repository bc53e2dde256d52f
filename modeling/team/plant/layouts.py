"""The named layouts of the robot team's plant step: its state and its parameters.

See docs/models.md#team-plant. The one definition of what each entry of the flat vectors of
:func:`haptic_codegen.modeling.team.plant.step.team_plant_step` means, for N robots:
``make codegen`` writes them to ``haptic_codegen.generated.layouts`` as
``TEAM_PLANT_N2_STATE``, ``TEAM_PLANT_N2_PARAMETERS`` (and ``N3``), and the runtime packs and
unpacks by name.
"""

from __future__ import annotations

from functools import cache

from haptic_codegen.generated._layout import Field, Layout

__all__ = ["JOINTS", "PAD_POINTS", "TABLE_CORNERS", "parameter_layout", "state_layout"]

JOINTS = 7  # per LWR 4+ arm
PAD_POINTS = 4  # points of each square pad patch
TABLE_CORNERS = 8  # box corners that may touch the table


@cache
def state_layout(robots: int) -> Layout:
    """State of the plant step of ``robots`` arms holding the box (docs/models.md#team-plant).

    Args:
        robots: N >= 1.

    Returns:
        The layout ``team_plant.n{N}_state``.
    """
    n = robots
    return Layout(f"team_plant.n{n}_state", (
        Field("joint_positions", JOINTS * n, "rad", "q_1, ..., q_N stacked (7 per arm)"),
        Field("joint_rates", JOINTS * n, "rad/s", "qdot_1, ..., qdot_N stacked"),
        Field("box_position", 3, "m", "centre of mass of the box, world"),
        Field("box_velocity", 3, "m/s", "its velocity, world"),
        Field("box_rotation", 9, "1", "box axes in world components, R row by row "
              "(numpy R.ravel())"),
        Field("box_angular_velocity", 3, "rad/s", "world components"),
        Field("pad_anchors", 3 * PAD_POINTS * n, "m",
              "elastic tangential displacement delta of every pad point (pad, point, xyz), "
              "world"),
        Field("table_anchors", 3 * TABLE_CORNERS, "m",
              "delta of every box corner on the table (corner, xyz), world"),
        Field("falling", 1, "1", "1 while the box falls (the contact report's flag)"),
        Field("drops", 1, "1", "number of drops so far (rising edges of falling)"),
        Field("slipped", 1, "1", "latch: 1 once a touching pad point slipped; the caller "
              "clears it each period"),
    ))


@cache
def parameter_layout(robots: int) -> Layout:
    """Parameters of the plant step of ``robots`` arms (docs/models.md#team-plant).

    Stiffness and damping are totals of a whole contact (a pad patch of 4 points, the 4
    resting corners on the table), as in the runtime's ContactConfig.

    Args:
        robots: N >= 1.

    Returns:
        The layout ``team_plant.n{N}_parameters``.
    """
    def contact(prefix: str, what: str) -> tuple[Field, ...]:
        return (
            Field(f"{prefix}_normal_stiffness_n_per_m", 1, "N/m", f"k_n of {what}",
                  minimum=0.0, strict=True),
            Field(f"{prefix}_normal_damping_n_s_per_m", 1, "N s/m", f"c_n of {what}",
                  minimum=0.0),
            Field(f"{prefix}_tangential_stiffness_n_per_m", 1, "N/m", f"k_t of {what}",
                  minimum=0.0, strict=True),
            Field(f"{prefix}_tangential_damping_n_s_per_m", 1, "N s/m", f"c_t of {what}",
                  minimum=0.0),
            Field(f"{prefix}_friction_coefficient", 1, "1", f"Coulomb mu of {what}",
                  minimum=0.0),
        )

    arms = tuple(field for i in range(1, robots + 1) for field in (
        Field(f"arm{i}_base_position_m", 3, "m", f"base origin of arm {i}, world"),
        Field(f"arm{i}_base_yaw_rad", 1, "rad", f"rotation of arm {i}'s base about world z"),
    ))
    return Layout(f"team_plant.n{robots}_parameters", (
        Field("box_present", 1, "1", "1: the box is simulated; 0: free arms, box state frozen",
              minimum=0.0),
        Field("table_present", 1, "1", "1: the table touches the box; 0: no table",
              minimum=0.0),
        Field("box_mass_kg", 1, "kg", "mass of the homogeneous box", minimum=0.0, strict=True),
        Field("box_size_m", 3, "m", "edge lengths along the box's x, y, z axes",
              minimum=0.0, strict=True),
        Field("box_drop_speed_mps", 1, "m/s", "sinking speed relative to the pads that counts "
              "as a drop", minimum=0.0, strict=True),
        *contact("pad", "one pad patch"),
        Field("pad_patch_half_width_m", 1, "m", "half side of the square pad patch",
              minimum=0.0, strict=True),
        Field("table_height_m", 1, "m", "height of the table top z = h, world"),
        *contact("table", "the table (4 resting corners)"),
        *arms,
    ))
