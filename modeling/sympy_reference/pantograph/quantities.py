"""The public quantities of the reference Pantograph, as numpy float64 arrays in SI units.

Kinematics (forward and inverse, passive angles, velocity map, Jacobian, loop-closure residual),
joint-space and task-space dynamics, each rounded to float64 only at the end.
"""

from __future__ import annotations

from typing import Any

import mpmath
import numpy as np
from numpy.typing import ArrayLike

from haptic_codegen.modeling.sympy_reference.pantograph.configuration import (
    _circle_intersection,
    _dynamics,
    _inv2,
    _jacobian_dot_mp,
    _jacobian_mp,
    _params,
    _state,
    _to_numpy,
    _vector,
)
from haptic_codegen.modeling.sympy_reference.pantograph.derivation import _DPS, _kernels
from haptic_codegen.modeling.sympy_reference.pantograph.parameters import (
    FloatArray,
)


# ----------------------------------------------------------------------------------------------
# Public interface
# ----------------------------------------------------------------------------------------------
def forward_kinematics(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """End-effector position by circle intersection (elbows out, E above the base).

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units, ordered as ``PARAMETER_NAMES``.

    Returns:
        (2,) E = (x, y) in the base frame [m].
    """
    with mpmath.workdps(_DPS):
        e, _, _ = _circle_intersection(_vector(theta, 2, "theta"), _params(p))
        return np.array([float(e[0]), float(e[1])], dtype=np.float64)


def passive_angles(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Absolute angles of the passive links.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (2,) [theta2, theta3] = [arg(E - P2), arg(E - P4)] in (-pi, pi] [rad].
    """
    with mpmath.workdps(_DPS):
        st = _state(theta, p)
        return np.array([float(st.q[1]), float(st.q[2])], dtype=np.float64)


def velocity_map(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Velocity map S with qdot = S thetadot, q = [theta1, theta2, theta3, theta5].

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (4, 2) S [rad/rad]; rows 0 and 3 are the identity.
    """
    with mpmath.workdps(_DPS):
        return _to_numpy(_state(theta, p).s_map)


def jacobian(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Kinematic Jacobian J = dE/dtheta.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (2, 2) J [m/rad]; column k is dE/dtheta_k.
    """
    with mpmath.workdps(_DPS):
        return _to_numpy(_jacobian_mp(_state(theta, p)))


def joint_inertia(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Reduced (closed-chain) inertia matrix on the motor angles.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (2, 2) I_red = S^T M_q S [kg m^2].
    """
    with mpmath.workdps(_DPS):
        return _to_numpy(_dynamics(theta, np.zeros(2), p).i_red)


def joint_bias(theta: ArrayLike, thetadot: ArrayLike, p: ArrayLike) -> FloatArray:
    """Reduced Coriolis/centrifugal torques (no gravity: horizontal plane).

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        thetadot: (2,) active angular velocities [rad/s].
        p: (18,) parameters in SI units.

    Returns:
        (2,) h_red = S^T (M_q Sdot thetadot + C_q qdot) [N m], so that
        I_red thetaddot + h_red = tau.
    """
    with mpmath.workdps(_DPS):
        return _to_numpy(_dynamics(theta, thetadot, p).h_red)[:, 0]


def kinetic_energy(theta: ArrayLike, thetadot: ArrayLike, p: ArrayLike) -> float:
    """Kinetic energy evaluated from the open-tree expression at qdot = S thetadot.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        thetadot: (2,) active angular velocities [rad/s].
        p: (18,) parameters in SI units.

    Returns:
        T [J].
    """
    with mpmath.workdps(_DPS):
        st = _state(theta, p)
        qd_col = st.s_map * mpmath.matrix(_vector(thetadot, 2, "thetadot"))
        qd = [qd_col[i] for i in range(4)]
        return float(_kernels().energy_q(*st.q, *qd, *st.par))


def task_inertia(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Task-space (end-effector) inertia.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (2, 2) M_n = J^-T I_red J^-1 [kg].
    """
    with mpmath.workdps(_DPS):
        dyn = _dynamics(theta, np.zeros(2), p)
        j_inv = _inv2(_jacobian_mp(dyn.st))
        return _to_numpy(j_inv.T * dyn.i_red * j_inv)


def task_coriolis_force(theta: ArrayLike, thetadot: ArrayLike, p: ArrayLike) -> FloatArray:
    """Task-space Coriolis/centrifugal force.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        thetadot: (2,) active angular velocities [rad/s].
        p: (18,) parameters in SI units.

    Returns:
        (2,) C_n xdot = J^-T h_red - M_n Jdot thetadot [N].
    """
    with mpmath.workdps(_DPS):
        dyn = _dynamics(theta, thetadot, p)
        thd = mpmath.matrix(_vector(thetadot, 2, "thetadot"))
        j_inv = _inv2(_jacobian_mp(dyn.st))
        m_n = j_inv.T * dyn.i_red * j_inv
        force = j_inv.T * dyn.h_red - m_n * (_jacobian_dot_mp(dyn) * thd)
        return _to_numpy(force)[:, 0]


def task_coriolis_matrix(theta: ArrayLike, thetadot: ArrayLike, p: ArrayLike) -> FloatArray:
    """Christoffel-consistent task-space Coriolis matrix (extra export form).

    See docs/models.md#dynamics.

    Built as ``C_n = J^-T (C_red - I_red J^-1 Jdot) J^-1`` with
    ``C_red = S^T M_q Sdot + S^T C_q S``; then ``C_n xdot`` equals ``task_coriolis_force`` and
    ``dM_n/dt - 2 C_n`` is skew-symmetric (which, for 2x2, fixes C_n uniquely).

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        thetadot: (2,) active angular velocities [rad/s].
        p: (18,) parameters in SI units.

    Returns:
        (2, 2) C_n [kg/s].
    """
    with mpmath.workdps(_DPS):
        dyn = _dynamics(theta, thetadot, p)
        s_t = dyn.st.s_map.T
        c_red = s_t * dyn.mass_q * dyn.s_dot + s_t * dyn.coriolis_q * dyn.st.s_map
        j_inv = _inv2(_jacobian_mp(dyn.st))
        c_n = j_inv.T * (c_red - dyn.i_red * j_inv * _jacobian_dot_mp(dyn)) * j_inv
        return _to_numpy(c_n)


def task_inertia_paper(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Paper P's task inertia as printed (eqs. 16-17): two decoupled arms, no passive-link terms.

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (2, 2) J^-T diag(I11, I44) J^-1 [kg] with I11 = Ip1 + I_motor + m2 l1^2 and
        I44 = Ip4 + I_motor + m3 l4^2.
    """
    with mpmath.workdps(_DPS):
        st = _state(theta, p)
        l1, _l2, _l3, l4, _l5, m1, m2, m3, m4, c1, _c2, _c3, c4, ic1, _, _, ic4, i_mot = st.par
        i11 = ic1 + m1 * c1**2 + i_mot + m2 * l1**2
        i44 = ic4 + m4 * c4**2 + i_mot + m3 * l4**2
        j_inv = _inv2(_jacobian_mp(st))
        return _to_numpy(j_inv.T * mpmath.diag([i11, i44]) * j_inv)


def inverse_kinematics(position: ArrayLike, p: ArrayLike) -> FloatArray:
    """Active angles placing E at ``position`` in the working assembly mode (elbows out).

    P2 lies to the right of the line joint1 -> E and P4 to the left of the line joint5 -> E.

    Args:
        position: (2,) E = (x, y) in the base frame [m].
        p: (18,) parameters in SI units.

    Returns:
        (2,) [theta1, theta5] [rad], theta1 in (-pi, pi], theta5 in (-pi, pi].

    Raises:
        ValueError: If ``position`` is out of reach of either arm.
    """
    with mpmath.workdps(_DPS):
        x, y = _vector(position, 2, "position")
        l1, l2, l3, l4, l5 = _params(p)[:5]

        def arm(dx: mpmath.mpf, dy: mpmath.mpf, prox: mpmath.mpf, dist: mpmath.mpf) -> Any:
            r = mpmath.sqrt(dx**2 + dy**2)
            cos_a = (prox**2 + r**2 - dist**2) / (2 * prox * r) if r != 0 else mpmath.mpf(2)
            if not -1 <= cos_a <= 1:
                raise ValueError("position: out of reach of the arm")
            return mpmath.atan2(dy, dx), mpmath.acos(cos_a)

        base1, half1 = arm(x, y, l1, l2)
        base5, half5 = arm(x + l5, y, l4, l3)
        th = [base1 - half1, base5 + half5]
        wrapped = [mpmath.atan2(mpmath.sin(a), mpmath.cos(a)) for a in th]
        return np.array([float(a) for a in wrapped], dtype=np.float64)


def loop_closure_residual(theta: ArrayLike, p: ArrayLike) -> FloatArray:
    """Loop-closure residual Phi(q) at the solved passive angles (diagnostic).

    Args:
        theta: (2,) active angles [theta1, theta5] [rad].
        p: (18,) parameters in SI units.

    Returns:
        (2,) l1 e^{i theta1} + l2 e^{i theta2} + l5 - l4 e^{i theta5} - l3 e^{i theta3} [m].
    """
    with mpmath.workdps(_DPS):
        st = _state(theta, p)
        zeros = [mpmath.mpf(0)] * 4
        return _to_numpy(_kernels().constraint(*st.q, *zeros, *st.par))[:, 0]
