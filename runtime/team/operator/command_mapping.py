"""Command mapping: tracked fingertips -> subtask velocity references (paper T eqs. 16-20).

The operator "grasps" a virtual object (paper T section IV-A, Fig. 3): the minimum enclosing
sphere of the tracked fingertips p_i^h (docs/models.md#operator), centre c_vo, radius r_vo;
its geometry is :mod:`~haptic_codegen.runtime.team.haptics.virtual_object`. Per fresh motion-capture
frame (period dt = the difference of the capture timestamps):

* centre velocity cdot_vo = (c_vo,k - c_vo,k-1) / dt [m/s];
* angular velocity omega_vo [rad/s]: the least-squares rigid rotation rate of the fingertip
  configuration about its centroid pbar, with r_i = p_i - pbar and rdot_i = pdot_i - pbardot
  (midpoint positions, finite-difference velocities),

      omega_vo = argmin_w sum_i |rdot_i - w x r_i|^2  (minimum norm)
               = (sum_i S(r_i)^T S(r_i))^+ sum_i r_i x rdot_i,

  exact for a rigid motion up to the unobservable part: with two fingertips d = p_1 - p_2
  it is (d x ddot) / |d|^2, the rotation of the line, with no component along d (a roll about
  the line between the fingertips cannot be seen from two markers; use the hand-back markers
  and :func:`virtual_object_twist`, paper T eq. 17, for it);
* with the hand-back pose tracked (paper T eqs. 16-17, :class:`~haptic_codegen.runtime.team.
  mocap.HandPose`), omega_vo = omega_b, the hand's angular velocity
  rotation_vector(R_b,k R_b,k-1^T) / dt (world): the virtual object keeps its orientation in
  the hand frame {b} (eq. 16), so it turns with the hand about every axis, the roll about
  the fingertip line included. The linear row of eq. 17, pdot_vo = pdot_b + omega_b x
  r_h,vo, is the rate of the fingertips' centre c_vo (the same for a rigid hand; the
  fingertips do not need the hand-back position and keep their noise and dead band);
* signed radius rate rdot_vo = (r_vo,k - r_vo,k-1) / dt [m/s], positive when the fingers
  open. Paper T paper T eq. 19 takes max_i |pdot_r,i|, a norm, which is never negative, so it cannot
  command opening (docs/conventions.md#team); with two fingertips rdot_vo = d . ddot / (2 |d|).

These pass a first-order low-pass filter (cut-off ``velocity_filter_hz``), a dead band (the
norm is shrunk by the band: continuous, zero inside it) and the workspace scaling, and give
(docs/conventions.md#team conventions, world components):

* cooperative twist v_c^d = [s_t cdot_vo; s_w omega_vo] (6,) (paper T eq. 18 with the scaling the
  brief asks for; s_t = s_w = 1 is paper T eq. 18 as printed);
* relative twist v_r^d = s_r rdot_vo J_r,t n (6(N-1),) (paper T eq. 20): J_r,t n stacks, per robot
  pair (i, i+1), n_i - n_{i+1} in the translation rows (J_r,t = [I, -I] blocks, the
  translation part of J_sr acting on translations) and zeros in the rotation rows (the
  relative orientation is held). n_i is the unit OUTWARD normal of the object's surface at
  robot i's contact (from the object towards robot i), so opening moves the robots apart:
  d/dt (p_1 - p_2) = 2 s_r rdot_vo n_1 when n_2 = -n_1.

Finally each block (cooperative translation, cooperative rotation, each relative pair) is
rate limited: the change of the block between two frames has a norm <= limit dt (direction
preserving). A held frame (a marker lost, docs/hardware.md#safety) commands a zero hand velocity
(the held
positions do not move), which the filter and the rate limit ramp down; a stop (the hold
timeout of :class:`~haptic_codegen.runtime.team.operator.dropout.HoldThenStop`) sets both twists to
zero at once and
restarts the differentiation on the next fresh frame.

ASSUMPTIONS (the paper gives no values): the filter cut-off, the dead bands and the rate
limits below; the scalings default to 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.validation import require
from haptic_codegen.runtime.team.haptics.virtual_object import (
    configuration_angular_velocity,
    minimum_enclosing_sphere,
    point_array,
    relative_translation_directions,
)
from haptic_codegen.runtime.team.operator.dropout import HeldFrame
from haptic_codegen.runtime.team.rotations import rotation_vector

__all__ = ["CommandMapping", "CommandMappingConfig", "TeamCommand"]


@dataclass(frozen=True)
class CommandMappingConfig:
    """Scalings, filter, dead bands and rate limits of the command mapping (paper T IV-A).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    robots: int = 2  # N, robots in the team (paper T: two KUKA LWR 4+)
    translation_scale: float = 1.0  # [1] s_t, hand -> team workspace scaling of paper T eq. 18
    rotation_scale: float = 1.0  # [1] s_w, angular velocity scaling of paper T eq. 18
    radius_scale: float = 1.0  # [1] s_r of paper T eq. 20
    velocity_filter_hz: float = 2.0  # [Hz] first-order low-pass cut-off; 0 disables (ASSUMED)
    # dead bands (ASSUMED): about the 99th percentile of the filtered rates of a still hand
    # under 0.2 mm marker noise at 100 Hz, fingertips 80 mm apart (5.8 mm/s, 0.13 rad/s,
    # 4.4 mm/s measured with the defaults)
    translation_dead_band_m_s: float = 0.006  # [m/s] on |cdot_vo|
    rotation_dead_band_rad_s: float = 0.15  # [rad/s] on |omega_vo|
    radius_dead_band_m_s: float = 0.005  # [m/s] on |rdot_vo|
    translation_rate_limit_m_s2: float = 0.5  # [m/s^2] on the change of s_t cdot_vo
    rotation_rate_limit_rad_s2: float = 1.0  # [rad/s^2] on the change of s_w omega_vo
    relative_rate_limit_m_s2: float = 0.5  # [m/s^2] per relative pair
    min_fingertip_spread_m: float = 0.005  # [m] below this omega_vo is set to 0
    # [rad/s] on |omega_b| when the hand-back orientation is tracked (ASSUMED): about the
    # 99th percentile of the filtered rate of a still hand under the mocap's default
    # orientation noise (2.8 mrad per axis at 100 Hz: 0.117 rad/s measured)
    hand_rotation_dead_band_rad_s: float = 0.12

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        if isinstance(self.robots, bool) or not isinstance(self.robots, int) or self.robots < 2:
            raise ConfigurationError("robots", self.robots, "an integer >= 2")
        for name in ("translation_scale", "rotation_scale", "radius_scale"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "a scaling factor > 0")
        for name in ("velocity_filter_hz", "translation_dead_band_m_s",
                     "rotation_dead_band_rad_s", "radius_dead_band_m_s",
                     "min_fingertip_spread_m", "hand_rotation_dead_band_rad_s"):
            value = getattr(self, name)
            require(name, value, value >= 0.0, ">= 0")
        for name in ("translation_rate_limit_m_s2", "rotation_rate_limit_rad_s2",
                     "relative_rate_limit_m_s2"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "a rate limit > 0")


