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
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import mpmath
import numpy as np
import sympy as sp
from numpy.typing import ArrayLike, NDArray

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

FloatArray = NDArray[np.float64]

PARAMETER_NAMES: tuple[str, ...] = (
    "l1", "l2", "l3", "l4", "l5",
    "m1", "m2", "m3", "m4",
    "c1", "c2", "c3", "c4",
    "Ic1", "Ic2", "Ic3", "Ic4",
    "I_motor",
)  # fmt: skip

_DPS = 40
"""Working precision (decimal digits) of every mpmath evaluation."""

_ACTIVE = (0, 3)
"""Indices of the active coordinates theta1, theta5 in q = [theta1, theta2, theta3, theta5]."""
_PASSIVE = (1, 2)
"""Indices of the passive coordinates theta2, theta3 in q."""

# TABLE II of paper P, as exact decimals in the table's units.
_L_MM = ("63", "75", "75", "63", "25")
_M_G = ("30.47", "14.01", "15.09", "30.47")
_C_MM = ("21.65", "38.04", "36.57", "21.65")
_I_GMM2 = ("32469.88", "27660.59", "26780.93", "32469.88")
_I_MOTOR_GCM2 = "9.11"


# ----------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------
def _table_parameters(centre_links: Sequence[int]) -> FloatArray:
    """Build the 18-parameter vector from TABLE II with exact rational arithmetic.

    Args:
        centre_links: Zero-based link indices whose TABLE II inertia is already about the centre
            of mass; the others are about the proximal joint (``Ic = I - m c^2``).

    Returns:
        (18,) parameter vector in SI units, ordered as ``PARAMETER_NAMES``.
    """
    lengths = [Fraction(v) / 1000 for v in _L_MM]
    masses = [Fraction(v) / 1000 for v in _M_G]
    coms = [Fraction(v) / 1000 for v in _C_MM]
    inertias = [Fraction(v) / 10**9 for v in _I_GMM2]
    centre = []
    for k in range(4):
        if k in centre_links:
            centre.append(inertias[k])
        else:
            centre.append(inertias[k] - masses[k] * coms[k] ** 2)
    motor = Fraction(_I_MOTOR_GCM2) / 10**7
    values = [*lengths, *masses, *coms, *centre, motor]
    return np.array([float(v) for v in values], dtype=np.float64)


def default_parameters() -> FloatArray:
    """TABLE II parameters, default reading (all four I_i about the proximal joint).

    Returns:
        (18,) float64 vector ``l1 l2 l3 l4 l5 [m], m1..m4 [kg], c1..c4 [m], Ic1..Ic4 [kg m^2],
        I_motor [kg m^2]`` with ``Ic_i = I_i - m_i c_i^2`` for every link.
    """
    return _table_parameters(centre_links=())


def as_printed_parameters() -> FloatArray:
    """TABLE II parameters in paper P's reading (I1, I4 about the motor axis, I2, I3 about the COM).

    Returns:
        (18,) float64 vector in SI units, ordered as ``PARAMETER_NAMES``; ``Ic1``, ``Ic4`` are
        ``I - m c^2`` and ``Ic2 = 27660.59 g mm^2``, ``Ic3 = 26780.93 g mm^2`` as printed.
    """
    return _table_parameters(centre_links=(1, 2))


# ----------------------------------------------------------------------------------------------
# Symbolic derivation (built once, cached)
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Kernels:
    """Lambdified (mpmath) symbolic pieces; each takes ``(*q, *qdot, *p)`` as flat scalars."""

    mass_q: Callable[..., Any]
    """M_q(q, p): 4x4 open-tree inertia matrix."""
    coriolis_q: Callable[..., Any]
    """C_q(q, qdot, p): 4x4 Christoffel Coriolis matrix, C_q qdot = Coriolis/centrifugal vector."""
    energy_q: Callable[..., Any]
    """T(q, qdot, p): open-tree kinetic energy."""
    constraint: Callable[..., Any]
    """Phi(q, p): 2x1 loop-closure residual."""
    constraint_jac: Callable[..., Any]
    """A(q, p) = dPhi/dq: 2x4."""
    constraint_jac_dot: Callable[..., Any]
    """Adot(q, qdot, p): 2x4 time derivative of A."""
    effector_jac: Callable[..., Any]
    """dE/dq(q, p): 2x4, E = P2 + l2 e^{i theta2}."""
    effector_jac_dot: Callable[..., Any]
    """d/dt dE/dq (q, qdot, p): 2x4."""


