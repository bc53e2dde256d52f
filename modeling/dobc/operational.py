"""Khatib's operational-space model of a device's task axes (translational and rotational).

See docs/models.md#rotational-and-redundant-task-spaces. :func:`operational_space` gives the
task inertia, the dynamically consistent generalised inverse, the task Coriolis matrix and
the task bias force of any task Jacobian of full row rank m <= n (Khatib, "A unified approach
for motion and force control of robot manipulators: the operational space formulation");
:func:`check_rank` refuses the task axes whose Jacobian cannot have that rank.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.modeling.devices.model import TASK_AXIS_NAMES, DeviceModel
from haptic_codegen.modeling.mechanics.lagrange import time_derivative
from haptic_codegen.modeling.mechanics.linalg import spd_inverse, spd_solve

__all__ = ["OperationalSpace", "Redundancy", "check_rank", "operational_space"]


def check_rank(model: DeviceModel, jacobian: ca.SX) -> None:
    """Refuse a task Jacobian J_t (m, n) without full row rank, structurally or at random q.

    Raises:
        ConfigurationError: field ``task_axes``: a task axis whose row of J_t is
            structurally zero, or rows of rank < m at three random q in [-pi, pi]^n
            (numerical rank, tolerance 1e-9 of the largest entry; samples where J_t is
            not finite, e.g. a closed chain that does not close, are skipped); the message
            lists the axes to choose from.
    """
    m = jacobian.shape[0]
    still = [axis for k, axis in enumerate(model.task_axes) if ca.SX(jacobian[k, :]).is_zero()]
    moving = [axis for axis in TASK_AXIS_NAMES if axis not in model.task_axes
              and not ca.SX(model.jacobian[TASK_AXIS_NAMES.index(axis), :]).is_zero()]
    advice = (f"pass task_axes= or --task-axes with at most {model.dof} axes the tip moves "
              f"along independently (others it moves along: {moving})")
    if still:
        raise ConfigurationError("task_axes", model.task_axes,
                                 f"axes the tip moves along: it never moves along {still}, "
                                 f"so J_t is singular everywhere; {advice}")
    evaluate = ca.Function("task_jacobian", [model.q], [jacobian])
    rng = np.random.default_rng(0)
    samples = [np.array(evaluate(rng.uniform(-np.pi, np.pi, model.dof)), dtype=np.float64)
               for _ in range(3)]
    ranks = [int(np.linalg.matrix_rank(value, tol=1e-9 * float(np.max(np.abs(value)))))
             for value in samples if np.all(np.isfinite(value)) and np.any(value)]
    if ranks and max(ranks) < m:  # a closed chain may not close at a random q: skipped
        raise ConfigurationError("task_axes", model.task_axes,
                                 f"independent axes: the rows of J_t have rank {max(ranks)} < "
                                 f"m = {m} at every sampled q (the tip cannot move along "
                                 f"them independently, so J_t M^-1 J_t^T is singular); "
                                 f"{advice}")


@dataclass(frozen=True)
class Redundancy:
    """The joint-space model of a redundant device (n > m) for its DOBC tick.

    SX of theta and thetadot (:mod:`haptic_codegen.modeling.dobc.redundant`).

    Attributes:
        joint_inertia: M(theta), (n, n).
        joint_coriolis: Christoffel C(theta, thetadot), (n, n).
        joint_gravity: g(theta), (n, 1) [N m or N], or None for no gravity.
        generalised_inverse: The dynamically consistent Jbar = M^-1 J^T M_n, (n, m) (Khatib,
            "A unified approach for motion and force control of robot manipulators: the
            operational space formulation": the dynamically consistent generalised inverse).
        task_bias: mu = (Jbar^T C - M_n Jdot) thetadot, (m, 1) [N or N m] (Khatib, ibid.: the
            task centrifugal and Coriolis force), including the null-space motion.
    """

    joint_inertia: ca.SX
    joint_coriolis: ca.SX
    joint_gravity: ca.SX | None
    generalised_inverse: ca.SX
    task_bias: ca.SX

    def check(self, n: int, m: int) -> None:
        """Check the shapes above for n joints and m task axes.

        Raises:
            InputShapeError: an expression of another shape.
        """
        shapes = {"joint_inertia": (n, n), "joint_coriolis": (n, n),
                  "generalised_inverse": (n, m), "task_bias": (m, 1), "joint_gravity": (n, 1)}
        for name, shape in shapes.items():
            value = getattr(self, name)
            if value is not None and tuple(value.shape) != shape:
                raise InputShapeError("Redundancy", name, tuple(value.shape), shape)


@dataclass(frozen=True)
class OperationalSpace:
    """The operational-space quantities of a task Jacobian, SX (see :func:`operational_space`).

    Attributes:
        inertia: M_n = (J M^-1 J^T)^-1, (m, m) [kg, kg m, kg m^2].
        generalised_inverse: Jbar = M^-1 J^T M_n, (n, m).
        coriolis: C_n = Jbar^T (C - M Jbar Jdot) Jbar, (m, m), dM_n/dt = C_n + C_n^T.
        task_bias: mu = (Jbar^T C - M_n Jdot) qdot, (m, 1) [N, N m].
    """

    inertia: ca.SX
    generalised_inverse: ca.SX
    coriolis: ca.SX
    task_bias: ca.SX


def operational_space(inertia: ca.SX, coriolis: ca.SX, jacobian: ca.SX, q: ca.SX,
                      qdot: ca.SX) -> OperationalSpace:
    """Khatib's operational-space model of M qddot + C qdot + g = tau on xdot = J qdot.

    Khatib, "A unified approach for motion and force control of robot manipulators: the
    operational space formulation": M_n of eq. 51, the dynamically consistent generalised
    inverse Jbar and the task Coriolis force mu of its redundant manipulator, J of full row
    rank m <= n. C_n is the Christoffel-consistent task Coriolis matrix of the minimum-energy
    motion qdot = Jbar xdot: with Mdot = C + C^T, dM_n/dt = C_n + C_n^T along any qdot
    (docs/models.md#rotational-and-redundant-task-spaces); for m = n, Jbar = J^-1 and C_n is
    Siciliano et al.'s J^-T (C - M J^-1 Jdot) J^-1 ("Robotics: Modelling, Planning and
    Control", eq. 7.161). Solves by Cholesky (:mod:`haptic_codegen.modeling.mechanics.linalg`).

    Args:
        inertia: M(q), SX (n, n), positive definite.
        coriolis: C(q, qdot), SX (n, n), Christoffel-consistent.
        jacobian: J(q), SX (m, n).
        q: Joint coordinates, SX (n, 1).
        qdot: Joint rates, SX (n, 1).
    """
    mobility = spd_solve(inertia, jacobian.T)  # M^-1 J^T, (n, m)
    operational = ca.mtimes(jacobian, mobility)
    task_inertia = spd_inverse(0.5 * (operational + operational.T))
    inverse = ca.mtimes(mobility, task_inertia)
    jacobian_rate = time_derivative(jacobian, q, qdot)
    task_coriolis = (ca.mtimes([inverse.T, coriolis, inverse])
                     - ca.mtimes([task_inertia, jacobian_rate, inverse]))
    task_bias = ca.mtimes(ca.mtimes(inverse.T, coriolis)
                          - ca.mtimes(task_inertia, jacobian_rate), qdot)
    return OperationalSpace(task_inertia, inverse, task_coriolis, task_bias)
