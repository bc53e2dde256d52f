"""Excitation trajectory: a finite Fourier series in joint space (docs/identification.md).

Per joint i (J. Swevers, C. Ganseman, D. B. Tukel, J. De Schutter and H. Van Brussel,
"Optimal robot excitation and estimation of robot dynamics parameters", IEEE Trans.
Robotics and Automation 13(5), 1997, eq. 19):

    theta_i(t) = theta_i0 + sum_{l=1..H} a_il / (w_f l) sin(w_f l t) - b_il / (w_f l) cos(w_f l t),

periodic with the base frequency w_f, so that the data can be averaged over periods and the
derivatives are known in closed form. The coefficients are chosen to minimise the condition
number of the stacked base regressor (columns scaled by the nominal base parameters, so the
number measures the relative sensitivity of the torques to each parameter) subject to the
handle staying inside the workspace rectangle (docs/models.md#kinematics) with a margin and
the motor currents of the nominal inverse dynamics staying under a fraction of the limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.native import pantograph, pantograph_identification
from haptic_codegen.runtime.core.errors import ConfigurationError, DomainError

__all__ = ["WORKSPACE_M", "FourierTrajectory", "design_excitation", "excitation_cost"]

#: The workspace rectangle (x_min, x_max, y_min, y_max) [m], docs/models.md#kinematics.
WORKSPACE_M = (-0.087, 0.062, 0.039, 0.101)


@dataclass(frozen=True)
class FourierTrajectory:
    """A finite Fourier series per joint (module docstring).

    Attributes:
        base_frequency_hz: f_f = w_f / (2 pi) [Hz]; the period is 1 / f_f.
        offset_rad: theta_0, (2,) [rad].
        sine: a, (2, H) [rad/s].
        cosine: b, (2, H) [rad/s].
    """

    base_frequency_hz: float
    offset_rad: tuple[float, float]
    sine: tuple[tuple[float, ...], ...]
    cosine: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        """Refuse a non-positive frequency or coefficient arrays of other shapes."""
        if not (np.isfinite(self.base_frequency_hz) and self.base_frequency_hz > 0):
            raise ConfigurationError("base_frequency_hz", self.base_frequency_hz,
                                     "a finite frequency > 0 Hz")
        a, b = np.asarray(self.sine, float), np.asarray(self.cosine, float)
        if a.ndim != 2 or a.shape[0] != 2 or a.shape != b.shape or not np.all(
                np.isfinite(a) & np.isfinite(b)):
            raise ConfigurationError("sine, cosine", (a.shape, b.shape),
                                     "two finite arrays of the same shape (2, H)")

    @property
    def harmonics(self) -> int:
        """H."""
        return len(self.sine[0])

    @property
    def period_s(self) -> float:
        """1 / f_f [s]."""
        return 1.0 / self.base_frequency_hz

    def evaluate(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(theta, thetadot, thetaddot) at the times, (N, 2) each [rad, rad/s, rad/s^2].

        Swevers et al. 1997 eq. 19 and its derivatives.
        """
        t = np.atleast_1d(np.asarray(time_s, dtype=np.float64))[:, None]
        w = 2.0 * np.pi * self.base_frequency_hz * np.arange(1, self.harmonics + 1)
        a, b = np.asarray(self.sine), np.asarray(self.cosine)
        sine, cosine = np.sin(w * t), np.cos(w * t)
        theta = np.asarray(self.offset_rad) + (sine / w) @ a.T - (cosine / w) @ b.T
        rate = cosine @ a.T + sine @ b.T
        acceleration = -(sine * w) @ a.T + (cosine * w) @ b.T
        return theta, rate, acceleration

    def as_dict(self) -> dict[str, object]:
        """JSON-serialisable fields."""
        return {"base_frequency_hz": self.base_frequency_hz, "offset_rad": list(self.offset_rad),
                "sine": [list(row) for row in self.sine],
                "cosine": [list(row) for row in self.cosine]}


