"""The platform pose of the wearable thimble: its push direction and the device's range.

See docs/models.md#operator.

Frames. The kinematics (``haptic_codegen.generated.native.thimble``,
:mod:`haptic_codegen.modeling.team.thimble.kinematics`) use the base frame {b}: z from the base
(nail side) through the finger towards the platform, x along the finger; pose x = (roll, pitch,
displacement), platform orientation R = R_y(pitch) R_x(roll), displacement > 0 pulls the
platform into the pad. Forces are given in the thimble frame {t} of docs/models.md#allocator
(at the FSR, point H of paper T Fig. 6), z pushing INTO the pad: {t} is {b} turned by pi
about x (x_t = x_b, y_t = -y_b, z_t = -z_b). The platform pushes the pad along -R z_b, in {t}

    u_t(roll, pitch) = (-sin(pitch) cos(roll), -sin(roll), cos(roll) cos(pitch)),

and its tilt from z_t is acos(cos(roll) cos(pitch)) (:data:`TILT_MAX` = 30 deg).
"""

from __future__ import annotations

import math

import numpy as np

from haptic_codegen.generated.native import thimble

__all__ = [
    "DISPLACEMENT_RANGE",
    "TILT_MAX",
    "platform_push_direction",
    "pose_from_push_direction",
    "saturate_pose",
]

#: Largest platform tilt [rad] (30 deg, docs/models.md#operator;
#: ``haptic_codegen.generated.native.thimble.TILT_MAX``).
TILT_MAX: float = float(thimble.TILT_MAX[0])
#: Displacement range [m] (0 to 8 mm,
#: ``haptic_codegen.generated.native.thimble.DISPLACEMENT_RANGE``).
DISPLACEMENT_RANGE: tuple[float, float] = (float(thimble.DISPLACEMENT_RANGE[0]),
                                           float(thimble.DISPLACEMENT_RANGE[1]))


def platform_push_direction(roll: float, pitch: float) -> np.ndarray:
    """Unit direction u_t in which the tilted platform pushes the pad, thimble frame {t}.

    u_t = (-sin(pitch) cos(roll), -sin(roll), cos(roll) cos(pitch)) (module docstring).

    Args:
        roll: Platform roll about x_b [rad].
        pitch: Platform pitch about y_b [rad].

    Returns:
        (3,) unit vector in {t}.
    """
    return np.array([-math.sin(pitch) * math.cos(roll), -math.sin(roll),
                     math.cos(roll) * math.cos(pitch)])


def pose_from_push_direction(direction: np.ndarray) -> tuple[float, float]:
    """(roll, pitch) [rad] whose push direction u_t is ``direction`` (the inverse of the above).

    roll = asin(-u_y), pitch = atan2(-u_x, u_z) for the normalised u; exact for any unit u
    with u_z > 0 (tilt < 90 deg).

    Args:
        direction: (3,) non-zero vector in {t} (normalised here).

    Returns:
        (roll, pitch) [rad].
    """
    u = np.asarray(direction, dtype=np.float64)
    u = u / float(np.linalg.norm(u))
    return math.asin(max(-1.0, min(1.0, -float(u[1])))), math.atan2(-float(u[0]), float(u[2]))


def saturate_pose(pose: np.ndarray, tilt_max: float = TILT_MAX,
                  displacement_range: tuple[float, float] = DISPLACEMENT_RANGE
                  ) -> tuple[np.ndarray, bool]:
    """Saturate a platform pose to the device's range, keeping the tilt's azimuth.

    A tilt beyond ``tilt_max`` is brought back to it along the same push-direction azimuth
    (u_t is rotated towards z_t); the displacement is clipped to ``displacement_range``.

    Args:
        pose: (3,) (roll [rad], pitch [rad], displacement [m]).
        tilt_max: Largest tilt [rad].
        displacement_range: (min, max) displacement [m].

    Returns:
        The saturated pose (3,) and whether anything was changed.
    """
    roll, pitch, displacement = (float(v) for v in pose)
    saturated = False
    direction = platform_push_direction(roll, pitch)
    tilt = math.acos(max(-1.0, min(1.0, float(direction[2]))))
    if tilt > tilt_max * (1.0 + 1e-12):
        shear = math.hypot(direction[0], direction[1])
        if shear > 0.0:  # else a flipped platform (tilt 180 deg): back to untilted
            direction = np.array([direction[0] / shear * math.sin(tilt_max),
                                  direction[1] / shear * math.sin(tilt_max),
                                  math.cos(tilt_max)])
        roll, pitch = pose_from_push_direction(direction if shear > 0.0 else np.eye(3)[2])
        saturated = True
    low, high = displacement_range
    if not low <= displacement <= high:
        displacement = min(max(displacement, low), high)
        saturated = True
    return np.array([roll, pitch, displacement]), saturated
