"""The symbolic derivation of the reference Pantograph, in sympy, lambdified once (mpmath).

The open tree in the four absolute link angles ``q = [theta1, theta2, theta3, theta5]``: its
kinetic energy, inertia matrix ``M_q``, Christoffel Coriolis matrix ``C_q``, the loop-closure
constraint Jacobian ``A(q)`` and the end-effector kinematics, each as an mpmath kernel.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import sympy as sp

from haptic_codegen.modeling.sympy_reference.pantograph.parameters import PARAMETER_NAMES

_DPS = 40
"""Working precision (decimal digits) of every mpmath evaluation."""

_ACTIVE = (0, 3)
"""Indices of the active coordinates theta1, theta5 in q = [theta1, theta2, theta3, theta5]."""
_PASSIVE = (1, 2)
"""Indices of the passive coordinates theta2, theta3 in q."""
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
