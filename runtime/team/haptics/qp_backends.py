r"""QP backends of the thimble-force allocator: OSQP direct and qpsolvers.

See docs/models.md#allocator.

Both solve the same problem, in OSQP's form [Stellato2020]_:

.. math::

    \min_x \tfrac12 x^T P x + q^T x \quad \text{s.t.} \quad l \le A x \le u,

with x the stacked thimble forces (3 n_t,) [N], P (3 n_t, 3 n_t) dense symmetric positive
definite, whose values change with the hand geometry but whose pattern (the full upper
triangle) never does, and a constant A (5 n_t, 3 n_t) built by :func:`thimble_constraints`.

* :class:`OSQPBackend` calls OSQP's own Python API: ``setup`` once with the constant
  pattern, then ``update(q=...)`` each tick and ``update(Px=...)`` only when the geometry
  changes, with OSQP's warm start (the previous primal-dual solution) on.
* :class:`QPSolversBackend` builds a new problem each call through
  :func:`qpsolvers.solve_qp` (backend choice; DAQP and quadprog are exact active-set
  solvers, used as the reference in the tests and the benchmark).

References:
    .. [Stellato2020] B. Stellato et al., "OSQP: an operator splitting solver for quadratic
       programs", Mathematical Programming Computation 12, 2020.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import osqp
import qpsolvers
import scipy.sparse as sparse
from qpsolvers.exceptions import QPError

from haptic_codegen.runtime.core.errors import AllocatorError

__all__ = [
    "SOLVED",
    "AllocatorError",
    "BackendResult",
    "OSQPBackend",
    "QPBackend",
    "QPSolversBackend",
    "thimble_constraints",
]

#: The status string of a successful solve, for every backend (OSQP's own spelling).
SOLVED = "solved"

#: Rows of the constraint matrix per thimble (F_z bounds, two for F_x, two for F_y).
ROWS_PER_THIMBLE = 5


def thimble_constraints(
    n_thimbles: int, f_max_n: float, tan_tilt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constant linear constraints ``l <= A x <= u`` of the allocation QP.

    Per thimble i, with x = [..., F_x,i, F_y,i, F_z,i, ...] in the thimble frame:
    ``0 <= F_z,i <= f_max``, ``F_x,i - t F_z,i <= 0``, ``F_x,i + t F_z,i >= 0`` and the same
    for F_y,i, where t = tan(tilt_max): the linear form of |F_x,i|, |F_y,i| <= t F_z,i.

    Args:
        n_thimbles: Number of thimbles n_t (>= 1).
        f_max_n: Largest pad force F_z of the device [N].
        tan_tilt: tan(tilt_max), the largest shear-to-normal ratio [dimensionless].

    Returns:
        A (5 n_t, 3 n_t), l (5 n_t,) and u (5 n_t,); l and u hold -inf / +inf where a row
        has one side only.
    """
    size = 3 * n_thimbles
    a = np.zeros((ROWS_PER_THIMBLE * n_thimbles, size))
    lower = np.full(ROWS_PER_THIMBLE * n_thimbles, -np.inf)
    upper = np.full(ROWS_PER_THIMBLE * n_thimbles, np.inf)
    for i in range(n_thimbles):
        row, z = ROWS_PER_THIMBLE * i, 3 * i + 2
        a[row, z], lower[row], upper[row] = 1.0, 0.0, f_max_n
        for k, shear in enumerate((3 * i, 3 * i + 1)):
            minus, plus = row + 1 + 2 * k, row + 2 + 2 * k
            a[minus, shear], a[minus, z], upper[minus] = 1.0, -tan_tilt, 0.0
            a[plus, shear], a[plus, z], lower[plus] = 1.0, tan_tilt, 0.0
    return a, lower, upper


@dataclass(frozen=True)
class BackendResult:
    """What a backend returns for one solve.

    Attributes:
        x: The primal solution (3 n_t,) [N] (a copy), or None when the solver gave none.
        status: ``"solved"`` on success, else the solver's status or error.
        iterations: Solver iterations (0 when the backend does not report them).
        polished: OSQP's polishing succeeded (exact active-set solution); False otherwise.
    """

    x: np.ndarray | None
    status: str
    iterations: int
    polished: bool


class QPBackend(ABC):
    """A solver of the allocation QP with a fixed constraint set and a changing P and q."""

    #: The backend's name as given in the configuration (``"osqp"``, ``"qpsolvers:daqp"``).
    name: str

    @abstractmethod
    def set_hessian(self, hessian: np.ndarray) -> None:
        """Replace P's values.

        Args:
            hessian: P (3 n_t, 3 n_t), symmetric positive definite [1].
        """

    @abstractmethod
    def solve(self, linear: np.ndarray) -> BackendResult:
        """Solve with the current P and the linear term q.

        Args:
            linear: q (3 n_t,) [N].

        Returns:
            The result; never raises for a failed solve.
        """

    @abstractmethod
    def warm_start(self, x: np.ndarray) -> None:
        """Start the next solve from x (3 n_t,) [N] with zero duals (no-op if unsupported)."""


