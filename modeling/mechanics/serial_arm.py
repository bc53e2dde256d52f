"""Serial revolute arms from standard Denavit-Hartenberg parameters, on CasADi SX.

Conventions (shared with ``haptic_codegen.modeling.sympy_reference.serial_arm`` and the Pinocchio
tests):

* standard DH, T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); link i carries frame i and
  joint i turns about z_{i-1};
* every vector is in base-frame components; the geometric Jacobian stacks
  [linear velocity of the frame-n origin; angular velocity] (6 x n);
* inertial parameters per link, 10 each, in the order of :data:`INERTIAL_FIELDS`: mass [kg],
  centre of mass in frame i [m], inertia tensor about the centre of mass in frame i
  [kg m^2] (tensor entries, not negated products of inertia);
* M(q) qddot + c(q, qdot) + g(q) = tau; ``bias`` = c + g, as Pinocchio's ``nle``.

Formulation: the exported dynamics use the recursive Newton-Euler algorithm (RNEA) on SX
for the bias and gravity forces and the composite-rigid-body algorithm (CRBA) for M(q).
Reason: they give O(n) and O(n^2) graphs, where the Euler-Lagrange route (Hessian of T,
Christoffel symbols) builds O(n^3) graphs that compile to slower C (for the LWR: 2.0k SX
instructions for M by RNEA columns, fewer by CRBA). The Euler-Lagrange route of
``haptic_codegen.modeling.mechanics.lagrange`` is kept as :func:`lagrangian_model`, and M by RNEA
columns as :func:`rnea_mass_matrix`; both cross-check the exported forms in the tests.

References:
    [Siciliano2009] B. Siciliano et al., Robotics: Modelling, Planning and Control, 2009,
    sections 2.8 (DH), 3.1 (geometric Jacobian), 7.2 (Lagrange), 7.5 (Newton-Euler).
    [Featherstone2008] R. Featherstone, Rigid Body Dynamics Algorithms, Springer 2008.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.mechanics.lagrange import JointSpaceModel, joint_space_model
from haptic_codegen.modeling.mechanics.linalg import spd_inverse, spd_solve

__all__ = [
    "INERTIAL_FIELDS",
    "DenavitHartenberg",
    "SerialArmSymbols",
    "build_serial_arm",
    "crba",
    "lagrangian_model",
    "rnea",
    "rnea_mass_matrix",
]

INERTIAL_FIELDS: tuple[str, ...] = ("m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
STANDARD_GRAVITY = (0.0, 0.0, -9.81)  # [m/s^2] in the base frame, z up


@dataclass(frozen=True)
class DenavitHartenberg:
    """Standard DH table of a revolute arm.

    Attributes:
        a: Link lengths a_i, (n,) [m].
        d: Link offsets d_i, (n,) [m].
        alpha: Link twists alpha_i, (n,) [rad].
    """

    a: tuple[float, ...]
    d: tuple[float, ...]
    alpha: tuple[float, ...]

    def __post_init__(self) -> None:
        """Reject tables of unequal lengths or non-finite entries."""
        if not len(self.a) == len(self.d) == len(self.alpha) >= 1:
            raise ConfigurationError(
                "dh", (len(self.a), len(self.d), len(self.alpha)), "a, d, alpha of equal length"
            )
        for name in ("a", "d", "alpha"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ConfigurationError(name, getattr(self, name), "finite values")

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return len(self.a)


def _rotation_z(angle: ca.SX) -> ca.SX:
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _rotation_x(angle: float) -> ca.SX:
    c, s = float(np.cos(angle)), float(np.sin(angle))
    # cos(pi/2) rounds to 6e-17: keep exact zeros so the graph carries no spurious terms
    c, s = (0.0 if abs(c) < 1e-15 else c), (0.0 if abs(s) < 1e-15 else s)
    return ca.SX(np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]))


def _link_transform(q: ca.SX, a: float, d: float, alpha: float) -> tuple[ca.SX, ca.SX]:
    """Rotation and translation of T_{i-1,i} = Rz(q) Tz(d) Tx(a) Rx(alpha)."""
    rz = _rotation_z(q)
    rotation = ca.mtimes(rz, _rotation_x(alpha))
    translation = ca.mtimes(rz, ca.vertcat(a, 0.0, 0.0)) + ca.vertcat(0.0, 0.0, d)
    return rotation, translation


@dataclass(frozen=True)
class _Kinematics:
    rotations: list[ca.SX]  # R_0 .. R_n, base-frame orientation of each frame
    origins: list[ca.SX]  # p_0 .. p_n [m]


def _kinematics(dh: DenavitHartenberg, q: ca.SX) -> _Kinematics:
    rotations, origins = [ca.SX.eye(3)], [ca.SX.zeros(3, 1)]
    for i in range(dh.dof):
        rotation, translation = _link_transform(q[i], dh.a[i], dh.d[i], dh.alpha[i])
        origins.append(origins[-1] + ca.mtimes(rotations[-1], translation))
        rotations.append(ca.mtimes(rotations[-1], rotation))
    return _Kinematics(rotations, origins)


def _link_inertia(inertial: ca.SX, i: int) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Mass, centre of mass (frame i) and inertia tensor (frame i) of link i."""
    k = inertial[10 * i: 10 * i + 10]
    tensor = ca.vertcat(
        ca.horzcat(k[4], k[5], k[6]), ca.horzcat(k[5], k[7], k[8]), ca.horzcat(k[6], k[8], k[9])
    )
    return k[0], k[1:4], tensor


