"""Independent reference kinematics and dynamics of a serial revolute arm.

The arm is described by standard Denavit-Hartenberg (DH) parameters. For
joint ``i = 1..n`` the link transform is::

    T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)

Link ``i`` is rigidly attached to frame ``i`` (the frame at the end of that
transform) and joint ``i`` rotates about ``z_{i-1}``. There is no tool
transform, no rotor inertia and no friction.

The dynamics follow the Euler-Lagrange route::

    T = sum_i 1/2 m_i |v_Gi|^2 + 1/2 w_i^T R_i I_i R_i^T w_i
    V = -sum_i m_i g . p_Gi
    M(q) qddot + C(q, qdot) qdot + g(q) = tau

with ``M`` read off ``T = 1/2 qdot^T M qdot``, ``C`` built from the
Christoffel symbols of the first kind
``C_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)`` and ``g(q) = dV/dq``.

Evaluation strategy (no large symbolic expressions): all quantities are
evaluated numerically in multi-precision arithmetic (``mpmath``, 40 decimal
digits) on truncated second-order Taylor jets of the DH chain. Every frame
transform ``T_{0,i}(q)`` is carried together with its exact first and second
partial derivatives with respect to all joint angles, propagated by the
product rule through the chain of elementary transforms. From these jets

* the link CoM velocity Jacobian is ``dp_Gi/dq`` (exact first derivative),
* the link body angular velocity Jacobian is ``vee(R_i^T dR_i/dq_k)``,
* ``dM/dq_k`` follows exactly from the second derivatives of the chain.

Nothing is obtained by finite differences, and the geometric Jacobian
formulas ``z_{j-1} x (p - o_{j-1})`` are deliberately not used, so that the
results are an independent check of other derivations. The float64 inputs are
converted exactly to multi-precision numbers; results are rounded to float64
only at the end, so they are exact to float64 rounding for the given inputs.
Intermediate results are cached per ``(q, dh)`` and ``(q, dh, inertia)``.

Units: lengths in m, angles in rad, masses in kg, inertias in kg m^2,
velocities in rad/s, gravity in m/s^2, joint efforts in N m.

The package: ``jets`` (the DH chain's jets), ``dynamics`` (M, C, g in mpmath), ``quantities``
(the public functions, re-exported here).
"""

from haptic_codegen.modeling.sympy_reference.serial_arm.quantities import (
    bias_forces,
    coriolis_matrix,
    forward_kinematics,
    gravity_torques,
    jacobian,
    kinetic_energy,
    mass_matrix,
)

__all__ = [
    "bias_forces",
    "coriolis_matrix",
    "forward_kinematics",
    "gravity_torques",
    "jacobian",
    "kinetic_energy",
    "mass_matrix",
]