def _upper_triangle_pattern(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row and column indices of the full upper triangle, in CSC data order, and indptr."""
    rows = np.array([i for j in range(size) for i in range(j + 1)], dtype=np.int64)
    cols = np.array([j for j in range(size) for _ in range(j + 1)], dtype=np.int64)
    indptr = np.concatenate([[0], np.cumsum(np.arange(1, size + 1))]).astype(np.int64)
    return rows, cols, indptr


class OSQPBackend(QPBackend):
    """OSQP through its own Python API, set up once with the constant sparsity pattern.

    P is stored as its full upper triangle with explicit entries (zeros included), so
    ``update(Px=...)`` with the values in CSC order never changes the pattern; A, l and u
    are set once. OSQP's ``warm_starting`` setting reuses the previous primal-dual solution.

    Attributes:
        name: ``"osqp"``.
        polish_failures: Solves whose polishing did not succeed (accuracy ~ eps, not exact).
    """

    name = "osqp"

    def __init__(
        self,
        hessian: np.ndarray,
        constraints: tuple[np.ndarray, np.ndarray, np.ndarray],
        settings: dict[str, float | int | bool],
    ) -> None:
        """Set up OSQP.

        Args:
            hessian: Initial P (3 n_t, 3 n_t), symmetric positive definite.
            constraints: A (m, 3 n_t), l (m,), u (m,) from :func:`thimble_constraints`.
            settings: OSQP settings (``eps_abs``, ``eps_rel``, ``polishing``, ``max_iter``).

        Raises:
            AllocatorError: OSQP rejected the problem or a setting.
        """
        a, lower, upper = constraints
        size = hessian.shape[0]
        self._rows, self._cols, indptr = _upper_triangle_pattern(size)
        p = sparse.csc_matrix((hessian[self._rows, self._cols], self._rows, indptr),
                              shape=(size, size))
        self._dual_zeros = np.zeros(a.shape[0])
        self._solver = osqp.OSQP()
        try:
            self._solver.setup(P=p, q=np.zeros(size), A=sparse.csc_matrix(a), l=lower, u=upper,
                               verbose=False, warm_starting=True, **settings)
        except (osqp.OSQPException, ValueError, TypeError) as error:
            raise AllocatorError(f"OSQP setup failed ({error!r}) with settings {settings}; "
                                 "check eps_abs, eps_rel, max_iter") from error
        self.polish_failures = 0

    def set_hessian(self, hessian: np.ndarray) -> None:
        """Update P's values in the fixed pattern (OSQP refactorises its KKT matrix)."""
        self._solver.update(Px=hessian[self._rows, self._cols])

    def solve(self, linear: np.ndarray) -> BackendResult:
        """Update q and solve (warm-started from the previous solution)."""
        self._solver.update(q=linear)
        result = self._solver.solve(raise_error=False)
        info = result.info
        polished = info.status_polish == 1
        if not polished:
            self.polish_failures += 1
        x = None if result.x is None else np.array(result.x, dtype=float)
        return BackendResult(x, str(info.status), int(info.iter), polished)

    def warm_start(self, x: np.ndarray) -> None:
        """Set OSQP's primal iterate to x and its duals to zero."""
        self._solver.warm_start(x=x, y=self._dual_zeros)


class QPSolversBackend(QPBackend):
    """One :func:`qpsolvers.solve_qp` call per solve (a new problem each call).

    The two-sided rows of ``l <= A x <= u`` become ``G x <= h`` (6 rows per thimble).
    Settings are forwarded to OSQP only (``qpsolvers:osqp``); DAQP and quadprog run with
    their defaults.

    Attributes:
        name: ``"qpsolvers:<solver>"``.
    """

    def __init__(
        self,
        solver: str,
        hessian: np.ndarray,
        constraints: tuple[np.ndarray, np.ndarray, np.ndarray],
        settings: dict[str, float | int | bool],
    ) -> None:
        """Prepare the problem data.

        Args:
            solver: A name in :data:`qpsolvers.available_solvers`.
            hessian: Initial P (3 n_t, 3 n_t).
            constraints: A, l, u from :func:`thimble_constraints`.
            settings: OSQP settings, used when ``solver == "osqp"``.

        Raises:
            AllocatorError: The solver is not installed.
        """
        if solver not in qpsolvers.available_solvers:
            raise AllocatorError(f"qpsolvers backend '{solver}' is not installed; available: "
                                 f"{sorted(qpsolvers.available_solvers)} (pip install {solver})")
        self.name = f"qpsolvers:{solver}"
        self._solver = solver
        a, lower, upper = constraints
        has_upper, has_lower = np.isfinite(upper), np.isfinite(lower)
        # Sparse solvers (OSQP) get CSC matrices, dense ones numpy arrays: no conversion warning.
        self._sparse = solver in qpsolvers.sparse_solvers
        g = np.vstack([a[has_upper], -a[has_lower]])
        self._g: np.ndarray | sparse.csc_matrix = sparse.csc_matrix(g) if self._sparse else g
        self._h = np.concatenate([upper[has_upper], -lower[has_lower]])
        self._hessian: np.ndarray | sparse.csc_matrix = self._as_matrix(hessian)
        # solve_qp forwards keyword settings to the solver (typed Any by its signature).
        self._settings: dict[str, Any] = dict(settings) if solver == "osqp" else {}

    def _as_matrix(self, hessian: np.ndarray) -> np.ndarray | sparse.csc_matrix:
        return sparse.csc_matrix(hessian) if self._sparse else np.array(hessian, dtype=float)

    def set_hessian(self, hessian: np.ndarray) -> None:
        """Store P (used by the next solve)."""
        self._hessian = self._as_matrix(hessian)

    def solve(self, linear: np.ndarray) -> BackendResult:
        """Build and solve a new problem; a ``None`` answer or an exception is a failure."""
        try:
            x = qpsolvers.solve_qp(self._hessian, linear, self._g, self._h,
                                   solver=self._solver, **self._settings)
        except (QPError, ValueError, ArithmeticError) as error:
            return BackendResult(None, f"error: {type(error).__name__}: {error}", 0, False)
        if x is None:
            return BackendResult(None, "failed", 0, False)
        return BackendResult(np.array(x, dtype=float), SOLVED, 0, False)

    def warm_start(self, x: np.ndarray) -> None:
        """No-op: every call is a new problem."""
