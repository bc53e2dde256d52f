"""The device description format: validated bodies, joints, loops, handle, hardware, workspace.

A description file (TOML, schema in docs/descriptions.md) describes a haptic device as a tree
of rigid bodies joined by revolute and prismatic joints, some actuated, the others passive, plus
the loop closures that make it a closed chain (pairs of points, one on each of two bodies, that
coincide), the handle point, the task axes, the per-joint hardware and the workspace bounds.
:func:`load_description` checks every value and returns a :class:`Description`; a bad value
raises :class:`~haptic_codegen.modeling.devices.description_file.DescriptionError` naming the
key, its file line and the value as written, with the fix. The mechanism checks that need the
kinematics (a loop that does not close, a singular assembly, a passive joint no loop
constrains) are in :mod:`haptic_codegen.modeling.devices.closed_chain`.

A serial device may instead name a URDF (``[device] urdf``, ``tip``) and add the hardware.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from haptic_codegen.modeling.devices.description_file import (
    DescriptionText,
    Key,
    Reader,
    read_description_text,
)

__all__ = ["BodySpec", "Description", "JointHardware", "JointSpec", "LoopSpec", "PointSpec",
           "SolverSpec", "load_description"]

_AXES = ("x", "y", "z")
_TASK_AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class BodySpec:
    """A rigid body of a description.

    Mass [kg] (0 for a massless link), centre of mass (3,) [m] and inertia about it (3, 3)
    [kg m^2], both in the body frame (the frame of the joint that carries it, after its motion).
    """

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class JointSpec:
    """A joint of a description.

    Kind, parent/child bodies, origin (xyz [m], rpy [rad]) in the parent frame, unit axis,
    actuated or passive, reference value [rad or m] and rotor inertia [kg m^2].
    """

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    actuated: bool
    reference: float
    rotor_inertia: float
    index: int


@dataclass(frozen=True)
class PointSpec:
    """A point fixed on a body ('base' for the ground), in that body's frame [m]."""

    body: str
    point: tuple[float, float, float]


@dataclass(frozen=True)
class LoopSpec:
    """A loop closure: points ``a`` and ``b`` coincide along the root ``components``.

    ``solve`` is how the generated code closes it: ``"newton"`` (the bounded iteration) or
    ``"circle"`` (in closed form, a planar dyad: two circle intersections' common point).
    """

    name: str
    a: PointSpec
    b: PointSpec
    components: tuple[int, ...]
    assembly: str
    index: int
    solve: str = "newton"


@dataclass(frozen=True)
class SolverSpec:
    """The generated closure solver's bounds.

    Continuation steps from the reference pose, Newton steps per continuation step and at the
    end, and the residual tolerance [m] above which the closure has not converged.
    """

    continuation_steps: int = 4
    newton_steps: int = 3
    final_steps: int = 4
    tolerance: float = 1e-12


@dataclass(frozen=True)
class JointHardware:
    """The drive of one actuated joint, SI units.

    The signal chain of docs/hardware.md: DAC -> amplifier -> motor -> gear.

    Attributes:
        torque_constant: K_t [N m/A] (N/A for a linear motor).
        gear_ratio: Motor turns per joint turn G (>= 1 for a reduction), tau = G K_t I.
        current_limit: I_max [A].
        counts_per_turn: Encoder counts per motor turn before quadrature decoding.
        quadrature_x4: Whether the counts are decoded x4.
        dac_bits: DAC resolution [bit].
        dac_range: DAC output range (low, high) [V].
        amplifier_gain: Current per DAC volt [A/V].
    """

    torque_constant: float
    gear_ratio: float
    current_limit: float
    counts_per_turn: int
    quadrature_x4: bool
    dac_bits: int
    dac_range: tuple[float, float]
    amplifier_gain: float

    @property
    def joint_torque_limit(self) -> float:
        """G K_t I_max [N m or N]."""
        return self.gear_ratio * self.torque_constant * self.current_limit

    @property
    def encoder_resolution(self) -> float:
        """Joint angle per decoded count, 2 pi / (N (4 if x4) G) [rad]."""
        decoded = self.counts_per_turn * (4 if self.quadrature_x4 else 1)
        return 2.0 * math.pi / (decoded * self.gear_ratio)

    @property
    def current_step(self) -> float:
        """Current per DAC code, amplifier gain x range / 2^bits [A]."""
        low, high = self.dac_range
        return self.amplifier_gain * (high - low) / 2**self.dac_bits