@functools.lru_cache(maxsize=1)
def _kernels() -> _Kernels:
    """Derive the open-tree model symbolically and lambdify it for mpmath.

    Returns:
        The cached ``_Kernels`` bundle.
    """
    t1, t2, t3, t5 = sp.symbols("theta1 theta2 theta3 theta5", real=True)
    w1, w2, w3, w5 = sp.symbols("omega1 omega2 omega3 omega5", real=True)
    par = sp.symbols(" ".join(PARAMETER_NAMES), positive=True)
    l1, l2, l3, l4, l5, m1, m2, m3, m4, c1, c2, c3, c4, ic1, ic2, ic3, ic4, i_mot = par
    q = sp.Matrix([t1, t2, t3, t5])
    qd = sp.Matrix([w1, w2, w3, w5])

    def unit(angle: sp.Expr) -> sp.Matrix:
        return sp.Matrix([sp.cos(angle), sp.sin(angle)])

    def time_derivative(expr: sp.Matrix) -> sp.Matrix:
        return expr.jacobian(q) * qd

    # Open tree: link 1 and link 2 from joint 1, link 4 and link 3 from joint 5.
    p2 = l1 * unit(t1)
    p4 = sp.Matrix([-l5, 0]) + l4 * unit(t5)
    g2 = p2 + c2 * unit(t2)
    g3 = p4 + c3 * unit(t3)
    v_g2 = time_derivative(g2)
    v_g3 = time_derivative(g3)
    ip1 = ic1 + m1 * c1**2
    ip4 = ic4 + m4 * c4**2
    energy = (
        sp.Rational(1, 2) * (ip1 + i_mot) * w1**2
        + sp.Rational(1, 2) * (ip4 + i_mot) * w5**2
        + sp.Rational(1, 2) * ic2 * w2**2
        + sp.Rational(1, 2) * m2 * (v_g2.T * v_g2)[0, 0]
        + sp.Rational(1, 2) * ic3 * w3**2
        + sp.Rational(1, 2) * m3 * (v_g3.T * v_g3)[0, 0]
    )
    energy = sp.expand(energy)

    # Inertia matrix as the Hessian of T in qdot (T is a quadratic form in qdot).
    mass = sp.hessian(energy, qd).applyfunc(lambda e: sp.trigsimp(sp.factor_terms(e)))
    residual = sp.expand(energy - sp.Rational(1, 2) * (qd.T * mass * qd)[0, 0])
    if sp.simplify(residual) != 0:
        raise RuntimeError("kinetic energy is not the quadratic form of its Hessian")

    # Christoffel symbols of the first kind: C_kj = sum_i Gamma_kij qdot_i.
    n = 4
    coriolis = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            acc = sp.Integer(0)
            for i in range(n):
                gamma = sp.Rational(1, 2) * (
                    sp.diff(mass[k, j], q[i])
                    + sp.diff(mass[k, i], q[j])
                    - sp.diff(mass[i, j], q[k])
                )
                acc += gamma * qd[i]
            coriolis[k, j] = sp.simplify(acc)

    # Loop closure: chain through link 1, 2 minus chain through link 4, 3.
    phi = l1 * unit(t1) + l2 * unit(t2) - (sp.Matrix([-l5, 0]) + l4 * unit(t5) + l3 * unit(t3))
    a_jac = phi.jacobian(q)
    a_dot = a_jac.applyfunc(lambda e: (sp.Matrix([e]).jacobian(q) * qd)[0, 0])

    effector = p2 + l2 * unit(t2)
    e_jac = effector.jacobian(q)
    e_jac_dot = e_jac.applyfunc(lambda e: (sp.Matrix([e]).jacobian(q) * qd)[0, 0])

    args = [*q, *qd, *par]

    def lam(expr: sp.Basic) -> Callable[..., Any]:
        return sp.lambdify(args, expr, modules="mpmath", cse=True)

    return _Kernels(
        mass_q=lam(mass),
        coriolis_q=lam(coriolis),
        energy_q=lam(energy),
        constraint=lam(phi),
        constraint_jac=lam(a_jac),
        constraint_jac_dot=lam(a_dot),
        effector_jac=lam(e_jac),
        effector_jac_dot=lam(e_jac_dot),
    )


