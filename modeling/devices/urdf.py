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

Before Pinocchio sees the file, its numbers are read here with the standard library's expat
parser and refused with :class:`UrdfValueError` (``file:line: ...``, the value as written):
any numeric attribute of a link's ``<inertial>`` (``origin xyz rpy``, ``mass value``,
``inertia ixx ... izz``) or of a joint (``origin xyz rpy``, ``axis xyz``, ``limit lower upper
effort velocity``, ``mimic multiplier offset``, ``dynamics damping friction``) that is not a
finite decimal number (NaN, inf, text), a vector without three numbers, a zero axis of a
moving joint, and for a link that moves, a negative mass or an inertia tensor with a negative
principal moment. (Pinocchio's parser would otherwise drop an inertial it cannot read, with
a console message but no error, or normalise a zero axis into NaN.)
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Literal
from xml.parsers import expat

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.mechanics.rigid_body import Body, RigidBodyTree, TipFrame

__all__ = ["UrdfModel", "UrdfValueError", "example_robot_urdf", "read_urdf"]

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


class UrdfValueError(ConfigurationError):
    """A value of a URDF file that the model cannot use, located in the file.

    The message is one line: ``FILE:LINE: <owner> <tag attribute="as written">: problem; fix``
    (without ``tag``: ``FILE:LINE: <owner>: problem; fix``).

    Attributes:
        field: The owner, element and attributes, e.g. ``link 'upper' <mass value>``.
        value: The attribute's text as written in the file (several: joined by spaces).
        expected: The problem and how to fix it.
        path: The URDF file.
        line: The line of the element's start tag (1-based).
    """

    def __init__(self, path: Path, line: int, owner: str, tag: str,
                 written: dict[str, str], expected: str) -> None:
        self.field = f"{owner} <{tag} {' '.join(written)}>" if tag else owner
        self.value, self.expected = " ".join(written.values()), expected
        self.path, self.line = path, line
        shown = " ".join(f'{key}="{value}"' for key, value in written.items())
        subject = f"{owner} <{tag} {shown}>" if tag else owner
        Exception.__init__(self, f"{path}:{line}: {subject}: {expected}")


#: A decimal number: digits, an optional point and exponent (no NaN, inf, "_" or ",").
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
#: What each numeric attribute holds and an example, by (element, attribute).
_NUMBERS: dict[tuple[str, str], tuple[str, str]] = {
    ("origin", "xyz"): ("a position in m", "0 0 0.1"),
    ("origin", "rpy"): ("roll, pitch and yaw in rad", "0 0 1.5708"),
    ("mass", "value"): ("the mass in kg", "0.5"),
    **{("inertia", key): ("the inertia about the centre of mass in kg m^2",
                          "0.001" if key[1] == key[2] else "0") for key in _INERTIA_KEYS},
    ("axis", "xyz"): ("the axis direction", "0 0 1"),
    ("limit", "lower"): ("the lower limit in rad or m", "-1.57"),
    ("limit", "upper"): ("the upper limit in rad or m", "1.57"),
    ("limit", "effort"): ("the effort limit in N m or N", "10"),
    ("limit", "velocity"): ("the velocity limit in rad/s or m/s", "2"),
    ("mimic", "multiplier"): ("the mimic ratio", "1"),
    ("mimic", "offset"): ("the mimic offset in rad or m", "0"),
    ("dynamics", "damping"): ("the damping", "0"),
    ("dynamics", "friction"): ("the friction", "0"),
}
#: A principal moment below -(1e-12 kg m^2 + 1e-9 of the largest) is negative: the bound of
#: :class:`~haptic_codegen.modeling.mechanics.rigid_body.Body`, plus the rounding of the written
#: digits.
_INERTIA_ATOL, _INERTIA_RTOL = 1e-12, 1e-9
_MOVING = ("revolute", "continuous", "prismatic")


def _parse_urdf(path: Path) -> tuple[ElementTree.Element, dict[ElementTree.Element, int]]:
    """The XML tree of a URDF and the line of each element's start tag (expat)."""
    builder = ElementTree.TreeBuilder()
    parser = expat.ParserCreate()
    lines: dict[ElementTree.Element, int] = {}

    def start(tag: str, attributes: dict[str, str]) -> None:
        lines[builder.start(tag, attributes)] = parser.CurrentLineNumber

    parser.StartElementHandler = start
    parser.EndElementHandler = builder.end
    try:
        with path.open("rb") as file:
            parser.ParseFile(file)
    except OSError as error:
        raise ConfigurationError("--urdf", str(path), f"a readable URDF file ({error})"
                                 ) from error
    except expat.ExpatError as error:
        raise UrdfValueError(path, error.lineno, "not well-formed XML", "", {},
                             f"{expat.ErrorString(error.code)} at column {error.offset + 1}; "
                             "fix the XML syntax") from error
    return builder.close(), lines


