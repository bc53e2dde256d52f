"""The generated feedback mapping (system ``feedback``) against its numpy reference.

Paper T eqs. 14, 21-24 (docs/models.md#operator). Every configuration axis (feedback type,
tilt mapping, eq. 23's share, grasp model, wrench convention, external part, N = 2 and 3,
given or default thimble frames, weighted inertia) over random wrenches and geometry: every
field of the command equal to the numpy path's within 1e-12 (relative to the field's scale).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.team.haptics.feedback_config import (
    FeedbackCommand,
    FeedbackMappingConfig,
    FeedbackType,
    InternalShare,
    TiltMapping,
)
from haptic_codegen.runtime.team.haptics.feedback_mapping import FeedbackMapping

AXES = list(itertools.product(FeedbackType, TiltMapping, InternalShare, ("wrench", "force")))
#: One fixed seed per setting (its index in AXES): the same scenes in every process and on
#: every machine (``hash()`` of a string is randomised per process).
SEEDS = {axes: 1000 + index for index, axes in enumerate(AXES)}


def _compare(generated: FeedbackCommand, reference: FeedbackCommand) -> None:
    for name, value, expected in zip(FeedbackCommand._fields, generated, reference, strict=True):
        value, expected = np.asarray(value, float), np.asarray(expected, float)
        assert value.shape == expected.shape, name
        scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
        np.testing.assert_allclose(value, expected, rtol=0, atol=1e-12 * scale, err_msg=name)


def _scene(rng: np.random.Generator, robots: int) -> tuple[np.ndarray, ...]:
    positions = rng.normal(0.0, 0.3, (robots, 3)) + np.array([0.5, 0.0, 0.3])
    squeeze = -(positions - positions.mean(axis=0)) * rng.uniform(20.0, 120.0)
    wrench = np.concatenate([np.concatenate([f, rng.normal(0.0, 0.5, 3)]) for f in squeeze])
    wrench = wrench + rng.normal(0.0, 3.0, 6 * robots) + np.tile([0, 0, 9.81 / robots, 0, 0, 0],
                                                                 robots)
    tips = rng.normal(0.0, 0.03, (2, 3)) + np.array([0.3, 0.0, 0.1])
    return wrench, positions, tips


@pytest.mark.parametrize(("kind", "tilt", "share", "grasp"), AXES,
                         ids=[f"{a.name}-{b.name}-{c.name}-{d}" for a, b, c, d in AXES])
def test_equals_the_numpy_reference_for_every_setting(kind: FeedbackType, tilt: TiltMapping,
                                                      share: InternalShare, grasp: str) -> None:
    rng = np.random.default_rng(SEEDS[kind, tilt, share, grasp])
    for robots in (2, 3):
        for acts_on, external in (("object", True), ("robot", False)):
            config = FeedbackMappingConfig(
                feedback_type=kind, tilt_mapping=tilt, internal_share=share, robots=robots,
                grasp_model=grasp, wrenches_act_on=acts_on, include_external=external)  # type: ignore[arg-type]
            mapping = FeedbackMapping(config)
            assert mapping._generated is not None
            for case in range(6):
                wrench, positions, tips = _scene(rng, robots)
                rotations = (Rotation.random(2, random_state=rng).as_matrix()
                             if case % 2 else None)
                inertia = None
                if case % 3 == 2:
                    root = rng.normal(0.0, 1.0, (6 * robots, 6 * robots))
                    inertia = root @ root.T + 6 * robots * np.eye(6 * robots)
                _compare(mapping.update(wrench, positions, tips, rotations, inertia),
                         mapping.update_reference(wrench, positions, tips, rotations, inertia))


def test_cue_thresholds_and_saturation_match_at_their_edges() -> None:
    """Grips at the CF/BF thresholds and tilts at the 30 deg clamp: same branch both ways."""
    positions = np.array([[0.5, 0.15, 0.3], [0.5, -0.15, 0.3]])
    tips = np.array([[0.3, 0.04, 0.1], [0.3, -0.04, 0.1]])
    for kind, grip in ((FeedbackType.CF, 20.0), (FeedbackType.BF, 7.0), (FeedbackType.DF, 8.5)):
        for value in (grip * (1 - 1e-9), grip, grip * (1 + 1e-9)):
            wrench = np.array([0, -value, 4.905, 0, 0, 0, 0, value, 4.905, 0, 0, 0])
            mapping = FeedbackMapping(FeedbackMappingConfig(feedback_type=kind))
            _compare(mapping.update(wrench, positions, tips),
                     mapping.update_reference(wrench, positions, tips))


def test_bad_arguments_raise_the_reference_s_typed_errors() -> None:
    mapping = FeedbackMapping()
    positions = np.array([[0.5, 0.15, 0.3], [0.5, -0.15, 0.3]])
    tips = np.array([[0.3, 0.04, 0.1], [0.3, -0.04, 0.1]])
    wrench = np.zeros(12)
    with pytest.raises(NonFiniteInputError, match="'fingertips'"):
        mapping.update(wrench, positions, np.full((2, 3), np.inf))
    with pytest.raises(InputShapeError, match="'rotations'"):
        mapping.update(wrench, positions, tips, rotations=np.zeros((2, 3)))
    with pytest.raises(ArgumentRangeError, match="'rotations'"):
        mapping.update(wrench, positions, tips, rotations=np.stack([np.eye(3), 2 * np.eye(3)]))
    with pytest.raises(ArgumentRangeError, match="'fingertips'"):  # coincident fingertips
        mapping.update(wrench, positions, np.zeros((2, 3)))
    with pytest.raises(DomainError):
        mapping.update(wrench, positions, tips, inertia=-np.eye(12))
    along = FeedbackMapping(FeedbackMappingConfig(along_finger=(1e-7, 1.0, 0.0)))
    with pytest.raises(ArgumentRangeError, match="'along_finger'"):  # on the pad normal
        along.update(wrench, positions, tips)


def test_more_fingertips_use_the_numpy_path() -> None:
    mapping = FeedbackMapping()
    tips = np.array([[0.3, 0.04, 0.1], [0.3, -0.04, 0.1], [0.3, 0.0, 0.13]])
    positions = np.array([[0.5, 0.15, 0.3], [0.5, -0.15, 0.3]])
    wrench = np.array([0, -20.0, 4.905, 0, 0, 0, 0, 20.0, 4.905, 0, 0, 0])
    _compare(mapping.update(wrench, positions, tips),
             mapping.update_reference(wrench, positions, tips))


@pytest.mark.parametrize("quantity", ["n2_mapping", "n2_mapping_default_frames", "n3_mapping",
                                      "n3_mapping_default_frames"])
def test_generated_python_and_native_equal_casadi(quantity: str) -> None:
    """The three forms of the system ``feedback`` agree to 1e-12 (docs/architecture.md)."""
    from haptic_codegen.generated import feedback as python_form
    from haptic_codegen.generated.native import feedback as native_form
    from haptic_codegen.modeling.registry import casadi_functions
    from haptic_codegen.runtime.team.haptics.feedback_native import settings_vector

    reference = casadi_functions("feedback")[quantity]
    robots = int(quantity[1])
    rng = np.random.default_rng(robots)
    for kind, tilt, share, grasp in AXES[::3]:
        wrench, positions, tips = _scene(rng, robots)
        root = rng.normal(0.0, 1.0, (6 * robots, 6 * robots))
        frames = (np.array([1.0, 0.2, -0.1]) if quantity.endswith("frames")
                  else Rotation.random(2, random_state=rng).as_matrix().reshape(6, 3))
        settings = settings_vector(FeedbackMappingConfig(
            feedback_type=kind, tilt_mapping=tilt, internal_share=share, robots=robots,
            grasp_model=grasp))  # type: ignore[arg-type]
        arguments = (wrench, positions, tips, frames, root @ root.T + np.eye(6 * robots),
                     settings)
        expected = [np.array(value.full()) for value in reference(*arguments)]
        for form in (python_form, native_form):
            for value, want in zip(getattr(form, quantity)(*arguments), expected, strict=True):
                value = np.asarray(value, float).reshape(want.shape)
                np.testing.assert_allclose(value, want, rtol=0,
                                           atol=1e-12 * max(1.0, float(np.abs(want).max())))