# ----------------------------------------------------------------------------------------------
# Input handling and mpmath helpers
# ----------------------------------------------------------------------------------------------
def _vector(value: ArrayLike, size: int, name: str) -> list[mpmath.mpf]:
    """Validate a float vector and convert it exactly to mpmath numbers.

    Args:
        value: Array-like input.
        size: Required length.
        name: Argument name used in error messages.

    Returns:
        List of ``size`` mpf values (exact binary copies of the float64 inputs).

    Raises:
        ValueError: If the shape is not ``(size,)`` or a value is not finite.
    """
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return [mpmath.mpf(float(v)) for v in arr]


def _params(p: ArrayLike) -> list[mpmath.mpf]:
    """Validate the (18,) parameter vector ``p`` and convert it to mpmath."""
    return _vector(p, len(PARAMETER_NAMES), "p")


def _to_numpy(mat: Any) -> FloatArray:
    """Convert an mpmath matrix to a float64 numpy array of the same shape."""
    return np.array(
        [[float(mat[r, c]) for c in range(mat.cols)] for r in range(mat.rows)], dtype=np.float64
    )


def _inv2(mat: Any) -> Any:
    """Inverse of a 2x2 mpmath matrix by the adjugate formula.

    Raises:
        ValueError: If the matrix is singular.
    """
    det = mat[0, 0] * mat[1, 1] - mat[0, 1] * mat[1, 0]
    if det == 0:
        raise ValueError("singular configuration (2x2 matrix not invertible)")
    return mpmath.matrix([[mat[1, 1], -mat[0, 1]], [-mat[1, 0], mat[0, 0]]]) / det


def _columns(mat: Any, cols: Sequence[int]) -> Any:
    """Sub-matrix of ``mat`` made of the given columns."""
    return mpmath.matrix([[mat[r, c] for c in cols] for r in range(mat.rows)])


def _embed_passive(passive: Any, active: Any | None) -> Any:
    """Assemble a 4-row matrix from its active rows and passive rows (q ordering).

    Args:
        passive: 2xk mpmath matrix for theta2, theta3.
        active: 2xk mpmath matrix for theta1, theta5, or None for zeros.

    Returns:
        4xk mpmath matrix.
    """
    cols = passive.cols
    out = mpmath.matrix(4, cols)
    for c in range(cols):
        for r, idx in enumerate(_PASSIVE):
            out[idx, c] = passive[r, c]
        if active is not None:
            for r, idx in enumerate(_ACTIVE):
                out[idx, c] = active[r, c]
    return out


def _circle_intersection(
    th: Sequence[mpmath.mpf], par: Sequence[mpmath.mpf]
) -> tuple[Any, Any, Any]:
    """Intersect the circles |E-P2| = l2 and |E-P4| = l3 in the working assembly mode.

    Args:
        th: [theta1, theta5] in rad (mpf).
        par: 18 parameters (mpf).

    Returns:
        ``(E, P2, P4)`` as 2-element mpmath column matrices [m].

    Raises:
        ValueError: If the circles do not intersect (configuration not assemblable).
    """
    l1, l2, l3, l4, l5 = par[:5]
    p2 = mpmath.matrix([l1 * mpmath.cos(th[0]), l1 * mpmath.sin(th[0])])
    p4 = mpmath.matrix([-l5 + l4 * mpmath.cos(th[1]), l4 * mpmath.sin(th[1])])
    d = p4 - p2
    dist = mpmath.sqrt(d[0] ** 2 + d[1] ** 2)
    if dist == 0:
        raise ValueError("theta: P2 and P4 coincide; E is undefined")
    along = (l2**2 - l3**2 + dist**2) / (2 * dist)
    h2 = l2**2 - along**2
    if h2 < 0:
        raise ValueError("theta: links 2 and 3 cannot close the loop at this configuration")
    height = mpmath.sqrt(h2)
    # Normal obtained by rotating (P4 - P2) by -90 deg: points away from the base (E above).
    normal = mpmath.matrix([d[1], -d[0]]) / dist
    e = p2 + d * (along / dist) + normal * height
    return e, p2, p4


