"""A :class:`RigidBodyTree` from a URDF file, parsed by Pinocchio's URDF parser.

Pinocchio (PyPI package ``pin``) reads the URDF: it composes the joint origins (xyz + rpy),
merges the bodies behind fixed joints into their parents (mass, centre of mass and rotated
inertial frames combined) and ignores the meshes. This module only translates its joint
placements, joint axes and body inertias into our description; every kinematic and dynamic
quantity is then derived by our own RNEA/CRBA on SX
(:mod:`haptic_codegen.modeling.mechanics.rigid_body`).

Supported joints: revolute, continuous (one angle coordinate, where Pinocchio uses
(cos, sin)), prismatic, fixed (merged). Refused with :class:`ConfigurationError`: floating and
planar joints (a floating base), and mimic joints unless ``mimic="independent"`` makes the
mimicking joint an independent coordinate (as Pinocchio's own default does).
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Literal

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.mechanics.rigid_body import Body, RigidBodyTree, TipFrame

__all__ = ["UrdfModel", "example_robot_urdf", "read_urdf"]

MimicPolicy = Literal["refuse", "independent"]
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class UrdfModel:
    """The tree of a URDF, its tip frame and what Pinocchio needs to be compared with it.

    Attributes:
        tree: Bodies, joints and inertias in our description.
        tip: The tip link's frame.
        path: The URDF file.
        continuous: Indices of continuous joints (Pinocchio's q holds cos, sin for them).
        mimic: The mimic policy used.
    """

    tree: RigidBodyTree
    tip: TipFrame
    path: Path
    continuous: tuple[int, ...]
    mimic: MimicPolicy

    def pinocchio_configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration vector for our q, (n,) -> (nq,)."""
        entries: list[float] = []
        for index, value in enumerate(np.asarray(q, dtype=np.float64)):
            entries += [np.cos(value), np.sin(value)] if index in self.continuous else [value]
        return np.array(entries)


def _check_joint_types(path: Path, mimic: MimicPolicy) -> None:
    """Refuse floating bases and (unless allowed) mimic joints, naming the joint."""
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise ConfigurationError("--urdf", str(path), f"a readable URDF file ({error})") from error
    for joint in root.iter("joint"):
        name, kind = joint.get("name", "?"), joint.get("type", "?")
        if kind in ("floating", "planar"):
            raise ConfigurationError(
                f"urdf joint '{name}'", kind,
                "revolute, continuous, prismatic or fixed joints: a floating base is not "
                "supported; fix the base (make that joint fixed) or remove it")
        if joint.find("mimic") is not None and mimic == "refuse":
            raise ConfigurationError(
                f"urdf joint '{name}'", f"mimic of '{joint.find('mimic').get('joint')}'",  # type: ignore[union-attr]
                "no mimic joints; pass mimic='independent' (CLI: --mimic independent) to "
                "treat it as an independent coordinate, or remove the <mimic> tag")


def _joint_axis(joint: object, shortname: str, joint_name: str) -> tuple[str, tuple[float, ...]]:
    """Kind ('revolute', 'continuous', 'prismatic') and unit axis of a Pinocchio joint."""
    families = {"JointModelR": "revolute", "JointModelRUB": "continuous",
                "JointModelP": "prismatic"}
    for prefix, kind in sorted(families.items(), key=lambda item: -len(item[0])):
        suffix = shortname[len(prefix):]
        if shortname.startswith(prefix) and suffix in _AXES:
            return kind, _AXES[suffix]
    unaligned = {"JointModelRevoluteUnaligned": "revolute",
                 "JointModelRevoluteUnboundedUnaligned": "continuous",
                 "JointModelPrismaticUnaligned": "prismatic"}
    if shortname in unaligned:
        # The axis from the motion subspace S = [linear; angular] at the zero configuration.
        data = joint.createData()  # type: ignore[attr-defined]
        zero = np.zeros(joint.nq)  # type: ignore[attr-defined]
        if unaligned[shortname] == "continuous":
            zero[0] = 1.0  # (cos, sin) of angle 0
        joint.calc(data, zero)  # type: ignore[attr-defined]
        subspace = np.asarray(data.S, dtype=np.float64).ravel()
        axis = subspace[:3] if unaligned[shortname] == "prismatic" else subspace[3:]
        return unaligned[shortname], tuple(float(v) for v in axis / np.linalg.norm(axis))
    raise ConfigurationError(f"urdf joint '{joint_name}'", shortname,
                             "a revolute, continuous or prismatic joint (one coordinate)")


def read_urdf(path: str | Path, tip: str, mimic: MimicPolicy = "refuse") -> UrdfModel:
    """Read a URDF into a tree with its tip link.

    Args:
        path: URDF file.
        tip: Name of the tip link (its frame origin is where J and the task inertia act).
        mimic: ``"refuse"`` (default) or ``"independent"``.

    Returns:
        The model; gravity -9.81 m/s^2 along the root z axis.

    Raises:
        ConfigurationError: unreadable file, unsupported joint, unknown tip link.
    """
    import pinocchio as pin

    urdf = Path(path)
    _check_joint_types(urdf, mimic)
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as error:
        raise ConfigurationError("--urdf", str(urdf), f"a URDF Pinocchio can parse ({error})"
                                 ) from error
    bodies, continuous = [], []
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        name = model.names[joint_id]
        kind, axis = _joint_axis(joint, joint.shortname(), name)
        if kind == "continuous":
            continuous.append(joint_id - 1)
        placement = model.jointPlacements[joint_id]
        inertia = model.inertias[joint_id]
        child = [frame.name for frame in model.frames
                 if frame.parentJoint == joint_id and frame.type == pin.FrameType.BODY]
        bodies.append(Body(
            name=child[0] if child else name, joint=name, parent=model.parents[joint_id] - 1,
            kind="prismatic" if kind == "prismatic" else "revolute", axis=axis,  # type: ignore[arg-type]
            origin_rotation=tuple(map(tuple, np.asarray(placement.rotation))),
            origin_translation=tuple(np.asarray(placement.translation)),
            mass=float(inertia.mass), com=tuple(np.asarray(inertia.lever)),
            inertia=tuple(map(tuple, np.asarray(inertia.inertia))),
        ))
    links = [frame.name for frame in model.frames if frame.type == pin.FrameType.BODY]
    if tip not in links:
        raise ConfigurationError("--tip", tip, f"a link of {urdf.name}: one of {links}")
    frame = model.frames[model.getFrameId(tip, pin.FrameType.BODY)]
    tip_frame = TipFrame(tip, frame.parentJoint - 1,
                         tuple(map(tuple, np.asarray(frame.placement.rotation))),
                         tuple(np.asarray(frame.placement.translation)))
    gravity = tuple(float(v) for v in np.asarray(model.gravity.linear))
    return UrdfModel(RigidBodyTree(tuple(bodies), gravity), tip_frame, urdf,  # type: ignore[arg-type]
                     tuple(continuous), mimic)


def example_robot_urdf(robot: Literal["panda", "ur5"]) -> Path:
    """The URDF of a robot of the PyPI package ``example-robot-data`` (extra ``robots``).

    Raises:
        ConfigurationError: the package is not installed.
    """
    relative = {"panda": "panda_description/urdf/panda.urdf",
                "ur5": "ur_description/urdf/ur5_robot.urdf"}[robot]
    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError as error:
        raise ConfigurationError("example-robot-data", "not installed",
                                 "pip install 'haptic-codegen[robots]'") from error
    for file in files:
        if file.as_posix().endswith(f"robots/{relative}"):
            return Path(str(file.locate())).resolve()
    raise ConfigurationError("example-robot-data", robot, f"a package holding {relative}")
