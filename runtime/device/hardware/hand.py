"""The operator's hand and its trajectories ("human hand model", paper P section V).

See docs/hardware.md#pantograph.

A mass-spring-damper hand (m 0.1-0.3 kg, k 100-300 N/m, b 2-5 N s/m) tracks a reference
trajectory and holds the handle through a stiff grasp spring-damper (``HandConfig.model =
"grasp"``, the generated plant) or rigidly, its mass on the handle (``"rigid"``,
:mod:`haptic_codegen.runtime.pantograph.hardware.rigid_hand`); the force of that grasp
is the TRUE hand-handle interaction force, F_h in the sign convention of docs/models.md#dobc
(M_n xddot + C_n xdot = F_m - F_h: F_h is the force the handle exerts on the hand).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from haptic_codegen.runtime.core.checks import vector2
from haptic_codegen.runtime.core.errors import ConfigurationError, InputShapeError
from haptic_codegen.runtime.core.validation import require

__all__ = [
    "HAND_MODELS",
    "HandConfig",
    "HandState",
    "HandTrajectory",
    "HumanHand",
    "Sinusoid",
    "Stationary",
    "Sweep",
]


class HandTrajectory(Protocol):
    """The reference motion of the operator's hand (paper P section V-C, D).

    See docs/hardware.md#pantograph.
    """

    def position(self, time_s: float) -> np.ndarray:
        """(2,) reference point in the base frame [m] at ``time_s`` [s]."""
        ...

    def velocity(self, time_s: float) -> np.ndarray:
        """(2,) its velocity [m/s] at ``time_s`` [s]."""
        ...


@dataclass(frozen=True, eq=False)
class Stationary:
    """A hand held still at ``point``, (2,) base frame [m]."""

    point: np.ndarray  # (2,) [m]

    def __post_init__(self) -> None:
        """Validate and freeze ``point``."""
        object.__setattr__(self, "point", _frozen2("point", self.point))

    def position(self, time_s: float) -> np.ndarray:
        """(2,) ``point`` [m]."""
        return self.point

    def velocity(self, time_s: float) -> np.ndarray:
        """Zeros of the shape of ``point`` [m/s]."""
        return np.zeros_like(self.point)


@dataclass(frozen=True, eq=False)
class Sinusoid:
    """r(t) = centre + amplitude sin(2 pi f t + phase), per axis.

    Paper P's slow motion is f ~ 0.5 Hz, its fast motion 2-3 Hz (docs/experiments.md#paper-p C).
    """

    centre: np.ndarray  # (2,) [m] base frame
    amplitude: np.ndarray  # (2,) [m] per axis (a negative entry flips that axis)
    frequency_hz: float  # [Hz] >= 0
    phase_rad: float = 0.0  # [rad]

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        object.__setattr__(self, "centre", _frozen2("centre", self.centre))
        object.__setattr__(self, "amplitude", _frozen2("amplitude", self.amplitude, self.centre))
        require("frequency_hz", self.frequency_hz, self.frequency_hz >= 0.0, ">= 0 Hz")
        require("phase_rad", self.phase_rad, True, "a finite angle in rad")

    def position(self, time_s: float) -> np.ndarray:
        """(2,) r(t) [m]."""
        angle = 2.0 * math.pi * self.frequency_hz * time_s + self.phase_rad
        return self.centre + self.amplitude * math.sin(angle)

    def velocity(self, time_s: float) -> np.ndarray:
        """(2,) r'(t) = 2 pi f amplitude cos(2 pi f t + phase) [m/s]."""
        omega = 2.0 * math.pi * self.frequency_hz
        return omega * self.amplitude * math.cos(omega * time_s + self.phase_rad)

    def sample(self, times_s: np.ndarray) -> np.ndarray:
        """[r, r'] at many instants at once, (n, 2 m) [m, m/s] (the fast path's input)."""
        omega = 2.0 * math.pi * self.frequency_hz
        angle = omega * np.asarray(times_s)[:, None] + self.phase_rad
        return np.hstack([self.centre + self.amplitude * np.sin(angle),
                          omega * self.amplitude * np.cos(angle)])


