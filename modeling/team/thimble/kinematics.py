"""Kinematics of the wearable 3-DoF fingertip thimble (docs/models.md#operator; Fig. 6 of paper T).

A rigid body on the nail side (the *base*) houses three servos whose cables pull a platform
against the finger pad. The platform's pose is x = (roll, pitch, displacement):

* base frame {b}: origin at the centre of the cable exits, z along the finger-pad normal
  from the base through the finger towards the platform, x along the finger, y completing a
  right-handed frame;
* cable i leaves the base at b_i = r_base [cos a_i, sin a_i, 0] and is attached to the
  platform at r_platform [cos a_i, sin a_i, 0] in platform coordinates, a_i = 90, 210, 330 deg;
* the platform centre is at [0, 0, h0 - displacement]: displacement > 0 pulls the platform
  towards the base, i.e. into the finger pad; its orientation is R = R_y(pitch) R_x(roll)
  (Z-Y-X angles with zero yaw; the cables cannot yaw the platform);
* cable length l_i = |b_i - (R q_i + [0, 0, h0 - displacement])| (docs/models.md#operator).

The inverse map (lengths -> pose) has no closed form; it is exported as a fixed number of
unrolled Newton steps from a given initial pose (the previous pose in a control loop, or rest),
so that it is a straight-line generated function with a convergence residual.

Geometry: paper T gives no dimensions of the device ([31] of the paper). The defaults
below (r_base 12 mm, r_platform 10 mm, h0 20 mm) are ASSUMPTIONS sized like a fingertip; the
generated functions take the geometry as a (3,) parameter vector so that a user can
substitute the measured values.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError, ParameterError

__all__ = [
    "ATTACHMENT_ANGLES",
    "DISPLACEMENT_RANGE",
    "NEWTON_STEPS",
    "PARAMETER_NAMES",
    "POSE_NAMES",
    "TILT_MAX",
    "ThimbleGeometry",
    "ThimbleSymbols",
    "build_thimble",
    "cable_lengths",
    "newton_inverse",
    "platform_rotation",
    "tilt_angle",
]

#: Angles a_i of the cable attachment points about z, on base and platform [rad]
#: (docs/models.md#operator).
ATTACHMENT_ANGLES: tuple[float, ...] = tuple(math.radians(a) for a in (90.0, 210.0, 330.0))

TILT_MAX: float = math.radians(30.0)
"""Largest tilt of the platform normal from z, acos(cos(roll) cos(pitch)) [rad].

