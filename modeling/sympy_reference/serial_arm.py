"""Independent reference kinematics and dynamics of a serial revolute arm.

The arm is described by standard Denavit-Hartenberg (DH) parameters. For
joint ``i = 1..n`` the link transform is::

    T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)

Link ``i`` is rigidly attached to frame ``i`` (the frame at the end of that
transform) and joint ``i`` rotates about ``z_{i-1}``. There is no tool
transform, no rotor inertia and no friction.

The dynamics follow the Euler-Lagrange route::

    T = sum_i 1/2 m_i |v_Gi|^2 + 1/2 w_i^T R_i I_i R_i^T w_i
    V = -sum_i m_i g . p_Gi
    M(q) qddot + C(q, qdot) qdot + g(q) = tau

with ``M`` read off ``T = 1/2 qdot^T M qdot``, ``C`` built from the
Christoffel symbols of the first kind
``C_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)`` and ``g(q) = dV/dq``.

Evaluation strategy (no large symbolic expressions): all quantities are
evaluated numerically in multi-precision arithmetic (``mpmath``, 40 decimal
digits) on truncated second-order Taylor jets of the DH chain. Every frame
transform ``T_{0,i}(q)`` is carried together with its exact first and second
partial derivatives with respect to all joint angles, propagated by the
product rule through the chain of elementary transforms. From these jets

* the link CoM velocity Jacobian is ``dp_Gi/dq`` (exact first derivative),
* the link body angular velocity Jacobian is ``vee(R_i^T dR_i/dq_k)``,
* ``dM/dq_k`` follows exactly from the second derivatives of the chain.

Nothing is obtained by finite differences, and the geometric Jacobian
formulas ``z_{j-1} x (p - o_{j-1})`` are deliberately not used, so that the
results are an independent check of other derivations. The float64 inputs are
converted exactly to multi-precision numbers; results are rounded to float64
only at the end, so they are exact to float64 rounding for the given inputs.
Intermediate results are cached per ``(q, dh)`` and ``(q, dh, inertia)``.

Units: lengths in m, angles in rad, masses in kg, inertias in kg m^2,
velocities in rad/s, gravity in m/s^2, joint efforts in N m.
"""

from functools import lru_cache

import mpmath
import numpy as np

__all__ = [
    "bias_forces",
    "coriolis_matrix",
    "forward_kinematics",
    "gravity_torques",
    "jacobian",
    "kinetic_energy",
    "mass_matrix",
]

_DPS = 40
"""Decimal digits of the multi-precision evaluation."""

_CACHE_SIZE = 64

_DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


# ---------------------------------------------------------------------------
# Input normalisation (hashable keys for the caches)
# ---------------------------------------------------------------------------


