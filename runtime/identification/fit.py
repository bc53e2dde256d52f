"""Least-squares identification of the Pantograph's base parameters (docs/identification.md).

From a log of measured joint angles and measured motor currents:

1. the angles are low-pass filtered without phase (Butterworth, forward and backward:
   ``scipy.signal.filtfilt``) and differentiated twice (central differences); the currents
   go through the same filter, so signals and derivatives share one (zero) phase, and the
   torques tau = K_t I are taken half a tick later than the angles (the zero-order hold);
2. the stacked base regressor W (generated ``pantograph_identification.regressor``) with
   viscous and smoothed Coulomb friction columns per motor gives the ordinary least squares
   beta = (W^T W)^-1 W^T tau, the residual RMS and each estimate's standard error
   sigma_i = sqrt(s^2 [(W^T W)^-1]_ii), s^2 = |r|^2 / (N - b) (Swevers et al. 1997
   section V; the classical statistics of W. Khalil and E. Dombre, "Modeling,
   Identification and Control of Robots", 2002, eq. 12.45);
3. the physically consistent fit: the 18-vector p is parametrised so that every mass and
   every centroidal inertia is positive and every centre of mass lies on its link (masses and
   inertias as exponentials, c_i = l_i / (1 + exp(-u_i))), and scipy's ``least_squares``
   minimises |W beta(p) - tau|^2 plus a small pull of the log-parameters to the nominal
   ones, which fixes the directions the data cannot see (those outside the base
   parameters) without moving the ones it sees. In the spirit of P. M. Wensing, S. Kim and
   J.-J. E. Slotine, "Linear matrix inequalities for physically consistent inertial parameter
   identification", IEEE RA-L 2018, and C. Rucker and P. M. Wensing, "Smooth parameterization
   of rigid-body inertia", IEEE RA-L 2022 (log-Cholesky): an unconstrained parametrisation
   whose every value is a physical body; for planar links turning about their own axis it
   reduces to these positive scalars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.layouts import PANTOGRAPH_PARAMETERS as PARAMETERS
from haptic_codegen.generated.native import pantograph_identification
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.log import RunLog

__all__ = ["FRICTION_NAMES", "Identification", "differentiate", "identify", "regressor_matrix",
           "require_excitation"]

FRICTION_NAMES = ("viscous_1", "viscous_5", "coulomb_1", "coulomb_5")
_FRICTION_SCALE_RAD_S = 1e-2  # [rad/s] tanh smoothing of the Coulomb columns (as the plant)
#: Entries of p the consistent fit moves (the others stay nominal: lengths, link 1 and 4's
#: masses and centres, which never act): log-masses, logit-centres, log-inertias.
_LOG = ("m2", "m3", "Ic1", "Ic2", "Ic3", "Ic4", "I_motor")
_ON_LINK = (("c2", "l2"), ("c3", "l3"))
_PRIOR_WEIGHT = 1e-4


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify` (SI units).

    Attributes:
        base_names: Names of the base parameters (generated BASE_PARAMETER_NAMES).
        least_squares: beta of the ordinary least squares, (5,).
        standard_errors: Their standard errors, (5,).
        friction: Viscous [N m s/rad] and Coulomb [N m] terms per motor, (4,).
        consistent: beta(p) of the physically consistent fit, (5,).
        parameters: That fit's 18-vector p (validated by the parameter layout).
        residual_rms_nm: RMS of tau - W beta, least squares [N m].
        consistent_residual_rms_nm: The same for the consistent fit [N m].
        torque_rms_nm: RMS of the measured torques [N m].
        condition_number: Of W with its columns scaled by the nominal beta.
        samples: Rows of W / 2 (ticks used).
    """

    base_names: tuple[str, ...]
    least_squares: np.ndarray
    standard_errors: np.ndarray
    friction: np.ndarray
    consistent: np.ndarray
    parameters: np.ndarray
    residual_rms_nm: float
    consistent_residual_rms_nm: float
    torque_rms_nm: float
    condition_number: float
    samples: int

    def report(self) -> dict[str, object]:
        """JSON-serialisable summary (the parameter file's ``identification`` entry)."""
        return {
            "base_parameters": {name: float(value) for name, value in
                                zip(self.base_names, self.consistent, strict=True)},
            "least_squares_base_parameters": {
                name: {"value": float(v), "standard_error": float(s),
                       "relative_standard_error": float(s / abs(v)) if v else math.inf}
                for name, v, s in zip(self.base_names, self.least_squares,
                                      self.standard_errors, strict=True)},
            "friction": {name: float(v) for name, v in zip(FRICTION_NAMES, self.friction,
                                                           strict=True)},
            "residual_rms_Nm": self.residual_rms_nm,
            "consistent_residual_rms_Nm": self.consistent_residual_rms_nm,
            "torque_rms_Nm": self.torque_rms_nm,
            "condition_number": self.condition_number, "samples": self.samples}