@dataclass(frozen=True)
class _State:
    """Numeric (mpmath) closed-chain state at one configuration."""

    par: list[mpmath.mpf]
    q: list[mpmath.mpf]
    effector: Any
    s_map: Any


def _state(theta: ArrayLike, p: ArrayLike) -> _State:
    """Solve the passive angles and the velocity map at ``theta``.

    ``S`` satisfies ``A(q) S = 0`` with the active rows equal to the identity:
    ``S_passive = -A_p^{-1} A_a``.
    """
    th = _vector(theta, 2, "theta")
    par = _params(p)
    e, p2, p4 = _circle_intersection(th, par)
    theta2 = mpmath.atan2(e[1] - p2[1], e[0] - p2[0])
    theta3 = mpmath.atan2(e[1] - p4[1], e[0] - p4[0])
    q = [th[0], theta2, theta3, th[1]]
    zeros = [mpmath.mpf(0)] * 4
    a_jac = _kernels().constraint_jac(*q, *zeros, *par)
    a_pas_inv = _inv2(_columns(a_jac, _PASSIVE))
    s_pas = -(a_pas_inv * _columns(a_jac, _ACTIVE))
    s_map = _embed_passive(s_pas, mpmath.eye(2))
    return _State(par=par, q=q, effector=e, s_map=s_map)


@dataclass(frozen=True)
class _Dynamics:
    """Numeric (mpmath) reduced dynamics at one state."""

    st: _State
    qd: list[mpmath.mpf]
    mass_q: Any
    coriolis_q: Any
    s_dot: Any
    i_red: Any
    h_red: Any


def _dynamics(theta: ArrayLike, thetadot: ArrayLike, p: ArrayLike) -> _Dynamics:
    """Evaluate the reduced dynamics via the open tree and the constraint.

    ``Sdot`` follows from ``Adot S + A Sdot = 0`` (active rows of ``Sdot`` are zero).
    """
    st = _state(theta, p)
    thd = mpmath.matrix(_vector(thetadot, 2, "thetadot"))
    kern = _kernels()
    qd_col = st.s_map * thd
    qd = [qd_col[i] for i in range(4)]
    mass_q = kern.mass_q(*st.q, *qd, *st.par)
    coriolis_q = kern.coriolis_q(*st.q, *qd, *st.par)
    a_jac = kern.constraint_jac(*st.q, *qd, *st.par)
    a_dot = kern.constraint_jac_dot(*st.q, *qd, *st.par)
    a_pas_inv = _inv2(_columns(a_jac, _PASSIVE))
    s_dot = _embed_passive(-(a_pas_inv * (a_dot * st.s_map)), None)
    s_t = st.s_map.T
    i_red = s_t * mass_q * st.s_map
    h_red = s_t * (mass_q * (s_dot * thd) + coriolis_q * qd_col)
    return _Dynamics(
        st=st, qd=qd, mass_q=mass_q, coriolis_q=coriolis_q, s_dot=s_dot, i_red=i_red, h_red=h_red
    )


def _jacobian_mp(st: _State) -> Any:
    """J = dE/dq S (2x2 mpmath)."""
    zeros = [mpmath.mpf(0)] * 4
    return _kernels().effector_jac(*st.q, *zeros, *st.par) * st.s_map


def _jacobian_dot_mp(dyn: _Dynamics) -> Any:
    """Jdot = dE/dq Sdot + (d/dt dE/dq) S (2x2 mpmath)."""
    kern = _kernels()
    st = dyn.st
    e_jac = kern.effector_jac(*st.q, *dyn.qd, *st.par)
    e_jac_dot = kern.effector_jac_dot(*st.q, *dyn.qd, *st.par)
    return e_jac * dyn.s_dot + e_jac_dot * st.s_map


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
