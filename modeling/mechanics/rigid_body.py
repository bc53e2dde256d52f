"""Tree-structured rigid-body systems on CasADi SX: description, RNEA, CRBA, Jacobians.

A :class:`RigidBodyTree` is a plain, numeric description of a mechanism with revolute and
prismatic joints (one coordinate each) arranged as a tree: every body hangs from its parent
body (or the root) through a fixed origin transform followed by the joint's motion about or
along a unit axis given in the joint frame. The body frame is the joint frame after the
motion; the inertial parameters (mass, centre of mass, inertia tensor about the centre of
mass) are in the body frame. Fixed joints are merged before a tree is built
(:mod:`haptic_codegen.modeling.devices.urdf` gets them merged by Pinocchio's parser;
:func:`tree_from_dh` has none).

The algorithms work in world-frame spatial coordinates about the root origin, [angular;
linear], so that the composite inertia of a subtree is a plain sum and the motion subspace
of joint i is s_i = [a_i; p_i x a_i] (revolute) or [0; a_i] (prismatic), with a_i the world
axis and p_i the joint origin:

* :func:`rnea`: tau = M(q) qddot + c(q, qdot) + g(q), the recursive Newton-Euler algorithm
  with the base acceleration -g ([Featherstone2008] section 5.3, in world coordinates);
* :func:`crba`: M(q) by the composite-rigid-body algorithm ([Featherstone2008] section 6.2);
* :func:`frame_pose` and :func:`frame_jacobian`: the pose of a frame fixed on a body and its
  geometric Jacobian [linear; angular], world-aligned, at the frame origin.

References:
    [Featherstone2008] R. Featherstone, Rigid Body Dynamics Algorithms, Springer 2008.
    [Siciliano2009] B. Siciliano et al., Robotics: Modelling, Planning and Control, 2009,
    section 3.1 (geometric Jacobian).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError

__all__ = [
    "STANDARD_GRAVITY",
    "Body",
    "RigidBodyTree",
    "TipFrame",
    "crba",
    "frame_jacobian",
    "frame_pose",
    "rnea",
    "tree_from_dh",
    "world_placements",
]

JointKind = Literal["revolute", "prismatic"]
#: Gravity in the root frame [m/s^2]: -9.81 along the root z axis.
STANDARD_GRAVITY: tuple[float, float, float] = (0.0, 0.0, -9.81)
_EXACT = 1e-15  # entries below this are rounding of exact zeros (cos(pi/2) = 6e-17)


def _clean(values: object, shape: tuple[int, ...], field: str) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ConfigurationError(field, values, f"finite values of shape {shape}")
    array[np.abs(array) < _EXACT] = 0.0
    return array


@dataclass(frozen=True)
class Body:
    """One body of a tree and the joint that carries it.

    Attributes:
        name: Body (link) name.
        joint: Name of its joint (the coordinate's name in ``JOINT_NAMES``).
        parent: Index of the parent body in :attr:`RigidBodyTree.bodies`, -1 for the root.
        kind: ``"revolute"`` (q in rad) or ``"prismatic"`` (q in m).
        axis: Unit joint axis in the joint frame, (3,).
        origin_rotation: Rotation of the joint frame in the parent body frame, (3, 3).
        origin_translation: Joint frame origin in the parent body frame, (3,) [m].
        mass: Mass [kg], >= 0.
        com: Centre of mass in the body frame, (3,) [m].
        inertia: Inertia tensor about the centre of mass, body-frame axes, (3, 3) [kg m^2].
    """

    name: str
    joint: str
    parent: int
    kind: JointKind
    axis: tuple[float, float, float]
    origin_rotation: tuple[tuple[float, float, float], ...]
    origin_translation: tuple[float, float, float]
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    def __post_init__(self) -> None:
        """Check the kind, the unit axis, the rotation and the inertial parameters."""
        if self.kind not in ("revolute", "prismatic"):
            raise ConfigurationError(f"{self.joint}.kind", self.kind,
                                     "'revolute' or 'prismatic' (merge fixed joints first)")
        axis = _clean(self.axis, (3,), f"{self.joint}.axis")
        if abs(np.linalg.norm(axis) - 1.0) > 1e-9:
            raise ConfigurationError(f"{self.joint}.axis", self.axis, "a unit vector")
        rotation = _clean(self.origin_rotation, (3, 3), f"{self.joint}.origin_rotation")
        if np.max(np.abs(rotation @ rotation.T - np.eye(3))) > 1e-9:
            raise ConfigurationError(f"{self.joint}.origin_rotation", self.origin_rotation,
                                     "an orthonormal rotation matrix")
        _clean(self.origin_translation, (3,), f"{self.joint}.origin_translation")
        _clean(self.com, (3,), f"{self.name}.com")
        inertia = _clean(self.inertia, (3, 3), f"{self.name}.inertia")
        if not np.isfinite(self.mass) or self.mass < 0.0:
            raise ConfigurationError(f"{self.name}.mass", self.mass, "a finite mass >= 0 kg")
        if (np.max(np.abs(inertia - inertia.T)) > 1e-12
                or np.min(np.linalg.eigvalsh(inertia)) < -1e-12):
            raise ConfigurationError(f"{self.name}.inertia", self.inertia,
                                     "a symmetric positive semi-definite tensor [kg m^2]")


@dataclass(frozen=True)
class TipFrame:
    """A frame fixed on a body (or on the root, ``body = -1``): the tip of a device.

    Attributes:
        name: Frame (link) name.
        body: Index of the body it is fixed on, -1 for the root.
        rotation: Its orientation in the body frame, (3, 3).
        translation: Its origin in the body frame, (3,) [m].
    """

    name: str
    body: int
    rotation: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                                                         (0.0, 0.0, 1.0))
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RigidBodyTree:
    """A tree of bodies, in an order where every parent comes before its children.

    Attributes:
        bodies: The bodies; the generalised coordinates are their joints, in this order.
        gravity: Gravity in the root frame, (3,) [m/s^2].
    """

    bodies: tuple[Body, ...]
    gravity: tuple[float, float, float] = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        """Check that parents precede children and names are unique."""
        if not self.bodies:
            raise ConfigurationError("bodies", (), "at least one moving body")
        for index, body in enumerate(self.bodies):
            if not -1 <= body.parent < index:
                raise ConfigurationError(f"{body.name}.parent", body.parent,
                                         f"-1 (root) or the index of an earlier body (< {index})")
        for field in ("name", "joint"):
            names = [getattr(body, field) for body in self.bodies]
            if len(set(names)) != len(names):
                raise ConfigurationError(f"body {field}s", names, "unique names")

    @property
    def dof(self) -> int:
        """Number of joint coordinates n."""
        return len(self.bodies)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints in the order of q."""
        return tuple(body.joint for body in self.bodies)

    def body_index(self, name: str) -> int:
        """Index of the body called ``name``.

        Raises:
            ConfigurationError: there is no such body.
        """
        for index, body in enumerate(self.bodies):
            if body.name == name:
                return index
        raise ConfigurationError("tip", name, f"one of the bodies {[b.name for b in self.bodies]}")

    def ancestors(self, index: int) -> list[int]:
        """``index`` and its ancestors up to the root, nearest first."""
        chain = []
        while index >= 0:
            chain.append(index)
            index = self.bodies[index].parent
        return chain


@dataclass(frozen=True)
class _Placements:
    rotations: list[ca.SX]  # world orientation of each body frame
    origins: list[ca.SX]  # world position of each body (= joint) origin [m]
    axes: list[ca.SX]  # world joint axes


def _sx(matrix: object) -> ca.SX:
    return ca.SX(np.asarray(matrix, dtype=np.float64))


def _axis_rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues' rotation about a fixed unit axis; exact for the coordinate axes."""
    c, s = ca.cos(angle), ca.sin(angle)
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        if axis[k] == 1.0:  # about a coordinate axis: the plain 3 x 3 with one block
            rotation = ca.SX.eye(3)
            rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = c, -s, s, c
            return rotation
    skew = _sx(np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                         [-axis[1], axis[0], 0.0]]))
    return ca.SX.eye(3) + s * skew + (1.0 - c) * ca.mtimes(skew, skew)


