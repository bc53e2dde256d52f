r"""QP-based thimble-force allocator (the design card's "QP-based allocator").

See docs/models.md#allocator.

Each of the n_t thimbles renders one force F_i (3,) [N] in its own thimble frame {t_i}
(z pushing into the finger pad, x and y shear). The feedback mapping of paper T
(paper T eqs. 21-24, corrected in docs/models.md#operator) gives the desired forces F*_i; the
device cannot render all of them: the pad force is limited, ``0 <= F_z,i <= f_max``, and the
platform tilts at most tilt_max (~30 deg, docs/models.md#operator), ``|F_x,i|, |F_y,i| <=
tan(tilt_max)
F_z,i`` (the tilt angles alpha, beta of paper T eq. 24 are atan(F_x/F_z), atan(F_y/F_z)).

With R_i (3, 3) the rotation of {t_i} to the common hand frame {h} and p_i (3,) [m] the
contact point of thimble i in {h}, the net wrench the hand feels is

.. math::

    W(F) = \sum_i \begin{bmatrix} R_i F_i \\ p_i \times R_i F_i \end{bmatrix} = G F,
    \qquad G_i = \begin{bmatrix} R_i \\ S(p_i) R_i \end{bmatrix},

and the allocator solves, over the stacked F (3 n_t,),

.. math::

    \min_F \; w_d \lVert F - F^* \rVert^2 + \lambda \lVert G (F - F^*) \rVert^2
    \quad \text{s.t. the limits above},

a strictly convex QP (Hessian 2 (w_d I + lambda G^T G), w_d > 0). When F* is within the
limits the minimiser is F* itself (the closed-form mapping); when limits bind it trades
distance for net-wrench fidelity, e.g. moving an internal (grip) force that is clipped on
one finger onto the other. The QP is solved by default in C, on OSQP's generated embedded
solver (:mod:`haptic_codegen.runtime.team.haptics.qp_native`, two thimbles), or by OSQP through
its own Python API (set up once, q and P updated per tick, warm-started;
:mod:`haptic_codegen.runtime.team.haptics.qp_backends`) or through qpsolvers; on a failed
solve the allocator falls back to :func:`scaled_fallback`, always within the limits, and
counts it (docs/hardware.md#safety).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.team.haptics.force_limits import (
    limit_violation,
    naive_clipping,
    scaled_fallback,
)
from haptic_codegen.runtime.team.haptics.qp_backends import (
    SOLVED,
    AllocatorError,
    OSQPBackend,
    QPBackend,
    QPSolversBackend,
    thimble_constraints,
)
from haptic_codegen.runtime.team.haptics.qp_native import NATIVE_THIMBLES, NativeQPBackend

__all__ = [
    "Allocation",
    "Allocator",
    "AllocatorConfig",
    "AllocatorError",
    "limit_violation",
    "naive_clipping",
    "scaled_fallback",
    "wrench_matrix",
]

#: Largest |R^T R - I| entry accepted for a rotation matrix.
ROTATION_TOLERANCE = 1e-6
#: Status of a solve whose solver reported success with a non-finite or infeasible x.
INVALID_SOLUTION = "invalid solution"
_EYE3 = np.eye(3)
#: S(p) = p @ _SKEW_BASIS reshaped to (3, 3): row k holds S(e_k) flattened.
_SKEW_BASIS = np.array([[0, 0, 0, 0, 0, -1, 0, 1, 0],
                        [0, 0, 1, 0, 0, 0, -1, 0, 0],
                        [0, -1, 0, 1, 0, 0, 0, 0, 0]], dtype=float)


@dataclass(frozen=True)
class AllocatorConfig:
    """Settings of the allocator (docs/models.md#allocator).

    Attributes:
        n_thimbles: Number of thimbles n_t (2 in paper T: thumb and index).
        f_max_n: Device limit of the pad force F_z [N].
        tilt_max_deg: Largest platform tilt [deg]; the shear limit is tan(tilt_max) F_z.
        distance_weight: w_d > 0, weight of ||F - F*||^2 [1/N^2, relative].
        wrench_weight: lambda >= 0, weight of ||W(F) - W(F*)||^2 (force part in N, torque
            part in N m, unscaled).
        backend: ``"auto"`` (default: ``"native"`` for 2 thimbles, else ``"osqp"``),
            ``"native"`` (the whole solve in C on OSQP's generated embedded solver,
            :mod:`~haptic_codegen.runtime.team.haptics.qp_native`; 2 thimbles only),
            ``"osqp"`` (OSQP's own Python API) or ``"qpsolvers:<name>"`` with a name in
            :data:`qpsolvers.available_solvers` (e.g. daqp, quadprog, osqp).
        eps_abs: OSQP absolute tolerance. Default 1e-9: with 1e-7 the solutions whose
            polishing fails (~7 % of random binding cases) are off by up to ~1e-6 N.
        eps_rel: OSQP relative tolerance (OSQP's default 1e-3 is off by ~0.1 N here).
        polishing: OSQP polishing (an exact active-set step after ADMM; the native backend
            runs its own, OSQP's embedded code has none).
        max_iter: OSQP iteration limit (a real-time bound; reaching it falls back).
        exact_when_within_limits: Return F* itself, without calling the solver, when it is
            within the limits (then it is the QP's unique minimiser, to the last bit).
    """

    n_thimbles: int = 2
    f_max_n: float = 6.0
    tilt_max_deg: float = 30.0
    distance_weight: float = 1.0
    wrench_weight: float = 10.0
    backend: str = "auto"
    eps_abs: float = 1e-9
    eps_rel: float = 1e-9
    polishing: bool = True
    max_iter: int = 4000
    exact_when_within_limits: bool = True

    def __post_init__(self) -> None:
        """Reject values outside their range, naming the field."""
        if isinstance(self.n_thimbles, bool) or not isinstance(self.n_thimbles, numbers.Integral) \
                or self.n_thimbles < 1:
            raise ConfigurationError("n_thimbles", self.n_thimbles, "an integer >= 1")
        if not (math.isfinite(self.f_max_n) and self.f_max_n > 0.0):
            raise ConfigurationError("f_max_n", self.f_max_n, "a finite force > 0 N")
        if not 0.0 < self.tilt_max_deg < 90.0:
            raise ConfigurationError("tilt_max_deg", self.tilt_max_deg, "in (0, 90) deg")
        if not (math.isfinite(self.distance_weight) and self.distance_weight > 0.0):
            raise ConfigurationError("distance_weight", self.distance_weight,
                                     "> 0 (the QP must be strictly convex)")
        if not (math.isfinite(self.wrench_weight) and self.wrench_weight >= 0.0):
            raise ConfigurationError("wrench_weight", self.wrench_weight, ">= 0")
        for name in ("eps_abs", "eps_rel"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(name, value, "a finite tolerance >= 0")
        if self.eps_abs == 0.0 and self.eps_rel == 0.0:
            raise ConfigurationError("eps_abs", 0.0, "> 0 when eps_rel is 0")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, numbers.Integral) \
                or self.max_iter < 1:
            raise ConfigurationError("max_iter", self.max_iter, "an integer >= 1")
        if self.backend not in ("auto", "native", "osqp") and not (
                self.backend.startswith("qpsolvers:") and len(self.backend) > len("qpsolvers:")):
            raise ConfigurationError("backend", self.backend, "'auto', 'native', 'osqp' or "
                                     "'qpsolvers:<name>', e.g. 'qpsolvers:daqp'")
        if self.backend == "native" and self.n_thimbles != NATIVE_THIMBLES:
            raise ConfigurationError("backend", self.backend,
                                     f"'native' needs n_thimbles = {NATIVE_THIMBLES} (the "
                                     "generated QP); use 'auto' or 'osqp' for other counts")

    @property
    def resolved_backend(self) -> str:
        """The backend ``"auto"`` stands for (``"native"`` for 2 thimbles, else ``"osqp"``)."""
        if self.backend != "auto":
            return self.backend
        return "native" if self.n_thimbles == NATIVE_THIMBLES else "osqp"

    @property
    def tan_tilt(self) -> float:
        """tan(tilt_max), the largest shear-to-normal force ratio [dimensionless]."""
        return math.tan(math.radians(self.tilt_max_deg))


class Allocation(NamedTuple):
    """The thimble forces of one tick (a named tuple: built in well under a microsecond).

    Attributes:
        forces: F (n_t, 3) [N], row i in the frame of thimble i, within the limits.
        status: ``"solved"``, or the failed solver's status (OSQP's spelling, e.g.
            ``"maximum iterations reached"``; ``"invalid solution"`` for a NaN or
            infeasible answer reported as solved).
        iterations: Solver iterations (0 for the closed form or a backend that does not
            report them).
        used_fallback: The forces come from :func:`scaled_fallback`.
        net_wrench_error: ||W(F) - W(F*)||_2 of the 6-vector [force N; torque N m].
    """

    forces: np.ndarray
    status: str
    iterations: int
    used_fallback: bool
    net_wrench_error: float


def wrench_matrix(rotations: np.ndarray, contact_points: np.ndarray) -> np.ndarray:
    """The map G from stacked thimble forces to the net wrench in the hand frame.

    Args:
        rotations: R_i (n_t, 3, 3), thimble frame {t_i} to hand frame {h}.
        contact_points: p_i (n_t, 3) [m], contact point of thimble i in {h}.

    Returns:
        G (6, 3 n_t): columns 3i..3i+2 are [R_i; S(p_i) R_i], so G F = sum_i
        [R_i F_i; p_i x R_i F_i] (force [N]; torque about the origin of {h} [N m]).
    """
    n = rotations.shape[0]
    skew = (contact_points @ _SKEW_BASIS).reshape(n, 3, 3)  # S(p_i)
    g = np.concatenate([rotations, skew @ rotations], axis=1)  # (n, 6, 3): [R_i; S(p_i) R_i]
    return g.transpose(1, 0, 2).reshape(6, 3 * n)


class Allocator:
    """Thimble-force allocator: one QP per tick, solver set up once (docs/models.md#allocator).

    Attributes:
        config: The settings.
        backend: The QP backend
            (:class:`~haptic_codegen.runtime.team.haptics.qp_backends.QPBackend`).
        solves: Calls of :meth:`solve`.
        fallbacks: Solves that used :func:`scaled_fallback`.
        closed_form: Solves answered by F* itself (within the limits, no solver call).
        status_counts: Status string -> number of solves with it (docs/hardware.md#safety: faults
            counted).
        polish_failures: OSQP solves whose polishing failed (accuracy ~ eps; 0 otherwise).

    Example:
        >>> import numpy as np
        >>> allocator = Allocator(AllocatorConfig())
        >>> rotations = np.stack([np.eye(3), np.diag([1.0, -1.0, -1.0])])
        >>> points = np.array([[0.0, 0.0, -0.03], [0.0, 0.0, 0.03]])
        >>> result = allocator.solve(np.array([[0.0, 0.0, 8.0], [0.0, 0.0, 7.0]]),
        ...                          rotations, points)
        >>> np.round(result.forces[:, 2], 3).tolist(), result.status
        ([6.0, 5.182], 'solved')
    """

    def __init__(self, config: AllocatorConfig | None = None) -> None:
        """Build the constant constraints and set up the backend once.

        Args:
            config: The settings (defaults: :class:`AllocatorConfig`).

        Raises:
            ConfigurationError: Unknown backend name.
            AllocatorError: The backend is not installed or rejected the problem.
        """
        self.config = config = config if config is not None else AllocatorConfig()
        n = int(config.n_thimbles)
        self._size = 3 * n
        self._tan = config.tan_tilt
        constraints = thimble_constraints(n, config.f_max_n, self._tan)
        settings: dict[str, float | int | bool] = {
            "eps_abs": config.eps_abs, "eps_rel": config.eps_rel,
            "polishing": bool(config.polishing), "max_iter": int(config.max_iter)}
        self._distance_hessian = 2.0 * config.distance_weight * np.eye(self._size)
        self._hessian = 2.0 * (config.distance_weight + config.wrench_weight) * np.eye(self._size)
        self.backend: QPBackend | NativeQPBackend
        self._native: NativeQPBackend | None = None
        backend = config.resolved_backend
        if backend == "native":
            self.backend = self._native = NativeQPBackend(
                config.f_max_n, self._tan, config.distance_weight, config.wrench_weight,
                settings, config.exact_when_within_limits)
        elif backend == "osqp":
            self.backend = OSQPBackend(self._hessian, constraints, settings)
        else:
            self.backend = QPSolversBackend(config.backend.removeprefix("qpsolvers:"),
                                            self._hessian, constraints, settings)
        # Accept a "solved" x whose violation is within the solver's own tolerance scale.
        self._violation_tolerance = 10.0 * (config.eps_abs + config.eps_rel * config.f_max_n)
        self._geometry_shapes: tuple[tuple[int, ...], ...] = ((), ())
        self._geometry_bytes = (b"", b"")
        self._rotations = np.tile(np.eye(3), (n, 1, 1))
        self._contact_points = np.zeros((n, 3))
        self._stale_matrices = True  # G and P do not match the stored geometry yet
        self._g = wrench_matrix(self._rotations, self._contact_points)
        self._last_forces = np.zeros((n, 3))
        self._restart = True  # the backend's iterate is not the last tick's solution
        self.solves = 0
        self.fallbacks = 0
        self.closed_form = 0
        self.status_counts: dict[str, int] = {}

    @property
    def polish_failures(self) -> int:
        """OSQP solves whose polishing did not succeed (0 for qpsolvers backends)."""
        return getattr(self.backend, "polish_failures", 0)

    def solve(
        self, desired: np.ndarray, rotations: np.ndarray, contact_points: np.ndarray
    ) -> Allocation:
        """Allocate the thimble forces of one tick.

        Args:
            desired: F* (n_t, 3) [N], desired force of each thimble in its frame (from the
                feedback mapping, paper T eqs. 21-24).
            rotations: R_i (n_t, 3, 3), rotation of each thimble frame to the hand frame.
            contact_points: p_i (n_t, 3) [m], contact point of each thimble in the hand frame.

        Returns:
            The allocation; on a failed solve the scaled fallback (``used_fallback``).

        Raises:
            InputShapeError: An argument has the wrong shape.
            NonFiniteInputError: An argument holds NaN or inf.
            ArgumentRangeError: A rotation matrix is not a proper rotation.
        """
        if self._native is not None:
            return self._solve_native(self._native, desired, rotations, contact_points)
        n = self.config.n_thimbles
        desired = _checked(desired, "desired", (n, 3))
        rotations = np.asarray(rotations, dtype=float)
        contact_points = np.asarray(contact_points, dtype=float)
        # Bytes and shapes equal to the last (validated) geometry: P is unchanged.
        if (rotations.shape != self._geometry_shapes[0]
                or contact_points.shape != self._geometry_shapes[1]
                or rotations.tobytes() != self._geometry_bytes[0]
                or contact_points.tobytes() != self._geometry_bytes[1]):
            self._set_geometry(rotations, contact_points)
        self.solves += 1
        f_max, tan = self.config.f_max_n, self._tan
        if self.config.exact_when_within_limits and limit_violation(desired, f_max, tan) == 0.0:
            forces, status, iterations, fallback, error = desired.copy(), SOLVED, 0, False, 0.0
            self.closed_form += 1
            self._restart = True
        else:
            forces, status, iterations, fallback = self._solve_qp(desired)
            residual = self._g @ (forces - desired).reshape(-1)
            error = math.sqrt(float(residual @ residual))
        self.status_counts[status] = self.status_counts.get(status, 0) + 1
        self._last_forces = forces
        return Allocation(forces, status, iterations, fallback, error)

    def _solve_native(self, native: NativeQPBackend, desired: np.ndarray,
                      rotations: np.ndarray, contact_points: np.ndarray) -> Allocation:
        """The whole solve in C (same checks, shortcut, QP, limits and fallback)."""
        forces, status, iterations, fallback, closed_form, error = native.solve(
            desired, rotations, contact_points)
        self.solves += 1
        if closed_form:
            self.closed_form += 1
        if fallback:
            self.fallbacks += 1
        self.status_counts[status] = self.status_counts.get(status, 0) + 1
        self._last_forces = forces
        return Allocation(forces, status, iterations, fallback, error)

    def _qp_backend(self) -> QPBackend:
        """The Python QP backend (OSQP or qpsolvers, or one put in its place by a caller).

        The native backend never gets here: it solves the whole allocation in C
        (:meth:`_solve_native`) and keeps its own Hessian.
        """
        backend = self.backend
        if isinstance(backend, NativeQPBackend):
            raise AllocatorError("the native backend solves in C; no Python QP to call")
        return backend

    def _solve_qp(self, desired: np.ndarray) -> tuple[np.ndarray, str, int, bool]:
        """Solve the QP; check status, finiteness and limits; fall back on failure."""
        if self._stale_matrices:
            self._update_matrices()
        backend = self._qp_backend()
        if self._restart:
            backend.warm_start(self._last_forces.reshape(-1))
        f_max, tan = self.config.f_max_n, self._tan
        result = backend.solve(-self._hessian @ desired.reshape(-1))
        self._restart = False
        status = result.status
        if status == SOLVED:
            if result.x is None:
                status = INVALID_SOLUTION
            else:
                candidate = result.x.reshape(desired.shape)
                violation = limit_violation(candidate, f_max, tan)
                if violation == 0.0:
                    return candidate, status, result.iterations, False
                if violation <= self._violation_tolerance:
                    # Clipping moves F by at most the solver's tolerance; the output is then
                    # within the limits exactly.
                    return naive_clipping(candidate, f_max, tan), status, result.iterations, False
                status = INVALID_SOLUTION
        self.fallbacks += 1
        self._restart = True  # the solver's iterate may be garbage: restart from the output
        return scaled_fallback(desired, f_max, tan), status, result.iterations, True

    def net_wrench(self, forces: np.ndarray) -> np.ndarray:
        """W(F) (6,) [N; N m] for the geometry of the last :meth:`solve` call.

        Args:
            forces: F (n_t, 3) [N], thimble frames.

        Returns:
            The net wrench in the hand frame, [force; torque about its origin].
        """
        forces = _checked(forces, "forces", (self.config.n_thimbles, 3), "Allocator.net_wrench")
        if self._native is not None:
            return self._native.wrench_matrix() @ forces.reshape(-1)
        if self._stale_matrices:
            self._update_matrices()
        return self._g @ forces.reshape(-1)

    def _set_geometry(self, rotations: np.ndarray, contact_points: np.ndarray) -> None:
        """Validate and store a new geometry; G and P are rebuilt when next needed."""
        n = self.config.n_thimbles
        rotations = _checked(rotations, "rotations", (n, 3, 3))
        contact_points = _checked(contact_points, "contact_points", (n, 3))
        deviation = float(np.abs(rotations.transpose(0, 2, 1) @ rotations - _EYE3).max())
        if deviation > ROTATION_TOLERANCE or np.any(np.linalg.det(rotations) <= 0.0):
            raise ArgumentRangeError(
                "Allocator.solve", "rotations", f"max |R^T R - I| = {deviation:.2e}",
                f"proper rotation matrices (R^T R = I within {ROTATION_TOLERANCE:g}, "
                "det R = +1); re-orthonormalise the thimble poses")
        self._rotations, self._contact_points = rotations.copy(), contact_points.copy()
        self._geometry_shapes = (rotations.shape, contact_points.shape)
        self._geometry_bytes = (rotations.tobytes(), contact_points.tobytes())
        self._stale_matrices = True

    def _update_matrices(self) -> None:
        """Rebuild G and P = 2 (w_d I + lambda G^T G) and send P's values to the backend."""
        g = wrench_matrix(self._rotations, self._contact_points)
        config = self.config
        hessian = 2.0 * config.wrench_weight * (g.T @ g) + self._distance_hessian
        self._qp_backend().set_hessian(hessian)
        self._g, self._hessian = g, hessian
        self._stale_matrices = False


def _checked(
    value: np.ndarray, name: str, shape: tuple[int, ...], function: str = "Allocator.solve"
) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` with finite entries, else a typed error."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        received = tuple(getattr(value, "shape", ()))
        raise InputShapeError(function, name, received, shape) from error
    if array.shape != shape:
        raise InputShapeError(function, name, array.shape, shape)
    if not np.isfinite(array).all():
        raise NonFiniteInputError(function, name, array.tolist())
    return array