def _float_tuple(values, shape, name):
    """Return ``values`` as a flat tuple of Python floats after shape checks."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return tuple(float(v) for v in arr.ravel())


def _keys(q, dh):
    """Validate ``q`` and ``dh`` and return their hashable keys."""
    dh_arr = np.asarray(dh, dtype=float)
    if dh_arr.ndim != 2 or dh_arr.shape[1] != 3 or dh_arr.shape[0] < 1:
        raise ValueError(f"dh must have shape (n, 3) with n >= 1, got {dh_arr.shape}")
    n = dh_arr.shape[0]
    q_key = _float_tuple(q, (n,), "q")
    dh_key = _float_tuple(dh_arr, (n, 3), "dh")
    return n, q_key, dh_key


def _inertia_key(inertia, n):
    """Validate the inertial parameter vector and return its hashable key."""
    return _float_tuple(inertia, (10 * n,), "inertia")


def _mp(x):
    """Convert a float exactly to an mpmath number."""
    return mpmath.mpf(x)


def _to_float(arr):
    """Round an object array of mpmath numbers to a float64 array."""
    return np.array([float(v) for v in np.ravel(arr)], dtype=float).reshape(
        np.shape(arr)
    )


def _zeros(shape):
    """Object array of exact multi-precision zeros."""
    out = np.empty(shape, dtype=object)
    out[...] = mpmath.mpf(0)
    return out


# ---------------------------------------------------------------------------
# Second-order jets of the DH chain
# ---------------------------------------------------------------------------


def _joint_jet(q_i, a_i, d_i, alpha_i):
    """Jet of one DH transform ``Rz(q) Tz(d) Tx(a) Rx(alpha)`` in its own angle.

    Returns:
        Tuple ``(A0, A1, A2)`` of (4, 4) object arrays: the transform and its
        first and second derivative with respect to ``q_i``.
    """
    zero, one = mpmath.mpf(0), mpmath.mpf(1)
    c, s = mpmath.cos(_mp(q_i)), mpmath.sin(_mp(q_i))
    ca, sa = mpmath.cos(_mp(alpha_i)), mpmath.sin(_mp(alpha_i))
    a, d = _mp(a_i), _mp(d_i)

    def rz(c_, s_, diag):
        # Rotation block [[c, -s], [s, c]]; ``diag`` is the value placed on
        # the z and homogeneous diagonal (1 for Rz, 0 for its derivatives).
        return np.array(
            [
                [c_, -s_, zero, zero],
                [s_, c_, zero, zero],
                [zero, zero, diag, zero],
                [zero, zero, zero, diag],
            ],
            dtype=object,
        )

    tz = np.array(
        [
            [one, zero, zero, zero],
            [zero, one, zero, zero],
            [zero, zero, one, d],
            [zero, zero, zero, one],
        ],
        dtype=object,
    )
    tx = np.array(
        [
            [one, zero, zero, a],
            [zero, one, zero, zero],
            [zero, zero, one, zero],
            [zero, zero, zero, one],
        ],
        dtype=object,
    )
    rx = np.array(
        [
            [one, zero, zero, zero],
            [zero, ca, -sa, zero],
            [zero, sa, ca, zero],
            [zero, zero, zero, one],
        ],
        dtype=object,
    )
    fixed = tz @ tx @ rx
    a0 = rz(c, s, one) @ fixed
    a1 = rz(-s, c, zero) @ fixed  # d/dq of Rz(q)
    a2 = rz(-c, -s, zero) @ fixed  # d^2/dq^2 of Rz(q)
    return a0, a1, a2


@lru_cache(maxsize=_CACHE_SIZE)
def _chain_jets(q_key, dh_key):
    """Second-order jets of all frame transforms ``T_{0,i}``, ``i = 1..n``.

    Args:
        q_key: Joint angles [rad], tuple of length n.
        dh_key: Flattened DH table rows ``(a, d, alpha)``, tuple of length 3 n.

    Returns:
        List of n tuples ``(T0, T1, T2)``: ``T0`` (4, 4) is ``T_{0,i}``,
        ``T1`` (n, 4, 4) holds ``dT_{0,i}/dq_k`` and ``T2`` (n, n, 4, 4) holds
        ``d^2 T_{0,i}/(dq_k dq_l)``. Object arrays of mpmath numbers.
    """
    n = len(q_key)
    with mpmath.workdps(_DPS):
        p0 = _zeros((4, 4))
        for r in range(4):
            p0[r, r] = mpmath.mpf(1)
        p1 = _zeros((n, 4, 4))
        p2 = _zeros((n, n, 4, 4))
        jets = []
        for j in range(n):
            a, d, alpha = dh_key[3 * j : 3 * j + 3]
            a0, a1, a2 = _joint_jet(q_key[j], a, d, alpha)
            # Product rule for T_{0,j+1} = T_{0,j} A_{j+1}(q_j); A depends on
            # q_j only and T_{0,j} does not depend on q_j.
            c0 = p0 @ a0
            c1 = p1 @ a0
            c1[j] = p0 @ a1
            c2 = p2 @ a0
            for k in range(j):
                cross = p1[k] @ a1
                c2[k, j] = cross
                c2[j, k] = cross
            c2[j, j] = p0 @ a2
            jets.append((c0, c1, c2))
            p0, p1, p2 = c0, c1, c2
    return jets


def _vee(skew):
    """Vector of a (numerically) skew-symmetric 3x3 matrix (antisymmetric part)."""
    half = mpmath.mpf(1) / 2
    return np.array(
        [
            half * (skew[2, 1] - skew[1, 2]),
            half * (skew[0, 2] - skew[2, 0]),
            half * (skew[1, 0] - skew[0, 1]),
        ],
        dtype=object,
    )


def _link_params(inertia_key, i):
    """Mass, homogeneous CoM and inertia tensor of link ``i`` (0-based).

    The tensor is ``[[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]``
    (tensor entries, URDF sign convention), about the CoM, in link frame i.
    """
    m, cx, cy, cz, ixx, ixy, ixz, iyy, iyz, izz = (
        _mp(v) for v in inertia_key[10 * i : 10 * i + 10]
    )
    com = np.array([cx, cy, cz, mpmath.mpf(1)], dtype=object)
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=object)
    return m, com, tensor


@lru_cache(maxsize=_CACHE_SIZE)
def _link_jacobians(q_key, dh_key, inertia_key):
    """Per-link CoM and body angular Jacobians with their q-derivatives.

    Returns:
        List of n tuples ``(m, I, Jv, dJv, Jb, dJb)``: mass, inertia tensor
        (3, 3) about the CoM in link frame, ``Jv = dp_G/dq`` (3, n) in the base
        frame, ``dJv[:, :, l] = dJv/dq_l`` (3, n, n), body angular velocity
        Jacobian ``Jb[:, k] = vee(R^T dR/dq_k)`` (3, n) in the link frame and
        its derivative ``dJb`` (3, n, n).
    """
    n = len(q_key)
    jets = _chain_jets(q_key, dh_key)
    out = []
    with mpmath.workdps(_DPS):
        for i, (t0, t1, t2) in enumerate(jets):
            m, com, tensor = _link_params(inertia_key, i)
            # CoM position jets: p = T com.
            jv = (t1 @ com)[:, :3].T  # (3, n)
            dp2 = (t2 @ com)[..., :3]  # (n, n, 3), [k, l, :] = d2p/dqk dql
            djv = np.transpose(dp2, (2, 0, 1))  # (3, n, n): [:, k, l]
            # Body angular velocity: [w_b]x = R^T Rdot.
            r0 = t0[:3, :3]
            r1 = t1[:, :3, :3]
            r2 = t2[:, :, :3, :3]
            r0t = r0.T
            jb = _zeros((3, n))
            djb = _zeros((3, n, n))
            for k in range(i + 1):
                jb[:, k] = _vee(r0t @ r1[k])
                for ll in range(i + 1):
                    djb[:, k, ll] = _vee(r1[ll].T @ r1[k] + r0t @ r2[k, ll])
            out.append((m, tensor, jv, djv, jb, djb))
    return out


@lru_cache(maxsize=_CACHE_SIZE)
def _mass_matrix_mp(q_key, dh_key, inertia_key):
    """Mass matrix (n, n) and its partials ``dM[:, :, k] = dM/dq_k`` (n, n, n)."""
    n = len(q_key)
    links = _link_jacobians(q_key, dh_key, inertia_key)
    with mpmath.workdps(_DPS):
        mass = _zeros((n, n))
        dmass = _zeros((n, n, n))
        for m, tensor, jv, djv, jb, djb in links:
            mass = mass + m * (jv.T @ jv) + jb.T @ tensor @ jb
            itjb = tensor @ jb
            for ll in range(n):
                djv_l = djv[:, :, ll]
                djb_l = djb[:, :, ll]
                lin = djv_l.T @ jv
                rot = djb_l.T @ itjb
                dmass[:, :, ll] = dmass[:, :, ll] + m * (lin + lin.T) + rot + rot.T
    return mass, dmass


@lru_cache(maxsize=_CACHE_SIZE)
def _mass_weighted_com_jacobian(q_key, dh_key, inertia_key):
    """``sum_i m_i dp_Gi/dq`` (3, n), the base-frame gravity Jacobian."""
    n = len(q_key)
    links = _link_jacobians(q_key, dh_key, inertia_key)
    with mpmath.workdps(_DPS):
        total = _zeros((3, n))
        for m, _tensor, jv, _djv, _jb, _djb in links:
            total = total + m * jv
    return total


def _coriolis_mp(q_key, qdot_key, dh_key, inertia_key):
    """Christoffel-form Coriolis matrix (n, n) as mpmath numbers."""
    n = len(q_key)
    _mass, dmass = _mass_matrix_mp(q_key, dh_key, inertia_key)
    with mpmath.workdps(_DPS):
        qd = np.array([_mp(v) for v in qdot_key], dtype=object)
        half = mpmath.mpf(1) / 2
        cor = _zeros((n, n))
        for i in range(n):
            for j in range(n):
                acc = mpmath.mpf(0)
                for k in range(n):
                    # C_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)
                    acc += (dmass[i, j, k] + dmass[i, k, j] - dmass[j, k, i]) * qd[k]
                cor[i, j] = half * acc
    return cor


def _gravity_mp(q_key, dh_key, inertia_key, gravity):
    """Gravity torques ``dV/dq`` (n,) as mpmath numbers."""
    g_key = _float_tuple(gravity, (3,), "gravity")
    jac = _mass_weighted_com_jacobian(q_key, dh_key, inertia_key)
    with mpmath.workdps(_DPS):
        gvec = np.array([_mp(v) for v in g_key], dtype=object)
        # V = -sum m g . p_G  =>  dV/dq = -(sum m dp_G/dq)^T g
        return -(jac.T @ gvec)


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
