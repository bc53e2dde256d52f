"""Registration of the fingertip thimble's kinematics in the codegen choke point.

See docs/models.md#operator.
"""

from __future__ import annotations

from functools import partial

from haptic_codegen.modeling.registry import Port, SystemExport, exported, register_system
from haptic_codegen.modeling.team.thimble.kinematics import (
    DISPLACEMENT_RANGE,
    NEWTON_STEPS,
    PARAMETER_NAMES,
    POSE_NAMES,
    TILT_MAX,
    ThimbleGeometry,
    build_thimble,
)

__all__ = ["thimble_export"]

_POSE = Port("pose", (3,), "rad | rad | m",
             "platform pose (roll, pitch, displacement along the pad normal z), base frame")
_GEOMETRY = Port("p", (len(PARAMETER_NAMES),), "m",
                 "geometry (r_base, r_platform, h0), order of PARAMETER_NAMES",
                 kind="parameters")
_LENGTHS = Port("lengths", (3,), "m", "cable lengths l_1, l_2, l_3 (cables at 90, 210, 330 deg)")
_FORWARD_HINT = (
    "a cable has zero length (platform attachment on its base exit); keep the displacement in "
    "[0, 8] mm and the lengths in p positive"
)
_INVERSE_HINT = (
    "Newton met a singular cable Jacobian or diverged; the lengths must come from a pose within "
    "30 deg tilt and the displacement range; start from the previous pose (or rest, zeros) "
    "and check the residual output"
)


@register_system("thimble")
def thimble_export() -> SystemExport:
    """The thimble's functions: cable lengths, their Jacobian, the Newton inverse."""
    model = build_thimble()

    export = partial(exported, "thimble")

    configuration = ((_POSE, model.pose), (_GEOMETRY, model.geometry))
    functions = (
        export("cable_lengths", "Cable lengths of a platform pose.",
               "docs/models.md#operator: l_i = |b_i - (R_y(pitch) R_x(roll) q_i + [0, 0, h0 - "
               "displacement])|",
               configuration, ((_LENGTHS, model.cable_lengths),), _FORWARD_HINT),
        export("cable_jacobian", "Jacobian dl/dpose of the cable lengths.",
               "docs/models.md#operator, derivative of cable_lengths", configuration,
               ((Port("cable_jacobian", (3, 3), "m/rad | m/rad | 1",
                      "dl_i/d(roll, pitch, displacement)"), model.cable_jacobian),),
               _FORWARD_HINT),
        export("inverse_kinematics", f"Platform pose of given cable lengths ({NEWTON_STEPS} "
               "Newton steps).",
               f"docs/models.md#operator: {NEWTON_STEPS} unrolled steps x <- x - J(x)^-1 (l(x) - "
               "l*)",
               ((_LENGTHS, model.lengths),
                (Port("initial_pose", (3,), "rad | rad | m",
                      "Newton's start: the previous pose, or zeros (rest)"), model.initial_pose),
                (_GEOMETRY, model.geometry)),
               ((_POSE, model.inverse_pose),
                (Port("residual", (3,), "m", "l(pose) - lengths after the last step"),
                 model.inverse_residual)), _INVERSE_HINT),
    )
    constants: dict[str, tuple[str, ...] | tuple[float, ...]] = {
        "PARAMETER_NAMES": PARAMETER_NAMES,
        "DEFAULT_PARAMETERS": tuple(ThimbleGeometry().as_vector().tolist()),
        "POSE_NAMES": POSE_NAMES,
        "TILT_MAX": (TILT_MAX,),
        "DISPLACEMENT_RANGE": DISPLACEMENT_RANGE,
    }
    return SystemExport(
        name="thimble",
        summary="Generated fingertip-thimble kinematics (docs/models.md#operator): cable lengths "
                "and inverse.",
        functions=functions,
        constants=constants,
    )
