"""Generic Euler-Lagrange toolkit on CasADi SX.

Every mechanical model of the package is derived here, from energies to the matrices the
controllers use, so that the Pantograph and the serial arms share one implementation:

* :func:`mass_matrix` and :func:`christoffel_coriolis` turn a kinetic energy T(q, qdot)
  into M(q) and the Christoffel-form C(q, qdot), for which dM/dt - 2 C is skew-symmetric;
* :func:`potential_forces` turns a potential V(q) into the gravity vector dV/dq;
* :func:`reduce_closed_chain` reduces a dynamics written in dependent coordinates q onto
  independent coordinates theta through a velocity map qdot = S(theta) thetadot;
* :func:`project_to_task_space` projects a joint-space model onto a task space through a
  square, invertible Jacobian x dot = J thetadot.

All functions are pure graph constructions: they take and return ``casadi.SX`` expressions
and never evaluate anything.

References:
    [Siciliano2009] B. Siciliano et al., Robotics: Modelling, Planning and Control,
    Springer 2009, sections 7.1-7.3 (Lagrange formulation, skew-symmetry of Mdot - 2C)
    and 7.8 (operational-space dynamics).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

__all__ = [
    "JointSpaceModel",
    "TaskSpaceModel",
    "christoffel_coriolis",
    "joint_space_model",
    "mass_matrix",
    "potential_forces",
    "project_to_task_space",
    "reduce_closed_chain",
    "time_derivative",
]


@dataclass(frozen=True)
class JointSpaceModel:
    """Joint-space dynamics M(q) qddot + C(q, qdot) qdot + g(q) = tau.

    Attributes:
        q: Generalised coordinates, SX (n, 1) [rad or m].
        qdot: Generalised velocities, SX (n, 1).
        inertia: M(q), SX (n, n), symmetric positive definite.
        coriolis: C(q, qdot), SX (n, n), with dM/dt - 2 C skew-symmetric.
        gravity: g(q) = dV/dq, SX (n, 1) (zero for a model without potential).
    """

    q: ca.SX
    qdot: ca.SX
    inertia: ca.SX
    coriolis: ca.SX
    gravity: ca.SX

    @property
    def bias(self) -> ca.SX:
        """Bias forces C(q, qdot) qdot + g(q), SX (n, 1) [N or N m]."""
        return ca.mtimes(self.coriolis, self.qdot) + self.gravity


@dataclass(frozen=True)
class TaskSpaceModel:
    """Task-space dynamics M_x(q) xddot + C_x(q, qdot) xdot = F (no gravity term).

    Attributes:
        inertia: M_x = J^-T M J^-1, SX (m, m) [kg].
        coriolis: C_x with C_x xdot = J^-T (C qdot) - M_x Jdot qdot, SX (m, m) [kg/s].
    """

    inertia: ca.SX
    coriolis: ca.SX


def time_derivative(expression: ca.SX, q: ca.SX, qdot: ca.SX) -> ca.SX:
    """Total time derivative of an expression that depends on time only through q.

    Args:
        expression: f(q), SX of any shape.
        q: Coordinates, SX (n, 1).
        qdot: Their rates, SX (n, 1).

    Returns:
        df/dt = sum_k (df/dq_k) qdot_k, SX of the shape of ``expression``.
    """
    rows, cols = expression.shape
    flat = ca.reshape(expression, rows * cols, 1)
    return ca.reshape(ca.jtimes(flat, q, qdot), rows, cols)


def mass_matrix(kinetic_energy: ca.SX, qdot: ca.SX) -> ca.SX:
    """Inertia matrix of a kinetic energy quadratic in the velocities.

    Args:
        kinetic_energy: T(q, qdot) = 1/2 qdot^T M(q) qdot, scalar SX [J].
        qdot: Generalised velocities, SX (n, 1).

    Returns:
        M(q) = d^2 T / dqdot^2, SX (n, n), symmetric ([Siciliano2009] eq. 7.21).
    """
    hessian, _ = ca.hessian(kinetic_energy, qdot)
    return 0.5 * (hessian + hessian.T)


def christoffel_coriolis(inertia: ca.SX, q: ca.SX, qdot: ca.SX) -> ca.SX:
    """Coriolis matrix in the Christoffel form.

    C_ij = sum_k c_ijk qdot_k with c_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)
    ([Siciliano2009] eqs. 7.44-7.45); with this choice dM/dt - 2 C is skew-symmetric.

    Args:
        inertia: M(q), SX (n, n).
        q: Generalised coordinates, SX (n, 1).
        qdot: Generalised velocities, SX (n, 1).

    Returns:
        C(q, qdot), SX (n, n).
    """
    mdot = time_derivative(inertia, q, qdot)  # (dM/dt)_ij = sum_k dM_ij/dq_k qdot_k
    # second term: sum_k dM_ik/dq_j qdot_k = d(M qdot)_i / dq_j with qdot held constant
    jac_m_qdot = ca.jacobian(ca.mtimes(inertia, qdot), q)
    return 0.5 * (mdot + jac_m_qdot - jac_m_qdot.T)


def potential_forces(potential_energy: ca.SX, q: ca.SX) -> ca.SX:
    """Generalised forces of a potential.

    Args:
        potential_energy: V(q), scalar SX [J].
        q: Generalised coordinates, SX (n, 1).

    Returns:
        g(q) = dV/dq, SX (n, 1) [N or N m] ([Siciliano2009] eq. 7.38).
    """
    return ca.gradient(potential_energy, q)


def joint_space_model(
    kinetic_energy: ca.SX,
    potential_energy: ca.SX | float,
    q: ca.SX,
    qdot: ca.SX,
) -> JointSpaceModel:
    """Euler-Lagrange equations d/dt dT/dqdot - dT/dq + dV/dq = tau of a holonomic system.

    Args:
        kinetic_energy: T(q, qdot), scalar SX [J].
        potential_energy: V(q), scalar SX or 0.0 [J].
        q: Generalised coordinates, SX (n, 1).
        qdot: Generalised velocities, SX (n, 1).

    Returns:
        The joint-space model (M, Christoffel C, g).
    """
    inertia = mass_matrix(kinetic_energy, qdot)
    coriolis = christoffel_coriolis(inertia, q, qdot)
    gravity = potential_forces(ca.SX(potential_energy), q)
    return JointSpaceModel(q=q, qdot=qdot, inertia=inertia, coriolis=coriolis, gravity=gravity)


def reduce_closed_chain(
    dependent: JointSpaceModel,
    coordinates_of_theta: ca.SX,
    theta: ca.SX,
    thetadot: ca.SX,
) -> JointSpaceModel:
    """Reduce a model in dependent coordinates q(theta) onto the independent theta.

    The closed chain's kinetic energy is T = 1/2 qdot^T M_q(q) qdot with qdot = S thetadot and
    S = dq/dtheta. The reduced inertia is I_red = S^T M_q S (docs/models.md#dynamics); the reduced
    Coriolis
    matrix is the Christoffel form of I_red(theta), whose product with thetadot equals
    h_red = S^T (M_q Sdot thetadot + C_q qdot), and dI_red/dt - 2 C_red is skew-symmetric.

    Args:
        dependent: Model in the dependent coordinates q, with M_q, C_q, g_q.
        coordinates_of_theta: q(theta), SX (n, 1), the closed-chain solution.
        theta: Independent coordinates, SX (m, 1).
        thetadot: Their rates, SX (m, 1).

    Returns:
        The reduced model on theta: I_red (m, m), C_red (m, m), g_red = S^T g_q (m, 1).
    """
    substitute = [dependent.q, dependent.qdot]
    velocity_map = ca.jacobian(coordinates_of_theta, theta)
    replacement = [coordinates_of_theta, ca.mtimes(velocity_map, thetadot)]
    inertia_q, gravity_q = ca.substitute(
        [dependent.inertia, dependent.gravity], substitute, replacement
    )
    inertia = ca.mtimes([velocity_map.T, inertia_q, velocity_map])
    inertia = 0.5 * (inertia + inertia.T)
    coriolis = christoffel_coriolis(inertia, theta, thetadot)
    gravity = ca.mtimes(velocity_map.T, gravity_q)
    return JointSpaceModel(
        q=theta, qdot=thetadot, inertia=inertia, coriolis=coriolis, gravity=gravity
    )


def project_to_task_space(joint: JointSpaceModel, task_jacobian: ca.SX) -> TaskSpaceModel:
    """Project a joint-space model onto a task space x with xdot = J qdot, J square.

    M_x = J^-T M J^-1 and C_x = J^-T (C - M J^-1 Jdot) J^-1, so that
    M_x xddot + C_x xdot = J^-T (M qddot + C qdot) and dM_x/dt - 2 C_x stays skew-symmetric
    ([Siciliano2009] eq. 7.161, with the Christoffel-consistent factorisation of
    docs/models.md#dynamics).

    Args:
        joint: Joint-space model whose C is Christoffel-consistent.
        task_jacobian: J(q) = dx/dq, SX (n, n), invertible on the workspace.

    Returns:
        The task-space inertia and Coriolis matrices, SX (n, n) each.
    """
    jacobian_inverse = ca.inv(task_jacobian)
    jacobian_rate = time_derivative(task_jacobian, joint.q, joint.qdot)
    inertia = ca.mtimes([jacobian_inverse.T, joint.inertia, jacobian_inverse])
    inertia = 0.5 * (inertia + inertia.T)
    coriolis_joint = joint.coriolis - ca.mtimes(
        [joint.inertia, jacobian_inverse, jacobian_rate]
    )
    coriolis = ca.mtimes([jacobian_inverse.T, coriolis_joint, jacobian_inverse])
    return TaskSpaceModel(inertia=inertia, coriolis=coriolis)
