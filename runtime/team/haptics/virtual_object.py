"""The virtual object of the command mapping: its geometry from the tracked points.

See docs/models.md#operator.

The operator "grasps" a virtual object (paper T section IV-A, Fig. 3): the minimum enclosing
sphere of the tracked fingertips p_i^h, centre c_vo, radius r_vo
(:func:`minimum_enclosing_sphere`). Its angular velocity is the least-squares rigid rotation
rate of the fingertip configuration (:func:`configuration_angular_velocity`); the twist of an
object rigidly held by the hand is paper T eq. 17 (:func:`virtual_object_twist`). The robots'
outward contact normals n_i (:func:`normals_from_positions`) give the relative directions
J_r,t n of paper T eq. 20 (:func:`relative_translation_directions`).
"""

from __future__ import annotations

import math

import numpy as np

from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    InputShapeError,
    NonFiniteInputError,
)

__all__ = [
    "configuration_angular_velocity",
    "minimum_enclosing_sphere",
    "normals_from_positions",
    "point_array",
    "relative_translation_directions",
    "virtual_object_twist",
]


def point_array(function: str, argument: str, value: object, rows: int | None = None
            ) -> np.ndarray:
    """``value`` as a finite (n, 3) float64 array (n = ``rows`` if given, else n >= 1).

    Raises:
        InputShapeError: not (n, 3), or not ``rows`` rows.
        NonFiniteInputError: a NaN or inf entry (named ``function``'s ``argument``).
    """
    expected = (rows if rows is not None else 1, 3)
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputShapeError(function, argument, (), expected) from error
    if array.ndim != 2 or array.shape[1] != 3 or array.shape[0] < 1 or (
            rows is not None and array.shape[0] != rows):
        raise InputShapeError(function, argument, array.shape, expected)
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array)
    return array


