"""The ATI Nano17-like force sensor of the simulated Pantograph (paper P section V-A).

See docs/hardware.md#pantograph. A stiff spring-damper between the handle point E and the
point it touches; its reading (noise, range clip, 1/320 N quantisation) is published as a
:class:`~haptic_codegen.runtime.core.faults.Sample` with the injected faults applied.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.checks import vector, vector2
from haptic_codegen.runtime.core.faults import FaultSchedule, Sample, SampleStream
from haptic_codegen.runtime.core.validation import require, require_int

__all__ = ["ForceSensor", "ForceSensorConfig"]


@dataclass(frozen=True)
class ForceSensorConfig:
    """ATI Nano17-like force sensor at the handle point E (paper P section V-A; docs/hardware.md).

    The sensor is a stiff spring-damper between E and the point it touches (clamped: it pulls
    as well as pushes); its reading is the force E exerts on that point, in the base frame.
    """

    stiffness_n_per_m: float = 1e4  # [N/m] "a stiff spring (~1e4 N/m)", docs/hardware.md#pantograph
    damping_n_s_per_m: float = 2.0  # [N s/m] "light damping", docs/hardware.md#pantograph
    resolution_n: float = 1.0 / 320.0  # [N] Nano17 Fx, Fy resolution, docs/hardware.md#pantograph
    range_n: float = 12.0  # [N] Fx, Fy range of the Nano17 SI-12-0.12 calibration (ATI)
    noise_std_n: float = 0.0  # [N] std of Gaussian noise per axis, before quantisation
    noise_seed: int = 0  # seed of the noise's numpy Generator (reseeded by reset())

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        for name in ("stiffness_n_per_m", "resolution_n", "range_n"):
            value = getattr(self, name)
            require(name, value, value > 0.0, "> 0 (SI units)")
        for name in ("damping_n_s_per_m", "noise_std_n"):
            value = getattr(self, name)
            require(name, value, value >= 0.0, ">= 0 (SI units)")
        require_int("noise_seed", self.noise_seed, 0, 2**63 - 1)


class ForceSensor:
    """A force sensor between the handle point E and a contact point, ``axes`` components.

    Two axes (Fx, Fy) for the Pantograph's Nano17; one per task axis of a device.

    Args:
        config: The sensor; default Nano17-like, noise-free.
        schedule: Faults injected into the reading [N]; channel k = the k-th axis.
        axes: Number of force components, >= 1.
    """

    def __init__(self, config: ForceSensorConfig | None = None,
                 schedule: FaultSchedule | None = None, axes: int = 2) -> None:
        self.config = config if config is not None else ForceSensorConfig()
        require_int("axes", axes, 1, 6)
        self.axes = axes
        self._stream: SampleStream[np.ndarray] = SampleStream(schedule, channels=axes)
        self._rng = np.random.default_rng(self.config.noise_seed)

    def contact_force(self, handle_position: np.ndarray, handle_velocity: np.ndarray,
                      contact_position: np.ndarray, contact_velocity: np.ndarray) -> np.ndarray:
        """True force the handle exerts on the contact point (F_h of docs/models.md#dobc) [N].

        F = k (p_E - p_c) + b (v_E - v_c); the handle receives -F.

        Args:
            handle_position: p_E, (2,) base frame [m].
            handle_velocity: v_E, (2,) [m/s].
            contact_position: p_c, (2,) the touched point where F = 0 at rest [m].
            contact_velocity: v_c, (2,) [m/s] (zeros for a sensor fixed to the base).

        Returns:
            (2,) force in the base frame [N].
        """
        name = "ForceSensor.contact_force"
        dp = vector2(name, "handle_position", handle_position) - vector2(
            name, "contact_position", contact_position)
        dv = vector2(name, "handle_velocity", handle_velocity) - vector2(
            name, "contact_velocity", contact_velocity)
        return self.config.stiffness_n_per_m * dp + self.config.damping_n_s_per_m * dv

    def measure(self, force_n: np.ndarray) -> tuple[np.ndarray, bool]:
        """Fault-free reading of a true force: noise, range clip, quantisation.

        Args:
            force_n: (axes,) true force [N].

        Returns:
            ((axes,) reading, a multiple of ``resolution_n`` [N], whether the range clipped it).
        """
        c = self.config
        force = vector("ForceSensor.measure", "force_n", force_n, self.axes)
        if c.noise_std_n > 0.0:
            force = force + self._rng.normal(0.0, c.noise_std_n, size=self.axes)
        clipped = bool(np.any(np.abs(force) > c.range_n))
        force = np.clip(force, -c.range_n, c.range_n)
        return np.round(force / c.resolution_n) * c.resolution_n, clipped

    def sample(self, force_n: np.ndarray, time_s: float) -> Sample[np.ndarray]:
        """Read a true force (2,) [N] at ``time_s`` [s], with the injected faults.

        Returns:
            A sample whose value is the (2,) reading [Fx, Fy] in the base frame [N].
        """
        reading, clipped = self.measure(force_n)
        return self._stream.publish(reading, time_s, clipped)

    def read(self, handle_position: np.ndarray, handle_velocity: np.ndarray,
             contact_position: np.ndarray, contact_velocity: np.ndarray,
             time_s: float) -> Sample[np.ndarray]:
        """Read the sensor at ``time_s`` [s] (arguments as in :meth:`contact_force`).

        Returns:
            A sample whose value is the (2,) reading [Fx, Fy] in the base frame [N].
        """
        force = self.contact_force(handle_position, handle_velocity, contact_position,
                                   contact_velocity)
        reading, clipped = self.measure(force)
        return self._stream.publish(reading, time_s, clipped)

    @property
    def last_sample(self) -> Sample[np.ndarray] | None:
        """The latest sample returned by :meth:`read`, or None."""
        return self._stream.last

    def reset(self) -> None:
        """Forget the previous sample and reseed the noise generator."""
        self._stream.reset()
        self._rng = np.random.default_rng(self.config.noise_seed)