def _trajectory(coefficients: np.ndarray, frequency: float, offset: np.ndarray,
                harmonics: int) -> FourierTrajectory:
    values = coefficients.reshape(2, 2, harmonics)
    return FourierTrajectory(frequency, (float(offset[0]), float(offset[1])),
                             tuple(map(tuple, values[0])), tuple(map(tuple, values[1])))


def excitation_cost(trajectory: FourierTrajectory, parameters: np.ndarray,
                    torque_limit_nm: float, margin_m: float = 0.004,
                    samples: int = 100) -> tuple[float, float]:
    """(log10 condition number, constraint violation) of a trajectory over one period.

    Args:
        trajectory: The excitation.
        parameters: The model's (18,) parameter vector.
        torque_limit_nm: Largest allowed |tau_i| of the nominal inverse dynamics [N m].
        margin_m: Distance kept from the workspace rectangle's edges [m].
        samples: Points per period.

    Returns:
        log10 cond(W_b diag(beta_nominal)) and the summed violation (0 when feasible): metres
        outside the shrunk rectangle plus relative torque excess.
    """
    time = np.arange(samples) * trajectory.period_s / samples
    theta, rate, acceleration = trajectory.evaluate(time)
    base = pantograph_identification.base_parameters(parameters)
    x_min, x_max, y_min, y_max = WORKSPACE_M
    rows, violation = [], 0.0
    for k in range(samples):
        try:
            position = pantograph.forward_kinematics(theta[k], parameters)
            regressor = pantograph_identification.regressor(theta[k], rate[k], acceleration[k],
                                                            parameters)
        except DomainError:
            return 20.0, 1e3
        violation += (max(0.0, x_min + margin_m - position[0])
                      + max(0.0, position[0] - x_max + margin_m)
                      + max(0.0, y_min + margin_m - position[1])
                      + max(0.0, position[1] - y_max + margin_m))
        torque = regressor @ base
        violation += float(np.sum(np.maximum(0.0, np.abs(torque) / torque_limit_nm - 1.0)))
        rows.append(regressor * base)
    singular = np.linalg.svd(np.vstack(rows), compute_uv=False)
    return float(np.log10(singular[0] / max(singular[-1], 1e-300))), violation


def design_excitation(parameters: np.ndarray, torque_limit_nm: float,
                      base_frequency_hz: float = 0.5, harmonics: int = 4,
                      start_position_m: tuple[float, float] = (-0.0125, 0.070),
                      seed: int = 0, iterations: int = 1500) -> FourierTrajectory:
    """Coefficients of low condition number inside the workspace and the torque limit.

    Random feasible starts, then a Nelder-Mead search on log10 cond + 100 x violation (Swevers
    et al. 1997 section IV optimise the same criterion with constraints).

    Args:
        parameters: The model's (18,) parameter vector (nominal).
        torque_limit_nm: Largest allowed |tau| of the nominal inverse dynamics [N m] (a
            fraction of K_t I_max, leaving room for the tracking feedback).
        base_frequency_hz: f_f [Hz].
        harmonics: H.
        start_position_m: The handle position of theta_0 [m] (inside the workspace).
        seed: Of the random starts.
        iterations: Nelder-Mead iterations.

    Returns:
        The trajectory (feasible when the search found a feasible point; the cost function
        reports its violation).
    """
    from scipy.optimize import minimize

    offset = pantograph.inverse_kinematics(np.asarray(start_position_m, float), parameters)
    rng = np.random.default_rng(seed)

    def cost(coefficients: np.ndarray) -> float:
        trajectory = _trajectory(coefficients, base_frequency_hz, offset, harmonics)
        condition, violation = excitation_cost(trajectory, parameters, torque_limit_nm)
        return condition + 100.0 * violation

    starts = [rng.normal(scale=0.15, size=4 * harmonics) for _ in range(24)]
    best = min(starts, key=cost)
    result = minimize(cost, best, method="Nelder-Mead",
                      options={"maxiter": iterations, "xatol": 1e-4, "fatol": 1e-5})
    return _trajectory(result.x, base_frequency_hz, offset, harmonics)
