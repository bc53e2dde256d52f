"""Symbolic control tick of the Pantograph DOBC (paper P eqs. 18-24, corrected).

See docs/models.md#dobc.

The Pantograph's fused tick is the instance n = m = 2 of the generic DOBC tick of
:mod:`haptic_codegen.modeling.dobc.tick` (whose docstring lists the steps: velocity and
acceleration filters, observer by ZOH, law, direction-preserving current saturation, next
state), with the task x = E, the end effector in the base frame, no gravity force (the
device is horizontal) and one torque constant K_t and current limit I_max shared by the two
Maxon RE 25. ``make codegen`` exports it as one fused C function per law and observer, while
``haptic_codegen.runtime.pantograph.controller`` implements the same steps with separate
generated calls (the step-by-step path the tests compare it with).

Sign convention (docs/models.md#dobc): M_n xddot + C_n xdot = F_m - F_h, F_h the force the handle
exerts on the operator's hand (what the operator feels). Goal: F_h = F_ref.

(Breaking the literal loop of paper P eqs. 20 + 22 + 23 with a one-sample delay on F_inertia
instead of solving it makes it a positive feedback of unit gain through the observer's
high-pass: in closed loop with the hand it limit-cycles at the current limit, felt force
0.44 N RMS for F_ref = 50 mN.)
"""

from __future__ import annotations

from typing import TypeAlias

from haptic_codegen.modeling.dobc.tick import (
    LAWS,
    OBSERVERS,
    TINY,
    DobcModel,
    DobcTickSymbols,
    LawName,
    ObserverName,
    build_dobc_tick,
    flush_tiny,
)
from haptic_codegen.modeling.pantograph.layouts import CONTROL_GAINS, CONTROL_STATE
from haptic_codegen.modeling.pantograph.model import PantographSymbols

__all__ = [
    "GAIN_NAMES",
    "LAWS",
    "OBSERVERS",
    "STATE_LAYOUT",
    "STATE_SIZE",
    "TINY",
    "ControlTickSymbols",
    "LawName",
    "ObserverName",
    "build_control_tick",
    "dobc_model",
    "flush_tiny",
]

#: Slices of the controller state vector, by name (layout pantograph.control_state).
STATE_LAYOUT: dict[str, slice] = CONTROL_STATE.slices()
STATE_SIZE = CONTROL_STATE.size

#: Gains vector of the tick, in this order (layout pantograph.control_gains).
GAIN_NAMES: tuple[str, ...] = CONTROL_GAINS.names

#: Inputs and outputs of one Pantograph tick: theta (2,), state (16,), F_ref (2,),
#: parameters (18,), gains (6,) and the outputs of ``dobc.DobcTickSymbols``.
ControlTickSymbols: TypeAlias = DobcTickSymbols


def dobc_model(model: PantographSymbols) -> DobcModel:
    """The Pantograph as a DOBC device: J = dE/dtheta, M_n, C_n and dM_n/dt on theta (2,).

    Args:
        model: The Pantograph model of
            :func:`haptic_codegen.modeling.pantograph.model.build_pantograph`.

    Returns:
        The task-space model, system ``pantograph``, no gravity, shared K_t and I_max.
    """
    return DobcModel(
        system="pantograph", theta=model.theta, thetadot=model.thetadot,
        parameters=model.parameters, jacobian=model.jacobian,
        task_inertia=model.task_inertia, task_coriolis=model.task_coriolis,
        task_inertia_rate=model.task_inertia_rate, task_gravity=None,
        per_joint_motors=False,
    )


def build_control_tick(
    model: PantographSymbols, law: LawName = "inertia", observer: ObserverName = "corrected"
) -> ControlTickSymbols:
    """One Pantograph control tick as an SX graph (``dobc.build_dobc_tick`` with n = m = 2).

    Args:
        model: The Pantograph model of
            :func:`haptic_codegen.modeling.pantograph.model.build_pantograph`.
        law: Control law.
        observer: Disturbance observer.

    Returns:
        The tick's symbols and expressions.
    """
    return build_dobc_tick(dobc_model(model), law, observer)
