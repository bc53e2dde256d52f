"""The public quantities of the reference arm, rounded to float64 only at the end.

Forward kinematics, the Jacobian, ``M``, ``C``, the gravity and bias torques, the kinetic energy.
"""


import mpmath
import numpy as np

from haptic_codegen.modeling.sympy_reference.serial_arm.dynamics import (
    _coriolis_mp,
    _gravity_mp,
    _link_jacobians,
    _mass_matrix_mp,
    _vee,
)
from haptic_codegen.modeling.sympy_reference.serial_arm.jets import (
    _DEFAULT_GRAVITY,
    _DPS,
    _chain_jets,
    _float_tuple,
    _inertia_key,
    _keys,
    _mp,
    _to_float,
    _zeros,
)

# ---------------------------------------------------------------------------
# Public interface
# ---------------------------------------------------------------------------


def forward_kinematics(q, dh):
    """Pose of the last DH frame in the base frame.

    Args:
        q: Joint angles (DH theta) [rad], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.

    Returns:
        Homogeneous transform ``T_{0,n}`` [m for the translation], shape (4, 4).
    """
    _n, q_key, dh_key = _keys(q, dh)
    return _to_float(_chain_jets(q_key, dh_key)[-1][0])


def jacobian(q, dh):
    """Geometric Jacobian of the last DH frame in the base frame.

    The linear part is the exact derivative of the frame-n origin with respect
    to q; the angular part is ``vee(dR/dq_k R^T)`` (base-frame angular
    velocity).

    Args:
        q: Joint angles [rad], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.

    Returns:
        Jacobian, shape (6, n): rows 0-2 linear velocity of the frame-n origin
        [m/rad], rows 3-5 angular velocity [rad/rad], both in the base frame.
    """
    n, q_key, dh_key = _keys(q, dh)
    t0, t1, _t2 = _chain_jets(q_key, dh_key)[-1]
    with mpmath.workdps(_DPS):
        jac = _zeros((6, n))
        r0t = t0[:3, :3].T
        for k in range(n):
            jac[:3, k] = t1[k, :3, 3]
            jac[3:, k] = _vee(t1[k, :3, :3] @ r0t)
    return _to_float(jac)


def mass_matrix(q, dh, inertia):
    """Joint-space mass matrix from the kinetic energy.

    Args:
        q: Joint angles [rad], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.
        inertia: Inertial parameters, shape (10 n,), per link i
            ``[m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]``: mass [kg], CoM in
            link frame i [m], inertia tensor about the CoM in link frame i
            [kg m^2] (tensor entries, ``I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz],
            [Ixz, Iyz, Izz]]``).

    Returns:
        Mass matrix M(q) [kg m^2], shape (n, n), symmetric positive definite.
    """
    n, q_key, dh_key = _keys(q, dh)
    mass, _dmass = _mass_matrix_mp(q_key, dh_key, _inertia_key(inertia, n))
    return _to_float(mass)


def coriolis_matrix(q, qdot, dh, inertia):
    """Coriolis/centrifugal matrix in Christoffel form.

    ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qdot_k``, so that
    ``C qdot`` are the Coriolis/centrifugal torques and ``Mdot - 2 C`` is
    skew-symmetric.

    Args:
        q: Joint angles [rad], shape (n,).
        qdot: Joint velocities [rad/s], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.
        inertia: Inertial parameters, shape (10 n,), see ``mass_matrix``.

    Returns:
        Coriolis matrix C(q, qdot) [kg m^2/s], shape (n, n).
    """
    n, q_key, dh_key = _keys(q, dh)
    qdot_key = _float_tuple(qdot, (n,), "qdot")
    return _to_float(_coriolis_mp(q_key, qdot_key, dh_key, _inertia_key(inertia, n)))


def gravity_torques(q, dh, inertia, gravity=_DEFAULT_GRAVITY):
    """Gravity torques ``g(q) = dV/dq`` with ``V = -sum_i m_i g . p_Gi``.

    Args:
        q: Joint angles [rad], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.
        inertia: Inertial parameters, shape (10 n,), see ``mass_matrix``.
        gravity: Gravity acceleration in the base frame [m/s^2], shape (3,).

    Returns:
        Gravity torques [N m], shape (n,).
    """
    n, q_key, dh_key = _keys(q, dh)
    return _to_float(_gravity_mp(q_key, dh_key, _inertia_key(inertia, n), gravity))


def bias_forces(q, qdot, dh, inertia, gravity=_DEFAULT_GRAVITY):
    """Bias forces ``C(q, qdot) qdot + g(q)`` (inverse dynamics at zero qddot).

    Args:
        q: Joint angles [rad], shape (n,).
        qdot: Joint velocities [rad/s], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.
        inertia: Inertial parameters, shape (10 n,), see ``mass_matrix``.
        gravity: Gravity acceleration in the base frame [m/s^2], shape (3,).

    Returns:
        Bias torques [N m], shape (n,).
    """
    n, q_key, dh_key = _keys(q, dh)
    qdot_key = _float_tuple(qdot, (n,), "qdot")
    inertia_key = _inertia_key(inertia, n)
    cor = _coriolis_mp(q_key, qdot_key, dh_key, inertia_key)
    grav = _gravity_mp(q_key, dh_key, inertia_key, gravity)
    with mpmath.workdps(_DPS):
        qd = np.array([_mp(v) for v in qdot_key], dtype=object)
        total = cor @ qd + grav
    return _to_float(total)


def kinetic_energy(q, qdot, dh, inertia):
    """Kinetic energy summed link by link.

    ``T = sum_i 1/2 m_i |v_Gi|^2 + 1/2 w_bi^T I_i w_bi`` with the CoM velocity
    ``v_Gi`` and the body-frame angular velocity ``w_bi = R_i^T w_i``.

    Args:
        q: Joint angles [rad], shape (n,).
        qdot: Joint velocities [rad/s], shape (n,).
        dh: DH table, shape (n, 3), rows ``[a_i [m], d_i [m], alpha_i [rad]]``.
        inertia: Inertial parameters, shape (10 n,), see ``mass_matrix``.

    Returns:
        Kinetic energy [J].
    """
    n, q_key, dh_key = _keys(q, dh)
    qdot_key = _float_tuple(qdot, (n,), "qdot")
    links = _link_jacobians(q_key, dh_key, _inertia_key(inertia, n))
    with mpmath.workdps(_DPS):
        qd = np.array([_mp(v) for v in qdot_key], dtype=object)
        half = mpmath.mpf(1) / 2
        energy = mpmath.mpf(0)
        for m, tensor, jv, _djv, jb, _djb in links:
            v = jv @ qd
            w = jb @ qd
            energy += half * m * (v @ v) + half * (w @ (tensor @ w))
    return float(energy)