def world_placements(tree: RigidBodyTree, q: ca.SX) -> _Placements:
    """World rotation, origin and joint axis of every body for the coordinates q (n, 1)."""
    rotations: list[ca.SX] = []
    origins: list[ca.SX] = []
    axes: list[ca.SX] = []
    for index, body in enumerate(tree.bodies):
        parent_rotation: ca.SX
        parent_origin: ca.SX
        if body.parent < 0:
            parent_rotation, parent_origin = ca.SX.eye(3), ca.SX.zeros(3, 1)
        else:
            parent_rotation, parent_origin = rotations[body.parent], origins[body.parent]
        joint_rotation = ca.mtimes(parent_rotation, _sx(body.origin_rotation))
        joint_origin = parent_origin + ca.mtimes(parent_rotation, _sx(body.origin_translation))
        axis = np.asarray(body.axis, dtype=np.float64)
        world_axis = ca.mtimes(joint_rotation, _sx(axis))
        if body.kind == "revolute":
            rotations.append(ca.mtimes(joint_rotation, _axis_rotation(axis, q[index])))
            origins.append(joint_origin)
        else:
            rotations.append(joint_rotation)
            origins.append(joint_origin + world_axis * q[index])
        axes.append(world_axis)
    return _Placements(rotations, origins, axes)


