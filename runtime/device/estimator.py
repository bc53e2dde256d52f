"""The EKF estimator's settings and its per-tick loop wrapper, for any device.

See docs/models.md#estimator. :class:`EstimatorConfig` holds the settings of the generated
EKF tick and its ``inertia`` law (the Pantograph's and any user device's,
``haptic-codegen codegen ... --estimator``); :meth:`EstimatorConfig.gains` packs them with a
device's hardware (:class:`EstimatorHardware`: the tick rate, per joint the encoder step, the
joint torque per ampere and the current limit, the DAC's current step) into the gains layout
of that device. :class:`LoopEstimator` runs a per-tick estimator (the Pantograph's
:class:`~haptic_codegen.runtime.pantograph.ekf.Estimator`, a device's
:class:`~haptic_codegen.runtime.device.ekf.DeviceEstimator`) in a control loop, in step whether
or not it renders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError, DomainError

__all__ = ["FORCE_MODELS", "FORCE_OUTPUT_SECTION_RATIO", "PASSIVITY_MODES", "EstimatorConfig",
           "EstimatorHardware", "EstimatorTickResult", "HasHardware", "LoopEstimator",
           "TickEstimator"]

#: The force models of the generated EKF ticks (docs/models.md#estimator).
FORCE_MODELS: tuple[str, ...] = ("random_walk", "integrated")
#: -3 dB frequency of one first-order section over that of the cascade of two: the cascade's
#: |H(f)|^2 = 1 / (1 + (f / f_s)^2)^2 is 1/2 at f = f_s sqrt(sqrt(2) - 1) = 0.6436 f_s.
FORCE_OUTPUT_SECTION_RATIO = 1.0 / math.sqrt(math.sqrt(2.0) - 1.0)
PASSIVITY_MODES: tuple[str, ...] = ("off", "tank")


class EstimatorHardware(Protocol):
    """What the estimator's gains are derived from (SI units; joint quantities).

    ``encoder_step_rad``, ``joint_torque_constant_nm_per_a`` and ``current_limit_a`` are one
    value for all joints (the Pantograph) or one per joint, as the device's gains layout.
    """

    @property
    def rate_hz(self) -> float:
        """Control tick rate [Hz]."""
        ...

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        ...

    @property
    def encoder_step_rad(self) -> float | np.ndarray:
        """One encoder count of joint coordinate [rad or m]."""
        ...

    @property
    def joint_torque_constant_nm_per_a(self) -> float | np.ndarray:
        """Joint torque per motor ampere G K_t [N m/A]."""
        ...

    @property
    def current_limit_a(self) -> float | np.ndarray:
        """Largest commanded current [A]."""
        ...

    @property
    def current_resolution_a(self) -> float:
        """One DAC code through the amplifier [A]."""
        ...

    def gains_layout(self, passive: bool) -> Packable:
        """The device's estimator gains layout (``_passive`` with the passivity layer)."""
        ...


class _Sliced(Protocol):
    """A layout's field lookup (the toolkit's or a device package's layout)."""

    def slice(self, name: str) -> slice:
        """The entries of one field."""
        ...


class Packable(Protocol):
    """A layout (the toolkit's or a device package's copy): packs gains by name."""

    def pack(self, values: Any = None, **named: object) -> np.ndarray:
        """A vector from every field's value, by name."""
        ...

    def slices(self) -> dict[str, slice]:
        """Every field's entries, by name."""
        ...


@runtime_checkable
class HasHardware(Protocol):
    """Anything that describes its hardware (e.g. a simulation configuration)."""

    def hardware_description(self) -> EstimatorHardware:
        """The hardware the estimator's gains are derived from."""
        ...


_Describes = HasHardware