@dataclass(frozen=True)
class Description:
    """A validated device description (docs/descriptions.md)."""

    name: str
    gravity: tuple[float, float, float]
    bodies: tuple[BodySpec, ...]
    joints: tuple[JointSpec, ...]
    loops: tuple[LoopSpec, ...]
    handle: PointSpec
    task_axes: tuple[str, ...] | None
    solver: SolverSpec
    hardware: dict[str, JointHardware]
    workspace: dict[str, tuple[float, float]]
    urdf: tuple[str, str] | None
    source: DescriptionText = field(repr=False)

    @property
    def actuated(self) -> tuple[str, ...]:
        """Names of the actuated joints, in file order (the generated JOINT_NAMES)."""
        return tuple(joint.name for joint in self.joints if joint.actuated)


def _inertia(reader: Reader, data: dict[str, object], key: Key, label: str, mass: float,
             com: tuple[float, ...]) -> tuple[tuple[float, float, float], ...]:
    """The inertia about the centre of mass from ``inertia`` and ``inertia_frame``."""
    xx, yy, zz, xy, xz, yz = reader.vector(data, key, label, "inertia", size=6)
    tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    frame = reader.text(data, key, label, "inertia_frame", "com", ("com", "body"))
    if frame == "body":  # about the body frame origin: parallel-axis theorem back to the CoM
        c = np.array(com)
        tensor = tensor - mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
    smallest = float(np.min(np.linalg.eigvalsh(tensor)))
    if mass == 0.0:
        if np.any(tensor != 0.0):
            raise reader.fail((*key, "inertia"), f"{label}.inertia",
                              "all zeros for a massless body (mass = 0: a universal joint's "
                              "cross, a prismatic stage), or give the body its mass")
    elif smallest <= 0.0:
        about = ("about the centre of mass" if frame == "com" else
                 "about the centre of mass after the parallel-axis shift from the body origin")
        raise reader.fail((*key, "inertia"), f"{label}.inertia",
                          f"a symmetric positive definite tensor [ixx, iyy, izz, ixy, ixz, iyz] "
                          f"[kg m^2] {about} (smallest eigenvalue {smallest:.3g}); fix the "
                          f"products or the frame (inertia_frame = 'com' or 'body')")
    return tuple((float(row[0]), float(row[1]), float(row[2])) for row in tensor)


def _bodies(reader: Reader, data: object) -> tuple[BodySpec, ...]:
    if not isinstance(data, list) or not data:
        raise reader.fail(("body",), "body", "one or more [[body]] tables")
    bodies = []
    for index, entry in enumerate(data):
        key: Key = ("body", index)
        table = reader.table(entry, key, f"body[{index}]")
        name = reader.text(table, key, f"body[{index}]", "name")
        label = f"body[{name}]"
        reader.known(table, key, label, {"name", "mass", "com", "inertia", "inertia_frame"})
        mass = reader.number(table, key, label, "mass", minimum=0.0,
                             hint=" kg (a negative mass is not physical; write the body's "
                             "mass, or 0 for a massless link such as a universal joint's cross)")
        com = reader.vector(table, key, label, "com", (0.0, 0.0, 0.0))
        inertia = _inertia(reader, table, key, label, mass, com)
        bodies.append(BodySpec(name, mass, com, inertia))  # type: ignore[arg-type]
    names = [body.name for body in bodies]
    for index, name in enumerate(names):
        if name == "base" or names.index(name) != index:
            raise reader.fail(("body", index, "name"), f"body[{index}].name",
                              "a unique body name other than 'base' (the ground)")
    return tuple(bodies)