def _motion_subspaces(tree: RigidBodyTree, placements: _Placements) -> list[ca.SX]:
    """s_i = [a; p x a] (revolute) or [0; a] (prismatic), world spatial coordinates."""
    motions = []
    for index, body in enumerate(tree.bodies):
        axis = placements.axes[index]
        if body.kind == "revolute":
            motions.append(ca.vertcat(axis, ca.cross(placements.origins[index], axis)))
        else:
            motions.append(ca.vertcat(ca.SX.zeros(3, 1), axis))
    return motions


def _spatial_inertias(tree: RigidBodyTree, placements: _Placements) -> list[ca.SX]:
    """Each body's spatial inertia about the world origin, [[I + m S S^T, m S], [m S^T, m]]."""
    inertias = []
    for index, body in enumerate(tree.bodies):
        rotation = placements.rotations[index]
        centre = placements.origins[index] + ca.mtimes(rotation, _sx(body.com))
        skew = ca.skew(centre)
        rotated = ca.mtimes([rotation, _sx(body.inertia), rotation.T])
        inertias.append(ca.vertcat(
            ca.horzcat(rotated + body.mass * ca.mtimes(skew, skew.T), body.mass * skew),
            ca.horzcat(body.mass * skew.T, body.mass * ca.SX.eye(3)),
        ))
    return inertias


def _cross_motion(velocity: ca.SX, motion: ca.SX) -> ca.SX:
    """Spatial motion cross product v x m ([Featherstone2008] eq. 2.31)."""
    w, v = velocity[:3], velocity[3:]
    return ca.vertcat(ca.cross(w, motion[:3]), ca.cross(v, motion[:3]) + ca.cross(w, motion[3:]))


def _cross_force(velocity: ca.SX, force: ca.SX) -> ca.SX:
    """Spatial force cross product v x* f ([Featherstone2008] eq. 2.32)."""
    w, v = velocity[:3], velocity[3:]
    return ca.vertcat(ca.cross(w, force[:3]) + ca.cross(v, force[3:]), ca.cross(w, force[3:]))


