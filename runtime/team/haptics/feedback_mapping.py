"""Feedback mapping: robot-team wrenches -> fingertip thimble forces and poses (paper T 21-24).

Slave side (docs/conventions.md#team conventions, world components). The measured wrenches
h = [h_1; ...; h_N] (6N,) of the robots are, by default, the wrenches each end effector
applies TO THE OBJECT (for a held 1 kg box f_c,z = +9.81 N); ``wrenches_act_on="robot"``
takes the reaction (an estimate of the external wrench on each arm) and negates it. With p_c
the centroid of the end effectors and r_i = p_i - p_c, the generated ``n{N}_subtask_wrenches`` gives

    [h_c; h_r] = P_s^T h      (paper T eq. 14),

h_c (6,) the cooperative (external: weight, inertia) wrench about p_c and h_r (6(N-1),) the
relative (internal, grip) wrenches; f_r is the translational part of the pair with the largest
norm (paper T eq. 23's argmax) and |f_r| the grip force. M defaults to the identity
(docs/conventions.md#team, Remark 3); pass the team's Cartesian inertia for the weighted one.

Master side, M_f fingertips p_i^h, virtual object = their minimum enclosing sphere (centre
c_vo), r_i,vo = p_i^h - c_vo:

* paper T eq. 21: h^h = s_h h^m with s_h = f^h_max / f^m_max = 4.7 / 30 (paper T section V-A);
* paper T eq. 22 with s_h (docs/conventions.md#team: the printed eq. 22 misses it): the
  fingertip wrenches that apply s_h h_c to the virtual object, by the pseudo-inverse of the
  master grasp matrix P_c^hT = [I 0 ... I 0; S(r_1,vo) I ... S(r_M,vo) I] (6, 6 M_f)
  (``grasp_model="wrench"``, as printed; the force rows are kept, the fingertip torques
  dropped because a thimble renders forces only) or of the point-contact grasp matrix
  [I ... I; S(r_1,vo) ... S(r_M,vo)] (6, 3 M_f) (``grasp_model="force"``). The force ON
  finger i is minus its share (the virtual object pushes back): the weight of a held object
  is felt pulling down;
* paper T eq. 23: the internal part, on every finger, along the line between the fingertips (for
  M_f > 2, along r_i,vo), pushing into the pad, of magnitude (paper T section V-C):

  - DF (dynamic relative feedback): s_h |f_r|, the force each finger's own pad carries
    (InternalShare.PER_PAD, default), or s_h |f_r| / M_f (InternalShare.LITERAL, paper T
    eq. 23 as printed; docs/deviations.md);
  - CF (constant relative feedback): s_h 20 N if |f_r| >= 20 N, else 0;
  - BF (binary feedback): s_h 7 N if |f_r| >= 7 N, else 0;
  - NF (no feedback): 0, and no external part either (nothing is rendered);

  the external part is added to DF, CF and BF unless ``include_external`` is False (the
  paper's user study rendered the relative force only).
* paper T eq. 24, thimble frame {t} of finger i (z into the pad, see
  :mod:`haptic_codegen.runtime.team.haptics.platform_pose`; rotations world <- {t} given, or
  built by :func:`thimble_rotations`), desired force F_i = R_i^T f_i:

  - TiltMapping.TOTAL_FORCE (default, docs/models.md#operator): the platform's push direction
    along the TOTAL finger force, tilt clamped to +-30 deg keeping its azimuth, displacement
    d = k_t F_i,z (the normal component), clipped to the stroke; F_i,z <= 0 (a pull the
    platform cannot render) gives the rest pose;
  - TiltMapping.LITERAL (paper T eq. 24 as printed): alpha = atan(f_e,x / f_e,z),
    beta = atan(f_e,y / f_e,z) of the EXTERNAL part in {t}, d = k_t |f_i| of the internal
    part, not clamped. In the paper's own grasp the object weight is shear on the pads,
    f_e,z ~ 0 and alpha, beta -> +-90 deg: the mapping is ill-posed (docs/models.md#operator).

  Eq. 24's tilt alpha (from the x shear) is, in the kinematics' convention, a pitch and beta
  (y shear) a roll: pose = (roll, pitch) = (-beta, -alpha), the small-angle inverse of the
  push direction u_t(roll, pitch). Eq. 24's s_h is applied once: our forces already carry
  s_h from paper T eq. 21 (the paper's paper T eq. 23 force does not).

The desired forces F_i (M_f, 3) in {t} are the input of the QP allocator
(docs/models.md#allocator); the poses (roll, pitch, displacement) are the closed-form command
of each thimble. For two fingertips :meth:`FeedbackMapping.update` is one generated call
(:mod:`~haptic_codegen.runtime.team.haptics.feedback_native`); the numpy path is its reference.

ASSUMPTIONS: the wrench sign convention above, p_c = the centroid of the end effectors, and the
default thimble frames (x_t along ``along_finger``).
"""