@dataclass(frozen=True, eq=False)
class Sweep:
    """Back and forth along start-end at constant speed, with smooth turnarounds.

    For the positioning-by-force experiment (docs/experiments.md#paper-p D, paper P Figs. 12-13).
    Each reversal
    takes ``turnaround_s``, the speed along the line following v cos(pi tau / T): velocity
    and acceleration are continuous, and the turnarounds peak exactly at ``start`` and
    ``end``. At t = 0 the hand is at ``start``, at rest, about to move towards ``end``.
    """

    start: np.ndarray  # (2,) [m] base frame
    end: np.ndarray  # (2,) [m]
    speed_mps: float  # [m/s] cruise speed v > 0
    turnaround_s: float = 0.2  # [s] T, duration of one reversal; v T / pi < |end - start| / 2

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        object.__setattr__(self, "start", _frozen2("start", self.start))
        object.__setattr__(self, "end", _frozen2("end", self.end, self.start))
        length = float(np.linalg.norm(self.end - self.start))
        if length == 0.0:
            raise ConfigurationError("end", self.end.tolist(), "a point other than start")
        require("speed_mps", self.speed_mps, self.speed_mps > 0.0, "> 0 m/s")
        limit = math.pi * length / (2.0 * self.speed_mps)
        require("turnaround_s", self.turnaround_s, 0.0 < self.turnaround_s < limit,
                 f"in (0, pi |end - start| / (2 speed) = {limit:.4g}) s")

    @property
    def period_s(self) -> float:
        """Duration of one back-and-forth cycle, 2 T + 2 (L - 2 v T / pi) / v [s]."""
        length = float(np.linalg.norm(self.end - self.start))
        ramp = self.speed_mps * self.turnaround_s / math.pi
        return 2.0 * self.turnaround_s + 2.0 * (length - 2.0 * ramp) / self.speed_mps

    def _along(self, time_s: float) -> tuple[float, float]:
        """(distance from start [m], speed along start->end [m/s]) at ``time_s``."""
        v, T = self.speed_mps, self.turnaround_s
        length = float(np.linalg.norm(self.end - self.start))
        d = v * T / math.pi  # distance covered in half a turnaround
        cruise = (length - 2.0 * d) / v
        t = time_s % self.period_s
        if t < T / 2:  # leaving start
            return d * (1.0 - math.cos(math.pi * t / T)), v * math.sin(math.pi * t / T)
        t -= T / 2
        if t < cruise:  # towards end
            return d + v * t, v
        t -= cruise
        if t < T:  # reversal at end
            return length - d + d * math.sin(math.pi * t / T), v * math.cos(math.pi * t / T)
        t -= T
        if t < cruise:  # back towards start
            return length - d - v * t, -v
        t -= cruise  # arriving at start
        return d - d * math.sin(math.pi * t / T), -v * math.cos(math.pi * t / T)

    def position(self, time_s: float) -> np.ndarray:
        """(2,) point on the segment [m]."""
        distance, _ = self._along(time_s)
        direction = (self.end - self.start) / np.linalg.norm(self.end - self.start)
        return self.start + distance * direction

    def velocity(self, time_s: float) -> np.ndarray:
        """(2,) velocity along the segment [m/s]."""
        _, speed = self._along(time_s)
        return speed * (self.end - self.start) / np.linalg.norm(self.end - self.start)


def _frozen2(name: str, value: object, like: np.ndarray | None = None) -> np.ndarray:
    """``value`` as a read-only finite 1-D array (the shape of ``like`` when given).

    One entry per task axis of the device: (2,) on the Pantograph's x, y.

    Raises:
        ConfigurationError: naming ``name``, for a non-finite value or the wrong shape.
    """
    array = np.array(value, dtype=np.float64)
    shape = "a finite 1-D vector" if like is None else f"a finite {like.shape} vector"
    if (array.ndim != 1 or array.size == 0 or (like is not None and array.shape != like.shape)
            or not np.all(np.isfinite(array))):
        raise ConfigurationError(name, value, f"{shape} in SI units (one entry per task axis)")
    array.flags.writeable = False
    return array


#: docs/hardware.md#pantograph ranges of a human hand; values outside warn (UserWarning) but are
#: accepted.
#: The hand models: the grasp spring (generated plant) and the rigid hand (its mass on E).
HAND_MODELS: tuple[str, ...] = ("grasp", "rigid")
_HUMAN_RANGES = {"mass_kg": (0.1, 0.3), "stiffness_n_per_m": (100.0, 300.0),
                 "damping_n_s_per_m": (2.0, 5.0)}


@dataclass(frozen=True)
class HandConfig:
    """Operator's hand: mass-spring-damper about a reference, and its grasp (docs/hardware.md).

    Values outside docs/hardware.md#pantograph's human ranges (m 0.1-0.3 kg, k 100-300 N/m, b 2-5 N
    s/m) are
    accepted with a UserWarning; non-positive values raise ConfigurationError.

    ``model``: ``grasp`` (default) holds the handle through the fingertip spring-damper
    k_g, b_g; ``rigid`` puts the hand's mass on the handle point E (k_g, b_g unused), the
    limit of an infinitely stiff grasp
    (:mod:`haptic_codegen.runtime.pantograph.hardware.rigid_hand`).
    """

    mass_kg: float = 0.2  # [kg] m, docs/hardware.md#pantograph range 0.1-0.3
    stiffness_n_per_m: float = 200.0  # [N/m] k, docs/hardware.md#pantograph range 100-300
    damping_n_s_per_m: float = 3.5  # [N s/m] b, docs/hardware.md#pantograph range 2-5
    grasp_stiffness_n_per_m: float = 2000.0  # [N/m] k_g of the fingertip-handle contact
    grasp_damping_n_s_per_m: float = 10.0  # [N s/m] b_g of the fingertip-handle contact
    model: Literal["grasp", "rigid"] = "grasp"  # how the hand holds the handle

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        if self.model not in HAND_MODELS:
            raise ConfigurationError("model", self.model,
                                     f"one of {HAND_MODELS} (the hand model)")
        for name in ("mass_kg", "stiffness_n_per_m", "damping_n_s_per_m",
                     "grasp_stiffness_n_per_m", "grasp_damping_n_s_per_m"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "> 0 (SI units)")
        for name, (low, high) in _HUMAN_RANGES.items():
            value = getattr(self, name)
            if not low <= value <= high:
                warnings.warn(f"HandConfig.{name} = {value} is outside the human range "
                              f"[{low}, {high}] of docs/hardware.md#pantograph", UserWarning,
                stacklevel=3)


