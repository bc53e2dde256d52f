"""The grasped 1 kg box: a free rigid body on compliant frictional patch contacts.

See docs/models.md#arms.

The box (6 DoF, gravity -9.81 m/s^2 along world z) touches

* N robot pads, one per end-effector: a square patch of 4 points in the flange's xy plane,
  pressing on the box face that the pad normal (flange z) faces;
* the table, the plane z = height, under the box's 8 corners (unilateral).

Every contact point (a *probe*: a pad point on a box face, or a box corner on the table) is
a regularised stick-slip contact, vectorised over the points::

    normal:      f_n = max(0, k_n d + c_n ddot),  d the penetration [m];
    tangential:  F_t = -(k_t delta + c_t v_t),    delta the elastic tangential displacement
                 of the probe from its stick point, integrating the sliding velocity v_t;
    Coulomb:     |F_t| <= mu f_n; beyond it the point slips, F_t is scaled to mu f_n and
                 delta is reset to the slip boundary (delta = -F_t / k_t).

The spring k_t regularises Coulomb's discontinuity at zero sliding speed (a stuck contact is
a stiff spring, not an infinite damper), so an explicit step of 0.5 ms stays stable.

Friction of the pads (derivation of :data:`GRIP_FRICTION_COEFFICIENT`): the box's weight
m g = 9.81 N hangs on two pads pressing with the grip force F each; together they hold at most
2 mu F, so the box slips when F < m g / (2 mu). Slip at F = 9 N needs
mu = 9.81 / (2 x 9) = 0.545; a 20 N grip then holds 2 x 0.545 x 20 = 21.8 N, a 2.2x margin on
the weight.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.validation import require_above
from haptic_codegen.runtime.team.rotations import rotation_from_vector

__all__ = [
    "GRAVITY_MPS2",
    "GRIP_FRICTION_COEFFICIENT",
    "SLIP_ONSET_GRIP_N",
    "BoxConfig",
    "ContactConfig",
    "ContactReport",
    "GraspedObject",
    "TableConfig",
    "contact_forces",
]

GRAVITY_MPS2 = 9.81  # [m/s^2], along -z of the world
#: Grip (pad normal) force below which the 1 kg box slips (docs/models.md#arms) [N].
SLIP_ONSET_GRIP_N = 9.0
#: mu = m g / (2 F_slip) for the 1 kg box on two pads (module docstring) [1].
GRIP_FRICTION_COEFFICIENT = 1.0 * GRAVITY_MPS2 / (2.0 * SLIP_ONSET_GRIP_N)
_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class BoxConfig:
    """The grasped object, a homogeneous box.

    Attributes:
        mass_kg: Mass [kg] (1 kg in paper T section V-A).
        size_m: Edge lengths along the box's x, y, z axes, (3,) [m].
        drop_speed_mps: Sinking speed of a box off the table whose touching pads all slip
            (or that no pad touches), relative to the pads, that counts as a drop [m/s].
    """

    mass_kg: float = 1.0
    size_m: tuple[float, float, float] = (0.1, 0.1, 0.1)
    drop_speed_mps: float = 0.1

    def __post_init__(self) -> None:
        """Reject a non-positive mass or size, naming the field."""
        require_above("mass_kg", self.mass_kg)
        if len(self.size_m) != 3:
            raise ConfigurationError("size_m", self.size_m, "three edge lengths [m]")
        for edge in self.size_m:
            require_above("size_m", edge)
        require_above("drop_speed_mps", self.drop_speed_mps)

    @property
    def inertia_kgm2(self) -> np.ndarray:
        """Principal inertia m (b^2 + c^2) / 12 ..., diagonal (3, 3) [kg m^2]."""
        a, b, c = self.size_m
        return self.mass_kg / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


@dataclass(frozen=True)
class ContactConfig:
    """A compliant frictional contact; stiffness and damping are totals over its points.

    Attributes:
        normal_stiffness_n_per_m: k_n of the whole patch [N/m].
        normal_damping_n_s_per_m: c_n of the whole patch [N s/m].
        tangential_stiffness_n_per_m: k_t of the whole patch [N/m].
        tangential_damping_n_s_per_m: c_t of the whole patch [N s/m].
        friction_coefficient: mu [1].
        patch_half_width_m: Half side of the square pad patch (pads only) [m].
    """

    normal_stiffness_n_per_m: float = 2.0e4
    normal_damping_n_s_per_m: float = 60.0
    tangential_stiffness_n_per_m: float = 1.0e4
    tangential_damping_n_s_per_m: float = 30.0
    friction_coefficient: float = GRIP_FRICTION_COEFFICIENT
    patch_half_width_m: float = 0.015

    def __post_init__(self) -> None:
        """Reject non-physical values, naming the field."""
        require_above("normal_stiffness_n_per_m", self.normal_stiffness_n_per_m)
        require_above("tangential_stiffness_n_per_m", self.tangential_stiffness_n_per_m)
        require_above("normal_damping_n_s_per_m", self.normal_damping_n_s_per_m, strict=False)
        require_above("tangential_damping_n_s_per_m", self.tangential_damping_n_s_per_m,
                      strict=False)
        require_above("friction_coefficient", self.friction_coefficient, strict=False)
        require_above("patch_half_width_m", self.patch_half_width_m)


@dataclass(frozen=True)
class TableConfig:
    """The table top, the plane z = height_m (world), under the box.

    Attributes:
        height_m: Height of the table top [m].
        contact: Its contact with the box corners (stiffness totals over 4 resting corners).
    """

    height_m: float = 0.25
    contact: ContactConfig = field(default_factory=lambda: ContactConfig(
        normal_stiffness_n_per_m=1.0e5, normal_damping_n_s_per_m=400.0,
        tangential_stiffness_n_per_m=5.0e4, tangential_damping_n_s_per_m=200.0,
        friction_coefficient=0.4))


def contact_forces(depth: np.ndarray, normal: np.ndarray, velocity: np.ndarray,
                   anchors: np.ndarray, contact: ContactConfig, points: int, dt: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forces on the probes of regularised stick-slip contacts (module docstring).

    Updates ``anchors`` (the elastic tangential displacements delta) in place.

    Args:
        depth: Penetration d of each probe, shape (n,) [m]; d <= 0 is no contact.
        normal: Outward unit normal of the touched surface at each probe, world, (n, 3).
        velocity: Velocity of each probe relative to the surface's material point, (n, 3)
            [m/s].
        anchors: delta of each probe, world, shape (n, 3) [m].
        contact: Stiffness, damping and friction; the totals are shared by ``points``.
        points: Number of points sharing the totals (4 pad points, 4 resting corners).
        dt: Step [s].

    Returns:
        The forces on the probes (n, 3) [N], their normal forces f_n (n,) [N] and whether
        each slips (n,) bool.
    """
    touching = depth > 0.0
    if not touching.any():
        anchors[:] = 0.0
        return np.zeros_like(velocity), np.zeros(len(depth)), touching
    rate = -(velocity * normal).sum(1)  # ddot, > 0 when pressing in
    f_n = (contact.normal_stiffness_n_per_m * depth
           + contact.normal_damping_n_s_per_m * rate) * (touching / points)
    np.maximum(f_n, 0.0, out=f_n)
    v_t = velocity + rate[:, None] * normal
    anchors += v_t * dt
    anchors -= (anchors * normal).sum(1)[:, None] * normal
    anchors *= touching[:, None]
    k_t = contact.tangential_stiffness_n_per_m / points
    f_t = (k_t * anchors + (contact.tangential_damping_n_s_per_m / points) * v_t)
    f_t *= -1.0 * touching[:, None]
    magnitude = np.sqrt((f_t * f_t).sum(1))
    limit = contact.friction_coefficient * f_n
    slipping = magnitude > limit
    if slipping.any():
        scale = np.where(slipping, limit / np.maximum(magnitude, 1e-300), 1.0)
        f_t *= scale[:, None]
        anchors[slipping] = f_t[slipping] / -k_t
    return f_n[:, None] * normal + f_t, f_n, slipping


