"""The inverse-dynamics regressor of a serial (tree) device (docs/identification.md).

Per body the ten standard parameters of Pinocchio's ``Inertia.toDynamicParameters`` order,
pi_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], with c the centre of mass
and I the inertia about the body (joint) frame's origin, both in the body frame. The spatial
inertia about the world origin of a body at origin o with orientation R is linear in them:

    [[R I R^T + m [o][o]^T + [o][R h]^T + [R h][o]^T,  [m o + R h]],
     [[m o + R h]^T,                                    m 1]],       h = m c,

([x] the cross-product matrix; the parallel-axis theorem of R. Featherstone, "Rigid Body
Dynamics Algorithms", Springer 2008, eq. 2.63), so the RNEA of
:func:`haptic_codegen.modeling.mechanics.rigid_body.rnea` with these inertias is linear in pi
and its Jacobian is the regressor (W. Khalil and E. Dombre, "Modeling, Identification and
Control of Robots", 2002, ch. 12; Pinocchio's ``computeJointTorqueRegressor`` computes the
same matrix, which the tests compare).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from haptic_codegen.modeling.identification.regressor import regressor
from haptic_codegen.modeling.mechanics.rigid_body import (
    RigidBodyTree,
    rnea,
    world_placements,
)

__all__ = ["BODY_PARAMETER_NAMES", "SerialRegressor", "build_serial_regressor",
           "standard_parameters"]

BODY_PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


@dataclass(frozen=True)
class SerialRegressor:
    """The symbols and regressor of a tree's inverse dynamics.

    Attributes:
        q, qdot, qddot: Joint coordinates, rates and accelerations, SX (n, 1) each.
        standard: pi, SX (10 n, 1), :data:`BODY_PARAMETER_NAMES` per body.
        regressor: Y(q, qdot, qddot), SX (n, 10 n) [N m or N per parameter unit].
        torque: tau = Y pi, SX (n, 1) [N m or N] (gravity of the tree included).
    """

    q: ca.SX
    qdot: ca.SX
    qddot: ca.SX
    standard: ca.SX
    regressor: ca.SX
    torque: ca.SX


def _inertia_matrix(entries: ca.SX) -> ca.SX:
    xx, xy, yy, xz, yz, zz = (entries[i] for i in range(6))
    return ca.vertcat(ca.horzcat(xx, xy, xz), ca.horzcat(xy, yy, yz), ca.horzcat(xz, yz, zz))


def build_serial_regressor(tree: RigidBodyTree) -> SerialRegressor:
    """Y with tau = Y pi for the tree's RNEA (module docstring), n = tree.dof.

    Returns:
        The symbols and expressions; see :class:`SerialRegressor`.
    """
    n = tree.dof
    q, qdot, qddot = ca.SX.sym("q", n), ca.SX.sym("qdot", n), ca.SX.sym("qddot", n)
    pi = ca.SX.sym("pi", 10 * n)
    placements = world_placements(tree, q)
    inertias = []
    for index in range(n):
        block = pi[10 * index:10 * index + 10]
        mass, first = block[0], block[1:4]
        rotation, origin = placements.rotations[index], placements.origins[index]
        rotated_first = ca.mtimes(rotation, first)
        skew_origin, skew_first = ca.skew(origin), ca.skew(rotated_first)
        rotational = (ca.mtimes([rotation, _inertia_matrix(block[4:10]), rotation.T])
                      + mass * ca.mtimes(skew_origin, skew_origin.T)
                      + ca.mtimes(skew_origin, skew_first.T)
                      + ca.mtimes(skew_first, skew_origin.T))
        coupling = ca.skew(mass * origin + rotated_first)
        inertias.append(ca.vertcat(ca.horzcat(rotational, coupling),
                                   ca.horzcat(coupling.T, mass * ca.SX.eye(3))))
    torque = rnea(tree, q, qdot, qddot, inertias=inertias)
    return SerialRegressor(q=q, qdot=qdot, qddot=qddot, standard=pi,
                           regressor=regressor(torque, pi), torque=torque)


def standard_parameters(tree: RigidBodyTree) -> np.ndarray:
    """The tree's pi (10 n,) in the order of :data:`BODY_PARAMETER_NAMES` per body [SI].

    I about the body origin = I_c + m ([c]^T [c]) (parallel axes, Featherstone eq. 2.63).
    """
    values = []
    for body in tree.bodies:
        com = np.asarray(body.com, dtype=np.float64)
        skew = np.array([[0.0, -com[2], com[1]], [com[2], 0.0, -com[0]],
                         [-com[1], com[0], 0.0]])
        inertia = np.asarray(body.inertia, dtype=np.float64) + body.mass * skew.T @ skew
        values += [body.mass, *(body.mass * com), inertia[0, 0], inertia[0, 1], inertia[1, 1],
                   inertia[0, 2], inertia[1, 2], inertia[2, 2]]
    return np.array(values)