def rnea(
    dh: DenavitHartenberg,
    q: ca.SX,
    qdot: ca.SX,
    qddot: ca.SX,
    inertial: ca.SX,
    gravity: Sequence[float] | ca.SX = STANDARD_GRAVITY,
) -> ca.SX:
    """Joint torques tau = M qddot + c(q, qdot) + g(q) by recursive Newton-Euler.

    Base-frame formulation ([Siciliano2009] section 7.5): the forward pass propagates the
    angular velocity, angular acceleration and origin acceleration (with -gravity at the base),
    the backward pass the force and the moment about each joint's origin.

    Args:
        dh: DH table.
        q: Joint angles, SX (n, 1) [rad].
        qdot: Joint rates, SX (n, 1) [rad/s].
        qddot: Joint accelerations, SX (n, 1) [rad/s^2].
        inertial: Inertial parameters, SX (10 n, 1), order of INERTIAL_FIELDS per link.
        gravity: Gravity acceleration in the base frame, (3,) [m/s^2].

    Returns:
        tau, SX (n, 1) [N m].
    """
    kinematics = _kinematics(dh, q)
    omega = ca.SX.zeros(3, 1)
    omega_rate = ca.SX.zeros(3, 1)
    acceleration = -ca.vertcat(*[gravity[k] for k in range(3)])  # of the frame-0 origin
    forces, moments, centres = [], [], []
    for i in range(dh.dof):
        axis = kinematics.rotations[i][:, 2]
        joint_origin, origin = kinematics.origins[i], kinematics.origins[i + 1]
        omega_rate = omega_rate + axis * qddot[i] + ca.cross(omega, axis) * qdot[i]
        omega = omega + axis * qdot[i]
        mass, com, tensor = _link_inertia(inertial, i)
        rotation = kinematics.rotations[i + 1]
        centre = origin + ca.mtimes(rotation, com)
        lever = centre - joint_origin
        centre_acceleration = (acceleration + ca.cross(omega_rate, lever)
                               + ca.cross(omega, ca.cross(omega, lever)))
        arm = origin - joint_origin
        acceleration = (acceleration + ca.cross(omega_rate, arm)
                        + ca.cross(omega, ca.cross(omega, arm)))
        inertia_world = ca.mtimes([rotation, tensor, rotation.T])
        forces.append(mass * centre_acceleration)
        moments.append(ca.mtimes(inertia_world, omega_rate)
                       + ca.cross(omega, ca.mtimes(inertia_world, omega)))
        centres.append(lever)
    torques = [ca.SX(0.0)] * dh.dof
    force_out, moment_out = ca.SX.zeros(3, 1), ca.SX.zeros(3, 1)  # of link i+1 on link i
    for i in reversed(range(dh.dof)):
        arm = kinematics.origins[i + 1] - kinematics.origins[i]
        moment = (moments[i] + ca.cross(centres[i], forces[i]) + moment_out
                  + ca.cross(arm, force_out))  # about the origin of frame i-1
        force_out = forces[i] + force_out
        moment_out = moment
        torques[i] = ca.dot(kinematics.rotations[i][:, 2], moment)
    return ca.vertcat(*torques)


