"""The KUKA LWR 4+: DH table, limits and documented default inertial parameters.

See docs/models.md#arms.

The DH table and the joint and torque limits are the manufacturer's (docs/models.md#arms). The
identified inertial parameters are not public in full, so the defaults are ASSUMPTIONS, built
by :func:`assumed_inertial_parameters` from the link masses of docs/models.md#arms:

* masses [4, 4, 3, 2.7, 1.7, 1.8, 0.3] kg (docs/models.md#arms);
* each link is a solid cylinder on the segment that the DH table gives it: the segment from
  the origin of frame i-1 to that of frame i when it is not empty (links 1, 3, 5, 7), else the
  segment from frame i to frame i+1 (links 2, 4, 6, whose own DH segment is empty);
* the centre of mass at the middle of that segment; the radius 0.06 m (0.04 m for link 7);
  the length that of the segment.

A user with identified parameters passes their (70,) vector to the ``*_parametric``
generated functions, or edits :data:`DEFAULT_INERTIAL_PARAMETERS` and runs ``make codegen``.
"""

from __future__ import annotations

import numpy as np

from haptic_codegen.modeling.mechanics.serial_arm import INERTIAL_FIELDS, DenavitHartenberg

__all__ = [
    "DEFAULT_INERTIAL_PARAMETERS",
    "DH",
    "INERTIAL_PARAMETER_NAMES",
    "LINK_MASSES",
    "POSITION_LIMITS",
    "TORQUE_LIMITS",
    "assumed_inertial_parameters",
]

_HALF_PI = np.pi / 2
DH = DenavitHartenberg(
    a=(0.0,) * 7,
    d=(0.3105, 0.0, 0.40, 0.0, 0.39, 0.0, 0.078),
    alpha=(_HALF_PI, -_HALF_PI, -_HALF_PI, _HALF_PI, _HALF_PI, -_HALF_PI, 0.0),
)
#: Joint position limits, symmetric, (7,) [rad]: +-170, 120, 170, 120, 170, 120, 170 deg.
POSITION_LIMITS = tuple(float(np.deg2rad(v)) for v in (170, 120, 170, 120, 170, 120, 170))
#: Joint torque limits, symmetric, (7,) [N m].
TORQUE_LIMITS = (176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0)
#: Link masses, (7,) [kg] (docs/models.md#arms).
LINK_MASSES = (4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3)
_RADII = (0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.04)  # [m], assumption
_MIN_LENGTH = 0.1  # [m], cylinder length used when the segment is shorter (assumption)

INERTIAL_PARAMETER_NAMES: tuple[str, ...] = tuple(
    f"{field}{link}" for link in range(1, 8) for field in INERTIAL_FIELDS
)


def _previous_origin_in_frame(dh: DenavitHartenberg, i: int) -> np.ndarray:
    """Origin of frame i-1 in frame i: (-a, -d sin(alpha), -d cos(alpha)) [m]."""
    return np.array([-dh.a[i], -dh.d[i] * np.sin(dh.alpha[i]), -dh.d[i] * np.cos(dh.alpha[i])])


def assumed_inertial_parameters(
    dh: DenavitHartenberg = DH,
    masses: tuple[float, ...] = LINK_MASSES,
    radii: tuple[float, ...] = _RADII,
) -> np.ndarray:
    """Cylinder-model inertial parameters (the module docstring's assumptions).

    Args:
        dh: DH table.
        masses: Link masses, (n,) [kg].
        radii: Cylinder radii, (n,) [m].

    Returns:
        (10 n,) vector, order of INERTIAL_FIELDS per link.
    """
    rows = []
    for i in range(dh.dof):
        segment = _previous_origin_in_frame(dh, i)
        if np.linalg.norm(segment) < 1e-12 and i + 1 < dh.dof:
            segment = np.array([dh.a[i + 1], 0.0, dh.d[i + 1]])  # frame i+1 at q_{i+1} = 0
        length = max(float(np.linalg.norm(segment)), _MIN_LENGTH)
        axis = segment / np.linalg.norm(segment)
        mass, radius = masses[i], radii[i]
        axial = 0.5 * mass * radius**2
        transverse = mass * (3 * radius**2 + length**2) / 12.0
        tensor = transverse * (np.eye(3) - np.outer(axis, axis)) + axial * np.outer(axis, axis)
        tensor[np.abs(tensor) < 1e-15] = 0.0
        centre = 0.5 * segment
        rows.append([mass, *centre, tensor[0, 0], tensor[0, 1], tensor[0, 2], tensor[1, 1],
                     tensor[1, 2], tensor[2, 2]])
    return np.array(rows, dtype=np.float64).ravel()


DEFAULT_INERTIAL_PARAMETERS: np.ndarray = assumed_inertial_parameters()
DEFAULT_INERTIAL_PARAMETERS.setflags(write=False)