@dataclass(frozen=True, eq=False)
class TeamCommand:
    """The subtask velocity references of one frame (arrays are read-only).

    Attributes:
        time_s: Capture time of the frame [s].
        cooperative_twist: v_c^d (6,) [m/s; rad/s], world components (paper T eq. 18).
        relative_twist: v_r^d (6(N-1),) [m/s; rad/s], world components (paper T eq. 20).
        centre: Virtual-object centre c_vo (3,) [m], world (held value when not fresh).
        radius_m: Virtual-object radius r_vo [m].
        centre_velocity: Filtered, dead-banded cdot_vo (3,) [m/s] (hand side, unscaled).
        angular_velocity: Filtered, dead-banded omega_vo (3,) [rad/s] (hand side, unscaled).
        radius_rate_m_s: Filtered, dead-banded signed rdot_vo [m/s] (> 0 opening).
        commanding: False when stopped (both twists are then zero).
        rate_limited: Whether a rate limit bound in this frame.
    """

    time_s: float
    cooperative_twist: np.ndarray
    relative_twist: np.ndarray
    centre: np.ndarray
    radius_m: float
    centre_velocity: np.ndarray
    angular_velocity: np.ndarray
    radius_rate_m_s: float
    commanding: bool
    rate_limited: bool


def _dead_band(vector: np.ndarray, band: float) -> np.ndarray:
    """``vector`` with its norm shrunk by ``band`` (zero inside the band)."""
    norm = float(np.linalg.norm(vector))
    return vector * (max(norm - band, 0.0) / norm) if norm > 0.0 else vector