@dataclass(frozen=True, eq=False)
class HandState:
    """State of the hand mass: position and velocity, (2,) each, base frame [m], [m/s]."""

    position: np.ndarray  # (2,) [m]
    velocity: np.ndarray  # (2,) [m/s]

    def __post_init__(self) -> None:
        """Validate and freeze the vectors."""
        for name in ("position", "velocity"):
            value = vector2("HandState", name, getattr(self, name)).copy()
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    def as_vector(self) -> np.ndarray:
        """(4,) [x, y, xdot, ydot] [m, m/s], the layout of :meth:`HumanHand.derivative`."""
        return np.concatenate([self.position, self.velocity])

    @classmethod
    def from_vector(cls, vector: np.ndarray) -> HandState:
        """From a (4,) [x, y, xdot, ydot] vector [m, m/s]."""
        array = np.asarray(vector, dtype=np.float64)
        if array.shape != (4,):
            raise InputShapeError("HandState.from_vector", "vector", array.shape, (4,))
        return cls(array[:2], array[2:])


@dataclass(frozen=True)
class HumanHand:
    """The operator's hand tracking a trajectory and grasping the handle (docs/hardware.md).

    m xddot = k (r - x) + b (rdot - xdot) + F_h, with the grasp force on the hand
    F_h = k_g (p_E - x) + b_g (v_E - xdot): F_h is the force the handle exerts on the hand,
    the force the operator feels, so the handle obeys M_n xddot + C_n xdot = F_m - F_h.

    Args:
        trajectory: The reference r(t) the hand's impedance is centred on.
        config: The hand; default m = 0.2 kg, k = 200 N/m, b = 3.5 N s/m.
    """

    trajectory: HandTrajectory
    config: HandConfig = field(default_factory=HandConfig)

    def initial_state(self, time_s: float = 0.0) -> HandState:
        """The hand on its reference at ``time_s`` [s]: x = r(t), xdot = rdot(t)."""
        return HandState(self.trajectory.position(time_s), self.trajectory.velocity(time_s))

    def interaction_force_on_hand(self, state: HandState, handle_position: np.ndarray,
                                  handle_velocity: np.ndarray) -> np.ndarray:
        """The true felt force F_h = k_g (p_E - x) + b_g (v_E - xdot), (2,) [N].

        Args:
            state: The hand's state.
            handle_position: p_E, (2,) handle point E in the base frame [m].
            handle_velocity: v_E, (2,) [m/s].

        Returns:
            (2,) force the handle exerts on the hand (minus the force on the handle) [N].
        """
        name = "HumanHand.interaction_force_on_hand"
        p = vector2(name, "handle_position", handle_position)
        v = vector2(name, "handle_velocity", handle_velocity)
        c = self.config
        return (c.grasp_stiffness_n_per_m * (p - state.position)
                + c.grasp_damping_n_s_per_m * (v - state.velocity))

    def free_derivative(self, state: HandState, time_s: float) -> np.ndarray:
        """d/dt [x, xdot] of a hand not touching the handle (F_h = 0), (4,) [m/s, m/s^2]."""
        c = self.config
        r, rdot = self.trajectory.position(time_s), self.trajectory.velocity(time_s)
        force = (c.stiffness_n_per_m * (r - state.position)
                 + c.damping_n_s_per_m * (rdot - state.velocity))
        return np.concatenate([state.velocity, force / c.mass_kg])

    def derivative(self, state: HandState, handle_position: np.ndarray,
                   handle_velocity: np.ndarray, time_s: float) -> np.ndarray:
        """d/dt [x, xdot] of the hand grasping the handle, (4,) [m/s, m/s^2], for RK4.

        Args:
            state: The hand's state.
            handle_position: p_E, (2,) base frame [m], at the same integration stage.
            handle_velocity: v_E, (2,) [m/s].
            time_s: Time [s] of the stage.
        """
        grasp = self.interaction_force_on_hand(state, handle_position, handle_velocity)
        rate = self.free_derivative(state, time_s)
        rate[2:] += grasp / self.config.mass_kg
        return rate
