"""Rotations of the team code: the cross-product matrix, Rodrigues' formula and its log map.

See docs/conventions.md#team.

A rotation vector phi = theta u (3,) [rad] turns by theta about the unit axis u;
:func:`rotation_from_vector` is exp(S(phi)) and :func:`rotation_vector` its inverse, with
S(a) b = a x b.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rotation_from_vector", "rotation_vector", "skew"]

_EYE3 = np.eye(3)


def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix S(a), S(a) b = a x b (docs/conventions.md#team).

    Args:
        a: Vector, shape (3,).

    Returns:
        S(a), shape (3, 3), skew-symmetric.
    """
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation_from_vector(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix exp(S(phi)) of a rotation vector (Rodrigues' formula).

    Args:
        phi: Rotation vector theta u, shape (3,) [rad].

    Returns:
        R, shape (3, 3), a rotation by |phi| about phi / |phi|.
    """
    theta = math.sqrt(float(phi @ phi))
    K = skew(phi)
    if theta < 1e-8:  # second-order series, exact to rounding below 1e-8 rad
        return _EYE3 + K + 0.5 * (K @ K)
    return _EYE3 + (math.sin(theta) / theta) * K + ((1.0 - math.cos(theta)) / theta**2) * (K @ K)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Rotation vector (log map) of a rotation matrix, the inverse of rotation_from_vector.

    Args:
        R: Rotation matrix, shape (3, 3).

    Returns:
        phi = theta u, shape (3,) [rad], theta in [0, pi].
    """
    vee = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    sine = math.sqrt(float(vee @ vee))
    cosine = 0.5 * (float(np.trace(R)) - 1.0)
    theta = math.atan2(sine, cosine)
    if sine < 1e-9:
        if cosine > 0.0:
            return vee  # theta ~ 0: phi ~ vee
        # theta ~ pi: the axis from the symmetric part, R + I = 2 u u^T
        column = np.argmax(np.diag(R))
        axis = (R[:, column] + _EYE3[:, column]) / math.sqrt(2.0 * (1.0 + R[column, column]))
        return theta * axis
    return (theta / sine) * vee
