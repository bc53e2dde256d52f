"""Independent sympy/mpmath reference model of the 5-bar Pantograph (docs/models.md#pantograph).

This module is deliberately derived along a different route from the CasADi model in
``modeling``: instead of differentiating an explicit forward-kinematics formula, it writes the
kinetic energy of the *open tree* in the four absolute link angles ``q = [theta1, theta2,
theta3, theta5]``, builds its 4x4 inertia matrix ``M_q(q)`` and Christoffel Coriolis matrix
``C_q(q, qdot)`` symbolically, and imposes the loop closure

    l1 e^{i theta1} + l2 e^{i theta2} = -l5 + l4 e^{i theta5} + l3 e^{i theta3}

through its 2x4 constraint Jacobian ``A(q)``. At a numeric configuration the passive angles come
from a circle intersection, the velocity map ``S`` (``qdot = S thetadot``) from ``A S = 0`` and
its time derivative from ``Adot S + A Sdot = 0``. The reduced dynamics are then

    I_red = S^T M_q S,    h_red = S^T (M_q Sdot thetadot + C_q qdot),

and the task-space quantities follow from ``J = dE/dq S`` with ``E = P2 + l2 e^{i theta2}``.

All numerics run in mpmath at ``_DPS`` decimal digits; the symbolic pieces are lambdified once
(cached) with ``modules="mpmath"``. Inputs and outputs are numpy float64 arrays in SI units.

The package: ``parameters`` (TABLE II), ``derivation`` (the sympy pieces), ``configuration``
(the numeric state at one configuration), ``quantities`` (the public functions, re-exported here).
"""

from haptic_codegen.modeling.sympy_reference.pantograph.parameters import (
    PARAMETER_NAMES,
    as_printed_parameters,
    default_parameters,
)
from haptic_codegen.modeling.sympy_reference.pantograph.quantities import (
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    joint_bias,
    joint_inertia,
    kinetic_energy,
    loop_closure_residual,
    passive_angles,
    task_coriolis_force,
    task_coriolis_matrix,
    task_inertia,
    task_inertia_paper,
    velocity_map,
)

__all__ = [
    "PARAMETER_NAMES",
    "as_printed_parameters",
    "default_parameters",
    "forward_kinematics",
    "inverse_kinematics",
    "jacobian",
    "joint_bias",
    "joint_inertia",
    "kinetic_energy",
    "loop_closure_residual",
    "passive_angles",
    "task_coriolis_force",
    "task_coriolis_matrix",
    "task_inertia",
    "task_inertia_paper",
    "velocity_map",
]