from __future__ import annotations

import math

import numpy as np

from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    InputShapeError,
)
from haptic_codegen.runtime.team.haptics.feedback_config import (
    _SUBTASK_WRENCHES,
    FeedbackCommand,
    FeedbackMappingConfig,
    FeedbackType,
    InternalShare,
    TiltMapping,
    _array,
)
from haptic_codegen.runtime.team.haptics.feedback_native import GeneratedMapping
from haptic_codegen.runtime.team.haptics.platform_pose import (
    pose_from_push_direction,
    saturate_pose,
)
from haptic_codegen.runtime.team.haptics.virtual_object import minimum_enclosing_sphere

__all__ = ["FeedbackMapping", "literal_tilt_angles", "thimble_rotations"]


def thimble_rotations(fingertips: np.ndarray,
                      along_finger: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> np.ndarray:
    """Default thimble frames {t}: z_t into the pad, x_t along the finger.

    z_t,i = (p_i - c_vo) / |p_i - c_vo| (the pad faces the virtual object's centre, pushing
    into it points away from the centre); x_t,i = ``along_finger`` made orthogonal to z_t,i;
    y_t,i = z_t,i x x_t,i.

    Args:
        fingertips: (M_f, 3) positions [m], world, M_f >= 2.
        along_finger: World direction the fingers point along (need not be unit).

    Returns:
        (M_f, 3, 3) rotations world <- {t} (columns x_t, y_t, z_t).

    Raises:
        InputShapeError: ``fingertips`` not (M_f, 3) with M_f >= 2.
        NonFiniteInputError: a non-finite entry.
        ArgumentRangeError: a fingertip at the centre, or ``along_finger`` along a z_t.
    """
    points = _array("thimble_rotations", "fingertips", fingertips, (-1, 3))
    if len(points) < 2:
        raise InputShapeError("thimble_rotations", "fingertips", points.shape, (2, 3))
    centre, radius = minimum_enclosing_sphere(points)
    along = _array("thimble_rotations", "along_finger", along_finger, (3,))
    rotations = np.empty((len(points), 3, 3))
    for index, point in enumerate(points):
        offset = point - centre
        distance = float(np.linalg.norm(offset))
        if distance <= 1e-9 * max(radius, 1e-300):
            raise ArgumentRangeError("thimble_rotations", "fingertips", points,
                                     f"fingertip {index} away from the virtual object's centre")
        z = offset / distance
        x = along - float(along @ z) * z
        if float(np.linalg.norm(x)) <= 1e-6 * float(np.linalg.norm(along)):
            raise ArgumentRangeError("thimble_rotations", "along_finger", along_finger,
                                     f"a direction not along the pad normal of fingertip {index}")
        x = x / float(np.linalg.norm(x))
        rotations[index] = np.column_stack([x, np.cross(z, x), z])
    return rotations


def literal_tilt_angles(force: np.ndarray) -> tuple[float, float]:
    """Eq. 24 of paper T as printed: alpha = atan(f_x / f_z), beta = atan(f_y / f_z).

    With f_z = 0 the ratio is infinite: +-pi/2 by the sign of the shear (0 for no shear),
    the limit the paper's grasp reaches (docs/models.md#operator).

    Args:
        force: (3,) the external force in the thimble frame {t} [N].

    Returns:
        (alpha, beta) [rad], in [-pi/2, pi/2].
    """
    def ratio_angle(shear: float, normal: float) -> float:
        if normal == 0.0:
            return math.copysign(math.pi / 2, shear) if shear != 0.0 else 0.0
        return math.atan(shear / normal)

    return ratio_angle(float(force[0]), float(force[2])), ratio_angle(float(force[1]),
                                                                       float(force[2]))


class FeedbackMapping:
    """Robot wrenches -> thimble forces and platform poses (module docstring).

    Args:
        config: Feedback type, tilt mapping, scalings; default DF with the corrected tilt.
    """

    def __init__(self, config: FeedbackMappingConfig | None = None) -> None:
        self.config = config if config is not None else FeedbackMappingConfig()
        robots = self.config.robots
        self._identity = np.eye(6 * robots)
        self._subtask_wrenches = _SUBTASK_WRENCHES[robots]
        self._generated = (GeneratedMapping(self.config, FeedbackCommand)
                           if self.config.backend == "generated" else None)

    def internal_magnitude(self, grip_force_n: float, fingers: int) -> float:
        """Per-finger internal force magnitude [N] for the feedback type (paper T eq. 23; V-C).

        Args:
            grip_force_n: |f_r| [N].
            fingers: M_f.
        """
        config = self.config
        kind = config.feedback_type
        if kind is FeedbackType.DF:
            share = grip_force_n if config.internal_share is InternalShare.PER_PAD else (
                grip_force_n / fingers)
            return config.force_scale * share
        if kind is FeedbackType.NF:
            return 0.0
        cue = config.constant_cue_n if kind is FeedbackType.CF else config.binary_cue_n
        # >= to rounding: a grip of exactly the threshold comes out of P_s^T h within 1 ulp
        return config.force_scale * cue if grip_force_n >= cue * (1.0 - 1e-12) else 0.0

    def update(self, robot_wrenches: np.ndarray, robot_positions: np.ndarray,
               fingertips: np.ndarray, rotations: np.ndarray | None = None,
               inertia: np.ndarray | None = None) -> FeedbackCommand:
        """Compute the thimble forces and poses of one tick (paper T eqs. 14, 21-24).

        Two fingertips with the ``"generated"`` backend (the default): one call of the
        generated ``feedback.n{N}_mapping``
        (:mod:`~haptic_codegen.runtime.team.haptics.feedback_native`);
        otherwise, and as its reference, :meth:`update_reference`. Arguments, result and
        errors are those of :meth:`update_reference`.
        """
        if self._generated is not None:
            command = self._generated.update(robot_wrenches, robot_positions, fingertips,
                                             rotations, inertia)
            if command is not None:
                return command
        return self.update_reference(robot_wrenches, robot_positions, fingertips, rotations,
                                     inertia)

    def update_reference(self, robot_wrenches: np.ndarray, robot_positions: np.ndarray,
                         fingertips: np.ndarray, rotations: np.ndarray | None = None,
                         inertia: np.ndarray | None = None) -> FeedbackCommand:
        """The numpy step-by-step mapping (any M_f): the reference of the generated one.

        Args:
            robot_wrenches: h (6N,) = [f_1; t_1; ...] [N; N m], world, per the configured
                ``wrenches_act_on`` convention, about each end effector p_i.
            robot_positions: (N, 3) end-effector positions p_i [m], world.
            fingertips: (M_f, 3) fingertip positions [m], world, M_f >= 2.
            rotations: (M_f, 3, 3) thimble frames world <- {t}, or None for
                :func:`thimble_rotations` with ``along_finger``.
            inertia: (6N, 6N) symmetric positive definite team inertia M, or None (I).

        Returns:
            The command (see :class:`FeedbackCommand`).

        Raises:
            InputShapeError: a wrong shape.
            NonFiniteInputError: a non-finite entry.
            ArgumentRangeError: a rotation that is not one (|R^T R - I| > 1e-6 or det < 0).
            DomainError: ``inertia`` not positive definite (from the generated function).
        """
        config = self.config
        function = "FeedbackMapping.update"
        robots = config.robots
        wrench = _array(function, "robot_wrenches", robot_wrenches, (6 * robots,))
        positions = _array(function, "robot_positions", robot_positions, (robots, 3))
        points = _array(function, "fingertips", fingertips, (-1, 3))
        fingers = len(points)
        if fingers < 2:
            raise InputShapeError(function, "fingertips", points.shape, (2, 3))
        frames = (thimble_rotations(points, config.along_finger) if rotations is None
                  else self._rotations(function, rotations, fingers))
        weights = self._identity if inertia is None else _array(
            function, "inertia", inertia, (6 * robots, 6 * robots))
        if config.wrenches_act_on == "robot":
            wrench = -wrench
        offsets = positions - positions.mean(axis=0)
        cooperative, relative = self._subtask_wrenches(weights, *offsets, wrench)
        pair_forces = relative.reshape(robots - 1, 6)[:, :3]
        strongest = int(np.argmax(np.linalg.norm(pair_forces, axis=1)))
        relative_force = pair_forces[strongest]
        grip = float(np.linalg.norm(relative_force))
        # ---- master side: paper T eq. 22 (external) and paper T eq. 23 (internal), world
        # components
        centre, _ = minimum_enclosing_sphere(points)
        arms = points - centre
        external = np.zeros((fingers, 3))
        rendering = config.feedback_type is not FeedbackType.NF
        if rendering and config.include_external:
            external = -self._distribute(config.force_scale * cooperative, arms)
        magnitude = self.internal_magnitude(grip, fingers) if rendering else 0.0
        lengths = np.linalg.norm(arms, axis=1)
        directions = np.where(lengths[:, None] > 1e-12, arms / np.maximum(lengths, 1e-300)[:, None],
                              frames[:, :, 2])
        internal = magnitude * directions
        in_frame = np.einsum("mji,mj->mi", frames, external + internal)  # R^T f per finger
        external_t = np.einsum("mji,mj->mi", frames, external)
        internal_t = np.einsum("mji,mj->mi", frames, internal)
        poses = np.zeros((fingers, 3))
        limited = np.zeros(fingers, dtype=bool)
        angles = np.array([literal_tilt_angles(f) for f in external_t])
        for finger in range(fingers):
            if config.tilt_mapping is TiltMapping.LITERAL:
                alpha, beta = angles[finger]
                poses[finger] = (-beta, -alpha, config.compliance_m_per_n
                                 * float(np.linalg.norm(internal_t[finger])))
            elif in_frame[finger, 2] > 0.0:
                roll, pitch = pose_from_push_direction(in_frame[finger])
                poses[finger], limited[finger] = saturate_pose(
                    np.array([roll, pitch, config.compliance_m_per_n * in_frame[finger, 2]]),
                    config.tilt_max_rad, config.displacement_range_m)
        return FeedbackCommand(
            snapshot(cooperative), snapshot(relative), snapshot(relative_force), grip,
            magnitude > 0.0, snapshot(external + internal), snapshot(in_frame),
            snapshot(external_t), snapshot(internal_t), snapshot(poses), snapshot(limited),
            snapshot(angles), snapshot(frames))

    def _distribute(self, wrench: np.ndarray, arms: np.ndarray) -> np.ndarray:
        """Forces (M_f, 3) applying ``wrench`` (6,) to the virtual object (paper T eq. 22)."""
        fingers = len(arms)
        skews = np.zeros((fingers, 3, 3))
        skews[:, 0, 1], skews[:, 0, 2], skews[:, 1, 2] = -arms[:, 2], arms[:, 1], -arms[:, 0]
        skews -= skews.transpose(0, 2, 1)  # S(r) b = r x b
        if self.config.grasp_model == "wrench":
            grasp = np.zeros((6, 6 * fingers))
            for finger in range(fingers):
                grasp[:3, 6 * finger:6 * finger + 3] = np.eye(3)
                grasp[3:, 6 * finger:6 * finger + 3] = skews[finger]
                grasp[3:, 6 * finger + 3:6 * finger + 6] = np.eye(3)
            # G has full row rank (its identity blocks), so G^+ = G^T (G G^T)^-1: one 6x6
            # solve instead of an SVD (4x faster, equal to rounding)
            shares = (grasp.T @ np.linalg.solve(grasp @ grasp.T, wrench)).reshape(fingers, 6)[:, :3]
        else:
            grasp = np.vstack([np.hstack([np.eye(3)] * fingers), np.hstack(list(skews))])
            shares = (np.linalg.pinv(grasp, rcond=1e-10) @ wrench).reshape(fingers, 3)
        result: np.ndarray = shares
        return result

    @staticmethod
    def _rotations(function: str, rotations: object, fingers: int) -> np.ndarray:
        frames = _array(function, "rotations", rotations, (fingers, 3, 3))
        gram = np.einsum("mji,mjk->mik", frames, frames) - np.eye(3)
        if np.max(np.abs(gram)) > 1e-6 or np.min(np.linalg.det(frames)) < 0.0:
            raise ArgumentRangeError(function, "rotations", frames,
                                     "proper rotation matrices (R^T R = I, det R = 1)")
        return frames


