"""Command mapping: tracked fingertips -> subtask velocity references (paper T eqs. 16-20).

The operator "grasps" a virtual object (paper T section IV-A, Fig. 3): the minimum enclosing
sphere of the tracked fingertips p_i^h (docs/models.md#operator), centre c_vo, radius r_vo. Per
fresh
motion-capture frame (period dt = the difference of the capture timestamps):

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
timeout of :class:`~haptic_codegen.runtime.team.mocap.HoldThenStop`) sets both twists to zero at
once and
restarts the differentiation on the next fresh frame.

ASSUMPTIONS (the paper gives no values): the filter cut-off, the dead bands and the rate
limits below; the scalings default to 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.validation import require
from haptic_codegen.runtime.team.mocap import HeldFrame

__all__ = [
    "CommandMapping",
    "CommandMappingConfig",
    "TeamCommand",
    "configuration_angular_velocity",
    "minimum_enclosing_sphere",
    "normals_from_positions",
    "relative_translation_directions",
    "virtual_object_twist",
]


def _points(function: str, argument: str, value: object, rows: int | None = None
            ) -> np.ndarray:
    """``value`` as a finite (n, 3) float64 array (n = ``rows`` if given, else n >= 1)."""
    expected = (rows if rows is not None else 1, 3)
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputShapeError(function, argument, (), expected) from error
    if array.ndim != 2 or array.shape[1] != 3 or array.shape[0] < 1 or (
            rows is not None and array.shape[0] != rows):
        raise InputShapeError(function, argument, array.shape, expected)
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array)
    return array


# ------------------------------------------------------------------------ geometry


def _sphere_through(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Smallest sphere with the <= 4 ``points`` on its boundary (centre in their affine hull).

    The centre c = p_0 + A^T lam solves 2 (p_i - p_0) . (c - p_0) = |p_i - p_0|^2, i.e.
    (A A^T) lam = |a_i|^2 / 2 with the rows a_i = p_i - p_0; a degenerate set (duplicates,
    collinear triple) takes the least-squares lam, and the radius is the largest distance so
    that every point is enclosed.
    """
    origin = points[0]
    if len(points) == 1:
        return origin.copy(), 0.0
    rows = points[1:] - origin
    weights = np.linalg.lstsq(rows @ rows.T, 0.5 * np.einsum("ij,ij->i", rows, rows),
                              rcond=None)[0]
    centre = origin + weights @ rows
    return centre, float(np.max(np.linalg.norm(points - centre, axis=1)))


