"""The feedback mapping of paper T eqs. 21-24 as one generated call (docs/models.md#operator).

``make codegen`` exports the mapping for two fingertips and N = 2, 3 robots as the system
``feedback`` (modeling/team/feedback/mapping.py): ``n{N}_mapping`` (thimble frames given) and
``n{N}_mapping_default_frames`` (frames from the finger direction). Every setting of
:class:`~haptic_codegen.runtime.team.haptics.feedback_config.FeedbackMappingConfig` is a number of
its settings vector, so one compiled function serves every configuration.
:meth:`FeedbackMapping.update
<haptic_codegen.runtime.team.haptics.feedback_mapping.FeedbackMapping.update>`
calls :class:`GeneratedMapping` for two fingertips; the numpy path
(``FeedbackMapping.update_reference``) stays the reference (equal to 1e-12, tests).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from haptic_codegen.generated.native import feedback
from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    DomainError,
    InputShapeError,
)

__all__ = ["GeneratedMapping", "settings_vector"]

#: Largest |R^T R - I| entry of an accepted thimble frame (as the numpy path).
ROTATION_TOLERANCE = 1e-6
#: Smallest accepted |x_t before normalisation| / |along_finger| (as thimble_rotations).
ALONG_FINGER_MARGIN = 1e-6
_MAPPINGS: dict[tuple[int, bool], Callable[..., tuple[Any, ...]]] = {
    (2, False): feedback.n2_mapping, (2, True): feedback.n2_mapping_default_frames,
    (3, False): feedback.n3_mapping, (3, True): feedback.n3_mapping_default_frames}
_FINGERS = int(feedback.FINGERS[0])


def settings_vector(config: Any) -> np.ndarray:
    """The generated function's settings (``feedback.SETTING_NAMES``) of a mapping config.

    Args:
        config: A
            :class:`~haptic_codegen.runtime.team.haptics.feedback_config.FeedbackMappingConfig`.

    Returns:
        (13,) float64, in the order of ``feedback.SETTING_NAMES`` (units there).
    """
    codes = dict(zip(feedback.FEEDBACK_NAMES, feedback.FEEDBACK_CODES, strict=True))
    low, high = config.displacement_range_m
    values = {
        "feedback_code": codes[config.feedback_type.name],
        "literal_tilt": float(config.tilt_mapping.name == "LITERAL"),
        "include_external": float(config.include_external),
        "point_contacts": float(config.grasp_model == "force"),
        "wrenches_on_robot": float(config.wrenches_act_on == "robot"),
        "per_finger_share": float(config.internal_share.name == "PER_PAD"),
        "force_scale": config.force_scale,
        "compliance_m_per_n": config.compliance_m_per_n,
        "constant_cue_n": config.constant_cue_n,
        "binary_cue_n": config.binary_cue_n,
        "tilt_max_rad": config.tilt_max_rad,
        "displacement_min_m": low,
        "displacement_max_m": high,
    }
    return np.array([values[name] for name in feedback.SETTING_NAMES], dtype=np.float64)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class GeneratedMapping:
    """One configuration's generated mapping (module docstring).

    Args:
        config: The mapping's configuration (robots 2 or 3).
        command_type: The result class (``FeedbackCommand``), built from the outputs.
    """

    def __init__(self, config: Any, command_type: Callable[..., Any]) -> None:
        robots = config.robots
        self._given = _MAPPINGS[(robots, False)]
        self._default = _MAPPINGS[(robots, True)]
        self._identity = np.eye(6 * robots)
        self._along = np.asarray(config.along_finger, dtype=np.float64)
        self._settings = settings_vector(config)
        self._command = command_type

    def update(self, robot_wrenches: object, robot_positions: object, fingertips: object,
               rotations: object | None, inertia: object | None) -> Any | None:
        """The command of one tick, or None where the numpy path must answer.

        None for a number of fingertips other than two, for an along-finger direction
        within 1e-6 of a pad normal, and for finite inputs without a finite result
        (coincident fingertips, an inertia that is not positive definite): the numpy path
        then raises the typed error that names the cause. Shape and finiteness errors are
        raised here (typed, naming the argument).

        Raises:
            InputShapeError: a wrong shape.
            NonFiniteInputError: a non-finite entry.
            ArgumentRangeError: a given rotation that is not one.
        """
        if np.asarray(fingertips).shape != (_FINGERS, 3):
            return None
        weights = self._identity if inertia is None else inertia
        try:
            if rotations is None:
                outputs = self._default(robot_wrenches, robot_positions, fingertips,
                                        self._along, weights, self._settings)
            else:
                frames = np.asarray(rotations, dtype=np.float64)
                if frames.shape != (_FINGERS, 3, 3):
                    raise InputShapeError("FeedbackMapping.update", "rotations", frames.shape,
                                          (_FINGERS, 3, 3))
                outputs = self._given(robot_wrenches, robot_positions, fingertips,
                                      frames.reshape(3 * _FINGERS, 3), weights, self._settings)
        except DomainError:
            return None
        (cooperative, relative, relative_force, grip, magnitude, finger, in_frame, external,
         internal, poses, limited, angles, frames_used, deviation, determinant,
         margin) = outputs
        if margin <= ALONG_FINGER_MARGIN:
            return None  # along_finger (nearly) on a pad normal: the reference's error
        if rotations is not None and (deviation > ROTATION_TOLERANCE or determinant < 0.0):
            raise ArgumentRangeError("FeedbackMapping.update", "rotations", rotations,
                                     "proper rotation matrices (R^T R = I, det R = 1)")
        return self._command(
            _frozen(cooperative), _frozen(relative), _frozen(relative_force), grip,
            magnitude > 0.0, _frozen(finger), _frozen(in_frame), _frozen(external),
            _frozen(internal), _frozen(poses), _frozen(limited), _frozen(angles),
            _frozen(frames_used.reshape(_FINGERS, 3, 3)))
