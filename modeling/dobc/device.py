"""The DOBC control ticks of a user device (``haptic-codegen codegen --dobc``).

See docs/models.md#dobc.

A :class:`~haptic_codegen.modeling.devices.model.DeviceModel` with as many task axes as joints
(m = n, e.g. a 2-DoF paddle on x, y, or a 6R arm on x y z rx ry rz) gets the same fused ticks
as the Pantograph (:mod:`haptic_codegen.modeling.dobc.tick`), for every law and observer; a
redundant device (m < n, e.g. a 3R planar arm on x, y) gets the ticks of
:mod:`haptic_codegen.modeling.dobc.redundant` (no ``literal`` law, a joint-space observer
and the null-space damping gain; docs/models.md#rotational-and-redundant-task-spaces).
:func:`device_dobc_model`
turns it into the task-space model of the tick, :func:`dobc_functions` into the exported
functions ``control_tick`` (law ``inertia``, observer ``corrected``) and
``control_tick_<law>_<observer>``, with the layouts ``<name>.control_state`` and
``<name>.control_gains`` (one K_t and I_max per motor). The device's parameters are numbers
in its description, so the ticks take no parameter vector.

Task-space model of translational axes with m = n (docs/models.md#dynamics): J = J_v on the
task axes, (m, n); with the
Christoffel C(q, qdot) of M(q) (Siciliano et al., "Robotics: Modelling, Planning and
Control", eqs. 7.44-7.45), M_n = J^-T M J^-1 and C_n = J^-T (C - M J^-1 Jdot) J^-1 (Siciliano
et al., eq. 7.161), dM_n/dt along qdot, and the task gravity force G_n = J^-T g(q),
compensated by every law (omitted when g is structurally zero, as for a horizontal device).
Rotational axes or m < n: the operational-space model of
:func:`~haptic_codegen.modeling.dobc.operational.operational_space` on the mixed Jacobian
(forces in N on translational axes, torques in N m on rotational axes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import casadi as ca

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.devices.model import DeviceModel
from haptic_codegen.modeling.dobc.estimator import (
    ESTIMATOR_LAWS,
    FORCE_MODELS,
    build_estimator_tick,
    estimator_gains_layout,
    estimator_state_layout,
    initial_estimator_state,
)
from haptic_codegen.modeling.dobc.layouts import JointWords
from haptic_codegen.modeling.dobc.operational import Redundancy, check_rank, operational_space
from haptic_codegen.modeling.dobc.redundant import REDUNDANT_LAWS, build_redundant_tick
from haptic_codegen.modeling.dobc.tick import (
    LAWS,
    OBSERVERS,
    DobcModel,
    LawName,
    ObserverName,
    build_dobc_tick,
)
from haptic_codegen.modeling.mechanics.lagrange import (
    JointSpaceModel,
    christoffel_coriolis,
    project_to_task_space,
    time_derivative,
)
from haptic_codegen.modeling.registry import ExportedFunction, Port, SystemExport, exported

__all__ = ["DEFAULT_TICK", "TickCombination", "device_dobc_model", "dobc_functions",
           "estimator_functions", "with_dobc", "with_estimator"]

TickCombination = tuple[str, LawName, ObserverName]
#: The default tick: well-posed inertia compensation and the unbiased observer.
DEFAULT_TICK: TickCombination = ("control_tick", "inertia", "corrected")
_WORDS = JointWords(coordinates="joint coordinates", rates="joint rates",
                    coordinate_unit="rad or m", rate_unit="rad/s or m/s",
                    torque_constant_unit="N m/A or N/A", frame="root frame")
#: The words of a device with rotational task axes (torques, angular rates).
_ROTATIONAL_WORDS = replace(_WORDS, force_unit="N or N m", velocity_unit="m/s or rad/s",
                            acceleration_unit="m/s^2 or rad/s^2",
                            force_rate_unit="N/s or N m/s")


def _words(model: DeviceModel) -> JointWords:
    return _ROTATIONAL_WORDS if model.rotational else _WORDS
_SINGULAR = ("the task Jacobian J_t on the task axes or M(q) is singular: keep the device "
             "away from its kinematic singularities (e.g. a stretched elbow) and check the "
             "inertial parameters")


def device_dobc_model(model: DeviceModel) -> DobcModel:
    """The task-space model of the DOBC tick of a device (module docstring).

    Translational task axes with m = n: the square projection above (unchanged graphs). Any
    rotational axis or m < n: the operational-space formulas on the mixed Jacobian J_t
    (rows [v; omega] of the task axes, :attr:`DeviceModel.task_jacobian`) of
    :func:`~haptic_codegen.modeling.dobc.operational.operational_space`
    (docs/models.md#rotational-and-redundant-task-spaces).

    Args:
        model: A device with n joints and m <= n task axes (``task_axes=...``, CLI
            ``--task-axes``).

    Returns:
        The model, system ``model.name``, one K_t and I_max per motor; with the joint-space
        fields when m < n (the tick of :mod:`haptic_codegen.modeling.dobc.redundant`).

    Raises:
        ConfigurationError: field ``task_axes``: more task axes than joints
            (under-actuated), or a task Jacobian without full row rank (a task axis the tip
            cannot move along, or axes whose rows are dependent everywhere); the message
            says which axes to pass instead.
    """
    n, m = model.dof, len(model.task_axes)
    if m > n:
        raise ConfigurationError(
            "task_axes", model.task_axes,
            f"at most {n} task axes for the {n} joints: with more task axes than motors the "
            f"device is under-actuated and cannot render an arbitrary task force (pass "
            f"task_axes= or --task-axes with at most {n} axes)")
    jacobian = model.task_jacobian
    check_rank(model, jacobian)
    coriolis = christoffel_coriolis(model.mass_matrix, model.q, model.qdot)
    gravity = ca.simplify(ca.SX(model.gravity_torques))
    if m == n and not model.rotational:
        joint = JointSpaceModel(q=model.q, qdot=model.qdot, inertia=model.mass_matrix,
                                coriolis=coriolis, gravity=model.gravity_torques)
        task = project_to_task_space(joint, jacobian)
        task_gravity = None if gravity.is_zero() else ca.solve(jacobian.T, gravity)
        return DobcModel(
            system=model.name, theta=model.q, thetadot=model.qdot, parameters=ca.SX(0, 1),
            jacobian=jacobian, task_inertia=task.inertia, task_coriolis=task.coriolis,
            task_inertia_rate=time_derivative(task.inertia, model.q, model.qdot),
            task_gravity=task_gravity, per_joint_motors=True, words=_words(model),
        )
    space = operational_space(model.mass_matrix, coriolis, jacobian, model.q, model.qdot)
    joint_gravity = None if gravity.is_zero() else model.gravity_torques
    task_gravity = (None if joint_gravity is None
                    else ca.mtimes(space.generalised_inverse.T, joint_gravity))
    redundancy = None if m == n else Redundancy(
        joint_inertia=model.mass_matrix, joint_coriolis=coriolis, joint_gravity=joint_gravity,
        generalised_inverse=space.generalised_inverse, task_bias=space.task_bias)
    return DobcModel(
        system=model.name, theta=model.q, thetadot=model.qdot, parameters=ca.SX(0, 1),
        jacobian=jacobian, task_inertia=space.inertia, task_coriolis=space.coriolis,
        task_inertia_rate=space.coriolis + space.coriolis.T, task_gravity=task_gravity,
        per_joint_motors=True, words=_words(model), redundancy=redundancy,
    )


def _combinations(laws: Sequence[str], observers: Sequence[str],
                  redundant: bool = False) -> list[TickCombination]:
    allowed = REDUNDANT_LAWS if redundant else LAWS
    if redundant and tuple(laws) == LAWS:
        laws = REDUNDANT_LAWS  # the default set, without the literal law
    for law in laws:
        if law not in allowed:
            raise ConfigurationError("laws", law, f"names among {allowed}" + (
                " for a redundant device (the literal law solves the task-space observer)"
                if redundant else ""))
    for observer in observers:
        if observer not in OBSERVERS:
            raise ConfigurationError("observers", observer, f"names among {OBSERVERS}")
    return [DEFAULT_TICK] + [(f"control_tick_{law}_{observer}", law, observer)  # type: ignore[misc]
                             for law in laws for observer in observers]


def dobc_functions(model: DeviceModel, laws: Sequence[str] = LAWS,
                   observers: Sequence[str] = OBSERVERS) -> tuple[ExportedFunction, ...]:
    """The fused DOBC ticks of a device: ``control_tick`` and one per law and observer.

    Each takes theta (n,) [rad or m], the state (layout ``<name>.control_state``), F_ref (m,)
    [N on translational axes, N m on rotational axes] on the task axes of the root frame and
    the gains (layout ``<name>.control_gains``), and returns the currents (n,) [A], the next
    state, F_hat_h (m,), F_inertia (m,), F_m before saturation (m,) and the saturation scale.

    Args:
        model: The device (m <= n task axes).
        laws: Laws to generate, among :data:`~haptic_codegen.modeling.dobc.tick.LAWS`
            (:data:`~haptic_codegen.modeling.dobc.redundant.REDUNDANT_LAWS` for m < n; the
            default set then drops ``literal``).
        observers: Observers to generate, among
            :data:`~haptic_codegen.modeling.dobc.tick.OBSERVERS`.

    Raises:
        ConfigurationError: m > n or a singular task Jacobian (:func:`device_dobc_model`),
            or an unknown law or observer.
    """
    dobc = device_dobc_model(model)
    n, m = dobc.dof, dobc.task_dimension
    state_size, gains_size = dobc.state_layout.size, dobc.gains_layout.size
    axes = (" " if model.rotational else "").join(model.task_axes)
    force = "N or N m" if model.rotational else "N"
    build = build_redundant_tick if dobc.redundant else build_dobc_tick
    ticks = []
    for quantity, law, observer in _combinations(laws, observers, dobc.redundant):
        tick = build(dobc, law, observer)
        ticks.append(exported(
            model.name, quantity,
            f"One fused DOBC control tick: law '{law}', observer '{observer}'.",
            "docs/models.md#dobc; paper P eqs. 18-24 corrected; "
            "haptic_codegen.modeling.dobc.tick",
            ((Port("theta", (n,), "rad or m", "measured joint coordinates, JOINT_NAMES"),
              tick.theta),
             (Port("state", (state_size,), "SI", "controller state, CONTROL_STATE_NAMES"),
              tick.state),
             (Port("force_reference", (m,), force, f"F_ref on the root axes {axes}"),
              tick.force_reference),
             (Port("gains", (gains_size,), "SI", "order CONTROL_GAIN_NAMES"), tick.gains)),
            ((Port("currents", (n,), "A", "motor currents after saturation"), tick.currents),
             (Port("next_state", (state_size,), "SI", "controller state"), tick.next_state),
             (Port("force_estimate", (m,), force, "F_hat_h"), tick.force_estimate),
             (Port("inertia_force", (m,), force, "F_inertia"), tick.inertia_force),
             (Port("motor_force", (m,), force, "F_m before saturation"), tick.motor_force),
             (Port("saturation_scale", (), "1", "largest s <= 1 with s |I| <= I_max"),
              tick.saturation_scale)),
            _SINGULAR,
        ))
    return tuple(ticks)


def with_dobc(system: SystemExport, model: DeviceModel, laws: Sequence[str] = LAWS,
              observers: Sequence[str] = OBSERVERS) -> SystemExport:
    """``system`` (:func:`~haptic_codegen.modeling.devices.model.device_export`) with DOBC ticks.

    Adds :func:`dobc_functions`, the constants ``CONTROL_LAWS``, ``CONTROL_OBSERVERS``,
    ``CONTROL_STATE_NAMES`` and ``CONTROL_GAIN_NAMES``, and the two layouts.
    """
    dobc = device_dobc_model(model)
    combinations = _combinations(laws, observers, dobc.redundant)
    constants = dict(system.constants)
    constants.update({
        "CONTROL_LAWS": tuple(dict.fromkeys(law for _, law, _ in combinations[1:])),
        "CONTROL_OBSERVERS": tuple(dict.fromkeys(obs for _, _, obs in combinations[1:])),
        "CONTROL_STATE_NAMES": dobc.state_layout.names,
        "CONTROL_GAIN_NAMES": dobc.gains_layout.names,
    })
    return replace(system, functions=system.functions + dobc_functions(model, laws, observers),
                   constants=constants,
                   layouts=(*system.layouts, dobc.state_layout, dobc.gains_layout),
                   summary=system.summary.rstrip(".") + ", DOBC control ticks.")


def estimator_functions(model: DeviceModel) -> tuple[ExportedFunction, ...]:
    """The fused EKF estimator ticks of a device (docs/models.md#estimator).

    ``estimator_tick_<law>_<force_model>`` for the laws ``none`` and ``inertia`` and both
    force models, ``estimator_tick_inertia_passive_<force_model>`` (the ``inertia`` tick with
    the energy tank of :mod:`haptic_codegen.modeling.dobc.passivity`, Hannaford and Ryu,
    "Time-domain passivity control of haptic interfaces"; its ``_passive`` layouts), and
    ``estimator_initial_state[_passive]_<force_model>``: the ticks of
    :func:`haptic_codegen.modeling.dobc.estimator.build_estimator_tick` on the device's
    task-space model (one K_t, I_max and encoder step per joint).

    Any m <= n task axes, translational or rotational (the model of
    :func:`device_dobc_model`); a redundant device's gains end with ``null_space_damping``.

    Raises:
        ConfigurationError: as :func:`device_dobc_model`.
    """
    n, m = model.dof, len(model.task_axes)
    dobc = device_dobc_model(model)
    axes = (" " if model.rotational else "").join(model.task_axes)
    force, words = ("N or N m" if model.rotational else "N"), _words(model)
    functions = []
    for force_model in FORCE_MODELS:
        for law, passive in [*((law, False) for law in ESTIMATOR_LAWS), ("inertia", True)]:
            size = estimator_state_layout(model.name, n, m, force_model, words, passive).size
            gains_size = estimator_gains_layout(model.name, n, True, words, passive,
                                                dobc.redundant).size
            names = "_PASSIVE" if passive else ""
            state_names = f"ESTIMATOR_STATE_{force_model.upper()}{names}_NAMES"
            tick = build_estimator_tick(dobc, law, force_model, passive)
            functions.append(exported(
                model.name, f"estimator_tick_{law}{'_passive' if passive else ''}_{force_model}",
                f"One fused EKF state-and-force estimator tick: law '{law}'"
                f"{' with the passivity layer' if passive else ''}, force model "
                f"'{force_model}'.",
                "docs/models.md#estimator; haptic_codegen.modeling.dobc.estimator",
                ((Port("theta", (n,), "rad or m", "measured joint coordinates, JOINT_NAMES"),
                  tick.theta),
                 (Port("state", (size,), "SI", f"estimator state, {state_names}"), tick.state),
                 (Port("force_reference", (m,), force, f"F_ref on the root axes {axes}"),
                  tick.force_reference),
                 (Port("gains", (gains_size,), "SI", f"order ESTIMATOR_GAIN{names}_NAMES"),
                  tick.gains)),
                ((Port("currents", (n,), "A", "motor currents after saturation"),
                  tick.currents),
                 (Port("next_state", (size,), "SI", "estimator state"), tick.next_state),
                 (Port("force_estimate", (m,), force, "F_hat_h, EKF posterior"),
                  tick.force_estimate),
                 (Port("inertia_force", (m,), force, "M_n xddot_hat + C_n xdot_hat"),
                  tick.inertia_force),
                 (Port("motor_force", (m,), force, "F_m before saturation"),
                  tick.motor_force),
                 (Port("saturation_scale", (), "1", "largest s <= 1 with s |I| <= I_max"),
                  tick.saturation_scale)),
                _SINGULAR,
            ))
        for passive in (False, True):
            size = estimator_state_layout(model.name, n, m, force_model, words, passive).size
            gains_size = estimator_gains_layout(model.name, n, True, words, passive,
                                                dobc.redundant).size
            theta = ca.SX.sym("theta", n)
            gains = ca.SX.sym("gains", gains_size)
            functions.append(exported(
                model.name,
                f"estimator_initial_state_{'passive_' if passive else ''}{force_model}",
                "The estimator state at rest at the measured joint coordinates"
                f"{' (passive tick: the tank full)' if passive else ''}.",
                "docs/models.md#estimator; haptic_codegen.modeling.dobc.estimator",
                ((Port("theta", (n,), "rad or m", "measured joint coordinates"), theta),
                 (Port("gains", (gains_size,), "SI", "order ESTIMATOR_GAIN"
                       f"{'_PASSIVE' if passive else ''}_NAMES"), gains)),
                ((Port("state", (size,), "SI", "estimator state at rest"),
                  initial_estimator_state(dobc, force_model, theta, gains,
                                          passivity=passive)),),
                _SINGULAR,
            ))
    return tuple(functions)


def with_estimator(system: SystemExport, model: DeviceModel) -> SystemExport:
    """``system`` with :func:`estimator_functions`, their layouts and constants.

    The constants: ``ESTIMATOR_LAWS``, ``ESTIMATOR_FORCE_MODELS``,
    ``ESTIMATOR_GAIN[_PASSIVE]_NAMES`` and ``ESTIMATOR_STATE_<FORCE_MODEL>[_PASSIVE]_NAMES``.
    """
    functions = estimator_functions(model)
    n, m = model.dof, len(model.task_axes)
    gains = [estimator_gains_layout(model.name, n, True, _words(model), passive, m < n)
             for passive in (False, True)]
    states = [estimator_state_layout(model.name, n, m, force_model, _words(model), passive)
              for force_model in FORCE_MODELS for passive in (False, True)]
    constants = dict(system.constants)
    constants.update({"ESTIMATOR_LAWS": ESTIMATOR_LAWS, "ESTIMATOR_FORCE_MODELS": FORCE_MODELS,
                      "ESTIMATOR_GAIN_NAMES": gains[0].names,
                      "ESTIMATOR_GAIN_PASSIVE_NAMES": gains[1].names})
    for layout in states:
        key = layout.name.split(".estimator_state_")[1].upper()
        constants[f"ESTIMATOR_STATE_{key}_NAMES"] = layout.names
    return replace(system, functions=system.functions + functions, constants=constants,
                   layouts=(*system.layouts, *gains, *states),
                   summary=system.summary.rstrip(".") + ", EKF estimator ticks.")