def _rate_limit(target: np.ndarray, previous: np.ndarray, step: float) -> tuple[np.ndarray, bool]:
    """``target`` if within ``step`` (norm) of ``previous``, else ``step`` towards it."""
    change = target - previous
    norm = float(np.linalg.norm(change))
    if norm <= step * (1.0 + 1e-12):
        return target, False
    return previous + change * (step / norm), True


class CommandMapping:
    """Fingertip positions -> cooperative and relative twist references (paper T eqs. 16-20).

    Call :meth:`update` once per motion-capture frame (see the module docstring).

    Args:
        config: Scalings, filter, dead bands and rate limits; default for N = 2.

    Attributes:
        counts: ``stops`` (commanding -> stopped), ``held_frames`` (frames not fresh),
            ``rate_limited`` (frames in which a rate limit bound).
    """

    def __init__(self, config: CommandMappingConfig | None = None) -> None:
        self.config = config if config is not None else CommandMappingConfig()
        self.counts: dict[str, int] = dict.fromkeys(("stops", "held_frames", "rate_limited"), 0)
        self._pairs = self.config.robots - 1
        self._last_s = -math.inf
        self._stopped = False
        self._hand_tracked = False
        self.reset()

    def reset(self) -> None:
        """Forget the differentiation baseline, the filter and the output (zero twists)."""
        self._baseline: tuple[float, np.ndarray, np.ndarray, float,
                              np.ndarray | None] | None = None
        self._filtered = np.zeros(7)  # [cdot_vo (3) m/s, omega_vo (3) rad/s, rdot_vo m/s]
        self._rates = np.zeros(7)  # the same after the dead bands
        self._cooperative = np.zeros(6)
        self._relative = np.zeros(6 * self._pairs)

    def update(self, time_s: float, fingertips: np.ndarray, normals: np.ndarray,
               fresh: bool = True, commanding: bool = True,
               hand_rotation: np.ndarray | None = None) -> TeamCommand:
        """Map one frame to the references v_c^d, v_r^d.

        Args:
            time_s: Capture timestamp of the frame [s], increasing.
            fingertips: (M, 3) fingertip positions (held ones included), world [m], M >= 2.
            normals: (N, 3) outward contact normals n_i at the robots, world (normalised
                here), e.g. :func:`normals_from_positions`.
            fresh: Every fingertip was measured in this frame (False: some are held).
            commanding: False = stop commanding (the hold timeout of docs/hardware.md#safety); the
                fingertips and normals are then not used (NaN allowed) and the centre and
                radius of the result are NaN.
            hand_rotation: R_b (3, 3) of the hand-back frame {b}, world, measured with the
                fingertips, or None: then omega_vo is the fingertips' rotation rate (see
                the module docstring). Give it in every frame or in none.

        Returns:
            The references of this frame.

        Raises:
            NonFiniteInputError: a non-finite argument.
            InputShapeError: a wrong shape.
            ArgumentRangeError: ``time_s`` not after the previous frame's, or a zero normal.
        """
        function = "CommandMapping.update"
        if not math.isfinite(time_s):
            raise NonFiniteInputError(function, "time_s", time_s)
        if time_s <= self._last_s:
            raise ArgumentRangeError(function, "time_s", time_s,
                                     f"> the previous frame's {self._last_s} s")
        if not commanding:  # the positions may be NaN (a marker never seen): not used
            self._last_s = time_s
            self.counts["stops"] += int(not self._stopped)
            self._stopped = True
            self.reset()
            return self._output(time_s, np.full(3, np.nan), math.nan, commanding=False,
                                limited=False)
        points = point_array(function, "fingertips", fingertips)
        if len(points) < 2:
            raise InputShapeError(function, "fingertips", points.shape, (2, 3))
        directions = point_array(function, "normals", normals, self.config.robots)
        lengths = np.linalg.norm(directions, axis=1)
        if np.min(lengths) < 1e-9:
            raise ArgumentRangeError(function, "normals", directions, "non-zero vectors")
        directions = directions / lengths[:, None]
        hand = None if hand_rotation is None else self._rotation(hand_rotation)
        period = time_s - self._last_s if math.isfinite(self._last_s) else 0.0
        self._last_s = time_s
        centre, radius = minimum_enclosing_sphere(points)
        self._stopped = False
        raw = np.zeros(7)
        if not fresh:
            self.counts["held_frames"] += 1
        elif self._baseline is not None:
            before_s, before, centre_before, radius_before, hand_before = self._baseline
            dt = time_s - before_s
            if hand is not None and hand_before is not None:
                omega = rotation_vector(hand @ hand_before.T) / dt  # paper T eq. 16
            else:
                omega = configuration_angular_velocity(
                    0.5 * (points + before), (points - before) / dt,
                    self.config.min_fingertip_spread_m)
            raw = np.concatenate([(centre - centre_before) / dt, omega,
                                  [(radius - radius_before) / dt]])
        if fresh:
            self._baseline = (time_s, points, centre, radius, hand)
        self._hand_tracked = hand is not None
        limited = self._advance(raw, directions, period)
        return self._output(time_s, centre, radius, commanding=True, limited=limited)

    def follow(self, held: HeldFrame, normals: np.ndarray) -> TeamCommand:
        """:meth:`update` from the hold-then-stop policy's output (docs/hardware.md#safety).

        Args:
            held: The policy's frame (its positions are the fingertips, in marker order).
            normals: (N, 3) outward contact normals at the robots, world.

        Returns:
            The references of this frame.
        """
        return self.update(held.time_s, held.positions, normals, held.fresh, held.commanding,
                           None if held.hand is None else held.hand.rotation)

    @staticmethod
    def _rotation(value: np.ndarray) -> np.ndarray:
        """``value`` as a finite (3, 3) float64 array (the hand-back orientation)."""
        rotation = np.array(value, dtype=np.float64)
        if rotation.shape != (3, 3):
            raise InputShapeError("CommandMapping.update", "hand_rotation", rotation.shape,
                                  (3, 3))
        if not np.all(np.isfinite(rotation)):
            raise NonFiniteInputError("CommandMapping.update", "hand_rotation", rotation)
        return rotation

    def _advance(self, raw: np.ndarray, directions: np.ndarray, period: float) -> bool:
        """Filter, dead band, scale and rate limit the hand rates ``raw`` (7,).

        Returns:
            Whether a rate limit bound.
        """
        config = self.config
        gain = 1.0 if config.velocity_filter_hz == 0.0 else (
            1.0 - math.exp(-2.0 * math.pi * config.velocity_filter_hz * period))
        self._filtered = self._filtered + gain * (raw - self._filtered)
        self._rates = np.concatenate([
            _dead_band(self._filtered[:3], config.translation_dead_band_m_s),
            _dead_band(self._filtered[3:6], config.hand_rotation_dead_band_rad_s
                       if self._hand_tracked else config.rotation_dead_band_rad_s),
            _dead_band(self._filtered[6:], config.radius_dead_band_m_s)])
        translation, limited_t = _rate_limit(config.translation_scale * self._rates[:3],
                                             self._cooperative[:3],
                                             config.translation_rate_limit_m_s2 * period)
        rotation, limited_w = _rate_limit(config.rotation_scale * self._rates[3:6],
                                          self._cooperative[3:],
                                          config.rotation_rate_limit_rad_s2 * period)
        self._cooperative = np.concatenate([translation, rotation])
        target = (config.radius_scale * self._rates[6]
                  * relative_translation_directions(directions)).reshape(self._pairs, 3)
        limited = limited_t or limited_w
        relative = self._relative.reshape(self._pairs, 6).copy()
        for pair in range(self._pairs):
            relative[pair, :3], bound = _rate_limit(target[pair], relative[pair, :3],
                                                    config.relative_rate_limit_m_s2 * period)
            limited |= bound
        self._relative = relative.ravel()
        self.counts["rate_limited"] += int(limited)
        return limited

    def _output(self, time_s: float, centre: np.ndarray, radius: float, commanding: bool,
                limited: bool) -> TeamCommand:
        return TeamCommand(time_s, snapshot(self._cooperative), snapshot(self._relative),
                           snapshot(centre), radius, snapshot(self._rates[:3]),
                           snapshot(self._rates[3:6]), float(self._rates[6]), commanding, limited)
