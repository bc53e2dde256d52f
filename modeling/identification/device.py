"""A serial device package's identification functions (docs/identification.md#user-devices).

``haptic-codegen codegen ... --identification`` adds to a device described as a rigid-body
tree (DH, URDF or tree descriptions) its regressors and base parameters:

* ``standard_regressor(q, qdot, qddot)``: Y, (n, 10 n), tau = Y pi with pi the ten standard
  parameters per body (:data:`~haptic_codegen.modeling.identification.serial.BODY_PARAMETER_NAMES`);
* ``regressor(q, qdot, qddot)``: the base regressor Y_b = Y[:, independent], (n, b), with
  tau = Y_b beta and beta = C pi;
* the constants ``STANDARD_PARAMETER_NAMES``, ``STANDARD_PARAMETERS`` (the description's pi),
  ``BASE_PARAMETER_NAMES``, ``BASE_PARAMETERS`` (C pi), ``BASE_COMBINATION`` (C, row-major).

The base set comes from the numerical QR of Y stacked over random states (M. Gautier,
"Numerical calculation of the base inertial parameters of robots", J. Robotic Systems 8(4),
1991): exact for the description's geometry, which the package fixes.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.devices.model import DeviceModel
from haptic_codegen.modeling.identification.regressor import BaseParameters, base_parameters
from haptic_codegen.modeling.identification.serial import (
    BODY_PARAMETER_NAMES,
    build_serial_regressor,
    standard_parameters,
)
from haptic_codegen.modeling.mechanics.rigid_body import Body, RigidBodyTree
from haptic_codegen.modeling.registry import Port, SystemExport, exported

__all__ = ["device_base_parameters", "device_tree", "with_identification"]

_STATES = 12  # random states per standard parameter in the stacked regressor
_FINITE = "the dynamics of a serial tree is finite for every finite input: report this as a bug"


def device_tree(model: DeviceModel) -> RigidBodyTree:
    """The rigid-body tree of a device described as one (its ``source``).

    Raises:
        ConfigurationError: the device is a Lagrangian or a closed chain (no tree).
    """
    source = model.source
    if source.get("kind") != "tree":
        raise ConfigurationError("identification", source.get("kind"),
                                 "a device described as a rigid-body tree (DH, URDF or tree); "
                                 "the regressor of Lagrangian and closed-chain devices is not "
                                 "generated")
    tree = source["tree"]
    bodies = tuple(Body(**body) for body in tree["bodies"])  # type: ignore[index]
    return RigidBodyTree(bodies, tuple(tree["gravity"]))  # type: ignore[index]


def device_base_parameters(tree: RigidBodyTree, function: ca.Function, seed: int = 0
                           ) -> BaseParameters:
    """The base parameters of ``tree`` from its standard regressor at random states.

    Args:
        tree: The device.
        function: (q, qdot, qddot) -> Y, (n, 10 n).
        seed: Of the random states (q uniform in [-pi, pi] rad or [-0.5, 0.5] m, rates and
            accelerations standard normal).
    """
    rng = np.random.default_rng(seed)
    n = tree.dof
    span = np.array([np.pi if body.kind == "revolute" else 0.5 for body in tree.bodies])
    rows = [np.array(function(rng.uniform(-span, span), rng.normal(size=n), rng.normal(size=n)))
            for _ in range(_STATES * 10)]
    return base_parameters(np.vstack(rows))


def _combination_names(names: list[str], found: BaseParameters) -> tuple[str, ...]:
    """beta_i as text: the independent parameter, then the grouped ones with K_ij."""
    labels = []
    for row, independent in enumerate(found.independent):
        text = names[independent]
        for column, dependent in enumerate(found.dependent):
            value = float(found.grouping[row, column])
            if value != 0.0:
                text += f"{'+' if value > 0 else '-'}{abs(value):.6g}*{names[dependent]}"
        labels.append(text)
    return tuple(labels)


def with_identification(system: SystemExport, model: DeviceModel) -> SystemExport:
    """``system`` with the identification functions and constants (module docstring).

    Raises:
        ConfigurationError: the device is not a rigid-body tree.
    """
    tree = device_tree(model)
    symbols = build_serial_regressor(tree)
    standard = ca.Function("standard_regressor", [symbols.q, symbols.qdot, symbols.qddot],
                           [symbols.regressor])
    found = device_base_parameters(tree, standard)
    names = [f"{body.name}.{field}" for body in tree.bodies for field in BODY_PARAMETER_NAMES]
    n, pi = tree.dof, standard_parameters(tree)
    state = ((Port("q", (n,), "rad or m", "joint coordinates in the order of JOINT_NAMES"),
              symbols.q),
             (Port("qdot", (n,), "rad/s or m/s", "joint rates"), symbols.qdot),
             (Port("qddot", (n,), "rad/s^2 or m/s^2", "joint accelerations"), symbols.qddot))
    reference = ("docs/identification.md#regressor: RNEA (Featherstone, Rigid Body Dynamics "
                 "Algorithms, 5.3) linear in the standard parameters")
    functions = (
        exported(model.name, "standard_regressor", "Standard regressor Y: tau = Y pi.",
                 reference, state, ((Port("standard_regressor", (n, 10 * n), "SI",
                                          "columns STANDARD_PARAMETER_NAMES"),
                                     symbols.regressor),), _FINITE),
        exported(model.name, "regressor", "Base regressor Y_b: tau = Y_b beta.",
                 reference + "; base parameters by the numerical QR (Gautier 1991)", state,
                 ((Port("regressor", (n, found.count), "SI", "columns BASE_PARAMETER_NAMES"),
                   symbols.regressor[:, list(found.independent)]),), _FINITE),
    )
    constants = dict(system.constants)
    constants.update({
        "STANDARD_PARAMETER_NAMES": tuple(names),
        "STANDARD_PARAMETERS": tuple(float(v) for v in pi),
        "BASE_PARAMETER_NAMES": _combination_names(names, found),
        "BASE_PARAMETERS": tuple(float(v) for v in found.combination() @ pi),
        "BASE_COMBINATION": tuple(float(v) for v in found.combination().ravel()),
    })
    return replace(system, functions=system.functions + functions, constants=constants,
                   summary=system.summary.rstrip(".") + ", identification regressors.")