def _joints(reader: Reader, data: object, bodies: tuple[BodySpec, ...]
            ) -> tuple[JointSpec, ...]:
    if not isinstance(data, list) or not data:
        raise reader.fail(("joint",), "joint", "one or more [[joint]] tables")
    names = {body.name for body in bodies}
    joints = []
    for index, entry in enumerate(data):
        key: Key = ("joint", index)
        table = reader.table(entry, key, f"joint[{index}]")
        name = reader.text(table, key, f"joint[{index}]", "name")
        label = f"joint[{name}]"
        reader.known(table, key, label, {"name", "type", "parent", "child", "origin", "rpy",
                                         "axis", "actuated", "reference", "rotor_inertia"})
        kind = reader.text(table, key, label, "type", choices=("revolute", "prismatic"))
        parent = reader.text(table, key, label, "parent")
        child = reader.text(table, key, label, "child")
        for role, owner in (("parent", parent), ("child", child)):
            if owner not in names | ({"base"} if role == "parent" else set()):
                raise reader.fail((*key, role), f"{label}.{role}",
                                  f"a body of the file{' or base' if role == 'parent' else ''} "
                                  f"({sorted(names)})")
        axis = np.array(reader.vector(table, key, label, "axis"))
        if float(np.linalg.norm(axis)) < 1e-9:
            raise reader.fail((*key, "axis"), f"{label}.axis", "a non-zero direction, e.g. "
                              "[0, 0, 1] (it is normalised)")
        actuated = table.get("actuated", False)
        if not isinstance(actuated, bool):
            raise reader.fail((*key, "actuated"), f"{label}.actuated", "true or false")
        rotor = reader.number(table, key, label, "rotor_inertia", 0.0, minimum=0.0)
        if rotor > 0.0 and (not actuated or parent != "base"):
            raise reader.fail((*key, "rotor_inertia"), f"{label}.rotor_inertia",
                              "0 unless the joint is actuated by a base-mounted motor (the "
                              "rotor is modelled as spinning at G qdot about a fixed axis)")
        joints.append(JointSpec(
            name, kind, parent, child, reader.vector(table, key, label, "origin"),  # type: ignore[arg-type]
            reader.vector(table, key, label, "rpy", (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
            tuple(float(v) for v in axis / np.linalg.norm(axis)),  # type: ignore[arg-type]
            actuated, reader.number(table, key, label, "reference"), rotor, index))
    joint_names, children = [j.name for j in joints], [j.child for j in joints]
    for joint in joints:
        if joint_names.count(joint.name) > 1 or children.count(joint.child) > 1:
            what = "name" if joint_names.count(joint.name) > 1 else "child"
            raise reader.fail(("joint", joint.index, what), f"joint[{joint.name}].{what}",
                              "unique joint names, and one joint per child body (a second "
                              "connection between two bodies is a [[loop]])")
    for index, body in enumerate(bodies):
        if body.name not in children:
            raise reader.fail(("body", index, "name"), f"body[{body.name}]",
                              "a body carried by a joint (a [[joint]] with child = "
                              f"'{body.name}')", body.name)
    if not any(joint.actuated for joint in joints):
        raise reader.fail(("joint",), "joint", "at least one joint with actuated = true")
    return tuple(joints)


def _point(reader: Reader, data: object, key: Key, label: str, names: set[str]) -> PointSpec:
    table = reader.table(data, key, label)
    reader.known(table, key, label, {"body", "point"})
    body = reader.text(table, key, label, "body")
    if body not in names | {"base"}:
        raise reader.fail((*key, "body"), f"{label}.body", f"a body of the file or base "
                          f"({sorted(names)})")
    return PointSpec(body, reader.vector(table, key, label, "point"))  # type: ignore[arg-type]


def _loops(reader: Reader, data: object, names: set[str]) -> tuple[LoopSpec, ...]:
    loops = []
    for index, entry in enumerate(data if isinstance(data, list) else []):
        key: Key = ("loop", index)
        table = reader.table(entry, key, f"loop[{index}]")
        name = reader.text(table, key, f"loop[{index}]", "name")
        label = f"loop[{name}]"
        reader.known(table, key, label, {"name", "a", "b", "components", "assembly", "solve"})
        components = table.get("components", ["x", "y", "z"])
        if (not isinstance(components, list) or not components
                or any(c not in _AXES for c in components) or len(set(components)) != len(
                    components)):
            raise reader.fail((*key, "components"), f"{label}.components",
                              "distinct root axes among 'x', 'y', 'z' along which the points "
                              "coincide (e.g. ['x', 'y'] for a planar loop)")
        loops.append(LoopSpec(name, _point(reader, table.get("a"), (*key, "a"), f"{label}.a",
                                           names),
                              _point(reader, table.get("b"), (*key, "b"), f"{label}.b", names),
                              tuple(_AXES.index(c) for c in components),
                              reader.text(table, key, label, "assembly", "as referenced"),
                              index, reader.text(table, key, label, "solve", "newton",
                                                 ("newton", "circle"))))
    return tuple(loops)


def _hardware(reader: Reader, data: object, actuated: tuple[str, ...]
              ) -> dict[str, JointHardware]:
    table = reader.table(data if data is not None else {}, ("hardware",), "hardware")
    drives = {}
    for joint, entry in table.items():
        key: Key = ("hardware", joint)
        label = f"hardware.{joint}"
        if joint not in actuated:
            raise reader.fail(key, label, f"a table named after an actuated joint {actuated}",
                              joint)
        drive = reader.table(entry, key, label)
        reader.known(drive, key, label, {"torque_constant", "gear_ratio", "current_limit",
                                         "encoder_counts_per_turn", "quadrature_x4",
                                         "dac_bits", "dac_range", "amplifier_gain"})
        x4 = drive.get("quadrature_x4", False)
        if not isinstance(x4, bool):
            raise reader.fail((*key, "quadrature_x4"), f"{label}.quadrature_x4", "true or false")
        low, high = reader.vector(drive, key, label, "dac_range", size=2)
        if not low < high:
            raise reader.fail((*key, "dac_range"), f"{label}.dac_range",
                              "[low, high] with low < high [V], e.g. [-10.0, 10.0]")
        bits = int(reader.number(drive, key, label, "dac_bits", integer=True, minimum=1))
        counts = int(reader.number(drive, key, label, "encoder_counts_per_turn", integer=True,
                                   minimum=1))
        drives[joint] = JointHardware(
            reader.number(drive, key, label, "torque_constant", strict=True, minimum=0.0,
                          hint=" N m/A (the motor's data sheet, e.g. 0.0161)"),
            reader.number(drive, key, label, "gear_ratio", 1.0, strict=True, minimum=0.0,
                          hint=" (motor turns per joint turn; 1 for direct drive)"),
            reader.number(drive, key, label, "current_limit", strict=True, minimum=0.0,
                          hint=" A (the amplifier's or motor's limit, e.g. 1.5)"),
            counts, x4, bits, (low, high),
            reader.number(drive, key, label, "amplifier_gain", strict=True, minimum=0.0,
                          hint=" A/V (current per DAC volt, e.g. 0.5)"))
    return drives


def _workspace(reader: Reader, data: object) -> dict[str, tuple[float, float]]:
    table = reader.table(data if data is not None else {}, ("workspace",), "workspace")
    reader.known(table, ("workspace",), "workspace", set(_AXES))
    bounds = {}
    for axis in table:
        low, high = reader.vector(table, ("workspace",), "workspace", axis, size=2)
        if not low < high:
            raise reader.fail(("workspace", axis), f"workspace.{axis}",
                              "[low, high] with low < high [m] (root frame)")
        bounds[axis] = (low, high)
    return bounds


def load_description(path: str | Path, text: str | None = None) -> Description:
    """Read and validate a description file (docs/descriptions.md).

    Args:
        path: The TOML file (its name only, when ``text`` is given).
        text: Its text, when already read (a package's MANIFEST.json carries it).

    Returns:
        The validated description (every length in m, angle in rad, mass in kg).

    Raises:
        DescriptionError: a missing, unknown or out-of-range key, naming it, its line, the
            value as written and the fix.
    """
    source = read_description_text(path, text)
    reader = Reader(source)
    data = source.data
    reader.known(data, (), "(top level)", {"device", "body", "joint", "loop", "handle",
                                           "solver", "hardware", "workspace"})
    device = reader.table(data.get("device"), ("device",), "device")
    reader.known(device, ("device",), "device", {"name", "gravity", "task_axes", "urdf", "tip"})
    name = reader.text(device, ("device",), "device", "name")
    if not name.isidentifier() or name != name.lower() or name.startswith("_"):
        raise reader.fail(("device", "name"), "device.name", "a lower-case Python identifier "
                          "not starting with '_' (the package name), e.g. 'pantograph_toml'")
    gravity = reader.vector(device, ("device",), "device", "gravity", (0.0, 0.0, -9.81))
    axes = device.get("task_axes")
    if axes is not None and (not isinstance(axes, list) or not axes or len(set(axes)) != len(
            axes) or any(a not in _TASK_AXES for a in axes)):
        raise reader.fail(("device", "task_axes"), "device.task_axes",
                          "distinct root axes among 'x', 'y', 'z' (and 'rx', 'ry', 'rz' "
                          "for a URDF device), e.g. ['x', 'y']")
    task_axes = tuple(axes) if axes is not None else None
    solver_table = reader.table(data.get("solver", {}), ("solver",), "solver")
    reader.known(solver_table, ("solver",), "solver", {"continuation_steps", "newton_steps",
                                                        "final_steps", "tolerance"})
    defaults = SolverSpec()
    steps = {key: int(reader.number(solver_table, ("solver",), "solver", key,
                                    getattr(defaults, key), 0, integer=True))
             for key in ("continuation_steps", "newton_steps", "final_steps")}
    solver = SolverSpec(steps["continuation_steps"], steps["newton_steps"],
                        steps["final_steps"],
                        reader.number(solver_table, ("solver",), "solver", "tolerance",
                                      defaults.tolerance, 0.0, strict=True))
    workspace = _workspace(reader, data.get("workspace"))
    if "urdf" in device:
        urdf = reader.text(device, ("device",), "device", "urdf")
        tip = reader.text(device, ("device",), "device", "tip")
        for section in ("body", "joint", "loop", "handle"):
            if section in data:
                raise reader.fail((section,), section, "no bodies, joints, loops or handle "
                                  "with device.urdf (the URDF describes the serial device)",
                                  f"[{section}]")
        resolved = str(Path(path).parent / urdf) if not Path(urdf).is_absolute() else urdf
        if not Path(resolved).is_file():
            raise reader.fail(("device", "urdf"), "device.urdf", f"a URDF file ({resolved} is "
                              "not a file; relative paths are from the description's folder)")
        hardware_table = data.get("hardware")
        joints = tuple(hardware_table) if isinstance(hardware_table, dict) else ()
        return Description(name, gravity, (), (), (), PointSpec(tip, (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
                           task_axes, solver, _hardware(reader, hardware_table, joints),
                           workspace, (resolved, tip), source)
    bodies = _bodies(reader, data.get("body"))
    joints = _joints(reader, data.get("joint"), bodies)
    names = {body.name for body in bodies}
    loops = _loops(reader, data.get("loop"), names)
    handle = _point(reader, data.get("handle"), ("handle",), "handle", names)
    actuated = tuple(joint.name for joint in joints if joint.actuated)
    return Description(name, gravity, bodies, joints, loops, handle, task_axes, solver,  # type: ignore[arg-type]
                       _hardware(reader, data.get("hardware"), actuated), workspace, None,
                       source)
