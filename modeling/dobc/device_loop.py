"""One fault-free closed-loop tick of a user device, as one generated function with a ``_scan``.

See docs/models.md#device-loop. The device-generic form of the Pantograph's closed loop
(:mod:`haptic_codegen.modeling.pantograph.loop`), for n joints and m task axes:

1. encoders: each joint coordinate quantised to the centre of its count,
   q_m = (floor(q / r) + 1/2) r with the joint resolution r [rad or m per count];
2. the workspace guard: the measured task coordinates x(q_m) inside the box of the
   description on every task axis (a NaN position, a closed chain that cannot be assembled,
   is outside; a rotational axis is bounded by its orientation error);
3. inside and not latched: the control tick (called, the exported ``control_tick``); outside
   and not latched: the velocity brake tau = -B (q_m - q_previous) / T within the current
   limit (it only removes energy); latched: no current;
4. per joint the DAC (codes of ``dac_step_v``, saturated to its half range), the current
   amplifier (I = alpha V within its limit) and the joint torque K_t I, with K_t the tick's
   joint torque per ampere (gear included), by magnitude: a sign error cannot reverse a force;
5. ``PLANT_SUBSTEPS`` calls of the exported ``plant_step``;
6. the latch: once the felt force exceeds ``hand_force_limit_n`` while the hand is engaged.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.generated._layout import Field, Layout

__all__ = ["PLANT_SUBSTEPS", "DeviceLoop", "build_device_loop", "loop_hardware_layout",
           "loop_state_layout"]

#: RK4 substeps of the plant per control tick (250 us at 1 kHz), as the Pantograph's loop.
PLANT_SUBSTEPS = 4


def loop_hardware_layout(system: str, n: int, m: int) -> Layout:
    """Layout ``<system>.loop_hardware``: encoders, DAC, amplifier, guard, latch, brake."""
    return Layout(f"{system}.loop_hardware", (
        Field("encoder_resolution", n, "rad or m", "joint coordinate per decoded count",
              minimum=0.0, strict=True),
        Field("dac_step_v", n, "V", "DAC resolution", minimum=0.0, strict=True),
        Field("dac_half_range_codes", n, "1", "2^(bits - 1)", minimum=1.0),
        Field("amplifier_gain_a_per_v", n, "A/V", "alpha of I = alpha V", minimum=0.0,
              strict=True),
        Field("amplifier_limit_a", n, "A", "amplifier output limit (by magnitude)",
              minimum=0.0),
        Field("workspace_min", m, "m or rad", "workspace box on the task axes, root frame"),
        Field("workspace_max", m, "m or rad", "workspace box on the task axes, root frame"),
        Field("hand_force_limit_n", 1, "N", "felt force above which the loop latches",
              minimum=0.0, strict=True),
        Field("brake_damping", n, "N m s/rad or N s/m",
              "joint damping of the velocity brake outside the workspace", minimum=0.0),
    ))


def loop_state_layout(system: str, plant: Layout, controller: Layout) -> Layout:
    """Layout ``<system>.loop_state``: the plant, the controller, the safety latch."""
    return Layout(f"{system}.loop_state", (
        Field("plant", plant.size, "SI", f"the plant state, layout {plant.name}"),
        Field("controller", controller.size, "SI",
              f"the controller state, layout {controller.name}"),
        Field("latched", 1, "1", "1 once a safety limit latched (read as a boolean), else 0"),
    ))


@dataclass(frozen=True)
class DeviceLoop:
    """Inputs and outputs of one closed-loop tick (module docstring), SX.

    Attributes:
        state: the loop state (input).
        force_reference: F_ref (m, 1) [N] (input).
        hand_reference: [r, rdot] of the hand (2 m, 1) (input).
        environment: the plant environment (input).
        gains: the tick's gains (input).
        hardware: the loop's hardware vector (input).
        next_state: the loop state after the tick.
        felt_force: F_h at the end of the tick, (m, 1) [N].
        force_estimate: F_hat_h (0 when not rendering), (m, 1) [N].
        currents: the commanded currents, (n, 1) [A].
        position: the true tip position at the end of the tick, (m, 1) [m].
        flags: [rendering, saturated, latched], (3, 1).
        state_layout: the loop state's layout.
        hardware_layout: the hardware vector's layout.
    """

    state: ca.SX
    force_reference: ca.SX
    hand_reference: ca.SX
    environment: ca.SX
    gains: ca.SX
    hardware: ca.SX
    next_state: ca.SX
    felt_force: ca.SX
    force_estimate: ca.SX
    currents: ca.SX
    position: ca.SX
    flags: ca.SX
    state_layout: Layout
    hardware_layout: Layout


def build_device_loop(system: str, n: int, m: int, tick: ca.Function, controller: Layout,
                      gains: Layout, plant: ca.Function, plant_layout: Layout,
                      environment_layout: Layout, task_position: ca.Function) -> DeviceLoop:
    """The closed-loop tick of the module docstring around an exported control tick.

    Args:
        system: The device's name (the layouts' prefix).
        n: Number of joints.
        m: Number of task axes.
        tick: The exported control tick: inputs (theta, state, force_reference, gains),
            outputs currents, next_state, force_estimate, saturation_scale.
        controller: The tick's state layout (``theta_previous``).
        gains: The tick's gains layout (``control_period_s``, ``torque_constant_nm_per_a``,
            ``current_limit_a``).
        plant: The exported plant step (:mod:`haptic_codegen.modeling.dobc.device_plant`).
        plant_layout: Its state layout.
        environment_layout: Its environment layout.
        task_position: (q (n), environment) -> x (m), the tip's task coordinates (the
            environment holds R_ref on a device with rotational axes).

    Returns:
        The tick's symbols and expressions.
    """
    hardware_layout = loop_hardware_layout(system, n, m)
    state_layout = loop_state_layout(system, plant_layout, controller)
    state = ca.SX.sym("state", state_layout.size)
    force_reference, hand_reference = ca.SX.sym("force_reference", m), ca.SX.sym(
        "hand_reference", 2 * m)
    environment = ca.SX.sym("environment", environment_layout.size)
    gain_vector = ca.SX.sym("gains", gains.size)
    hardware = ca.SX.sym("hardware", hardware_layout.size)
    h = {field.name: hardware[hardware_layout.slice(field.name)]
         for field in hardware_layout.fields}
    g = {field.name: gain_vector[gains.slice(field.name)] for field in gains.fields}
    plant_state = state[state_layout.slice("plant")]
    controller_state = state[state_layout.slice("controller")]
    latched = state[state_layout.slice("latched")] != 0  # any non-zero (or NaN) latches

    resolution = h["encoder_resolution"]
    theta = (ca.floor(plant_state[:n] / resolution) + 0.5) * resolution
    position = task_position(theta, environment)
    inside = ca.SX(1)
    for axis in range(m):
        inside = inside * (position[axis] >= h["workspace_min"][axis]) * (
            position[axis] <= h["workspace_max"][axis])
    rendering = inside * (1 - latched)
    results = tick.call({"theta": theta, "state": controller_state,
                         "force_reference": force_reference, "gains": gain_vector})
    torque_constant = ca.fabs(g["torque_constant_nm_per_a"])
    limit = ca.fabs(g["current_limit_a"])
    period = g["control_period_s"]
    previous = controller_state[controller.slice("theta_previous")]
    rate = (theta - previous) / period
    brake = ca.fmin(ca.fmax(-ca.fabs(h["brake_damping"]) * rate / torque_constant, -limit), limit)
    currents = rendering * results["currents"] + (1 - inside) * (1 - latched) * brake
    rest = ca.vertcat(theta, ca.SX.zeros(controller.size - n, 1))
    next_controller = ca.if_else(rendering, results["next_state"], rest)

    half = ca.fabs(h["dac_half_range_codes"])
    alpha, step_v = h["amplifier_gain_a_per_v"], h["dac_step_v"]
    code = ca.fmin(ca.fmax(ca.floor(currents / alpha / step_v + 0.5), -half), half - 1)
    amplifier_limit = ca.fabs(h["amplifier_limit_a"])
    current = ca.fmin(ca.fmax(alpha * code * step_v, -amplifier_limit), amplifier_limit)
    torques = torque_constant * current
    held = {"motor_torque": torques, "hand_reference": hand_reference,
            "environment": environment, "step": period / PLANT_SUBSTEPS}
    advanced, felt = plant_state, ca.SX.zeros(m, 1)
    for _ in range(PLANT_SUBSTEPS):
        outputs = plant.call({"state": advanced, **held})
        advanced, felt = outputs["next_state"], outputs["hand_force"]
    engaged = environment[environment_layout.slice("hand_engaged")]
    over = ca.sqrt(ca.sumsqr(felt)) > ca.fabs(h["hand_force_limit_n"])
    latched_next = ca.fmax(latched, engaged * over)
    next_state = ca.vertcat(advanced, next_controller, latched_next)
    return DeviceLoop(
        state=state, force_reference=force_reference, hand_reference=hand_reference,
        environment=environment, gains=gain_vector, hardware=hardware, next_state=next_state,
        felt_force=felt, force_estimate=rendering * results["force_estimate"],
        currents=currents, position=task_position(advanced[:n], environment),
        flags=ca.vertcat(rendering, rendering * (results["saturation_scale"] < 1), latched_next),
        state_layout=state_layout, hardware_layout=hardware_layout)