def rnea(tree: RigidBodyTree, q: ca.SX, qdot: ca.SX, qddot: ca.SX,
         gravity: Sequence[float] | None = None,
         inertias: Sequence[ca.SX] | None = None) -> ca.SX:
    """Joint forces tau = M qddot + c(q, qdot) + g(q) by recursive Newton-Euler.

    Forward pass: v_i = v_parent + s_i qdot_i, a_i = a_parent + s_i qddot_i + v_i x s_i
    qdot_i, with a_root = [0; -gravity]; f_i = I_i a_i + v_i x* I_i v_i; backward pass:
    tau_i = s_i . f_i, f_parent += f_i ([Featherstone2008] table 5.1, world coordinates).

    Args:
        tree: The mechanism.
        q: Joint coordinates, SX (n, 1) [rad or m].
        qdot: Joint rates, SX (n, 1) [rad/s or m/s].
        qddot: Joint accelerations, SX (n, 1).
        gravity: Gravity in the root frame, (3,) [m/s^2]; the tree's when None.
        inertias: Each body's spatial inertia about the world origin, SX (6, 6), in place of
            the tree's (symbolic parameters: the identification regressor), or None.

    Returns:
        tau, SX (n, 1) [N m or N].
    """
    placements = world_placements(tree, q)
    motions = _motion_subspaces(tree, placements)
    if inertias is None:
        inertias = _spatial_inertias(tree, placements)
    g = tree.gravity if gravity is None else tuple(gravity)
    root_acceleration = _sx([0.0, 0.0, 0.0, -g[0], -g[1], -g[2]])
    velocities: list[ca.SX] = []
    accelerations: list[ca.SX] = []
    forces: list[ca.SX] = []
    for index, body in enumerate(tree.bodies):
        if body.parent < 0:
            velocity, acceleration = ca.SX.zeros(6, 1), root_acceleration
        else:
            velocity, acceleration = velocities[body.parent], accelerations[body.parent]
        joint_velocity = motions[index] * qdot[index]
        velocity = velocity + joint_velocity
        acceleration = (acceleration + motions[index] * qddot[index]
                        + _cross_motion(velocity, joint_velocity))
        velocities.append(velocity)
        accelerations.append(acceleration)
        forces.append(ca.mtimes(inertias[index], acceleration)
                      + _cross_force(velocity, ca.mtimes(inertias[index], velocity)))
    torques = [ca.SX(0.0)] * tree.dof
    for index in reversed(range(tree.dof)):
        torques[index] = ca.dot(motions[index], forces[index])
        parent = tree.bodies[index].parent
        if parent >= 0:
            forces[parent] = forces[parent] + forces[index]
    return ca.vertcat(*torques)


def crba(tree: RigidBodyTree, q: ca.SX) -> ca.SX:
    """M(q) by the composite-rigid-body algorithm, world spatial coordinates.

    I^c_j = I_j + sum over the children's I^c; M_ij = M_ji = s_i . (I^c_j s_j) for every
    ancestor i of j ([Featherstone2008] table 6.2); entries of unrelated joints are zero.

    Args:
        tree: The mechanism.
        q: Joint coordinates, SX (n, 1).

    Returns:
        M(q), SX (n, n) [kg m^2, kg m, kg], symmetric by construction.
    """
    placements = world_placements(tree, q)
    motions = _motion_subspaces(tree, placements)
    composite = _spatial_inertias(tree, placements)
    n = tree.dof
    for index in reversed(range(n)):
        parent = tree.bodies[index].parent
        if parent >= 0:
            composite[parent] = composite[parent] + composite[index]
    entries = [[ca.SX(0.0)] * n for _ in range(n)]
    for j in range(n):
        force = ca.mtimes(composite[j], motions[j])
        for i in tree.ancestors(j):
            entries[i][j] = entries[j][i] = ca.dot(motions[i], force)
    return ca.vertcat(*[ca.horzcat(*row) for row in entries])


def frame_pose(tree: RigidBodyTree, frame: TipFrame, q: ca.SX) -> ca.SX:
    """Homogeneous pose of ``frame`` in the root frame, SX (4, 4) [m]."""
    if frame.body < 0:
        rotation, origin = ca.SX.eye(3), ca.SX.zeros(3, 1)
    else:
        placements = world_placements(tree, q)
        rotation, origin = placements.rotations[frame.body], placements.origins[frame.body]
    position = origin + ca.mtimes(rotation, _sx(frame.translation))
    orientation = ca.mtimes(rotation, _sx(frame.rotation))
    return ca.vertcat(ca.horzcat(orientation, position), _sx([[0.0, 0.0, 0.0, 1.0]]))


