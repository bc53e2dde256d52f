"""Bring your own device: the public modelling API behind ``haptic-codegen codegen``.

A :class:`DeviceModel` is what every generated device package exports, from one of:

* :func:`device_from_urdf`: a URDF file (Pinocchio's parser, our RNEA/CRBA on SX);
* :func:`device_from_dh`: a standard Denavit-Hartenberg table of a revolute arm;
* :func:`device_from_tree`: a :class:`~haptic_codegen.modeling.mechanics.rigid_body.RigidBodyTree`
  written by hand (revolute and prismatic joints, any axes and origins);
* :func:`device_from_lagrangian`: kinetic and potential energy in generalised coordinates
  and the tip pose, through the Euler-Lagrange toolkit (closed chains reduced with
  :func:`haptic_codegen.modeling.mechanics.lagrange.reduce_closed_chain` come in this way).

Every model has the same quantities, in SI units, gravity along the root z axis: the tip pose
T(q) (4, 4); its geometric Jacobian J(q) (6, n), rows [linear; angular], world-aligned at the
tip origin; M(q); the bias forces c(q, qdot) + g(q) (Pinocchio's ``nle``); g(q); and the
operational-space inertia (J_t M^-1 J_t^T)^-1 at the tip (Khatib, "A unified approach for
motion and force control of robot manipulators: the operational space formulation", eq. 51)
on the task axes: translational ``x y z`` (rows of J_v) and rotational ``rx ry rz`` (rows of
J_omega), m <= n of them (docs/models.md#rotational-and-redundant-task-spaces).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.devices.urdf import MimicPolicy, read_urdf
from haptic_codegen.modeling.mechanics.lagrange import joint_space_model
from haptic_codegen.modeling.mechanics.linalg import spd_inverse, spd_solve
from haptic_codegen.modeling.mechanics.rigid_body import (
    RigidBodyTree,
    TipFrame,
    crba,
    frame_jacobian,
    frame_pose,
    rnea,
    tree_from_dh,
)
from haptic_codegen.modeling.registry import ExportedFunction, Port, SystemExport, exported

__all__ = [
    "TASK_AXIS_NAMES",
    "DeviceModel",
    "check_name",
    "device_export",
    "device_from_dh",
    "device_from_lagrangian",
    "device_from_tree",
    "device_from_urdf",
    "orientation_error",
    "parse_task_axes",
]

_AXIS_NAMES = ("x", "y", "z")
#: Every task axis, in the order of the rows of :attr:`DeviceModel.jacobian` ([v; omega]).
TASK_AXIS_NAMES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class DeviceModel:
    """Symbolic kinematics and dynamics of a device with n joint coordinates.

    Attributes:
        name: Python package name of the generated device (an identifier).
        joint_names: The joints in the order of q, (n,).
        q: Joint coordinates, SX (n, 1) [rad or m].
        qdot: Joint rates, SX (n, 1) [rad/s or m/s].
        pose: Tip pose in the root frame, SX (4, 4) [m].
        jacobian: Tip Jacobian [linear; angular], world-aligned at the tip origin, SX (6, n).
        mass_matrix: M(q), SX (n, n).
        bias_forces: c(q, qdot) + g(q), SX (n, 1) [N m or N].
        gravity_torques: g(q), SX (n, 1) [N m or N].
        task_axes: Task axes of the root frame among :data:`TASK_AXIS_NAMES`, e.g.
            ("x", "y", "z") or ("x", "y", "z", "rx", "ry", "rz"); m <= n of them.
        source: The description, for ``haptic-codegen check``: {"kind": "tree", ...} with the
            tree and tip, or {"kind": "lagrangian"} (checked from the energies).
        kinetic_energy: T(q, qdot), SX scalar [J] (the tree's from M).
        inverse_kinematics: (position symbol (m, 1) [m] on the task axes, q (n, 1) that puts
            the tip there), or None (a device from a URDF has none).
    """

    name: str
    joint_names: tuple[str, ...]
    q: ca.SX
    qdot: ca.SX
    pose: ca.SX
    jacobian: ca.SX
    mass_matrix: ca.SX
    bias_forces: ca.SX
    gravity_torques: ca.SX
    task_axes: tuple[str, ...]
    source: dict[str, object] = field(repr=False)
    kinetic_energy: ca.SX = field(repr=False)
    inverse_kinematics: tuple[ca.SX, ca.SX] | None = field(default=None, repr=False)

    @property
    def dof(self) -> int:
        """Number of joint coordinates n."""
        return len(self.joint_names)

    @property
    def rotational(self) -> bool:
        """True if a task axis is rotational (``rx``, ``ry`` or ``rz``)."""
        return any(axis not in _AXIS_NAMES for axis in self.task_axes)

    @property
    def task_jacobian(self) -> ca.SX:
        """J_t, the rows of :attr:`jacobian` on :attr:`task_axes`, SX (m, n) [m/rad, 1].

        Rows ``x y z`` are J_v (the tip's linear velocity), rows ``rx ry rz`` J_omega (its
        angular velocity in the root frame), both world-aligned at the tip origin.
        """
        rows = [TASK_AXIS_NAMES.index(axis) for axis in self.task_axes]
        return self.jacobian[rows, :]

    @property
    def task_inertia(self) -> ca.SX:
        """(J_t M^-1 J_t^T)^-1 on :attr:`task_axes`, SX (m, m) [kg, kg m, kg m^2].

        Khatib, "A unified approach for motion and force control of robot manipulators: the
        operational space formulation", eq. 51, on the mixed Jacobian :attr:`task_jacobian`:
        kg between translational axes, kg m^2 between rotational axes, kg m between a
        translational and a rotational axis. Translational axes only: unchanged from the
        translational operational-space inertia.
        """
        linear = self.task_jacobian
        operational = ca.mtimes(linear, spd_solve(self.mass_matrix, linear.T))
        return spd_inverse(0.5 * (operational + operational.T))

    def task_position(self, reference_rotation: ca.SX) -> ca.SX:
        """The task coordinates of the tip: positions and orientation error, SX (m, 1).

        Entries ``x y z``: the tip position in the root frame [m]; entries ``rx ry rz``: the
        rotation vector of the tip orientation w.r.t. ``reference_rotation``
        (:func:`orientation_error`) [rad], so that x_t - x_t,ref with x_t,ref = [p_ref, 0]
        renders a translational and rotational spring F = -K (x_t - x_t,ref) (torques in
        N m on the rotational axes) and d x_t / dt = J_t qdot at the reference (first
        order on the rotational axes).

        Args:
            reference_rotation: R_ref, SX (3, 3), the root-frame orientation where the
                rotational entries are zero.
        """
        error = orientation_error(self.pose[:3, :3], reference_rotation)
        coordinates = ca.vertcat(self.pose[:3, 3], error)
        return ca.vertcat(*[coordinates[TASK_AXIS_NAMES.index(axis)]
                            for axis in self.task_axes])


def orientation_error(rotation: ca.SX, reference_rotation: ca.SX) -> ca.SX:
    """Rotation vector of R R_ref^T in the root frame, SX (3, 1) [rad].

    Convention: the relative rotation R_e = R R_ref^T = Rot(u, phi) (axis u in the root
    frame, 0 <= phi < pi) takes the reference orientation to the tip's; the error is
    e = phi u = log(R_e)^vee, with sin(phi) u = vee((R_e - R_e^T) / 2) and
    cos(phi) = (tr R_e - 1) / 2, phi = atan2(|sin(phi) u|, cos(phi)). Positive when the tip
    has turned positively (right hand) about a root axis from the reference; de/dt = omega
    (the root-frame angular velocity, rows ``rx ry rz`` of J) at e = 0, and to first order
    about it. Below |sin(phi)| = 1e-6 the factor phi / sin(phi) is its series
    1 + sin(phi)^2 / 6 (no 0/0 at the reference). Undefined at phi = pi (the axis flips).
    Siciliano et al., "Robotics: Modelling, Planning and Control", section 3.7.3 (axis-angle
    orientation error; their e_O = r sin(theta) of R_d R_e^T has the opposite sign and stays
    first-order only).

    Args:
        rotation: R, the tip orientation, SX (3, 3).
        reference_rotation: R_ref, SX (3, 3).
    """
    relative = ca.mtimes(rotation, reference_rotation.T)
    sine = 0.5 * ca.vertcat(relative[2, 1] - relative[1, 2], relative[0, 2] - relative[2, 0],
                            relative[1, 0] - relative[0, 1])
    cosine = 0.5 * (relative[0, 0] + relative[1, 1] + relative[2, 2] - 1.0)
    squared = ca.sumsqr(sine)
    size = ca.sqrt(squared)
    # near phi = 0 the series of phi / sin(phi) in sin^2 (not in |sin|: the square root's
    # derivative is infinite at 0, and the plant differentiates this error)
    factor = ca.if_else(squared < 1e-12, 1.0 + squared / 6.0,
                        ca.atan2(size, cosine) / ca.fmax(size, 1e-300))
    return factor * sine


def parse_task_axes(text: str) -> tuple[str, ...]:
    """Task axes from a CLI value: ``xy``, ``xyzrxryrz`` or ``x,y,z,rx`` (``--task-axes``).

    Raises:
        ConfigurationError: field ``--task-axes``, a name not among :data:`TASK_AXIS_NAMES`.
    """
    parts = [part for part in text.replace(",", " ").split() if part]
    names: list[str] = []
    for part in parts:
        k = 0
        while k < len(part):
            size = 2 if part[k] == "r" else 1
            names.append(part[k:k + size])
            k += size
    if not names or any(name not in TASK_AXIS_NAMES for name in names):
        raise ConfigurationError("--task-axes", text, f"names among {TASK_AXIS_NAMES}, e.g. "
                                 "xy, xyz or xyzrxryrz (or x,y,z,rx,ry,rz)")
    return tuple(names)


def check_name(name: str) -> str:
    """``name`` if it can be a package name: a lower-case identifier not starting with '_'.

    Raises:
        ConfigurationError: field ``--name``.
    """
    if not name.isidentifier() or name.startswith("_") or name != name.lower():
        raise ConfigurationError("--name", name, "a lower-case Python identifier not starting "
                                 "with '_' (it becomes the package name), e.g. 'paddle'")
    return name


def _task_axes(jacobian: ca.SX, dof: int, task_axes: Sequence[str] | None) -> tuple[str, ...]:
    """The task axes given, or those the tip moves along (rows of J_v not structurally 0)."""
    if task_axes is not None:
        axes = tuple(task_axes)
        if not axes or len(set(axes)) != len(axes) or not set(axes) <= set(TASK_AXIS_NAMES):
            raise ConfigurationError("task_axes", axes, "distinct names among 'x', 'y', 'z' "
                                     "(translational) and 'rx', 'ry', 'rz' (rotational)")
    else:
        axes = tuple(name for k, name in enumerate(_AXIS_NAMES)
                     if not ca.SX(jacobian[k, :]).is_zero())
    if not 1 <= len(axes) <= dof:
        raise ConfigurationError("task_axes", axes, f"at most n = {dof} axes the tip moves "
                                 "along (pass task_axes=..., CLI --task-axes xy): a device "
                                 "with fewer joints than task axes is under-actuated, and "
                                 "its task force cannot be rendered")
    return axes


def device_from_tree(name: str, tree: RigidBodyTree, tip: TipFrame,
                     task_axes: Sequence[str] | None = None) -> DeviceModel:
    """A device from a rigid-body tree and its tip frame (RNEA and CRBA on SX).

    Args:
        name: Package name.
        tree: Bodies and joints.
        tip: Frame where the pose, Jacobian and task inertia are taken.
        task_axes: Translational task axes; by default those the tip moves along.

    Returns:
        The model.
    """
    n = tree.dof
    q, qdot = ca.SX.sym("q", n), ca.SX.sym("qdot", n)
    zero = ca.SX.zeros(n, 1)
    jacobian = frame_jacobian(tree, tip, q)
    mass_matrix = crba(tree, q)
    source: dict[str, object] = {"kind": "tree", "tree": _tree_json(tree), "tip": _tip_json(tip)}
    return DeviceModel(
        name=check_name(name), joint_names=tree.joint_names, q=q, qdot=qdot,
        pose=frame_pose(tree, tip, q), jacobian=jacobian, mass_matrix=mass_matrix,
        bias_forces=rnea(tree, q, qdot, zero), gravity_torques=rnea(tree, q, zero, zero),
        task_axes=_task_axes(jacobian, n, task_axes), source=source,
        kinetic_energy=0.5 * ca.bilin(mass_matrix, qdot, qdot),
    )


def device_from_urdf(name: str, path: str | Path, tip: str, mimic: MimicPolicy = "refuse",
                     task_axes: Sequence[str] | None = None) -> DeviceModel:
    """A device from a URDF file and its tip link (see :mod:`haptic_codegen.modeling.devices.urdf`).

    Raises:
        ConfigurationError: an unsupported joint, a mimic joint (unless ``mimic`` is
            ``"independent"``), or an unknown tip link.
    """
    model = read_urdf(path, tip, mimic)
    return device_from_tree(name, model.tree, model.tip, task_axes)


def device_from_dh(name: str, a: Sequence[float], d: Sequence[float], alpha: Sequence[float],
                   inertial: np.ndarray, joint_names: Sequence[str] | None = None,
                   task_axes: Sequence[str] | None = None) -> DeviceModel:
    """A revolute arm from a standard DH table; the tip is DH frame n (the flange).

    Args:
        name: Package name.
        a: Link lengths a_i, (n,) [m].
        d: Link offsets d_i, (n,) [m].
        alpha: Link twists alpha_i, (n,) [rad].
        inertial: (10 n,) per link [m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz] in DH frame i
            (the order of :data:`haptic_codegen.modeling.mechanics.serial_arm.INERTIAL_FIELDS`).
        joint_names: Names of the joints, ``joint1`` ... by default.
        task_axes: Translational task axes; by default those the flange moves along.
    """
    tree, tip = tree_from_dh(a, d, alpha, np.asarray(inertial, dtype=np.float64), joint_names)
    return device_from_tree(name, tree, tip, task_axes)


def device_from_lagrangian(name: str, q: ca.SX, qdot: ca.SX, kinetic_energy: ca.SX,
                           potential_energy: ca.SX, tip_pose: ca.SX,
                           joint_names: Sequence[str] | None = None,
                           task_axes: Sequence[str] | None = None) -> DeviceModel:
    """A device from its energies in generalised coordinates (the Euler-Lagrange toolkit).

    M = d^2 T / d qdot^2, C by Christoffel symbols, g = dV/dq (Siciliano et al., "Robotics:
    Modelling, Planning and Control", section 7.1); the angular Jacobian columns are
    vee(dR/dq_i R^T) of the tip rotation R.

    Args:
        name: Package name.
        q: Generalised coordinates, purely symbolic SX (n, 1).
        qdot: Their rates, purely symbolic SX (n, 1).
        kinetic_energy: T(q, qdot), SX scalar [J], quadratic in qdot.
        potential_energy: V(q), SX scalar [J] (gravity along -z of the root frame).
        tip_pose: Tip pose in the root frame as a function of q, SX (4, 4) [m].
        joint_names: Names of the coordinates, ``q1`` ... by default.
        task_axes: Translational task axes; by default those the tip moves along.
    """
    n = q.numel()
    if not (q.is_valid_input() and qdot.is_valid_input() and qdot.numel() == n):
        raise ConfigurationError("q, qdot", (q.shape, qdot.shape),
                                 "purely symbolic SX column vectors of equal length")
    if tip_pose.shape != (4, 4):
        raise ConfigurationError("tip_pose", tip_pose.shape, "a (4, 4) homogeneous pose")
    names = tuple(joint_names) if joint_names is not None else tuple(
        f"q{i + 1}" for i in range(n))
    model = joint_space_model(kinetic_energy, potential_energy, q, qdot)
    rotation = tip_pose[:3, :3]
    angular = []
    for i in range(n):
        spin = ca.mtimes(ca.jacobian(ca.vec(rotation), q[i]).reshape((3, 3)), rotation.T)
        angular.append(ca.vertcat(spin[2, 1], spin[0, 2], spin[1, 0]))
    jacobian = ca.vertcat(ca.jacobian(tip_pose[:3, 3], q), ca.horzcat(*angular))
    return DeviceModel(
        name=check_name(name), joint_names=names, q=q, qdot=qdot, pose=tip_pose,
        jacobian=jacobian, mass_matrix=model.inertia, bias_forces=model.bias,
        gravity_torques=model.gravity, task_axes=_task_axes(jacobian, n, task_axes),
        source={"kind": "lagrangian"}, kinetic_energy=kinetic_energy,
    )


def _tree_json(tree: RigidBodyTree) -> dict[str, object]:
    bodies = [{key: getattr(body, key) for key in body.__dataclass_fields__}
              for body in tree.bodies]
    return {"bodies": bodies, "gravity": list(tree.gravity)}


def _tip_json(tip: TipFrame) -> dict[str, object]:
    return {key: getattr(tip, key) for key in tip.__dataclass_fields__}


_CLOSURE = ("for a closed chain (--description), its loops did not close at q: the bounded "
            "Newton iteration did not converge (q outside the workspace of the assembly mode, "
            "or near a singular assembly)")
_DOMAIN = ("M(q) is singular: check the inertial parameters (positive masses, positive "
           f"definite inertia tensors, no massless end of the chain); {_CLOSURE}")
_SINGULAR = ("J_v M^-1 J_v^T is singular: the device is at a kinematic singularity of its "
             f"task axes; move away from it; {_CLOSURE}")
_FINITE = ("the kinematics of a serial device is finite for every finite q (report this as a "
           f"bug); {_CLOSURE}")


def device_export(model: DeviceModel) -> SystemExport:
    """The generated functions of a device, under the system name ``model.name``.

    Returns:
        ``forward_kinematics``, ``jacobian``, ``mass_matrix``, ``bias_forces``,
        ``gravity_torques``, ``task_inertia`` (on the task axes, translational and
        rotational), ``task_position`` and the constants ``JOINT_NAMES`` and ``TASK_AXES``.
    """
    n, m = model.dof, len(model.task_axes)
    reference_rotation = ca.SX.sym("reference_rotation", 3, 3)
    q = (Port("q", (n,), "rad or m", "joint coordinates in the order of JOINT_NAMES"), model.q)
    qdot = (Port("qdot", (n,), "rad/s or m/s", "joint rates"), model.qdot)

    def export(quantity: str, summary: str, reference: str,
               inputs: tuple[tuple[Port, ca.SX], ...], output: tuple[Port, ca.SX],
               hint: str) -> ExportedFunction:
        return exported(model.name, quantity, summary, reference, inputs, (output,), hint)

    featherstone = "Featherstone, Rigid Body Dynamics Algorithms"
    functions: tuple[ExportedFunction, ...] = (
        export("forward_kinematics", "Tip pose in the root frame.", "the device description",
               (q,), (Port("pose", (4, 4), "m", "homogeneous transform"), model.pose), _FINITE),
        export("jacobian", "Tip Jacobian [linear; angular], world-aligned at the tip origin.",
               "Siciliano et al., Robotics: Modelling, Planning and Control, eq. 3.30", (q,),
               (Port("jacobian", (6, n), "m/rad, 1", "[v; omega] = J qdot"), model.jacobian),
               _FINITE),
        export("mass_matrix", "Joint-space inertia matrix M(q).", f"CRBA, {featherstone} 6.2",
               (q,), (Port("mass_matrix", (n, n), "kg m^2, kg m, kg", "M(q)"),
                      model.mass_matrix), _DOMAIN),
        export("bias_forces", "Coriolis, centrifugal and gravity forces c(q, qdot) + g(q).",
               f"RNEA with qddot = 0, {featherstone} 5.3", (q, qdot),
               (Port("bias_forces", (n,), "N m or N", "c + g"), model.bias_forces), _DOMAIN),
        export("gravity_torques", "Gravity forces g(q), gravity -9.81 m/s^2 along root z.",
               "RNEA with qdot = qddot = 0", (q,),
               (Port("gravity_torques", (n,), "N m or N", "g(q)"), model.gravity_torques),
               _DOMAIN),
        export("task_inertia", "Translational operational-space inertia at the tip."
               if not model.rotational else "Operational-space inertia at the tip on the "
               "task axes (translational and rotational).",
               "(J_t M^-1 J_t^T)^-1, Khatib, A unified approach for motion and force control "
               "of robot manipulators, eq. 51", (q,),
               (Port("task_inertia", (m, m), "kg" if not model.rotational else
                     "kg, kg m, kg m^2", f"on the root axes {model.task_axes}"),
                model.task_inertia), _SINGULAR),
        export("task_position", "Task coordinates: tip position and orientation error.",
               "docs/models.md#rotational-and-redundant-task-spaces; the rotation vector of "
               "R R_ref^T (Siciliano et al., Robotics: Modelling, Planning and Control, "
               "section 3.7.3)",
               (q, (Port("reference_rotation", (3, 3), "1", "R_ref, root frame: the "
                         "orientation where the rotational entries are zero"),
                    reference_rotation)),
               (Port("task_position", (m,), "m or rad", "x y z of the tip [m], rotation "
                     f"vector of R R_ref^T [rad], root axes {model.task_axes}"),
                model.task_position(reference_rotation)), _FINITE),
    )
    if model.inverse_kinematics is not None:
        position, solution = model.inverse_kinematics
        functions += (export(
            "inverse_kinematics", "Joint coordinates that put the tip at a task position.",
            "loop closures and task coordinates by Newton's method along a continuation from "
            "the reference pose (docs/descriptions.md#inverse-kinematics)",
            ((Port("position", (m,), "m", f"tip position on the root axes {model.task_axes}"),
              position),),
            (Port("q", (n,), "rad or m", "joint coordinates, the reference pose's assembly "
                  "and working modes"), solution),
            "the position is out of reach, or reached only in another assembly or working "
            "mode; keep it inside the workspace of the description"),)
    return SystemExport(
        name=model.name,
        summary=f"Generated model of the device '{model.name}': FK, Jacobian, M, bias, "
                f"gravity, task inertia.",
        functions=functions,
        constants={"JOINT_NAMES": model.joint_names, "TASK_AXES": model.task_axes},
    )