About 30 deg (docs/models.md#operator: "up to ~30 deg tilt"); the QP allocator's
friction-cone-like bound
|F_x|, |F_y| <= tan(TILT_MAX) F_z uses it (docs/models.md#allocator). The Newton inverse is tested
within it.
"""

#: Displacement range of the platform along z [m]: from rest (0) to 8 mm into the pad.
#: ASSUMPTION (the paper gives no stroke); with the default geometry the attachment points
#: stay >= 7 mm from the base plane over the whole range and +-TILT_MAX.
DISPLACEMENT_RANGE: tuple[float, float] = (0.0, 0.008)

#: Unrolled Newton steps of the exported inverse; from rest they reach rounding level
#: (residual < 1e-15 m) everywhere within TILT_MAX and DISPLACEMENT_RANGE.
NEWTON_STEPS: int = 8

#: Names of the pose entries, in order; units rad, rad, m.
POSE_NAMES: tuple[str, ...] = ("roll", "pitch", "displacement")

#: Names of the geometry vector's entries, in order (all in m).
PARAMETER_NAMES: tuple[str, ...] = ("r_base", "r_platform", "h0")


@dataclass(frozen=True)
class ThimbleGeometry:
    """Geometry of the thimble's cable platform, SI units.

    The defaults are assumptions (paper T gives no dimensions), see the module docstring.
    """

    r_base: float = 0.012  # [m] radius of the cable exits on the base (assumed)
    r_platform: float = 0.010  # [m] radius of the cable attachments on the platform (assumed)
    h0: float = 0.020  # [m] base-platform distance at rest, displacement 0 (assumed)

    def __post_init__(self) -> None:
        """Reject non-finite or non-positive lengths, naming the field."""
        for name, value in zip(PARAMETER_NAMES, astuple(self), strict=True):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite length > 0 in metres")

    def as_vector(self) -> np.ndarray:
        """The geometry vector p, (3,) [m], order of :data:`PARAMETER_NAMES`."""
        return np.array(astuple(self), dtype=np.float64)

    @classmethod
    def from_vector(cls, vector: np.ndarray) -> ThimbleGeometry:
        """Geometry from a (3,) vector [m] in the order of :data:`PARAMETER_NAMES`.

        Raises:
            ParameterError: the vector does not have shape (3,).
        """
        array = np.asarray(vector, dtype=np.float64)
        if array.shape != (len(PARAMETER_NAMES),):
            raise ParameterError("ThimbleGeometry.from_vector", "vector", array.shape,
                                 (len(PARAMETER_NAMES),))
        return cls(*(float(value) for value in array))


def platform_rotation(roll: ca.SX, pitch: ca.SX) -> ca.SX:
    """Orientation of the platform in the base frame, R = R_y(pitch) R_x(roll).

    Args:
        roll: Rotation about x [rad], SX scalar.
        pitch: Rotation about y [rad], SX scalar.

    Returns:
        R, SX (3, 3).
    """
    cr, sr, cp, sp = ca.cos(roll), ca.sin(roll), ca.cos(pitch), ca.sin(pitch)
    about_x = ca.vertcat(ca.horzcat(1.0, 0.0, 0.0), ca.horzcat(0.0, cr, -sr),
                         ca.horzcat(0.0, sr, cr))
    about_y = ca.vertcat(ca.horzcat(cp, 0.0, sp), ca.horzcat(0.0, 1.0, 0.0),
                         ca.horzcat(-sp, 0.0, cp))
    return ca.mtimes(about_y, about_x)


def tilt_angle(roll: float, pitch: float) -> float:
    """Tilt of the platform normal from z, acos(cos(roll) cos(pitch)) [rad]."""
    return math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))


def cable_lengths(pose: ca.SX, geometry: ca.SX) -> ca.SX:
    """Cable lengths of a platform pose (docs/models.md#operator).

    l_i = |b_i - (R(roll, pitch) q_i + [0, 0, h0 - displacement])|.

    Args:
        pose: x = (roll [rad], pitch [rad], displacement [m]), SX (3, 1).
        geometry: (r_base, r_platform, h0), SX (3, 1) [m].

    Returns:
        l = (l_1, l_2, l_3), SX (3, 1) [m], cables at 90, 210, 330 deg.
    """
    r_base, r_platform, h0 = geometry[0], geometry[1], geometry[2]
    rotation = platform_rotation(pose[0], pose[1])
    centre = ca.vertcat(0.0, 0.0, h0 - pose[2])
    lengths = []
    for angle in ATTACHMENT_ANGLES:
        direction = ca.DM([math.cos(angle), math.sin(angle), 0.0])
        cable = r_base * direction - (r_platform * ca.mtimes(rotation, direction) + centre)
        lengths.append(ca.norm_2(cable))
    return ca.vertcat(*lengths)


def newton_inverse(
    lengths: ca.SX, initial_pose: ca.SX, geometry: ca.SX, steps: int = NEWTON_STEPS
) -> tuple[ca.SX, ca.SX]:
    """Pose of given cable lengths by ``steps`` unrolled Newton steps.

    x_{k+1} = x_k - J(x_k)^-1 (l(x_k) - l*), J = dl/dx, from x_0 = ``initial_pose``.

    Args:
        lengths: Target lengths l*, SX (3, 1) [m].
        initial_pose: x_0 = (roll, pitch, displacement), SX (3, 1) [rad, rad, m].
        geometry: (r_base, r_platform, h0), SX (3, 1) [m].
        steps: Number of Newton steps (>= 1).

    Returns:
        The pose x_steps, SX (3, 1), and the residual l(x_steps) - l*, SX (3, 1) [m].

    Raises:
        ConfigurationError: ``steps`` < 1.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ConfigurationError("steps", steps, "an integer >= 1")
    pose, parameters = ca.SX.sym("pose", 3), ca.SX.sym("p", 3)
    model = cable_lengths(pose, parameters)
    # a Function called on SX arguments is inlined: each step is a copy of l(x) and dl/dx
    forward = ca.Function("thimble_forward", [pose, parameters],
                          [model, ca.jacobian(model, pose)])
    estimate = initial_pose
    for _ in range(steps):
        current, jacobian = forward(estimate, geometry)
        estimate = estimate - ca.solve(jacobian, current - lengths)  # 3 x 3 solve
    residual = forward(estimate, geometry)[0] - lengths
    return estimate, residual


@dataclass(frozen=True)
class ThimbleSymbols:
    """The thimble's symbolic inputs and derived quantities.

    Attributes:
        pose: x = (roll, pitch, displacement), SX (3, 1) [rad, rad, m].
        lengths: Target cable lengths l*, SX (3, 1) [m] (input of the inverse).
        initial_pose: Newton's x_0, SX (3, 1) [rad, rad, m].
        geometry: (r_base, r_platform, h0), SX (3, 1) [m].
        cable_lengths: l(x), SX (3, 1) [m].
        cable_jacobian: dl/dx, SX (3, 3) [m/rad | m/rad | 1].
        inverse_pose: Newton's x after :data:`NEWTON_STEPS` steps, SX (3, 1).
        inverse_residual: l(inverse_pose) - l*, SX (3, 1) [m].
    """

    pose: ca.SX
    lengths: ca.SX
    initial_pose: ca.SX
    geometry: ca.SX
    cable_lengths: ca.SX
    cable_jacobian: ca.SX
    inverse_pose: ca.SX
    inverse_residual: ca.SX


def build_thimble(steps: int = NEWTON_STEPS) -> ThimbleSymbols:
    """Derive the thimble's kinematics symbolically (docs/models.md#operator).

    Args:
        steps: Unrolled Newton steps of the inverse.

    Returns:
        The symbols and expressions; see :class:`ThimbleSymbols`.
    """
    pose = ca.SX.sym("pose", 3)
    lengths = ca.SX.sym("lengths", 3)
    initial_pose = ca.SX.sym("initial_pose", 3)
    geometry = ca.SX.sym("p", len(PARAMETER_NAMES))
    forward = cable_lengths(pose, geometry)
    inverse_pose, residual = newton_inverse(lengths, initial_pose, geometry, steps)
    return ThimbleSymbols(
        pose=pose,
        lengths=lengths,
        initial_pose=initial_pose,
        geometry=geometry,
        cable_lengths=forward,
        cable_jacobian=ca.jacobian(forward, pose),
        inverse_pose=inverse_pose,
        inverse_residual=residual,
    )