def frame_jacobian(tree: RigidBodyTree, frame: TipFrame, q: ca.SX) -> ca.SX:
    """Geometric Jacobian of ``frame``, rows [linear; angular], world-aligned at its origin.

    Column i for an ancestor joint: [a_i x (x - p_i); a_i] (revolute) or [a_i; 0]
    (prismatic) ([Siciliano2009] eq. 3.30); zero for the other joints.

    Returns:
        J(q), SX (6, n) [m/rad and 1, or 1 and 0].
    """
    placements = world_placements(tree, q)
    tip = frame_pose(tree, frame, q)[:3, 3]
    chain = set(tree.ancestors(frame.body)) if frame.body >= 0 else set()
    columns = []
    for index, body in enumerate(tree.bodies):
        axis = placements.axes[index]
        if index not in chain:
            columns.append(ca.SX.zeros(6, 1))
        elif body.kind == "revolute":
            columns.append(ca.vertcat(ca.cross(axis, tip - placements.origins[index]), axis))
        else:
            columns.append(ca.vertcat(axis, ca.SX.zeros(3, 1)))
    return ca.horzcat(*columns)


def tree_from_dh(a: Sequence[float], d: Sequence[float], alpha: Sequence[float],
                 inertial: np.ndarray, names: Sequence[str] | None = None,
                 gravity: Sequence[float] = STANDARD_GRAVITY) -> tuple[RigidBodyTree, TipFrame]:
    """A revolute serial arm from a standard DH table, as a tree and its flange frame.

    Standard DH: T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); joint i turns about z_{i-1}.
    Body i's frame here is the joint frame (z_{i-1} rotated by q_i); DH frame i is fixed on
    it by Tz(d_i) Tx(a_i) Rx(alpha_i), and the inertial parameters, given in DH frame i, are
    moved into the body frame. The flange is DH frame n.

    Args:
        a: Link lengths a_i, (n,) [m].
        d: Link offsets d_i, (n,) [m].
        alpha: Link twists alpha_i, (n,) [rad].
        inertial: (10 n,) per link [m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz] in DH frame i.
        names: Joint names, (n,); ``joint1`` ... by default.
        gravity: Gravity in the base frame, (3,) [m/s^2].

    Returns:
        The tree and the tip frame ``flange``.
    """
    n = len(a)
    if not n == len(d) == len(alpha) >= 1:
        raise ConfigurationError("dh", (len(a), len(d), len(alpha)), "a, d, alpha of equal length")
    parameters = _clean(inertial, (10 * n,), "inertial")
    joint_names = tuple(names) if names is not None else tuple(f"joint{i + 1}" for i in range(n))
    bodies = []
    previous = (np.eye(3), np.zeros(3))  # DH frame i-1 in body i-1's frame
    for i in range(n):
        c, s = np.cos(alpha[i]), np.sin(alpha[i])
        dh_rotation = _clean([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]], (3, 3), "alpha")
        dh_translation = np.array([a[i], 0.0, d[i]])  # DH frame i in body i's frame
        k = parameters[10 * i: 10 * i + 10]
        tensor = np.array([[k[4], k[5], k[6]], [k[5], k[7], k[8]], [k[6], k[8], k[9]]])
        com = dh_translation + dh_rotation @ k[1:4]
        bodies.append(Body(
            name=f"link{i + 1}", joint=joint_names[i], parent=i - 1, kind="revolute",
            axis=(0.0, 0.0, 1.0),
            origin_rotation=tuple(map(tuple, previous[0])),
            origin_translation=tuple(previous[1]),  # type: ignore[arg-type]
            mass=float(k[0]), com=tuple(com),
            inertia=tuple(map(tuple, dh_rotation @ tensor @ dh_rotation.T)),
        ))
        previous = (dh_rotation, dh_translation)
    tip = TipFrame("flange", n - 1, tuple(map(tuple, previous[0])),
                   tuple(previous[1]))  # type: ignore[arg-type]
    return RigidBodyTree(tuple(bodies), tuple(gravity)), tip  # type: ignore[arg-type]
