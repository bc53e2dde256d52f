"""The DOBC controller of any generated device: one native call a tick.

See docs/devices.md#simulating-a-device and docs/models.md#dobc. :class:`DeviceController`
calls the package's fused tick ``control_tick_<law>_<observer>`` (paper P eqs. 18-24 as
corrected in docs/models.md#dobc, on the device's task-space model) with the gains packed from
:class:`ControllerSettings` and the package's hardware: per joint the joint torque per ampere
G K_t (gear included) and the current limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.device.package import DevicePackage

__all__ = ["ControllerSettings", "DeviceController", "DeviceTick"]

LAWS = ("none", "coriolis", "literal", "inertia")
OBSERVERS = ("printed", "corrected", "momentum")


@dataclass(frozen=True)
class ControllerSettings:
    """Law, observer, rate and filters of the DOBC tick (the Pantograph's defaults).

    Attributes:
        law: ``inertia`` (default), ``literal``, ``coriolis`` or ``none`` (docs/models.md#dobc).
        observer: ``corrected`` (default), ``printed`` (paper P eq. 22) or ``momentum``.
        rate_hz: Control rate [Hz].
        observer_gain_radps: Observer bandwidth g [rad/s].
        velocity_cutoff_hz: Low-pass of the encoder finite difference [Hz].
        acceleration_cutoff_hz: Low-pass of the acceleration estimate [Hz].
        null_space_damping: D of the null-space torque N^T (g - D thetadot) of a redundant
            device (n > m) [N m s/rad], every joint
            (docs/models.md#rotational-and-redundant-task-spaces).
    """

    law: str = "inertia"
    observer: str = "corrected"
    rate_hz: float = 1000.0
    observer_gain_radps: float = 23.0
    velocity_cutoff_hz: float = 400.0
    acceleration_cutoff_hz: float = 40.0
    null_space_damping: float = 0.01

    def __post_init__(self) -> None:
        """Reject an unknown law or observer and rates beyond Nyquist, naming the field."""
        if self.law not in LAWS:
            raise ConfigurationError("law", self.law, f"one of {LAWS}")
        if self.observer not in OBSERVERS:
            raise ConfigurationError("observer", self.observer, f"one of {OBSERVERS}")
        for name in ("rate_hz", "observer_gain_radps", "velocity_cutoff_hz",
                     "acceleration_cutoff_hz"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigurationError(name, value, "a finite number > 0")
        for name in ("velocity_cutoff_hz", "acceleration_cutoff_hz"):
            if getattr(self, name) >= 0.5 * self.rate_hz:
                raise ConfigurationError(name, getattr(self, name),
                                         f"below the Nyquist rate {0.5 * self.rate_hz} Hz")
        if self.observer_gain_radps >= math.pi * self.rate_hz:
            raise ConfigurationError("observer_gain_radps", self.observer_gain_radps,
                                     f"below pi / T = {math.pi * self.rate_hz:.0f} rad/s")

    @property
    def period_s(self) -> float:
        """Control period T [s]."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class DeviceTick:
    """Outputs of one DOBC tick (SI units, root frame).

    Attributes: currents (n,) [A], the next state, F_hat_h, F_inertia and F_m (m,) [N],
    and the saturation scale [1].
    """

    currents: np.ndarray
    state: np.ndarray
    force_estimate: np.ndarray
    inertia_force: np.ndarray
    motor_force: np.ndarray
    saturation_scale: float


class DeviceController:
    """The fused DOBC tick of a device package with its gains (module docstring).

    Args:
        package: The loaded package.
        settings: Law, observer, rate, filters.

    Raises:
        ConfigurationError: the package lacks the tick of that law and observer.
    """

    def __init__(self, package: DevicePackage, settings: ControllerSettings) -> None:
        self.package, self.settings = package, settings
        name = ("control_tick" if (settings.law, settings.observer) == ("inertia", "corrected")
                else f"control_tick_{settings.law}_{settings.observer}")
        if not hasattr(package.native, name):
            raise ConfigurationError("law, observer", (settings.law, settings.observer),
                                     f"a tick the package '{package.name}' has (no {name}: "
                                     f"generate it with --dobc)")
        self._tick = getattr(package.native, name)
        drives = package.drives
        layout = package.layouts["control_gains"]
        extra = ({"null_space_damping": np.full(package.n, settings.null_space_damping)}
                 if "null_space_damping" in layout.slices() else {})
        self.gains: np.ndarray = layout.pack(
            extra, control_period_s=settings.period_s,
            observer_gain_radps=settings.observer_gain_radps,
            velocity_cutoff_hz=settings.velocity_cutoff_hz,
            acceleration_cutoff_hz=settings.acceleration_cutoff_hz,
            torque_constant_nm_per_a=[d.joint_torque_constant for d in drives],
            current_limit_a=[d.current_limit for d in drives])
        self._layout = package.layouts["control_state"]

    def initial_state(self, theta: np.ndarray, thetadot: np.ndarray | None = None
                      ) -> np.ndarray:
        """The controller state at the measured joint coordinates theta (n,) [rad or m].

        At rest, or with the rate estimate at ``thetadot`` (n,) [rad/s or m/s] (a device
        grasped while moving, as the Pantograph's simulation starts).
        """
        state = np.zeros(self._layout.size)
        state[self._layout.slice("theta_previous")] = theta
        if thetadot is not None:
            state[self._layout.slice("thetadot_estimate")] = thetadot
        return state

    def tick(self, theta: np.ndarray, state: np.ndarray, force_reference: np.ndarray
             ) -> DeviceTick:
        """One tick: measured theta (n,), the state, F_ref (m,) [N] -> :class:`DeviceTick`."""
        currents, state, estimate, inertia, motor, scale = self._tick(
            theta, state, force_reference, self.gains)
        return DeviceTick(currents, state, estimate, inertia, motor, float(scale))
