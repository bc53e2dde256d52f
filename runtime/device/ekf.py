"""The per-tick EKF of any generated device: one native call a tick, fed the measured current.

See docs/models.md#estimator and docs/devices.md#simulating-a-device. :class:`DeviceEstimator`
binds a package's generated EKF tick (``--estimator``) with the gains of its hardware
(:class:`DeviceHardware`, from the package's MANIFEST.json).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from haptic_codegen.runtime.core.checks import vector
from haptic_codegen.runtime.core.errors import ConfigurationError, InputShapeError
from haptic_codegen.runtime.device.estimator import (
    FORCE_OUTPUT_SECTION_RATIO,
    EstimatorConfig,
    EstimatorTickResult,
)
from haptic_codegen.runtime.device.package import DevicePackage, PackageLayout

__all__ = ["DeviceEstimator", "DeviceHardware"]


@dataclass(frozen=True, eq=False)
class DeviceHardware:
    """A device package's hardware as its estimator sees it (:class:`EstimatorHardware`).

    Per joint: the encoder step 2 pi / (N (4 if x4) G), the joint torque per ampere G K_t
    and the current limit; the finest DAC current step of the joints.
    """

    package: DevicePackage
    rate_hz: float

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz

    @property
    def encoder_step_rad(self) -> np.ndarray:
        """(n,) one count of each joint [rad or m]."""
        return np.array([drive.resolution for drive in self.package.drives])

    @property
    def joint_torque_constant_nm_per_a(self) -> np.ndarray:
        """(n,) G K_t [N m/A]."""
        return np.array([drive.joint_torque_constant for drive in self.package.drives])

    @property
    def current_limit_a(self) -> np.ndarray:
        """(n,) I_max [A]."""
        return np.array([drive.current_limit for drive in self.package.drives])

    @property
    def current_resolution_a(self) -> float:
        """The finest current step of the joints' DAC and amplifier [A]."""
        return min(drive.amplifier_gain * drive.dac_step_v for drive in self.package.drives)

    def gains_layout(self, passive: bool) -> PackageLayout:
        """The package's ``estimator_gains[_passive]`` layout."""
        return self.package.layouts[
            f"estimator_gains{'_passive' if passive else ''}"]


class DeviceEstimator:
    """A device package's fused EKF tick with its law, fed the measured current.

    The generated ``estimator_tick_<law>[_passive]_<force_model>`` of the package (written
    with ``--estimator``; docs/models.md#estimator), one native call a tick, as the
    Pantograph's :class:`~haptic_codegen.runtime.pantograph.ekf.Estimator`: the stored torque
    is overwritten with G K_t I_measured before each call, and the posterior F_hat_h also
    goes through the output low-pass of :attr:`EstimatorConfig.force_output_bandwidth_hz`.
    The state is the generated tick's followed by the low-pass's (section 1, then section
    2, m axes each).

    Raises:
        ConfigurationError: a package without the estimator ticks, an unknown law, gains
            out of range.
    """

    def __init__(self, config: EstimatorConfig, package: DevicePackage, rate_hz: float,
                 law: Literal["inertia", "none"] = "inertia") -> None:
        if not package.estimator:
            raise ConfigurationError("package", package.name, "a package generated with "
                                     "--estimator (it has no EKF ticks)")
        if law not in ("inertia", "none"):
            raise ConfigurationError("law", law, "'inertia' or 'none'")
        passive = config.passivity == "tank"
        if passive and law != "inertia":
            raise ConfigurationError("law", law, "'inertia' with passivity='tank'")
        self.config, self.package, self.law = config, package, law
        #: What the package's functions raise where the model cannot be evaluated.
        self.domain_errors = package.domain_errors
        self.hardware = DeviceHardware(package, rate_hz)
        self.gains = config.gains(self.hardware)
        suffix = "_passive" if passive else ""
        self.layout: PackageLayout = package.layouts[
            f"estimator_state_{config.force_model}{suffix}"]
        self._torque = self.layout.slice("torque_applied_previous")
        self._tick: Callable[..., tuple[np.ndarray, ...]] = getattr(
            package.native, f"estimator_tick_{law}{suffix}_{config.force_model}")
        self._initial = getattr(package.native, "estimator_initial_state_"
                                f"{'passive_' if passive else ''}{config.force_model}")
        section = FORCE_OUTPUT_SECTION_RATIO * config.force_output_bandwidth_hz
        self._pole = math.exp(-2.0 * math.pi * section * self.hardware.period_s)

    @property
    def state_size(self) -> int:
        """The generated tick's state and 2 m of the output low-pass."""
        return self.layout.size + 2 * self.package.m

    def initial_state(self, theta: np.ndarray, thetadot: np.ndarray | None = None
                      ) -> np.ndarray:
        """The state at the measured theta (n,), moving at thetadot (n,) (None: at rest)."""
        state = np.zeros(self.state_size)
        state[:self.layout.size] = self._initial(np.asarray(theta, dtype=float), self.gains)
        if thetadot is not None:
            state[self.layout.slice("thetadot_estimate")] = vector(
                "DeviceEstimator.initial_state", "thetadot", thetadot, self.package.n)
        return state

    def restart(self, state: np.ndarray, theta: np.ndarray, thetadot: np.ndarray
                ) -> np.ndarray:
        """The motion states from the encoders, the force estimate and the filters kept."""
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self.state_size,):
            raise InputShapeError("DeviceEstimator.restart", "state", state.shape,
                                  (self.state_size,))
        fresh = self.initial_state(theta, thetadot)
        for name in ("force_estimate", "compensation_filter", "force_rate_estimate"):
            if name in self.layout.slices():
                fresh[self.layout.slice(name)] = state[self.layout.slice(name)]
        fresh[self.layout.size:] = state[self.layout.size:]
        return fresh

    def tick(self, theta: np.ndarray, state: np.ndarray, force_reference: np.ndarray,
             measured_current: np.ndarray | None = None) -> EstimatorTickResult:
        """One tick on theta (n,), the state, F_ref (m,) [N] and the measured currents (n,)."""
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self.state_size,):
            raise InputShapeError("DeviceEstimator.tick", "state", state.shape,
                                  (self.state_size,))
        size, m = self.layout.size, self.package.m
        native = state[:size]
        if measured_current is not None and self.config.torque_feedback == "measured":
            native = native.copy()
            native[self._torque] = self.hardware.joint_torque_constant_nm_per_a * vector(
                "DeviceEstimator.tick", "measured_current", measured_current, self.package.n)
        currents, tick_state, estimate, inertia, motor, scale = self._tick(
            theta, native, force_reference, self.gains)
        pole = self._pole
        first = pole * state[size:size + m] + (1.0 - pole) * estimate
        second = pole * state[size + m:] + (1.0 - pole) * first
        next_state = np.concatenate([tick_state, first, second])
        return EstimatorTickResult(currents, next_state, estimate, second, inertia, motor,
                                   float(scale))