def _numbers(path: Path, line: int, owner: str, element: ElementTree.Element,
             attribute: str) -> tuple[float, ...] | None:
    """The finite numbers of a numeric attribute (three for xyz and rpy); None if absent."""
    written = element.get(attribute)
    if written is None:
        return None
    meaning, example = _NUMBERS[(element.tag, attribute)]
    count = 3 if attribute in ("xyz", "rpy") else 1
    fix = f'write {meaning}, e.g. {attribute}="{example}"'
    parts = written.split()
    if len(parts) != count:
        raise UrdfValueError(path, line, owner, element.tag, {attribute: written},
                             f"{len(parts)} value{'s' * (len(parts) != 1)} where "
                             f"{'1 number is' if count == 1 else f'{count} numbers are'} "
                             f"expected; {fix}")
    values = []
    for part in parts:
        try:
            value: float | None = float(part)
        except ValueError:
            value = None
        if value is not None and math.isfinite(value) and _DECIMAL.fullmatch(part):
            values.append(value)
            continue
        finite = value is None or math.isfinite(value)
        problem = "is not a decimal number" if finite else "is not finite (NaN or infinity)"
        raise UrdfValueError(path, line, owner, element.tag, {attribute: written},
                             f"'{part}' {problem}; {fix}")
    return tuple(values)


def _check_inertial(path: Path, lines: dict[ElementTree.Element, int], owner: str,
                    inertial: ElementTree.Element, moves: bool) -> None:
    """Finite numbers; if the link ``moves``, a mass >= 0 and principal moments >= 0.

    The triangle inequality of the principal moments is not checked: 12 of the 69 URDFs of
    example-robot-data break it (PR2, ANYmal, Allegro, ...) with a positive semi-definite
    tensor, which keeps M(q) positive definite.
    """
    for child in inertial:
        for tag, attribute in _NUMBERS:
            if tag == child.tag:
                _numbers(path, lines[child], owner, child, attribute)
    if not moves:
        return
    mass = inertial.find("mass")
    if mass is not None and float(mass.get("value", "0")) < 0.0:
        raise UrdfValueError(path, lines[mass], owner, "mass", {"value": mass.get("value", "")},
                             'a negative mass; write the mass in kg (>= 0), e.g. value="0.5"')
    inertia = inertial.find("inertia")
    if inertia is None or any(inertia.get(key) is None for key in _INERTIA_KEYS):
        return  # Pinocchio reports a missing attribute
    written = {key: inertia.get(key, "") for key in _INERTIA_KEYS}
    xx, xy, xz, yy, yz, zz = (float(value) for value in written.values())
    moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    tolerance = _INERTIA_ATOL + _INERTIA_RTOL * float(np.max(np.abs(moments)))
    if moments[0] >= -tolerance:
        return
    shown = ", ".join(f"{float(value):.6g}" for value in moments)
    raise UrdfValueError(
        path, lines[inertia], owner, "inertia", written,
        f"principal moments (eigenvalues) {shown} kg m^2, a negative one: the tensor is not "
        "positive semi-definite; write the inertia about the centre of mass, e.g. a solid box "
        "of mass m and sides a, b, c has ixx = m (b^2 + c^2) / 12, iyy = m (a^2 + c^2) / 12, "
        "izz = m (a^2 + b^2) / 12, ixy = ixz = iyz = 0")


def _check_numbers(path: Path, root: ElementTree.Element,
                   lines: dict[ElementTree.Element, int]) -> None:
    """Refuse the numbers of the links' inertials and of the joints that no model can use.

    The mass and inertia of a link welded to the root link by fixed joints are merged into
    the fixed ground and never used: only their finiteness is checked (TIAGo's antennas have
    tensors with negative principal moments).
    """
    parents: dict[str | None, tuple[str | None, str | None]] = {}  # child: (parent, type)
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            parents[child.get("link")] = (parent.get("link"), joint.get("type"))

    def moves(link: str | None) -> bool:
        seen = set()
        while link in parents and link not in seen:
            seen.add(link)
            link, kind = parents[link]
            if kind != "fixed":
                return True
        return False

    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            _check_inertial(path, lines, f"link '{link.get('name', '?')}'", inertial,
                            moves(link.get("name")))
    for joint in root.findall("joint"):
        owner = f"joint '{joint.get('name', '?')}'"
        for child in joint:
            for tag, attribute in _NUMBERS:
                if tag == child.tag:
                    _numbers(path, lines[child], owner, child, attribute)
        axis = joint.find("axis")
        if axis is not None and joint.get("type") in _MOVING:
            direction = _numbers(path, lines[axis], owner, axis, "xyz")
            if direction is not None and not any(direction):
                raise UrdfValueError(path, lines[axis], owner, "axis",
                                     {"xyz": axis.get("xyz", "")},
                                     'a zero-length axis has no direction; write the '
                                     'direction of the joint axis, e.g. xyz="0 0 1"')


def _check_joint_types(path: Path, mimic: MimicPolicy) -> None:
    """Refuse bad numbers, floating bases and (unless allowed) mimic joints, naming the joint."""
    root, lines = _parse_urdf(path)
    _check_numbers(path, root, lines)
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