def _sphere_through(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Smallest sphere with the <= 4 ``points`` on its boundary (centre in their affine hull).

    The centre c = p_0 + A^T lam solves 2 (p_i - p_0) . (c - p_0) = |p_i - p_0|^2, i.e.
    (A A^T) lam = |a_i|^2 / 2 with the rows a_i = p_i - p_0; a degenerate set (duplicates,
    collinear triple) takes the least-squares lam, and the radius is the largest distance so
    that every point is enclosed.
    """
    origin = points[0]
    if len(points) == 1:
        return origin.copy(), 0.0
    rows = points[1:] - origin
    weights = np.linalg.lstsq(rows @ rows.T, 0.5 * np.einsum("ij,ij->i", rows, rows),
                              rcond=None)[0]
    centre = origin + weights @ rows
    return centre, float(np.max(np.linalg.norm(points - centre, axis=1)))


def minimum_enclosing_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimum enclosing sphere of n points: the virtual object of paper T (Fig. 3; docs/models.md).

    Welzl's algorithm in its incremental (move-through) form: the sphere of the first i
    points is grown by forcing each outside point onto the boundary, with up to 4 boundary
    points in 3-D. Exact (to rounding) for any n >= 1, including coplanar, collinear and
    repeated points; for two points it is the midpoint and half the distance.

    Args:
        points: (n, 3) positions [m], n >= 1.

    Returns:
        centre (3,) [m] and radius [m].

    Raises:
        InputShapeError: ``points`` not of shape (n, 3) with n >= 1.
        NonFiniteInputError: ``points`` holds NaN or inf.

    References:
        E. Welzl, "Smallest enclosing disks (balls and ellipsoids)", LNCS 555, 1991.
    """
    cloud = point_array("minimum_enclosing_sphere", "points", points)
    if len(cloud) == 2:  # the thumb-index grasp of every tick: the closed form, 10x faster
        difference = cloud[1] - cloud[0]
        return cloud[0] + 0.5 * difference, 0.5 * math.sqrt(float(difference @ difference))
    scale = float(np.max(np.abs(cloud - cloud[0]))) if len(cloud) > 1 else 0.0
    slack = 1e-12 * scale + 1e-300  # [m] containment tolerance (rounding of the centre)

    def outside(index: int, centre: np.ndarray, radius: float) -> bool:
        return float(np.linalg.norm(cloud[index] - centre)) > radius + slack

    centre, radius = cloud[0].copy(), 0.0
    for i in range(1, len(cloud)):
        if not outside(i, centre, radius):
            continue
        centre, radius = cloud[i].copy(), 0.0
        for j in range(i):
            if not outside(j, centre, radius):
                continue
            centre, radius = _sphere_through(cloud[[i, j]])
            for k in range(j):
                if not outside(k, centre, radius):
                    continue
                centre, radius = _sphere_through(cloud[[i, j, k]])
                for m in range(k):
                    if outside(m, centre, radius):
                        centre, radius = _sphere_through(cloud[[i, j, k, m]])
    return centre, radius


def configuration_angular_velocity(positions: np.ndarray, velocities: np.ndarray,
                                   min_spread_m: float = 0.0) -> np.ndarray:
    """Least-squares angular velocity of a point set (see the module docstring).

    omega = (sum_i S(r_i)^T S(r_i))^+ sum_i r_i x rdot_i, r_i = p_i - pbar about the
    centroid; the pseudo-inverse (relative cut-off 1e-9) leaves out the unobservable
    rotation about the line of collinear points.

    Args:
        positions: (n, 3) positions p_i [m], n >= 1.
        velocities: (n, 3) velocities pdot_i [m/s].
        min_spread_m: Below this largest distance from the centroid [m] the rotation is
            ill-conditioned and zero is returned.

    Returns:
        omega (3,) [rad/s], world components.

    Raises:
        InputShapeError: shapes differ or are not (n, 3).
        NonFiniteInputError: a non-finite entry.
    """
    points = point_array("configuration_angular_velocity", "positions", positions)
    rates = point_array("configuration_angular_velocity", "velocities", velocities, len(points))
    offsets = points - points.mean(axis=0)
    spread = float(np.max(np.linalg.norm(offsets, axis=1)))
    if spread <= min_spread_m or spread == 0.0:
        return np.zeros(3)
    relative = rates - rates.mean(axis=0)
    tensor = np.sum(offsets * offsets) * np.eye(3) - offsets.T @ offsets
    moment = np.cross(offsets, relative).sum(axis=0)
    result: np.ndarray = np.linalg.pinv(tensor, rcond=1e-9, hermitian=True) @ moment
    return result


def virtual_object_twist(hand_twist: np.ndarray, offset_to_object: np.ndarray) -> np.ndarray:
    """Twist of the virtual object rigidly attached to the hand (paper T eq. 17, corrected).

    v_vo = [I S^T(r_h,vo); 0 I] v_b, i.e. pdot_vo = pdot_b + omega_b x r_h,vo
    (docs/conventions.md#team: the
    paper prints S(r_h,vo), which has the wrong sign), with q_vo constant in the hand (paper T eq.
    16).

    Args:
        hand_twist: v_b = [pdot_b; omega_b] (6,), world components [m/s; rad/s].
        offset_to_object: r_h,vo = p_vo - p_b (3,), world components [m].

    Returns:
        v_vo (6,) [m/s; rad/s], world components.

    Raises:
        InputShapeError: a wrong shape.
        NonFiniteInputError: a non-finite entry.
    """
    twist = np.array(hand_twist, dtype=np.float64)
    offset = np.array(offset_to_object, dtype=np.float64)
    for name, array, shape in (("hand_twist", twist, (6,)), ("offset_to_object", offset, (3,))):
        if array.shape != shape:
            raise InputShapeError("virtual_object_twist", name, array.shape, shape)
        if not np.all(np.isfinite(array)):
            raise NonFiniteInputError("virtual_object_twist", name, array)
    return np.concatenate([twist[:3] + np.cross(twist[3:], offset), twist[3:]])


def normals_from_positions(robot_positions: np.ndarray) -> np.ndarray:
    """Outward contact normals estimated as n_i = (p_i - pbar) / |p_i - pbar|.

    A stand-in for the known surface normals of paper T eq. 20 when the object is not modelled:
    exact for two robots on opposite faces of a box, both facing its centre.

    Args:
        robot_positions: (N, 3) end-effector positions p_i, world [m], N >= 2.

    Returns:
        (N, 3) unit vectors, world components.

    Raises:
        InputShapeError: not (N, 3) with N >= 2.
        NonFiniteInputError: a non-finite entry.
        ArgumentRangeError: a robot at the centroid (no direction).
    """
    points = point_array("normals_from_positions", "robot_positions", robot_positions)
    if len(points) < 2:
        raise InputShapeError("normals_from_positions", "robot_positions", points.shape, (2, 3))
    offsets = points - points.mean(axis=0)
    lengths = np.linalg.norm(offsets, axis=1)
    if np.min(lengths) <= 1e-9 * max(float(np.max(lengths)), 1e-300):
        raise ArgumentRangeError("normals_from_positions", "robot_positions", points,
                                 "no robot at the centroid of the team")
    result: np.ndarray = offsets / lengths[:, None]
    return result


def relative_translation_directions(normals: np.ndarray) -> np.ndarray:
    """J_r,t n of paper T eq. 20: per consecutive pair (i, i+1), n_i - n_{i+1}, stacked (3(N-1),).

    Args:
        normals: (N, 3) unit outward contact normals n_i, world components, N >= 2.

    Returns:
        (3(N-1),) [1], world components.
    """
    return (normals[:-1] - normals[1:]).ravel()
