"""The robot team's fault-free closed loop: the control tick and the team plant's steps.

See docs/models.md#team-loop. :func:`build_closed_loop_tick` appends to the controller tick
(:func:`haptic_codegen.modeling.team.loop.tick.tick_kernel`) the team plant (arms, box, pads,
table: PLANT_SUBSTEPS semi-implicit Euler steps of
:mod:`haptic_codegen.modeling.team.plant.step`), so that a C ``_scan`` runs a whole fault-free
run in one call.

Composition (docs/architecture.md#composition): the tick is one call of its kernel and each
plant step one call of ``team_plant_n{N}_dynamics``, the step given the arms' models. The first
step's arm models are the tick's (its q, qdot are the state's), so that the arms' dynamics at
the start of the period are evaluated once, as in one inlined graph; the later steps call the
arm model kernel ``lwr4_flange_dynamics``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.modeling.team.loop.tick import (
    JOINTS,
    PLANT_SUBSTEPS,
    TickSymbols,
    called_tick,
    controller_state_layout,
    gains_layout,
)
from haptic_codegen.modeling.team.model import check_robot_count
from haptic_codegen.modeling.team.plant.layouts import parameter_layout as plant_parameter_layout
from haptic_codegen.modeling.team.plant.layouts import state_layout as plant_state_layout
from haptic_codegen.modeling.team.plant.step import arm_model, plant_dynamics_kernel

__all__ = ["LoopSymbols", "build_closed_loop_tick"]


@dataclass(frozen=True)
class LoopSymbols:
    """The fault-free closed loop of N arms and the box: the tick plus PLANT_SUBSTEPS steps.

    Attributes:
        tick: The controller tick (its inputs but q, qdot and tau are the loop's inputs).
        state: [plant state (layout team_plant.n{N}_state), tau (7N), controller state].
        plant_parameters: The plant's parameters (layout team_plant.n{N}_parameters).
        next_state: The state after the period.
        max_joint_speed: max |qdot| after the period [rad/s] (the servo-divergence check).
        contact: [pad normal forces (N) [N], pad slipping flags (N), table normal force [N]]
            of the last plant step, and the slip latch of the period (1 when any pad point
            slipped in any step).
    """

    tick: TickSymbols
    state: ca.SX
    plant_parameters: ca.SX
    next_state: ca.SX
    max_joint_speed: ca.SX
    contact: ca.SX


def build_closed_loop_tick(robots: int) -> LoopSymbols:
    """Controller tick and the team plant over one period (module docstring).

    The plant of ``TeamSimulation._plant``: PLANT_SUBSTEPS steps of
    :func:`haptic_codegen.modeling.team.plant.step.team_plant_step` (arms, box, pads, table;
    the box and table switched by the plant parameters), h = dt / PLANT_SUBSTEPS, the new
    torques held over the period; the plant's slip latch is cleared at the start of the
    period, so that it reports the period's pad slip.

    Args:
        robots: N.
    """
    n = check_robot_count(robots)
    joints = JOINTS * n
    plant_layout = plant_state_layout(n)
    plant_size = plant_layout.size
    state = ca.SX.sym("state", plant_size + joints + controller_state_layout(n).size)
    parameters = ca.SX.sym("plant_parameters", plant_parameter_layout(n).size)
    plant_state = state[0:plant_size]
    tau = state[plant_size: plant_size + joints]
    controller = state[plant_size + joints:]
    q = plant_state[plant_layout.slice("joint_positions")]
    qdot = plant_state[plant_layout.slice("joint_rates")]
    tick = called_tick(n, {"state": controller, "q": q, "qdot": qdot, "tau": tau})
    next_controller, torques = tick.next_state, tick.torques
    period = tick.gains[gains_layout(n).slice("period_s")][0]
    step = period / PLANT_SUBSTEPS
    latch = plant_layout.index("slipped")
    x = ca.vertcat(plant_state[0:latch], 0.0, plant_state[latch + 1:])
    models = tick.arm_models  # the tick's arm model is the first step's (the same q, qdot)
    for substep in range(PLANT_SUBSTEPS):
        if substep > 0:
            q_all = x[plant_layout.slice("joint_positions")]
            qdot_all = x[plant_layout.slice("joint_rates")]
            models = tuple(arm_model(q_all[JOINTS * i: JOINTS * (i + 1)],
                                     qdot_all[JOINTS * i: JOINTS * (i + 1)]) for i in range(n))
        x, _, pad_forces, pad_slipping, table_force, _ = plant_dynamics_kernel(n)(
            x, torques, step, parameters, *[value for model in models for value in model])
    rates = x[plant_layout.slice("joint_rates")]
    return LoopSymbols(tick, state, parameters,
                       ca.vertcat(x, torques, next_controller), ca.mmax(ca.fabs(rates)),
                       ca.vertcat(pad_forces, pad_slipping, table_force, x[latch]))