def differentiate(time_s: np.ndarray, signal: np.ndarray, cutoff_hz: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-phase filtered signal and its first two derivatives (module docstring, step 1).

    Args:
        time_s: Uniform sample times, (N,) [s].
        signal: (N, k) samples.
        cutoff_hz: Cut-off of the 4th-order Butterworth low-pass [Hz], below half the rate.

    Returns:
        (filtered, d/dt, d^2/dt^2), (N, k) each (units of ``signal`` per s, per s^2).
    """
    from scipy.signal import butter, filtfilt

    step = float(np.mean(np.diff(time_s)))
    nyquist = 0.5 / step
    if not 0 < cutoff_hz < nyquist:
        raise ConfigurationError("cutoff_hz", cutoff_hz, f"a frequency in (0, {nyquist:g}) Hz")
    b, a = butter(4, cutoff_hz / nyquist)
    filtered = filtfilt(b, a, signal, axis=0)
    rate = np.gradient(filtered, step, axis=0)
    return filtered, rate, np.gradient(rate, step, axis=0)


def regressor_matrix(theta: np.ndarray, rate: np.ndarray, acceleration: np.ndarray,
                     parameters: np.ndarray) -> np.ndarray:
    """Stacked [Y_b | friction] over the samples, (2 N, 5 + 4).

    Rows 2k, 2k + 1 are motors 1 and 5 at sample k; the friction columns are
    [thetadot_1, thetadot_5, tanh(thetadot_1 / w), tanh(thetadot_5 / w)] on their own rows,
    the joint friction of the plant (docs/hardware.md#pantograph) with the sign of a torque
    the motor supplies.
    """
    rows = []
    for k in range(len(theta)):
        base = pantograph_identification.regressor(theta[k], rate[k], acceleration[k],
                                                   parameters)
        friction = np.hstack([np.diag(rate[k]), np.diag(np.tanh(rate[k]
                                                                / _FRICTION_SCALE_RAD_S))])
        rows.append(np.hstack([base, friction]))
    return np.vstack(rows)


def require_excitation(matrix: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Singular values of ``matrix`` with its columns scaled; refuse a rank-deficient one.

    Args:
        matrix: The stacked regressor W, (rows, b).
        scale: Column scales (the nominal parameters; zeros count as 1), (b,).

    Raises:
        ConfigurationError: the motion of the log does not excite every column (a device at
            rest, or moving one joint only): no least-squares estimate exists.
    """
    scale = np.where(np.abs(scale) > 0, np.abs(scale), 1.0)
    singular = np.linalg.svd(matrix * scale, compute_uv=False)
    if not singular[-1] > 1e-10 * singular[0]:
        raise ConfigurationError("log", f"condition number {singular[0] / singular[-1]:.3g}",
                                 "a log whose motion excites every base parameter (run the "
                                 "excitation trajectory: haptic-codegen identification excite)")
    return singular


def _physical(values: np.ndarray, nominal: np.ndarray) -> np.ndarray:
    """P of the unconstrained vector [log entries of _LOG, logit c2, c3] (module docstring)."""
    p = nominal.copy()
    for index, name in enumerate(_LOG):
        p[PARAMETERS.index(name)] = math.exp(values[index])
    for index, (centre, length) in enumerate(_ON_LINK):
        p[PARAMETERS.index(centre)] = (p[PARAMETERS.index(length)]
                                       / (1.0 + math.exp(-values[len(_LOG) + index])))
    return p


def _unconstrained(p: np.ndarray) -> np.ndarray:
    logs = [math.log(p[PARAMETERS.index(name)]) for name in _LOG]
    fractions = [p[PARAMETERS.index(c)] / p[PARAMETERS.index(length)] for c, length in _ON_LINK]
    return np.array(logs + [math.log(f / (1.0 - f)) for f in fractions])


def identify(log: RunLog, nominal: np.ndarray, cutoff_hz: float = 20.0,
             trim_s: float = 0.25) -> Identification:
    """Identify the base parameters from a log (module docstring).

    Args:
        log: Columns ``time`` [s], ``theta_measured`` [rad] and ``motor_current`` [A]; the
            metadata ``torque_constant_nm_per_a``.
        nominal: The model's (18,) parameter vector: the geometry, the start of the
            consistent fit and its pull for the unseen directions.
        cutoff_hz: Low-pass cut-off of the differentiation [Hz].
        trim_s: Time discarded at each end (filter transients) [s].

    Returns:
        The estimates, their standard errors and the consistent 18-vector.
    """
    from scipy.optimize import least_squares

    for name in ("time", "theta_measured", "motor_current"):
        if name not in log.names():
            raise ConfigurationError("log", log.names(), f"a run log with the column '{name}' "
                                     "(written by haptic-codegen identification excite)")
    try:
        torque_constant = float(log.metadata.get("torque_constant_nm_per_a",
                                                 math.nan))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        torque_constant = math.nan
    if not (math.isfinite(torque_constant) and torque_constant > 0):
        raise ConfigurationError("log.metadata.torque_constant_nm_per_a", torque_constant,
                                 "the motors' K_t > 0 N m/A in the log's metadata")
    nominal = np.asarray(nominal, dtype=np.float64)
    PARAMETERS.validate(nominal)
    time = np.asarray(log["time"], dtype=np.float64)
    theta, rate, acceleration = differentiate(time, np.asarray(log["theta_measured"]),
                                              cutoff_hz)
    current, _, _ = differentiate(time, np.asarray(log["motor_current"]), cutoff_hz)
    step = float(np.mean(np.diff(time)))
    # the current of tick k acts over [t_k, t_k + T): compare it with the motion at t_k + T/2
    shifted = [np.column_stack([np.interp(time + 0.5 * step, time, column[:, j])
                                for j in range(2)]) for column in (theta, rate, acceleration)]
    kept = (time >= time[0] + trim_s) & (time <= time[-1] - trim_s)
    if np.count_nonzero(kept) < 50:
        raise ConfigurationError("log", f"{len(time)} rows",
                                 f"a log longer than 2 x trim_s = {2 * trim_s} s plus 50 ticks")
    matrix = regressor_matrix(shifted[0][kept], shifted[1][kept], shifted[2][kept], nominal)
    torque = (torque_constant * current[kept]).reshape(-1)
    base_count = len(pantograph_identification.BASE_PARAMETER_NAMES)
    scale = np.concatenate([pantograph_identification.base_parameters(nominal), np.ones(4)])
    require_excitation(matrix, scale)
    singular = np.linalg.svd(matrix[:, :base_count] * np.abs(scale[:base_count]),
                             compute_uv=False)
    estimate, *_ = np.linalg.lstsq(matrix, torque, rcond=None)
    residual = torque - matrix @ estimate
    dof = matrix.shape[0] - matrix.shape[1]
    variance = float(residual @ residual) / dof
    covariance = variance * np.linalg.inv(matrix.T @ matrix)
    start = _unconstrained(nominal)
    norm = max(float(np.sqrt(np.mean(torque**2))), 1e-12)

    def residuals(values: np.ndarray) -> np.ndarray:
        p = _physical(values[:-4], nominal)
        beta = np.concatenate([pantograph_identification.base_parameters(p), values[-4:]])
        data = (matrix @ beta - torque) / (norm * math.sqrt(len(torque)))
        return np.concatenate([data, _PRIOR_WEIGHT * (values[:-4] - start)])

    solution = least_squares(residuals, np.concatenate([start, estimate[-4:]]), method="lm",
                             xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=20000)
    parameters = _physical(solution.x[:-4], nominal)
    PARAMETERS.validate(parameters)
    consistent = pantograph_identification.base_parameters(parameters)
    consistent_residual = torque - matrix @ np.concatenate([consistent, solution.x[-4:]])
    return Identification(
        base_names=tuple(pantograph_identification.BASE_PARAMETER_NAMES),
        least_squares=estimate[:base_count],
        standard_errors=np.sqrt(np.diag(covariance))[:base_count],
        friction=estimate[base_count:], consistent=consistent, parameters=parameters,
        residual_rms_nm=float(np.sqrt(np.mean(residual**2))),
        consistent_residual_rms_nm=float(np.sqrt(np.mean(consistent_residual**2))),
        torque_rms_nm=float(np.sqrt(np.mean(torque**2))),
        condition_number=float(singular[0] / singular[-1]), samples=int(np.count_nonzero(kept)))
