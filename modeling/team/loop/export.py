"""Registration of the robot team's fused control tick and closed loop (system ``team_loop``).

See docs/models.md#team-loop. For N = 2 and N = 3 (``n2_*``, ``n3_*``):

* ``n{N}_controller_tick``: the control tick of :mod:`haptic_codegen.modeling.team.loop.tick`;
* ``n{N}_closed_loop_tick``: the tick and the team plant (arms, box, pads, table) over one
  period, with a C ``_scan`` over the per-tick noise and commands (a fault-free run in one
  call).
"""

from __future__ import annotations

from functools import partial

import casadi as ca

from haptic_codegen.modeling.registry import (
    ExportedFunction,
    Port,
    SystemExport,
    exported,
    register_system,
)
from haptic_codegen.modeling.team.loop.closed_loop import build_closed_loop_tick
from haptic_codegen.modeling.team.loop.tick import (
    JOINTS,
    PLANT_SUBSTEPS,
    TickSymbols,
    called_tick,
    controller_state_layout,
    gains_layout,
)
from haptic_codegen.modeling.team.plant.layouts import parameter_layout as plant_parameter_layout
from haptic_codegen.modeling.team.plant.layouts import state_layout as plant_state_layout

__all__ = ["ROBOT_COUNTS", "team_loop_export"]

#: Team sizes exported.
ROBOT_COUNTS: tuple[int, ...] = (2, 3)
_HINT = ("a Cholesky pivot failed: an arm is at a kinematic singularity (J M^-1 J^T or "
         "J J^T + lambda^2 I not positive definite) or the state diverged; the numpy reference "
         "(TeamSimulationConfig(backend='numpy')) shows which step")
_REFERENCE = ("paper T eqs. 11, 12, 14, 15 and section V-A (projections, impedances, "
              "resolved-rate IK, joint servo, wrench estimation); "
              "haptic_codegen.modeling.team.loop.tick")
export = partial(exported, "team_loop")


def _recorded(tick: TickSymbols) -> tuple[tuple[Port, ca.SX], ...]:
    n, pairs = tick.robots, tick.robots - 1
    described = {
        "subtask_twist": ((6 * n,), "m/s | rad/s", "measured [v_c; v_r] = P_s^-1 v (eq. 11)"),
        "flange_wrenches": ((6 * n,), "N | N m", "estimated h_hat_i on each flange, world"),
        "cooperative_wrench": ((6,), "N | N m", "h_c of P_s^T h_hat (eq. 14), world"),
        "relative_wrench": ((6 * pairs,), "N | N m", "h_r of P_s^T h_hat (eq. 14), world"),
        "reference_cooperative": ((6,), "m/s | rad/s", "v_c,ref = v_c^d + edot_c (eq. 15)"),
        "reference_relative": ((6 * pairs,), "m/s | rad/s", "v_r,ref = v_r^d + R_i edot_r"),
        "flange_offsets": ((3 * pairs,), "m", "r_i,i+1 = p_i - p_i+1 at the start, world"),
        "grip_forces": ((pairs,), "N", "f_r,i . r_i,i+1 / |r_i,i+1| per pair"),
        "reference_relative_twist": ((6 * pairs,), "m/s | rad/s", "J_sr v_ref"),
        "cooperative_reference_relative_twist": ((6 * pairs,), "m/s | rad/s",
                                                 "J_sr P_sc v_c,ref"),
        "clipped": ((2 * n,), "1", "joint-limit flag per arm, then torque-limit flag per arm"),
    }
    return tuple((Port(name, *described[name]), expression)
                 for name, expression in tick.outputs.items())


def _command_ports(tick: TickSymbols) -> tuple[tuple[Port, ca.SX], ...]:
    n = tick.robots
    return (
        (Port("noise", (JOINTS * n,), "1", "standard-normal joint-torque sensor draws"),
         tick.noise),
        (Port("cooperative_command", (6,), "m/s | rad/s", "v_c^d, world"),
         tick.cooperative_command),
        (Port("relative_command", (6 * (n - 1),), "m/s | rad/s", "v_r^d, world"),
         tick.relative_command),
        (Port("gains", (gains_layout(n).size,), "SI", f"layout team_loop.n{n}_gains"),
         tick.gains),
    )


def _functions(robots: int) -> tuple[ExportedFunction, ...]:
    tick = called_tick(robots)
    n, joints = robots, JOINTS * robots
    size = controller_state_layout(n).size
    controller_tick = export(
        f"n{n}_controller_tick", f"The fused 1 kHz control tick of {n} LWR 4+ arms.",
        _REFERENCE,
        ((Port("state", (size,), "SI", f"layout team_loop.n{n}_controller_state"), tick.state),
         (Port("q", (joints,), "rad", "joint angles, arm-major"), tick.q),
         (Port("qdot", (joints,), "rad/s", "joint rates, arm-major"), tick.qdot),
         (Port("tau", (joints,), "N m", "torques held over the last period"), tick.tau),
         *_command_ports(tick)),
        ((Port("next_state", (size,), "SI", "controller state after the tick"),
          tick.next_state),
         (Port("torques", (joints,), "N m", "servo torques held over the next period"),
          tick.torques),
         *_recorded(tick)),
        _HINT)
    loop = build_closed_loop_tick(robots)
    plant_state, plant_parameters = plant_state_layout(n), plant_parameter_layout(n)
    closed_loop_tick = export(
        f"n{n}_closed_loop_tick",
        f"Control tick and {PLANT_SUBSTEPS} plant steps of {n} LWR 4+ arms, box, pads, table.",
        _REFERENCE + "; the plant of haptic_codegen.modeling.team.plant.step",
        ((Port("state", (plant_state.size + joints + size,), "SI",
               f"[plant (layout {plant_state.name}), tau (7N), controller (layout "
               f"team_loop.n{n}_controller_state)]"), loop.state),
         *_command_ports(loop.tick),
         (Port("plant_parameters", (plant_parameters.size,), "SI",
               f"layout {plant_parameters.name}", kind="parameters"), loop.plant_parameters)),
        ((Port("next_state", (plant_state.size + joints + size,), "SI",
               "state after the period"), loop.next_state),
         (Port("max_joint_speed", (), "rad/s", "max |qdot| after the period"),
          loop.max_joint_speed),
         (Port("contact", (2 * n + 2,), "N | 1",
               "[pad normal forces (N), pad slipping (N), table normal force] of the last "
               "step, slip latch of the period"), loop.contact),
         *_recorded(loop.tick)),
        _HINT, scan_inputs=("noise", "cooperative_command", "relative_command"))
    return controller_tick, closed_loop_tick


@register_system("team_loop")
def team_loop_export() -> SystemExport:
    """The fused team tick and closed loop for N = 2 and N = 3."""
    functions: tuple[ExportedFunction, ...] = ()
    layouts = []
    for robots in ROBOT_COUNTS:
        functions += _functions(robots)
        layouts += [controller_state_layout(robots), gains_layout(robots)]
    return SystemExport(
        name="team_loop",
        summary="Generated robot-team control tick and closed loop (docs/models.md#team-loop).",
        functions=functions,
        constants={"ROBOT_COUNTS": tuple(float(n) for n in ROBOT_COUNTS),
                   "JOINTS": (float(JOINTS),), "PLANT_SUBSTEPS": (float(PLANT_SUBSTEPS),)},
        layouts=tuple(layouts),
    )
