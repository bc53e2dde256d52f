"""The feedback mapping's choices and its command (paper T eqs. 21-24, docs/models.md#operator).

The hand scale s_h (:data:`SCALE_HAND`), the feedback types of the study (:class:`FeedbackType`),
the readings of eq. 23's internal share and eq. 24's tilt (:class:`InternalShare`,
:class:`TiltMapping`, docs/deviations.md), the validated :class:`FeedbackMappingConfig` and
what one update returns (:class:`FeedbackCommand`). The mapping is
:class:`~haptic_codegen.runtime.team.haptics.feedback_mapping.FeedbackMapping`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Literal, NamedTuple

import numpy as np

from haptic_codegen.generated.native import team
from haptic_codegen.runtime.core.errors import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.validation import require
from haptic_codegen.runtime.team.haptics.platform_pose import (
    DISPLACEMENT_RANGE,
    TILT_MAX,
)

__all__ = [
    "SCALE_HAND",
    "FeedbackCommand",
    "FeedbackMappingConfig",
    "FeedbackType",
    "InternalShare",
    "TiltMapping",
]

#: s_h = f^h_max / f^m_max = 4.7 / 30 [1] (paper T eq. 21, section V-A).
SCALE_HAND: float = 4.7 / 30.0

_SUBTASK_WRENCHES: dict[int, Callable[..., tuple[np.ndarray, np.ndarray]]] = {
    2: team.n2_subtask_wrenches, 3: team.n3_subtask_wrenches}


class FeedbackType(Enum):
    """The feedback types of paper T's user study (section V-C; docs/models.md#operator)."""

    NF = "no feedback"
    DF = "dynamic relative feedback"
    CF = "constant relative feedback"
    BF = "binary feedback"


class InternalShare(Enum):
    """How paper T eq. 23's internal magnitude is shared by the fingers (docs/deviations.md)."""

    PER_PAD = "per_pad"  # default: every finger gets s_h |f_r|, the force its own pad carries
    LITERAL = "literal"  # paper T eq. 23 as printed: s_h |f_r| / M_f


class TiltMapping(Enum):
    """How paper T eq. 24's platform tilt is obtained (module docstring)."""

    TOTAL_FORCE = "total_force"  # default: along the total finger force, clamped
    LITERAL = "literal"  # paper T eq. 24 as printed: shear / normal of the external part