def rnea_mass_matrix(dh: DenavitHartenberg, q: ca.SX, inertial: ca.SX) -> ca.SX:
    """M(q) as the n unit-acceleration columns of :func:`rnea` (cross-check of :func:`crba`).

    Args:
        dh: DH table.
        q: Joint angles, SX (n, 1) [rad].
        inertial: Inertial parameters, SX (10 n, 1).

    Returns:
        M(q), SX (n, n) [kg m^2].
    """
    zero = ca.SX.zeros(dh.dof, 1)
    columns = [rnea(dh, q, zero, ca.SX(np.eye(dh.dof)[:, j]), inertial, (0.0, 0.0, 0.0))
               for j in range(dh.dof)]
    return ca.horzcat(*columns)


def crba(dh: DenavitHartenberg, q: ca.SX, inertial: ca.SX) -> ca.SX:
    """M(q) by the composite-rigid-body algorithm in base-frame spatial coordinates.

    With spatial quantities about the base origin, the composite inertia of the subtree of
    link j is the plain sum I^c_j = sum_{i >= j} I_i, and M_ij = s_i^T I^c_max(i,j) s_j with
    the joint motion vector s_j = [z_{j-1}; p_{j-1} x z_{j-1}] ([Featherstone2008] 6.2).
    Spatial inertia of a body of mass m, centre c and rotated inertia I_w:
    [[I_w + m S(c) S(c)^T, m S(c)], [m S(c)^T, m 1]].

    Args:
        dh: DH table.
        q: Joint angles, SX (n, 1) [rad].
        inertial: Inertial parameters, SX (10 n, 1).

    Returns:
        M(q), SX (n, n) [kg m^2], symmetric by construction.
    """
    kinematics = _kinematics(dh, q)
    n = dh.dof
    composite = ca.SX.zeros(6, 6)
    motions = []
    for j in range(n):
        axis = kinematics.rotations[j][:, 2]
        motions.append(ca.vertcat(axis, ca.cross(kinematics.origins[j], axis)))
    entries = [[ca.SX(0.0)] * n for _ in range(n)]
    for j in reversed(range(n)):
        mass, com, tensor = _link_inertia(inertial, j)
        rotation = kinematics.rotations[j + 1]
        centre = kinematics.origins[j + 1] + ca.mtimes(rotation, com)
        skew = ca.skew(centre)
        rotated = ca.mtimes([rotation, tensor, rotation.T])
        spatial = ca.vertcat(
            ca.horzcat(rotated + mass * ca.mtimes(skew, skew.T), mass * skew),
            ca.horzcat(mass * skew.T, mass * ca.SX.eye(3)),
        )
        composite = composite + spatial
        force = ca.mtimes(composite, motions[j])
        for i in range(j + 1):
            entries[i][j] = entries[j][i] = ca.dot(motions[i], force)
    return ca.vertcat(*[ca.horzcat(*row) for row in entries])


@dataclass(frozen=True)
class SerialArmSymbols:
    """Symbolic kinematics and dynamics of a serial arm.

    Attributes:
        q: Joint angles, SX (n, 1) [rad].
        qdot: Joint rates, SX (n, 1) [rad/s].
        inertial: Inertial parameters, SX (10 n, 1) (or numbers folded in, see build).
        flange_pose: T_{0,n}, SX (4, 4) [m].
        jacobian: Geometric Jacobian [linear; angular] of the frame-n origin, SX (6, n).
        jacobian_rate_times_qdot: Jdot qdot, SX (6, 1) [m/s^2; rad/s^2].
        mass_matrix: M(q), SX (n, n) [kg m^2].
        bias_forces: c(q, qdot) + g(q), SX (n, 1) [N m].
        gravity_torques: g(q), SX (n, 1) [N m].
        cartesian_inertia: Lambda = (J M^-1 J^T)^-1, SX (6, 6) [kg, kg m, kg m^2].
        dynamically_consistent_inverse: J# = M^-1 J^T Lambda, SX (n, 6).
    """

    q: ca.SX
    qdot: ca.SX
    inertial: ca.SX
    flange_pose: ca.SX
    jacobian: ca.SX
    jacobian_rate_times_qdot: ca.SX
    mass_matrix: ca.SX
    bias_forces: ca.SX
    gravity_torques: ca.SX
    cartesian_inertia: ca.SX
    dynamically_consistent_inverse: ca.SX


