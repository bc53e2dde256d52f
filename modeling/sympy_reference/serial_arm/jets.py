"""Second-order Taylor jets of a DH chain in mpmath, and the hashable keys of their caches.

Every frame transform ``T_{0,i}(q)`` with its exact first and second partial derivatives in
all joint angles, propagated by the product rule through the elementary transforms.
"""

from functools import lru_cache

import mpmath
import numpy as np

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
