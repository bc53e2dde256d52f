"""``haptic-codegen codegen --description FILE``: a device model from a description file.

:func:`device_from_description` reads and validates the file
(:mod:`haptic_codegen.modeling.devices.description`), builds the closed chain
(:mod:`haptic_codegen.modeling.devices.closed_chain`) and returns the same
:class:`~haptic_codegen.modeling.devices.model.DeviceModel` as the URDF route: JOINT_NAMES are the
actuated joints, q = theta, and forward kinematics, Jacobian, M, bias and gravity are the
reduced closed-chain quantities (the passive coordinates solved inside the graph). A serial
device may name a URDF in the description (``[device] urdf``, ``tip``), for the hardware
section. The model's ``source`` carries the file's text, the hardware (with the joint torque
limit G K_t I_max, the encoder's joint resolution and the current per DAC code) and the
workspace: they land in the package's MANIFEST.json, from which ``haptic-codegen check``
rebuilds the model.
"""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.devices.chain_inverse import inverse_kinematics
from haptic_codegen.modeling.devices.closed_chain import (
    ClosedChain,
    build_chain,
    reduced_chain,
)
from haptic_codegen.modeling.devices.description import Description, load_description
from haptic_codegen.modeling.devices.model import (
    DeviceModel,
    _task_axes,
    check_name,
    device_from_urdf,
)

__all__ = ["DESCRIPTION_KIND", "device_from_description", "load_chain"]

#: ``source["kind"]`` of a device built from a description (in MANIFEST.json).
DESCRIPTION_KIND = "description"


def load_chain(path: str | Path, text: str | None = None) -> tuple[Description, ClosedChain]:
    """The validated description of ``path`` (or of ``text``) and its checked closed chain.

    Raises:
        DescriptionError: see :func:`~haptic_codegen.modeling.devices.description.load_description`
            and :func:`~haptic_codegen.modeling.devices.closed_chain.build_chain`.
    """
    description = load_description(path, text)
    if description.urdf is not None:
        raise description.source.error(("device", "urdf"), "device.urdf",
                                       "a description with bodies and joints (a URDF device "
                                       "has no closed chain)")
    return description, build_chain(description)


def device_from_description(path: str | Path, text: str | None = None,
                            name: str | None = None) -> DeviceModel:
    """A device from a description file (docs/descriptions.md).

    Args:
        path: The TOML file (only its name when ``text`` is given).
        text: Its text, if already read (e.g. from a package's MANIFEST.json).
        name: Package name; ``[device] name`` of the file by default.

    Returns:
        The device on its actuated coordinates theta (m,): pose (4, 4) [m], J (6, m),
        M (m, m), bias and gravity (m,) [N m or N], task axes of the file (or those the
        handle moves along).

    Raises:
        DescriptionError: a bad description, naming the key, its line and the fix.
    """
    description = load_description(path, text)
    package = check_name(name if name is not None else description.name)
    hardware = {joint: {**asdict(drive), "joint_torque_limit": drive.joint_torque_limit,
                        "encoder_resolution": drive.encoder_resolution,
                        "current_step": drive.current_step}
                for joint, drive in description.hardware.items()}
    source: dict[str, object] = {"kind": DESCRIPTION_KIND, "file": Path(str(path)).name,
                                 "text": description.source.text, "hardware": hardware,
                                 "workspace": description.workspace}
    if description.urdf is not None:
        urdf, tip = description.urdf
        model = device_from_urdf(package, urdf, tip, task_axes=description.task_axes)
        unknown = sorted(set(description.hardware) - set(model.joint_names))
        if unknown:
            raise description.source.error(("hardware", unknown[0]), f"hardware.{unknown[0]}",
                                           f"a joint of the URDF {list(model.joint_names)}",
                                           unknown[0])
        return replace(model, source={**model.source, "hardware": hardware,
                                      "workspace": description.workspace})
    rotational = [a for a in description.task_axes or () if a.startswith("r")]
    if rotational:
        raise description.source.error(
            ("device", "task_axes"), "device.task_axes",
            "translational axes among 'x', 'y', 'z' for a closed chain (its inverse "
            "kinematics solves task positions, not orientations); rotational task axes "
            f"{rotational} need a serial device: name a URDF in [device] urdf")
    chain = build_chain(description)
    reduced = reduced_chain(chain)
    m = len(chain.actuated)
    try:
        task_axes = _task_axes(reduced.jacobian, m, description.task_axes)
    except ConfigurationError as error:
        axes = list(error.value)  # type: ignore[call-overload]  # the tuple of names
        given = description.task_axes is not None
        at_reference = ca.Function("jacobian", [reduced.theta], [reduced.jacobian[:3, :]])
        reference = chain.reference[list(chain.actuated)]
        offsets = [0.0, 0.3, -0.3]  # off a stretched reference pose too [rad or m / 10]
        rows = sum(np.linalg.norm(np.nan_to_num(np.array(at_reference(
            reference + offset * (-1.0) ** np.arange(m)))), axis=1) for offset in offsets)
        moving = [axis for k, axis in enumerate("xyz") if k in np.argsort(-rows)[:m]]
        raise description.source.error(
            ("device", "task_axes"), "device.task_axes",
            f"at most {m} axes (one per actuated joint) that the handle moves along"
            + ("" if given else f"; the handle moves along {axes}, so name them")
            + f", e.g. task_axes = {moving} (the handle's fastest axes near the reference pose)",
            None if given else axes) from error
    position = ca.SX.sym("position", len(task_axes))
    return DeviceModel(
        name=package, joint_names=chain.joint_names, q=reduced.theta, qdot=reduced.thetadot,
        pose=reduced.pose, jacobian=reduced.jacobian, mass_matrix=reduced.mass_matrix,
        bias_forces=reduced.bias_forces, gravity_torques=reduced.gravity_torques,
        task_axes=task_axes, source=source,
        kinetic_energy=0.5 * ca.bilin(reduced.mass_matrix, reduced.thetadot, reduced.thetadot),
        inverse_kinematics=(position, inverse_kinematics(chain, task_axes, package, position)),
    )