def build_serial_arm(
    dh: DenavitHartenberg,
    inertial: ca.SX | np.ndarray,
    gravity: Sequence[float] = STANDARD_GRAVITY,
) -> SerialArmSymbols:
    """Derive a serial arm's kinematics and RNEA dynamics.

    Args:
        dh: DH table.
        inertial: Inertial parameters: an SX symbol (10 n, 1) for parametric functions, or a
            numeric (10 n,) array whose values are folded into the graph.
        gravity: Gravity in the base frame, (3,) [m/s^2].

    Returns:
        The symbols and expressions, see :class:`SerialArmSymbols`.
    """
    n = dh.dof
    q, qdot = ca.SX.sym("q", n), ca.SX.sym("qdot", n)
    parameters = inertial if isinstance(inertial, ca.SX) else ca.SX(np.asarray(inertial, float))
    if parameters.shape != (10 * n, 1):
        raise ConfigurationError("inertial", parameters.shape, f"({10 * n}, 1)")
    kinematics = _kinematics(dh, q)
    flange = kinematics.origins[-1]
    columns = []
    for i in range(n):
        axis = kinematics.rotations[i][:, 2]
        columns.append(ca.vertcat(ca.cross(axis, flange - kinematics.origins[i]), axis))
    jacobian = ca.horzcat(*columns)
    zero = ca.SX.zeros(n, 1)
    mass_matrix = crba(dh, q, parameters)
    bias = rnea(dh, q, qdot, zero, parameters, gravity)
    gravity_torques = rnea(dh, q, zero, zero, parameters, gravity)
    projected = spd_solve(mass_matrix, jacobian.T)  # M^-1 J^T
    operational = ca.mtimes(jacobian, projected)  # J M^-1 J^T
    operational = 0.5 * (operational + operational.T)
    cartesian_inertia = spd_inverse(operational)
    # J# = M^-1 J^T Lambda as the solve (J M^-1 J^T) J#^T = J M^-1: its residual J J# - I
    # stays at eps cond(J M^-1 J^T), where multiplying by the rounded Lambda would not.
    consistent_inverse = spd_solve(operational, projected.T).T
    last_row = ca.SX(np.array([[0.0, 0.0, 0.0, 1.0]]))
    pose = ca.vertcat(ca.horzcat(kinematics.rotations[-1], flange), last_row)
    return SerialArmSymbols(
        q=q,
        qdot=qdot,
        inertial=parameters,
        flange_pose=pose,
        jacobian=jacobian,
        jacobian_rate_times_qdot=ca.jtimes(ca.mtimes(jacobian, qdot), q, qdot),
        mass_matrix=mass_matrix,
        bias_forces=bias,
        gravity_torques=gravity_torques,
        cartesian_inertia=cartesian_inertia,
        dynamically_consistent_inverse=consistent_inverse,
    )


def lagrangian_model(
    dh: DenavitHartenberg,
    q: ca.SX,
    qdot: ca.SX,
    inertial: ca.SX,
    gravity: Sequence[float] = STANDARD_GRAVITY,
) -> JointSpaceModel:
    """The same arm by the Euler-Lagrange toolkit (cross-check of :func:`rnea`).

    T = sum_i 1/2 m_i |v_Gi|^2 + 1/2 w_i^T R_i I_i R_i^T w_i, V = -sum_i m_i g . p_Gi
    ([Siciliano2009] eqs. 7.14-7.31), then M, Christoffel C and g from
    ``haptic_codegen.modeling.mechanics.lagrange``.

    Args:
        dh: DH table.
        q: Joint angles, SX (n, 1) [rad].
        qdot: Joint rates, SX (n, 1) [rad/s].
        inertial: Inertial parameters, SX (10 n, 1).
        gravity: Gravity in the base frame, (3,) [m/s^2].

    Returns:
        The joint-space model.
    """
    kinematics = _kinematics(dh, q)
    kinetic, potential = ca.SX(0.0), ca.SX(0.0)
    omega = ca.SX.zeros(3, 1)
    for i in range(dh.dof):
        omega = omega + kinematics.rotations[i][:, 2] * qdot[i]
        mass, com, tensor = _link_inertia(inertial, i)
        rotation = kinematics.rotations[i + 1]
        centre = kinematics.origins[i + 1] + ca.mtimes(rotation, com)
        velocity = ca.jtimes(centre, q, qdot)
        inertia_world = ca.mtimes([rotation, tensor, rotation.T])
        kinetic += 0.5 * mass * ca.sumsqr(velocity) + 0.5 * ca.bilin(inertia_world, omega, omega)
        potential -= mass * ca.dot(ca.vertcat(*gravity), centre)
    return joint_space_model(kinetic, potential, q, qdot)
