"""The simulation functions of a user device package (``haptic-codegen codegen --dobc``).

``plant_step`` (with ``plant_step_repeat``,
:mod:`haptic_codegen.modeling.dobc.device_plant`) and ``closed_loop_tick`` (with
``closed_loop_tick_scan``, :mod:`haptic_codegen.modeling.dobc.device_loop`), and their layouts
``<name>.plant_state``, ``.plant_environment``, ``.loop_hardware`` and ``.loop_state``: what
``haptic-codegen device simulate`` runs (docs/devices.md#simulating-a-device).
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca

from haptic_codegen.modeling.devices.model import DeviceModel
from haptic_codegen.modeling.dobc.device_loop import PLANT_SUBSTEPS, build_device_loop
from haptic_codegen.modeling.dobc.device_plant import build_device_plant, task_coordinates
from haptic_codegen.modeling.registry import Port, SystemExport, exported

__all__ = ["simulated", "with_simulation"]

_SINGULAR = ("M(q) is singular or the closed chain cannot be assembled at this state: keep "
             "the device inside the workspace of its description")


def simulated(model: DeviceModel) -> bool:
    """Whether the device gets the simulation functions (every device with DOBC ticks)."""
    return model.dof >= 1


def with_simulation(system: SystemExport, model: DeviceModel) -> SystemExport:
    """``system`` with its DOBC ticks (``with_dobc``) plus the simulation functions.

    Args:
        system: The device's export with ``control_tick`` and the ``<name>.control_state``
            and ``<name>.control_gains`` layouts.
        model: The device (any task axes; rotational ones with their orientation error).

    Returns:
        The export with ``plant_step`` and ``closed_loop_tick``, the four
        layouts and the constant ``LOOP_PLANT_SUBSTEPS``.
    """
    name, n, m = model.name, model.dof, len(model.task_axes)
    axes = "".join(model.task_axes)
    layouts = {layout.name: layout for layout in system.layouts}
    controller = layouts[f"{name}.control_state"]
    gains = layouts[f"{name}.control_gains"]
    ticks = {function.quantity: function for function in system.functions}
    plant = build_device_plant(model)
    state_port = Port("state", (plant.state_layout.size,), "rad, rad/s, m, m/s",
                      f"layout {plant.state_layout.name}")
    plant_function = exported(
        name, "plant_step",
        "One RK4 step of the simulated device, the operator's hand and the clamp.",
        "docs/models.md#device-plant; haptic_codegen.modeling.dobc.device_plant",
        ((state_port, plant.state),
         (Port("motor_torque", (n,), "N m or N", "joint torques, held over the step"),
          plant.motor_torque),
         (Port("hand_reference", (2 * m,), "m, m/s", "[r, rdot] of the hand, root frame"),
          plant.hand_reference),
         (Port("environment", (plant.environment_layout.size,), "SI",
               f"layout {plant.environment_layout.name}"), plant.environment),
         (Port("step", (), "s", "RK4 step"), plant.step)),
        ((Port("next_state", state_port.shape, state_port.unit, "state after the step"),
          plant.next_state),
         (Port("hand_force", (m,), "N", "F_h, the handle on the hand"), plant.hand_force),
         (Port("sensor_force", (m,), "N", "the clamp on the handle"), plant.sensor_force)),
        _SINGULAR, repeatable=True)
    environment = plant.environment
    slices = plant.environment_layout.slices()
    rotation_of = (ca.reshape(environment[slices["reference_rotation"]], 3, 3).T
                   if model.rotational else None)
    position, _ = task_coordinates(model, rotation_of)
    task_kernel = ca.Function(f"{name}_task_coordinates", [model.q, environment], [position])
    loop = build_device_loop(name, n, m, ticks["control_tick"].casadi_function(), controller,
                             gains, plant_function.casadi_function(), plant.state_layout,
                             plant.environment_layout, task_kernel)
    loop_port = Port("state", (loop.state_layout.size,), "SI", f"layout {loop.state_layout.name}")
    loop_function = exported(
        name, "closed_loop_tick",
        "One fault-free closed-loop tick: encoders, workspace guard, DOBC, DAC, amplifier, "
        "plant.",
        "docs/models.md#device-loop; haptic_codegen.modeling.dobc.device_loop (the default "
        "law and observer, control_tick)",
        ((loop_port, loop.state),
         (Port("force_reference", (m,), "N", f"F_ref on the root axes {axes}"),
          loop.force_reference),
         (Port("hand_reference", (2 * m,), "m, m/s", "[r, rdot] of the hand"),
          loop.hand_reference),
         (Port("environment", (plant.environment_layout.size,), "SI",
               f"layout {plant.environment_layout.name}"), loop.environment),
         (Port("gains", (gains.size,), "SI", f"layout {gains.name}"), loop.gains),
         (Port("hardware", (loop.hardware_layout.size,), "SI",
               f"layout {loop.hardware_layout.name}"), loop.hardware)),
        ((Port("next_state", loop_port.shape, "SI", "the loop state after the tick"),
          loop.next_state),
         (Port("felt_force", (m,), "N", "F_h at the end of the tick"), loop.felt_force),
         (Port("force_estimate", (m,), "N", "F_hat_h, 0 when not rendering"),
          loop.force_estimate),
         (Port("currents", (n,), "A", "commanded currents"), loop.currents),
         (Port("position", (m,), "m", "true tip position at the end of the tick"),
          loop.position),
         (Port("flags", (3,), "1", "[rendering, saturated, latched]"), loop.flags)),
        _SINGULAR, scan_inputs=("force_reference", "hand_reference"))
    constants = dict(system.constants)
    constants["LOOP_PLANT_SUBSTEPS"] = (float(PLANT_SUBSTEPS),)
    return replace(system,
                   functions=(*system.functions, plant_function, loop_function),
                   constants=constants,
                   layouts=(*system.layouts, plant.state_layout, plant.environment_layout,
                            loop.hardware_layout, loop.state_layout),
                   summary=system.summary.rstrip(".") + ", plant and closed loop.")