def minimum_enclosing_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimum enclosing sphere of n points: the virtual object of paper T (Fig. 3; docs/models.md).

    Welzl's algorithm in its incremental (move-through) form: the sphere of the first i
    points is grown by forcing each outside point onto the boundary, with up to 4 boundary
    points in 3-D. Exact (to rounding) for any n >= 1, including coplanar, collinear and
    repeated points; for two points it is the midpoint and half the distance.

    Args:
        points: (n, 3) positions [m], n >= 1.

    Returns:
        centre (3,) [m] and radius [m].

    Raises:
        InputShapeError: ``points`` not of shape (n, 3) with n >= 1.
        NonFiniteInputError: ``points`` holds NaN or inf.

    References:
        E. Welzl, "Smallest enclosing disks (balls and ellipsoids)", LNCS 555, 1991.
    """
    cloud = _points("minimum_enclosing_sphere", "points", points)
    if len(cloud) == 2:  # the thumb-index grasp of every tick: the closed form, 10x faster
        difference = cloud[1] - cloud[0]
        return cloud[0] + 0.5 * difference, 0.5 * math.sqrt(float(difference @ difference))
    scale = float(np.max(np.abs(cloud - cloud[0]))) if len(cloud) > 1 else 0.0
    slack = 1e-12 * scale + 1e-300  # [m] containment tolerance (rounding of the centre)

    def outside(index: int, centre: np.ndarray, radius: float) -> bool:
        return float(np.linalg.norm(cloud[index] - centre)) > radius + slack

    centre, radius = cloud[0].copy(), 0.0
    for i in range(1, len(cloud)):
        if not outside(i, centre, radius):
            continue
        centre, radius = cloud[i].copy(), 0.0
        for j in range(i):
            if not outside(j, centre, radius):
                continue
            centre, radius = _sphere_through(cloud[[i, j]])
            for k in range(j):
                if not outside(k, centre, radius):
                    continue
                centre, radius = _sphere_through(cloud[[i, j, k]])
                for m in range(k):
                    if outside(m, centre, radius):
                        centre, radius = _sphere_through(cloud[[i, j, k, m]])
    return centre, radius


def configuration_angular_velocity(positions: np.ndarray, velocities: np.ndarray,
                                   min_spread_m: float = 0.0) -> np.ndarray:
    """Least-squares angular velocity of a point set (see the module docstring).

    omega = (sum_i S(r_i)^T S(r_i))^+ sum_i r_i x rdot_i, r_i = p_i - pbar about the
    centroid; the pseudo-inverse (relative cut-off 1e-9) leaves out the unobservable
    rotation about the line of collinear points.

    Args:
        positions: (n, 3) positions p_i [m], n >= 1.
        velocities: (n, 3) velocities pdot_i [m/s].
        min_spread_m: Below this largest distance from the centroid [m] the rotation is
            ill-conditioned and zero is returned.

    Returns:
        omega (3,) [rad/s], world components.

    Raises:
        InputShapeError: shapes differ or are not (n, 3).
        NonFiniteInputError: a non-finite entry.
    """
    points = _points("configuration_angular_velocity", "positions", positions)
    rates = _points("configuration_angular_velocity", "velocities", velocities, len(points))
    offsets = points - points.mean(axis=0)
    spread = float(np.max(np.linalg.norm(offsets, axis=1)))
    if spread <= min_spread_m or spread == 0.0:
        return np.zeros(3)
    relative = rates - rates.mean(axis=0)
    tensor = np.sum(offsets * offsets) * np.eye(3) - offsets.T @ offsets
    moment = np.cross(offsets, relative).sum(axis=0)
    result: np.ndarray = np.linalg.pinv(tensor, rcond=1e-9, hermitian=True) @ moment
    return result


def virtual_object_twist(hand_twist: np.ndarray, offset_to_object: np.ndarray) -> np.ndarray:
    """Twist of the virtual object rigidly attached to the hand (paper T eq. 17, corrected).

    v_vo = [I S^T(r_h,vo); 0 I] v_b, i.e. pdot_vo = pdot_b + omega_b x r_h,vo
    (docs/conventions.md#team: the
    paper prints S(r_h,vo), which has the wrong sign), with q_vo constant in the hand (paper T eq.
    16).

    Args:
        hand_twist: v_b = [pdot_b; omega_b] (6,), world components [m/s; rad/s].
        offset_to_object: r_h,vo = p_vo - p_b (3,), world components [m].

    Returns:
        v_vo (6,) [m/s; rad/s], world components.

    Raises:
        InputShapeError: a wrong shape.
        NonFiniteInputError: a non-finite entry.
    """
    twist = np.array(hand_twist, dtype=np.float64)
    offset = np.array(offset_to_object, dtype=np.float64)
    for name, array, shape in (("hand_twist", twist, (6,)), ("offset_to_object", offset, (3,))):
        if array.shape != shape:
            raise InputShapeError("virtual_object_twist", name, array.shape, shape)
        if not np.all(np.isfinite(array)):
            raise NonFiniteInputError("virtual_object_twist", name, array)
    return np.concatenate([twist[:3] + np.cross(twist[3:], offset), twist[3:]])


def normals_from_positions(robot_positions: np.ndarray) -> np.ndarray:
    """Outward contact normals estimated as n_i = (p_i - pbar) / |p_i - pbar|.

    A stand-in for the known surface normals of paper T eq. 20 when the object is not modelled:
    exact for two robots on opposite faces of a box, both facing its centre.

    Args:
        robot_positions: (N, 3) end-effector positions p_i, world [m], N >= 2.

    Returns:
        (N, 3) unit vectors, world components.

    Raises:
        InputShapeError: not (N, 3) with N >= 2.
        NonFiniteInputError: a non-finite entry.
        ArgumentRangeError: a robot at the centroid (no direction).
    """
    points = _points("normals_from_positions", "robot_positions", robot_positions)
    if len(points) < 2:
        raise InputShapeError("normals_from_positions", "robot_positions", points.shape, (2, 3))
    offsets = points - points.mean(axis=0)
    lengths = np.linalg.norm(offsets, axis=1)
    if np.min(lengths) <= 1e-9 * max(float(np.max(lengths)), 1e-300):
        raise ArgumentRangeError("normals_from_positions", "robot_positions", points,
                                 "no robot at the centroid of the team")
    result: np.ndarray = offsets / lengths[:, None]
    return result


def relative_translation_directions(normals: np.ndarray) -> np.ndarray:
    """J_r,t n of paper T eq. 20: per consecutive pair (i, i+1), n_i - n_{i+1}, stacked (3(N-1),).

    Args:
        normals: (N, 3) unit outward contact normals n_i, world components, N >= 2.

    Returns:
        (3(N-1),) [1], world components.
    """
    return (normals[:-1] - normals[1:]).ravel()


# ------------------------------------------------------------------------ mapping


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

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        if isinstance(self.robots, bool) or not isinstance(self.robots, int) or self.robots < 2:
            raise ConfigurationError("robots", self.robots, "an integer >= 2")
        for name in ("translation_scale", "rotation_scale", "radius_scale"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "a scaling factor > 0")
        for name in ("velocity_filter_hz", "translation_dead_band_m_s",
                     "rotation_dead_band_rad_s", "radius_dead_band_m_s",
                     "min_fingertip_spread_m"):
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
        self.reset()

    def reset(self) -> None:
        """Forget the differentiation baseline, the filter and the output (zero twists)."""
        self._baseline: tuple[float, np.ndarray, np.ndarray, float] | None = None
        self._filtered = np.zeros(7)  # [cdot_vo (3) m/s, omega_vo (3) rad/s, rdot_vo m/s]
        self._rates = np.zeros(7)  # the same after the dead bands
        self._cooperative = np.zeros(6)
        self._relative = np.zeros(6 * self._pairs)

    def update(self, time_s: float, fingertips: np.ndarray, normals: np.ndarray,
               fresh: bool = True, commanding: bool = True) -> TeamCommand:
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
        points = _points(function, "fingertips", fingertips)
        if len(points) < 2:
            raise InputShapeError(function, "fingertips", points.shape, (2, 3))
        directions = _points(function, "normals", normals, self.config.robots)
        lengths = np.linalg.norm(directions, axis=1)
        if np.min(lengths) < 1e-9:
            raise ArgumentRangeError(function, "normals", directions, "non-zero vectors")
        directions = directions / lengths[:, None]
        period = time_s - self._last_s if math.isfinite(self._last_s) else 0.0
        self._last_s = time_s
        centre, radius = minimum_enclosing_sphere(points)
        self._stopped = False
        raw = np.zeros(7)
        if not fresh:
            self.counts["held_frames"] += 1
        elif self._baseline is not None:
            before_s, before, centre_before, radius_before = self._baseline
            dt = time_s - before_s
            omega = configuration_angular_velocity(
                0.5 * (points + before), (points - before) / dt,
                self.config.min_fingertip_spread_m)
            raw = np.concatenate([(centre - centre_before) / dt, omega,
                                  [(radius - radius_before) / dt]])
        if fresh:
            self._baseline = (time_s, points, centre, radius)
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
        return self.update(held.time_s, held.positions, normals, held.fresh, held.commanding)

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
            _dead_band(self._filtered[3:6], config.rotation_dead_band_rad_s),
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
        def frozen(array: np.ndarray) -> np.ndarray:
            copy = np.array(array, dtype=np.float64)
            copy.flags.writeable = False
            return copy

        return TeamCommand(time_s, frozen(self._cooperative), frozen(self._relative),
                           frozen(centre), radius, frozen(self._rates[:3]),
                           frozen(self._rates[3:6]), float(self._rates[6]), commanding, limited)
