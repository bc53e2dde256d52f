"""Registration of the feedback mapping (paper T eqs. 21-24) in the codegen choke point.

See docs/models.md#operator and :mod:`haptic_codegen.modeling.team.feedback.mapping`. Four
functions: ``n{N}_mapping`` (thimble frames given) and ``n{N}_mapping_default_frames`` (frames built
from the finger direction) for N = 2 and 3 robots, two fingertips each.
"""

from __future__ import annotations

from haptic_codegen.modeling.registry import Port, SystemExport, exported, register_system
from haptic_codegen.modeling.team.feedback.mapping import (
    FEEDBACK_CODES,
    FINGERS,
    SETTING_NAMES,
    build_feedback,
)

__all__ = ["ROBOT_COUNTS", "feedback_export"]

#: Robot counts of the exported variants.
ROBOT_COUNTS = (2, 3)
_REFERENCE = ("paper T eqs. 14 and 21-24 (docs/models.md#operator; eq. 22 with s_h, eq. 23's "
              "share and eq. 24's tilt as in docs/deviations.md)")
_HINT = ("the inertia must be symmetric positive definite, the two fingertips distinct and, for "
         "the default frames, along_finger not along the line between the fingertips")


def _ports(robots: int, default_frames: bool) -> tuple[tuple[Port, ...], tuple[Port, ...]]:
    n, m = robots, FINGERS
    frames = (Port("along_finger", (3,), "1", "world direction the fingers point along (x_t)")
              if default_frames else
              Port("rotations", (3 * m, 3), "1", "thimble frames: rows 3i..3i+2 = R_i, world <- "
                   "{t_i} (columns x_t, y_t, z_t)"))
    inputs = (
        Port("robot_wrenches", (6 * n,), "N | N m",
             "stacked wrenches h = [f_1; t_1; ...] about each end effector, world"),
        Port("robot_positions", (n, 3), "m", "end-effector positions p_i, world"),
        Port("fingertips", (m, 3), "m", "fingertip positions p_i^h, world"),
        frames,
        Port("inertia", (6 * n, 6 * n), "kg | kg m | kg m^2",
             "team inertia M of the projection (identity: unweighted), SPD"),
        Port("settings", (len(SETTING_NAMES),), "1 | m/N | N | rad | m",
             "mapping settings, order of SETTING_NAMES", kind="parameters"),
    )
    outputs = (
        Port("cooperative_wrench", (6,), "N | N m", "h_c about the robots' centroid, world"),
        Port("relative_wrench", (6 * (n - 1),), "N | N m", "h_r of the consecutive pairs, world"),
        Port("relative_force", (3,), "N", "f_r, the relative force of largest norm, world"),
        Port("grip_force", (), "N", "|f_r|"),
        Port("internal_magnitude", (), "N", "paper T eq. 23's force on each finger"),
        Port("finger_forces", (m, 3), "N", "force on each finger, world"),
        Port("thimble_forces", (m, 3), "N", "the same in each thimble frame (the allocator's F*)"),
        Port("external_forces", (m, 3), "N", "paper T eq. 22 part, thimble frames"),
        Port("internal_forces", (m, 3), "N", "paper T eq. 23 part, thimble frames"),
        Port("platform_poses", (m, 3), "rad | rad | m", "(roll, pitch, displacement) per thimble"),
        Port("tilt_limited", (m,), "1", "1 where the default tilt saturated tilt or stroke"),
        Port("paper_angles", (m, 2), "rad", "paper T eq. 24's (alpha, beta) as printed"),
        Port("thimble_frames", (3 * m, 3), "1", "the frames used: rows 3i..3i+2 = R_i"),
        Port("frame_deviation", (), "1", "max |R_i^T R_i - I| (a rotation: ~1e-16)"),
        Port("frame_determinant", (), "1", "min det R_i (a rotation: 1)"),
        Port("frame_margin", (), "1", "default frames: min |along - (along . z_t) z_t| / |along| "
             "(near 0: along_finger on a pad normal); 1 for given frames"),
    )
    return inputs, outputs


@register_system("feedback")
def feedback_export() -> SystemExport:
    """The feedback mapping for N = 2, 3 robots, frames given or default."""
    functions = []
    for robots in ROBOT_COUNTS:
        for default_frames in (False, True):
            graph = build_feedback(robots, default_frames)
            inputs, outputs = _ports(robots, default_frames)
            name = f"n{robots}_mapping" + ("_default_frames" if default_frames else "")
            functions.append(exported(
                "feedback", name,
                f"Feedback mapping of {robots} robots' wrenches to two thimbles"
                + (" (default thimble frames)." if default_frames else "."),
                _REFERENCE,
                tuple((port, graph.inputs[port.name]) for port in inputs),
                tuple((port, graph.outputs[port.name]) for port in outputs), _HINT))
    constants: dict[str, tuple[str, ...] | tuple[float, ...]] = {
        "SETTING_NAMES": SETTING_NAMES,
        "FEEDBACK_NAMES": tuple(FEEDBACK_CODES),
        "FEEDBACK_CODES": tuple(FEEDBACK_CODES.values()),
        "ROBOT_COUNTS": tuple(float(n) for n in ROBOT_COUNTS),
        "FINGERS": (float(FINGERS),),
    }
    return SystemExport(
        name="feedback",
        summary="Generated feedback mapping of paper T eqs. 21-24 (docs/models.md#operator): "
                "robot wrenches to thimble forces and platform poses.",
        functions=tuple(functions),
        constants=constants,
    )