def _array(function: str, argument: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape`` (-1 = any length >= 1)."""
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputShapeError(function, argument, (), shape) from error
    if array.ndim != len(shape) or any(
            (size < 1) if want == -1 else (size != want)
            for size, want in zip(array.shape, shape, strict=True)):
        raise InputShapeError(function, argument, array.shape, shape)
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array)
    return array


@dataclass(frozen=True)
class FeedbackMappingConfig:
    """The feedback mapping of paper T eqs. 21-24 (section IV-B, V-A, V-C).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    feedback_type: FeedbackType = FeedbackType.DF  # paper T section V-C
    tilt_mapping: TiltMapping = TiltMapping.TOTAL_FORCE  # docs/models.md#operator default
    internal_share: InternalShare = InternalShare.PER_PAD  # paper T eq. 23's 1/M: LITERAL
    robots: int = 2  # N (2 or 3: the generated subtask wrenches)
    force_scale: float = SCALE_HAND  # [1] s_h, paper T eq. 21: 4.7 / 30 (paper T section V-A)
    compliance_m_per_n: float = 0.002  # [m/N] k_t, eq. 24: 2 mm/N (paper T, its [33])
    include_external: bool = True  # add paper T eq. 22's part (False: the paper's study)
    grasp_model: Literal["wrench", "force"] = "wrench"  # paper T eq. 22 as printed / point contacts
    wrenches_act_on: Literal["object", "robot"] = "object"  # body the measured h_i acts on
    constant_cue_n: float = 20.0  # [N] CF threshold and level (paper T section V-C)
    binary_cue_n: float = 7.0  # [N] BF threshold and level (paper T section V-C)
    tilt_max_rad: float = TILT_MAX  # [rad] device tilt limit, 30 deg (docs/models.md#operator)
    displacement_range_m: tuple[float, float] = DISPLACEMENT_RANGE  # [m] device stroke
    along_finger: tuple[float, float, float] = (1.0, 0.0, 0.0)  # world x_t guess (ASSUMED)
    backend: Literal["generated", "numpy"] = "generated"  # generated C for two fingertips

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        if self.backend not in ("generated", "numpy"):
            raise ConfigurationError("backend", self.backend, "'generated' or 'numpy'")
        for name, kind in (("feedback_type", FeedbackType), ("tilt_mapping", TiltMapping),
                           ("internal_share", InternalShare)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigurationError(name, getattr(self, name), f"a {kind.__name__} member")
        if self.robots not in _SUBTASK_WRENCHES or isinstance(self.robots, bool):
            raise ConfigurationError("robots", self.robots,
                                     f"one of {sorted(_SUBTASK_WRENCHES)} (generated variants)")
        require("force_scale", self.force_scale, self.force_scale > 0.0,
                 "> 0 (paper T: s_h = 4.7 / 30)")
        require("compliance_m_per_n", self.compliance_m_per_n, self.compliance_m_per_n > 0.0,
                 "> 0 m/N (paper T: k_t = 2 mm/N)")
        if not isinstance(self.include_external, bool):
            raise ConfigurationError("include_external", self.include_external, "True or False")
        if self.grasp_model not in ("wrench", "force"):
            raise ConfigurationError("grasp_model", self.grasp_model, "'wrench' or 'force'")
        if self.wrenches_act_on not in ("object", "robot"):
            raise ConfigurationError("wrenches_act_on", self.wrenches_act_on,
                                     "'object' or 'robot'")
        for name in ("constant_cue_n", "binary_cue_n"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "> 0 N")
        require("tilt_max_rad", self.tilt_max_rad, 0.0 < self.tilt_max_rad < math.pi / 2,
                 "in (0, pi/2) rad")
        low, high = self.displacement_range_m
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high):
            raise ConfigurationError("displacement_range_m", self.displacement_range_m,
                                     "(min, max) in m with 0 <= min < max")
        along = np.asarray(self.along_finger, dtype=np.float64)
        if along.shape != (3,) or not np.all(np.isfinite(along)) or not np.any(along):
            raise ConfigurationError("along_finger", self.along_finger,
                                     "a non-zero (3,) direction, world components")


class FeedbackCommand(NamedTuple):
    """The feedback of one tick (a named tuple; arrays are read-only; M_f fingertips, N robots).

    Attributes:
        cooperative_wrench: h_c (6,) [N; N m], world, about p_c (paper T eq. 14).
        relative_wrench: h_r (6(N-1),) [N; N m], world (paper T eq. 14).
        relative_force: f_r (3,) [N], world: the relative force of largest norm (paper T eq. 23).
        grip_force_n: |f_r| [N].
        cue_active: The internal part is non-zero (CF/BF: the threshold is crossed).
        finger_forces: (M_f, 3) force on each finger [N], world.
        thimble_forces: (M_f, 3) the same in each thimble frame {t} [N]: the allocator's F*.
        external_forces: (M_f, 3) its paper T eq. 22 part in {t} [N].
        internal_forces: (M_f, 3) its paper T eq. 23 part in {t} [N].
        platform_poses: (M_f, 3) (roll [rad], pitch [rad], displacement [m]) per thimble.
        tilt_limited: (M_f,) bool, the default mapping saturated tilt or displacement.
        paper_angles: (M_f, 2) paper T eq. 24's (alpha, beta) as printed [rad] (diagnostic).
        thimble_frames: (M_f, 3, 3) the thimble frames used, world <- {t} (given or default).
    """

    cooperative_wrench: np.ndarray
    relative_wrench: np.ndarray
    relative_force: np.ndarray
    grip_force_n: float
    cue_active: bool
    finger_forces: np.ndarray
    thimble_forces: np.ndarray
    external_forces: np.ndarray
    internal_forces: np.ndarray
    platform_poses: np.ndarray
    tilt_limited: np.ndarray
    paper_angles: np.ndarray
    thimble_frames: np.ndarray