#: Levi-Civita symbol, S(w)_ik = sum_j w_j LEVI_CIVITA[i, j, k] (S(w) a = w x a).
_LEVI_CIVITA = np.zeros((3, 3, 3))
for _i, _j, _k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _LEVI_CIVITA[_i, _j, _k], _LEVI_CIVITA[_i, _k, _j] = 1.0, -1.0


def _cross_rows(w: np.ndarray, a: np.ndarray) -> np.ndarray:
    """w_n x a_nk for rates w (n, 3) and vectors a (n, m, 3), without np.cross's overhead."""
    skews = np.einsum("nj,ijk->nik", w, _LEVI_CIVITA)  # S(w_n), (n, 3, 3)
    return a @ skews.transpose(0, 2, 1)


_VEE_ROWS, _VEE_COLUMNS = np.array([1, 2, 0]), np.array([2, 0, 1])


def _moment(arms: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Sum_k r_k x F_k of lever arms and forces (..., k, 3), from one 3 x 3 product each.

    Returns:
        Shape (..., 3): sum over k of the moments.
    """
    m = np.swapaxes(arms, -1, -2) @ forces  # m_ij = sum_k r_ki F_kj
    m -= np.swapaxes(m, -1, -2)
    return m[..., _VEE_ROWS, _VEE_COLUMNS]  # (m_12 - m_21, m_20 - m_02, m_01 - m_10)


@dataclass(frozen=True)
class ContactReport:
    """What the contacts did in one step.

    Attributes:
        pad_normal_forces_n: Total normal force of each pad, (N,) [N].
        pad_slipping: Whether any touching point of each pad slips, (N,) bool.
        table_normal_force_n: Total normal force of the table [N].
        falling: Off the table and held by no sticking pad, the box sinks faster than
            drop_speed_mps relative to the touching pads (to the world when none touches).
    """

    pad_normal_forces_n: np.ndarray
    pad_slipping: np.ndarray
    table_normal_force_n: float
    falling: bool


class GraspedObject:
    """The box's state, its contacts with the pads and the table, and its integration.

    Attributes:
        position: Centre of mass, world, (3,) [m].
        velocity: Its velocity, world, (3,) [m/s].
        rotation: Orientation, (3, 3), box axes in world components.
        angular_velocity: World components, (3,) [rad/s].
        drops: Number of drops (rising edges of ``falling``).
    """

    def __init__(self, box: BoxConfig, pads: ContactConfig, table: TableConfig | None,
                 pad_count: int, position: np.ndarray, rotation: np.ndarray | None = None
                 ) -> None:
        """Place the box at rest at ``position`` (world, (3,) [m]) with ``rotation``."""
        self.box, self.pads, self.table = box, pads, table
        self.position = np.array(position, dtype=float)
        self.velocity = np.zeros(3)
        self.rotation = np.eye(3) if rotation is None else np.array(rotation, dtype=float)
        self.angular_velocity = np.zeros(3)
        self.drops = 0
        self._falling = False
        self._half = 0.5 * np.array(box.size_m)
        self._inertia = box.inertia_kgm2
        self._inertia_diagonal = np.diag(self._inertia).copy()
        w = pads.patch_half_width_m
        #: Patch points in the flange frame, (4, 3) [m].
        self.patch = np.array([[w, w, 0.0], [-w, w, 0.0], [-w, -w, 0.0], [w, -w, 0.0]])
        self._pad_anchors = np.zeros((pad_count, 4, 3))
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        self._corners = signs * self._half
        self._table_anchors = np.zeros((8, 3))
        self._table_normals = np.tile(_UP, (8, 1))

    def step(self, pad_positions: np.ndarray, pad_rotations: np.ndarray,
             pad_twists: np.ndarray, dt: float) -> tuple[np.ndarray, ContactReport]:
        """Advance the box by ``dt`` (semi-implicit Euler) under the pads and the table.

        Args:
            pad_positions: Flange positions, world, shape (N, 3) [m].
            pad_rotations: Flange orientations, world, shape (N, 3, 3).
            pad_twists: Flange twists [v; omega], world, shape (N, 6) [m/s | rad/s].
            dt: Step [s].

        Returns:
            The wrench each pad receives at its flange origin, world, (N, 6) [N | N m], and
            the contact report.
        """
        mass, R, half = self.box.mass_kg, self.rotation, self._half
        count = len(pad_positions)
        rows = np.arange(count)
        levers = self.patch @ pad_rotations.transpose(0, 2, 1)  # R_i s_k, (N, 4, 3)
        offsets = levers + (pad_positions - self.position)[:, None, :]  # from the box centre
        in_box = offsets @ R  # box-frame coordinates of the points
        facing = pad_rotations[:, :, 2] @ R  # pad normals in the box frame, (N, 3)
        axis = np.abs(facing).argmax(1)  # the face each pad presses on
        sign = np.where(facing[rows, axis] > 0.0, -1.0, 1.0)  # its outward normal: sign e_axis
        inside = np.abs(in_box) <= half
        inside[rows, :, axis] = True
        d = half[axis][:, None] - sign[:, None] * in_box[rows, :, axis]
        depth = d * (inside.all(2) & (d < 2.0 * half[axis][:, None]))
        normals = np.repeat(sign[:, None] * R.T[axis], 4, axis=0)
        velocities = (pad_twists[:, None, :3] - self.velocity
                      + _cross_rows(pad_twists[:, 3:], levers)
                      - _cross_rows(self.angular_velocity[None, :], offsets))
        on_pads, f_n, slipping = contact_forces(
            depth.reshape(-1), normals, velocities.reshape(-1, 3),
            self._pad_anchors.reshape(-1, 3), self.pads, 4, dt)
        wrenches = np.empty((count, 6))
        wrenches[:, :3] = on_pads.reshape(count, 4, 3).sum(1)
        wrenches[:, 3:] = _moment(levers, on_pads.reshape(count, 4, 3))
        force = np.array([0.0, 0.0, -mass * GRAVITY_MPS2]) - wrenches[:, :3].sum(0)
        torque = -_moment(offsets.reshape(-1, 3), on_pads)
        table_force = 0.0
        if self.table is not None:
            arms = self._corners @ R.T
            corner_depth = self.table.height_m - self.position[2] - arms[:, 2]
            if (corner_depth > 0.0).any() or self._table_anchors.any():
                velocity = self.velocity + _cross_rows(self.angular_velocity[None], arms[None])[0]
                on_box, table_n, _ = contact_forces(corner_depth, self._table_normals, velocity,
                                                    self._table_anchors, self.table.contact, 4,
                                                    dt)
                force += on_box.sum(0)
                torque += _moment(arms, on_box)
                table_force = float(table_n.sum())
        # semi-implicit Euler: velocities first, then positions with the new velocities
        self.velocity += (dt / mass) * force
        self.position += dt * self.velocity
        # Euler's equations in the body frame: I_b wdot_b = tau_b - w_b x I_b w_b
        omega = self.angular_velocity @ R
        momentum = self._inertia_diagonal * omega
        gyroscopic = np.array([omega[1] * momentum[2] - omega[2] * momentum[1],
                               omega[2] * momentum[0] - omega[0] * momentum[2],
                               omega[0] * momentum[1] - omega[1] * momentum[0]])
        omega = omega + (dt / self._inertia_diagonal) * (torque @ R - gyroscopic)
        self.angular_velocity = R @ omega
        self.rotation = rotation_from_vector(dt * self.angular_velocity) @ R
        # a drop: off the table, held by no pad that sticks, and sinking past the pads (or
        # free of them) faster than the threshold; a fast but held descent is not one
        pad_forces = f_n.reshape(count, 4).sum(1)
        pad_slipping = np.asarray(slipping.reshape(count, 4).any(1))
        touching = pad_forces > 0.0
        sinking = self.velocity[2] - (float(pad_twists[touching, 2].mean()) if touching.any()
                                      else 0.0)
        falling = (table_force == 0.0 and bool(np.all(pad_slipping[touching]))
                   and sinking < -self.box.drop_speed_mps)
        if falling and not self._falling:
            self.drops += 1
        self._falling = falling
        return wrenches, ContactReport(pad_forces, pad_slipping, table_force, falling)

    @property
    def anchors(self) -> tuple[np.ndarray, np.ndarray]:
        """The stick-slip anchors delta, world [m]: pad points (N, 4, 3), table corners (8, 3).

        Views of the state (the generated plant reads and writes them in place).
        """
        return self._pad_anchors, self._table_anchors

    @property
    def falling(self) -> bool:
        """Whether the box fell in the last step (the edge detector of ``drops``)."""
        return self._falling

    @falling.setter
    def falling(self, value: bool) -> None:
        self._falling = bool(value)

    def energy(self) -> float:
        """Kinetic plus gravitational energy (zero height at z = 0) [J]."""
        R = self.rotation
        rotational = 0.5 * self.angular_velocity @ (R @ self._inertia @ R.T) @ self.angular_velocity
        return float(0.5 * self.box.mass_kg * self.velocity @ self.velocity + rotational
                     + self.box.mass_kg * GRAVITY_MPS2 * self.position[2])
