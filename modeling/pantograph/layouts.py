"""The named layouts of the Pantograph's vectors: parameters, controller state, gains, plant.

The one definition of what each entry of a flat vector means: the symbolic models read their
inputs through these layouts, ``make codegen`` writes them to
``haptic_codegen.generated.layouts``, and the runtime and the tests pack and unpack by name.
See docs/conventions.md#pantograph (parameters) and docs/models.md#dobc (controller).
"""

from __future__ import annotations

from haptic_codegen.generated._layout import Field, Layout
from haptic_codegen.modeling.dobc.layouts import control_gains_layout, control_state_layout

__all__ = ["CONTROL_GAINS", "CONTROL_STATE", "LOOP_HARDWARE", "LOOP_STATE", "PARAMETERS",
           "PLANT_ENVIRONMENT", "PLANT_STATE"]


def _links(prefix: str, unit: str, what: str, strict: bool = True,
           within_link: bool = False) -> tuple[Field, ...]:
    return tuple(Field(f"{prefix}{i}", 1, unit, f"{what} of link {i}", minimum=0.0,
                       strict=strict, at_most=f"l{i}" if within_link else None)
                 for i in range(1, 5))


#: The 18-entry parameter vector p (TABLE II of paper P; docs/conventions.md#pantograph), with
#: the physical range of each entry: positive lengths, masses and centroidal inertias, centres
#: of mass on their links.
PARAMETERS = Layout("pantograph.parameters", (
    *_links("l", "m", "length"),
    Field("l5", 1, "m", "base length: motor 2 at (-l5, 0)", minimum=0.0, strict=True),
    *_links("m", "kg", "mass"),
    *_links("c", "m", "distance from the proximal joint to the centre of mass",
            strict=False, within_link=True),
    *_links("Ic", "kg m^2", "inertia about the centre of mass (joint value - m c^2)"),
    Field("I_motor", 1, "kg m^2", "rotor inertia of each motor", minimum=0.0),
))

#: State of the fused DOBC control tick (paper P eqs. 18-24 as in docs/models.md#dobc): the
#: generic DOBC layout (:mod:`haptic_codegen.modeling.dobc.layouts`) with n = m = 2.
CONTROL_STATE = control_state_layout("pantograph", 2, 2)

#: Gains of the control tick: one K_t and one I_max shared by the two motors.
CONTROL_GAINS = control_gains_layout("pantograph", 2, per_joint_motors=False)

#: State of the plant step: the device and the operator's hand.
PLANT_STATE = Layout("pantograph.plant_state", (
    Field("theta", 2, "rad", "motor angles [theta1, theta5]"),
    Field("thetadot", 2, "rad/s", "motor rates"),
    Field("hand_position", 2, "m", "position of the operator's hand, base frame"),
    Field("hand_velocity", 2, "m/s", "velocity of the operator's hand, base frame"),
))

#: Environment of the plant step: the hand model, the Nano17 contact and joint friction.
PLANT_ENVIRONMENT = Layout("pantograph.plant_environment", (
    Field("hand_engaged", 1, "1", "1 when the hand grasps the handle, else 0"),
    Field("hand_mass_kg", 1, "kg", "mass of the hand model"),
    Field("hand_stiffness_n_per_m", 1, "N/m", "hand to its reference trajectory"),
    Field("hand_damping_n_s_per_m", 1, "N s/m", "hand to its reference trajectory"),
    Field("grasp_stiffness_n_per_m", 1, "N/m", "hand-handle coupling"),
    Field("grasp_damping_n_s_per_m", 1, "N s/m", "hand-handle coupling"),
    Field("sensor_engaged", 1, "1", "1 when the handle is clamped on the Nano17, else 0"),
    Field("sensor_stiffness_n_per_m", 1, "N/m", "Nano17 contact"),
    Field("sensor_damping_n_s_per_m", 1, "N s/m", "Nano17 contact"),
    Field("sensor_anchor_x_m", 1, "m", "Nano17 anchor, base frame"),
    Field("sensor_anchor_y_m", 1, "m", "Nano17 anchor, base frame"),
    Field("viscous_friction_nm_s_per_rad", 1, "N m s/rad", "joint friction"),
    Field("coulomb_friction_nm", 1, "N m", "joint friction"),
    Field("friction_velocity_scale_rad_s", 1, "rad/s", "smoothing of the Coulomb term"),
))

#: Hardware and safety settings of the closed-loop tick.
LOOP_HARDWARE = Layout("pantograph.loop_hardware", (
    Field("encoder_counts_per_turn", 1, "1", "counts per revolution after decoding"),
    Field("dac_step_v", 1, "V", "DAC resolution"),
    Field("dac_half_range_codes", 1, "1", "2^(bits - 1)"),
    Field("amplifier_gain_a_per_v", 1, "A/V", "alpha of I = alpha V"),
    Field("amplifier_limit_a", 1, "A", "amplifier output limit (by magnitude)"),
    Field("workspace_x_min_m", 1, "m", "workspace rectangle, base frame"),
    Field("workspace_x_max_m", 1, "m", "workspace rectangle, base frame"),
    Field("workspace_y_min_m", 1, "m", "workspace rectangle, base frame"),
    Field("workspace_y_max_m", 1, "m", "workspace rectangle, base frame"),
    Field("min_transmission_rad", 1, "rad", "smallest transmission angle that renders"),
    Field("hand_force_limit_n", 1, "N", "felt force above which the loop latches"),
    Field("brake_damping_nm_s_per_rad", 1, "N m s/rad",
          "joint damping of the velocity brake outside the workspace"),
))

#: State of the closed-loop tick: plant, controller, and the safety latch.
LOOP_STATE = Layout("pantograph.loop_state", (
    Field("plant", PLANT_STATE.size, "SI", "the plant state, layout pantograph.plant_state"),
    Field("controller", CONTROL_STATE.size, "SI",
          "the controller state, layout pantograph.control_state"),
    Field("latched", 1, "1", "1 once a safety limit latched (read as a boolean), else 0"),
))
