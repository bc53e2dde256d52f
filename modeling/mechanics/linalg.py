"""Symbolic linear algebra on SX that stays accurate in floating point.

``casadi.solve`` on SX builds an unpivoted symbolic QR, whose residuals grow well beyond
eps cond(A) (measured on the LWR's J M^-1 J^T: residual 1.7e-5 at cond 7e6, against 1.5e-9
for LAPACK). For the symmetric positive definite matrices of robot dynamics (M, J M^-1 J^T,
subtask inertias) the Cholesky factorisation is backward stable without pivoting, so these
graphs use it.
"""

from __future__ import annotations

import casadi as ca

__all__ = ["cholesky_factor", "spd_inverse", "spd_solve"]


def cholesky_factor(matrix: ca.SX) -> ca.SX:
    """Lower-triangular L with L L^T = A (Cholesky-Banachiewicz), for A SPD.

    Args:
        matrix: A, SX (n, n), symmetric positive definite (only its lower triangle is read).

    Returns:
        L, SX (n, n); NaN entries where A is not positive definite.
    """
    n = matrix.shape[0]
    factor = [[ca.SX(0.0)] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            partial = matrix[i, j] - sum((factor[i][k] * factor[j][k] for k in range(j)),
                                         ca.SX(0.0))
            factor[i][j] = ca.sqrt(partial) if i == j else partial / factor[j][j]
    return ca.vertcat(*[ca.horzcat(*row) for row in factor])


def spd_solve(matrix: ca.SX, right: ca.SX) -> ca.SX:
    """X = A^-1 B for A SPD, by Cholesky and two triangular substitutions.

    Args:
        matrix: A, SX (n, n), symmetric positive definite.
        right: B, SX (n, m).

    Returns:
        X, SX (n, m).
    """
    factor = cholesky_factor(matrix)
    n, m = right.shape
    columns = []
    for c in range(m):
        forward: list[ca.SX] = []
        for i in range(n):
            known = sum((factor[i, k] * forward[k] for k in range(i)), ca.SX(0.0))
            forward.append((right[i, c] - known) / factor[i, i])
        backward: list[ca.SX] = [ca.SX(0.0)] * n
        for i in reversed(range(n)):
            known = sum((factor[k, i] * backward[k] for k in range(i + 1, n)), ca.SX(0.0))
            backward[i] = (forward[i] - known) / factor[i, i]
        columns.append(ca.vertcat(*backward))
    return ca.horzcat(*columns)


def spd_inverse(matrix: ca.SX) -> ca.SX:
    """A^-1 for A SPD, symmetrised, SX (n, n)."""
    inverse = spd_solve(matrix, ca.SX.eye(matrix.shape[0]))
    return 0.5 * (inverse + inverse.T)