@dataclass(frozen=True)
class EstimatorConfig:
    """Settings of the EKF estimator and its ``inertia`` law (docs/models.md#estimator).

    Attributes:
        force_model: ``random_walk`` (default: f' white) or ``integrated`` (f'' white, a
            force and its rate as states; on the Nano17 clamp at f_c = 14 Hz it keeps a
            quantisation limit cycle of up to 10 mN standard deviation, the random walk one
            of up to 2.2 mN).
        torque_constant_tolerance: epsilon, relative K_t uncertainty [1] (0.05: the motor's
            catalogue value is a nominal one; an assumption, not a measured spread).
        force_amplitude_n: A of the force model's intensity [N].
        hand_bandwidth_hz: f_h of the force model's intensity [Hz].
        compensation_cutoff_hz: f_c of the filter H of the law [Hz]; bounded by the
            stability of experiment A on the Nano17 clamp (docs/models.md#estimator). At
            1 kHz with the ``random_walk`` model the clamp keeps a bounded quantisation
            limit cycle of 2.2 mN (standard deviation) at 14 Hz, 4.6 mN at 18 Hz (the
            setting that meets both transparency targets) and 11.5 mN at 20 Hz; with the
            ``integrated`` model 14 Hz is stable, 16 Hz oscillates (6-8 mN) and 18 Hz and
            above diverge.
        compensation_damping: zeta of H [1].
        compensation_lead_periods: T_d of H in control periods (1: the law's force is the
            inertia force of the last period and acts over the next one).
        force_output_bandwidth_hz: -3 dB frequency f_b [Hz] of the low-pass of
            :attr:`EstimatorTickResult.filtered_force`: two cascaded first-order sections,
            each y += (1 - a)(u - y) with a = exp(-2 pi f_s T), f_s = f_b / sqrt(sqrt(2) - 1)
            = 1.554 f_b (unity gain at 0 Hz, -40 dB/decade above f_s, no overshoot). The
            default 20 Hz takes the raw estimate's ~55 mN RMS of quantisation noise (>99 %
            above 50 Hz) to 1-3 mN while a 2 Hz hand force passes with 0.4 % attenuation and
            a 6.7 degree lag (at 1 kHz the recursion is 3 dB down at 20.05 Hz;
            docs/models.md#estimator). Used by the per-tick estimators
            only (not by the generated tick or its scan).
        torque_feedback: ``measured`` (default: the prediction uses N K_t times the current
            the monitor measured) or ``commanded`` (the generated tick's own assumption, that
            its command reached the motors; for comparison). Used by the per-tick estimators only.
        passivity: ``off`` (default: the tick ``estimator_tick_<law>_<force_model>``) or
            ``tank``: the compensation through the passivity observer and controller of
            docs/models.md#passivity (Hannaford and Ryu, "Time-domain passivity control of
            haptic interfaces"), the tick ``estimator_tick_inertia_passive_<force_model>``
            (law ``inertia`` only; the per-tick estimators only, not the whole-run scan).
        passivity_tank_j: E_max [J], the energy the compensation may generate beyond the
            kinetic energy of the mass it cancels (the tank's capacity and initial level).
        passivity_damping_limit_n_s_per_m: alpha_max [N s/m], the largest damping of the
            passivity controller (below 2 M_n / T, 70 N s/m for the Pantograph at home).
        passivity_band_hz: f_p [Hz], the layer observes and damps the compensation's
            exchange above it (0: the whole band, Hannaford and Ryu's observer).
        passivity_refill_n_s_per_m: b_r [N s/m], the tank is refilled with b_r |v|^2, the
            dissipation of a damper the layer assumes of the device and the hand (0: none).
        null_space_damping: D [N m s/rad] of the null-space torque of a redundant device
            (n > m), every joint; unused by square devices.
    """

    force_model: str = "random_walk"
    torque_constant_tolerance: float = 0.05
    force_amplitude_n: float = 0.5
    hand_bandwidth_hz: float = 5.0
    compensation_cutoff_hz: float = 14.0
    compensation_damping: float = 0.7
    compensation_lead_periods: float = 1.0
    force_output_bandwidth_hz: float = 20.0
    torque_feedback: Literal["measured", "commanded"] = "measured"
    passivity: Literal["off", "tank"] = "off"
    passivity_tank_j: float = 1e-3
    passivity_damping_limit_n_s_per_m: float = 20.0
    passivity_band_hz: float = 0.0
    passivity_refill_n_s_per_m: float = 0.0
    null_space_damping: float = 0.01

    def __post_init__(self) -> None:
        """Reject an unknown force model and out-of-range values, naming the field."""
        if self.force_model not in FORCE_MODELS:
            raise ConfigurationError("force_model", self.force_model, f"one of {FORCE_MODELS}")
        if self.torque_feedback not in ("measured", "commanded"):
            raise ConfigurationError("torque_feedback", self.torque_feedback,
                                     "'measured' or 'commanded'")
        if self.passivity not in PASSIVITY_MODES:
            raise ConfigurationError("passivity", self.passivity, f"one of {PASSIVITY_MODES}")
        for name in ("torque_constant_tolerance", "compensation_lead_periods",
                     "passivity_tank_j", "passivity_damping_limit_n_s_per_m", "null_space_damping",
                     "passivity_band_hz", "passivity_refill_n_s_per_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(name, value, "a finite number >= 0")
        for name in ("force_amplitude_n", "hand_bandwidth_hz", "compensation_cutoff_hz",
                     "compensation_damping", "force_output_bandwidth_hz"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigurationError(name, value, "a finite number > 0")

    def force_noise_intensity(self) -> float:
        """The force model's intensity q [N^2/s^3 or N^2/s], omega_h = 2 pi f_h.

        q = A^2 omega_h^3 for ``integrated``, A^2 omega_h for ``random_walk`` (module docstring
        of :mod:`haptic_codegen.runtime.pantograph.estimator`).
        """
        omega = 2.0 * math.pi * self.hand_bandwidth_hz
        power = 3 if self.force_model == "integrated" else 1
        return self.force_amplitude_n**2 * omega**power

    def gains(self, hardware: EstimatorHardware | HasHardware) -> np.ndarray:
        """The gains vector for ``hardware`` (a (10,) or (14,) array).

        Layout ``PANTOGRAPH_ESTIMATOR_GAINS`` (10,), or with ``passivity="tank"``
        ``PANTOGRAPH_ESTIMATOR_GAINS_PASSIVE`` (14,).

        Args:
            hardware: The hardware, or anything with ``hardware_description()`` (such as a
                :class:`~haptic_codegen.runtime.pantograph.simulation.SimulationConfig`).

        Raises:
            ConfigurationError: f_c, the output bandwidth or f_p at or above the Nyquist rate.
        """
        if not hasattr(hardware, "gains_layout"):
            hardware = hardware.hardware_description()
        assert not isinstance(hardware, _Describes)
        nyquist = 0.5 * hardware.rate_hz
        for name in ("compensation_cutoff_hz", "force_output_bandwidth_hz",
                     "passivity_band_hz"):
            if getattr(self, name) >= nyquist:
                raise ConfigurationError(name, getattr(self, name),
                                         f"below the Nyquist rate {nyquist} Hz of the tick "
                                         f"rate {hardware.rate_hz} Hz")
        period = hardware.period_s
        extra: dict[str, object] = ({} if self.passivity == "off" else dict(
            passivity_tank_j=self.passivity_tank_j,
            passivity_damping_limit_n_s_per_m=self.passivity_damping_limit_n_s_per_m,
            passivity_band_hz=self.passivity_band_hz,
            passivity_refill_n_s_per_m=self.passivity_refill_n_s_per_m))
        layout = hardware.gains_layout(self.passivity != "off")
        if "null_space_damping" in layout.slices():  # a redundant device (n > m)
            extra["null_space_damping"] = np.full(np.size(hardware.encoder_step_rad),
                                                  self.null_space_damping)
        return layout.pack(
            extra, control_period_s=period, encoder_step=hardware.encoder_step_rad,
            torque_constant_nm_per_a=hardware.joint_torque_constant_nm_per_a,
            current_limit_a=hardware.current_limit_a,
            torque_constant_tolerance=self.torque_constant_tolerance,
            current_resolution_a=hardware.current_resolution_a,
            force_noise_intensity=self.force_noise_intensity(),
            compensation_cutoff_hz=self.compensation_cutoff_hz,
            compensation_damping=self.compensation_damping,
            compensation_lead_s=self.compensation_lead_periods * period)



@dataclass(frozen=True)
class EstimatorTickResult:
    """Outputs of one estimator tick (SI, base frame).

    Attributes:
        currents: Motor currents after saturation, (n,) [A].
        state: Next estimator state, (the estimator's ``state_size``,).
        force_estimate: F_hat_h, the EKF posterior, (m,) [N] (broadband noise included).
        filtered_force: F_hat_h through the output low-pass, (m,) [N].
        inertia_force: M_n xddot_hat + C_n xdot_hat, (m,) [N].
        motor_force: F_m before saturation, (m,) [N].
        saturation_scale: min(1, I_max / max|I|); 1 when not saturated.
    """

    currents: np.ndarray
    state: np.ndarray
    force_estimate: np.ndarray
    filtered_force: np.ndarray
    inertia_force: np.ndarray
    motor_force: np.ndarray
    saturation_scale: float



class TickEstimator(Protocol):
    """An estimator :class:`LoopEstimator` runs: the Pantograph's or a device's."""

    @property
    def hardware(self) -> EstimatorHardware:
        """Its hardware (the control period)."""
        ...

    @property
    def layout(self) -> _Sliced:
        """The generated tick's state layout."""
        ...

    def initial_state(self, theta: np.ndarray, thetadot: np.ndarray | None = None
                      ) -> np.ndarray:
        """The state at theta moving at thetadot."""
        ...

    def restart(self, state: np.ndarray, theta: np.ndarray, thetadot: np.ndarray
                ) -> np.ndarray:
        """The motion states restarted, the force estimate and filters kept."""
        ...

    def tick(self, theta: np.ndarray, state: np.ndarray, force_reference: np.ndarray,
             measured_current: np.ndarray | None = None) -> EstimatorTickResult:
        """One tick."""
        ...


class LoopEstimator:
    """An :class:`Estimator` as a control loop runs it, in step whether or not it renders.

    The loop calls :meth:`tick` on every tick whose encoder readings are plausible (rendering,
    latched or braking alike) and :meth:`miss` on the others, and sets :attr:`measured` to
    the currents the monitor let through over the period (zero where it cut the drive).
    After missed ticks (or a pose the model cannot evaluate) the estimator restarts at the
    next reading, moving at the finite-difference rate of the last two readings, its force
    estimate and filters kept (:meth:`Estimator.restart`).

    Attributes:
        estimator: The bound estimator.
        state: Its current state, (the estimator's ``state_size``,).
        measured: The monitor's reading over the last period, (n,) [A].
        valid: False after a missed tick, until the next one.
        rates: The slice of the rate estimate thetadot_hat [rad/s] in :attr:`state`.
    """

    def __init__(self, estimator: TickEstimator, theta: np.ndarray, thetadot: np.ndarray
                 ) -> None:
        """Start at the first reading's angles theta (n,), moving at thetadot (n,).

        The state is that of one period before the first reading (the tick predicts one
        period ahead), so the first :meth:`tick` takes the reading at theta.
        """
        self.estimator, self._period = estimator, estimator.hardware.period_s
        self.state = estimator.initial_state(theta - self._period * thetadot, thetadot)
        self.valid = True
        self.measured = np.zeros(np.size(theta))
        self.rates = estimator.layout.slice("thetadot_estimate")
        self._last: tuple[np.ndarray, float] | None = None

    def miss(self) -> None:
        """Note a tick without a plausible reading: restart at the next one."""
        self.valid = False

    def tick(self, theta: np.ndarray, time_s: float, force_reference: np.ndarray
             ) -> EstimatorTickResult | None:
        """One tick on the reading theta (n,) at ``time_s`` [s], F_ref (m,) [N].

        Returns:
            The tick's outputs, or None where the model cannot be evaluated at the pose (a
            DomainError: render nothing; the estimator restarts at the next reading).
        """
        if not self.valid and self._last is not None:
            previous, then = self._last
            rate = (theta - previous) / (time_s - then)
            self.state = self.estimator.restart(self.state, theta - self._period * rate, rate)
        self._last = (theta, time_s)
        try:
            result = self.estimator.tick(theta, self.state, force_reference, self.measured)
        except getattr(self.estimator, "domain_errors", (DomainError,)):
            self.valid = False
            return None
        self.state, self.valid = result.state, True
        return result
