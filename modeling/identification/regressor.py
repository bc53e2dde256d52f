"""The inverse-dynamics regressor and its base parameters (docs/identification.md).

The joint forces of a rigid mechanism are linear in its inertial parameters pi:
tau = Y(q, qdot, qddot) pi. :func:`regressor` builds Y exactly as the Jacobian of a symbolic
inverse dynamics with respect to symbolic parameters (exact because the dynamics is linear in
them). :func:`base_parameters` finds a minimal set of linear combinations (the base parameters)
numerically, by the QR decomposition with column pivoting of a regressor stacked over random
states: M. Gautier, "Numerical calculation of the base inertial parameters of robots",
J. Robotic Systems 8(4), 1991, after W. Khalil and M. Gautier's symbolic grouping rules
(M. Gautier and W. Khalil, "Direct calculation of minimum set of inertial parameters of serial
robots", IEEE Trans. Robotics and Automation 6(3), 1990).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["BaseParameters", "base_parameters", "regressor", "stack"]


def regressor(torque: ca.SX, parameters: ca.SX) -> ca.SX:
    """Y = d tau / d pi of joint forces linear in the parameters.

    Args:
        torque: tau(q, qdot, qddot, pi), SX (n, 1) [N m or N], linear in ``parameters``.
        parameters: pi, purely symbolic SX (r, 1) (SI units of each entry).

    Returns:
        Y, SX (n, r), with tau = Y pi exactly (the linearity is checked by the tests).
    """
    return ca.jacobian(torque, parameters)


def stack(function: Callable[[np.ndarray], np.ndarray], states: np.ndarray) -> np.ndarray:
    """The regressors of ``states`` stacked row-wise.

    Args:
        function: state (k,) -> Y (n, r).
        states: (N, k) states.

    Returns:
        W, (N n, r).
    """
    return np.vstack([np.asarray(function(state), dtype=np.float64) for state in states])


@dataclass(frozen=True)
class BaseParameters:
    """A minimal set of linear combinations of the standard parameters.

    With the columns of W split by the pivoted QR into independent (``independent``) and
    dependent (``dependent``) ones, W_d = W_i K, so W pi = W_i (pi_i + K pi_d) = W_i beta:
    beta = pi_i + K pi_d is the base-parameter vector.

    Attributes:
        independent: Indices of the standard parameters kept (sorted), (b,).
        dependent: Indices of the other parameters, (r - b,) (zero columns included).
        grouping: K, (b, r - b).
        singular_values: Of the stacked W, descending, (r,) (the rank gap).
    """

    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    grouping: np.ndarray
    singular_values: np.ndarray

    @property
    def count(self) -> int:
        """Number of base parameters b."""
        return len(self.independent)

    def combination(self) -> np.ndarray:
        """Beta = C pi: C, (b, r)."""
        size = len(self.independent) + len(self.dependent)
        matrix = np.zeros((self.count, size))
        matrix[:, list(self.independent)] = np.eye(self.count)
        if self.dependent:
            matrix[:, list(self.dependent)] = self.grouping
        return matrix


def base_parameters(stacked: np.ndarray, tolerance: float = 1e-9) -> BaseParameters:
    """Base parameters of a stacked regressor by pivoted QR (Gautier 1991, module docstring).

    Args:
        stacked: W, (N n, r) over random states (N n >> r), columns scaled comparably.
        tolerance: Relative threshold on |R_kk| / |R_00| for the numerical rank.

    Returns:
        The independent columns, the grouping matrix K and the singular values of W.
    """
    from scipy.linalg import qr

    _, triangle, permutation = qr(stacked, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(triangle))
    rank = int(np.sum(diagonal > tolerance * diagonal[0]))
    independent = sorted(int(i) for i in permutation[:rank])
    dependent = sorted(int(i) for i in permutation[rank:])
    independent_columns = stacked[:, independent]
    grouping, *_ = np.linalg.lstsq(independent_columns, stacked[:, dependent], rcond=None)
    largest = max(1.0, float(np.max(np.abs(grouping), initial=0.0)))
    grouping[np.abs(grouping) < 1e-12 * largest] = 0.0
    return BaseParameters(tuple(independent), tuple(dependent), grouping,
                          np.linalg.svd(stacked, compute_uv=False))
