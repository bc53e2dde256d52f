"""The Euler-Lagrange dynamics of the reference arm from the jets, in mpmath (cached).

Link CoM and angular-velocity Jacobians, ``M`` read off the kinetic energy, ``C`` from the
Christoffel symbols of the first kind (``dM/dq_k`` exact from the second derivatives) and the
gravity torques ``g(q) = dV/dq``.
"""

from functools import lru_cache

import mpmath
import numpy as np

from haptic_codegen.modeling.sympy_reference.serial_arm.jets import (
    _CACHE_SIZE,
    _DPS,
    _chain_jets,
    _float_tuple,
    _mp,
    _zeros,
)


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
