"""The reference Pantograph at one numeric configuration, in mpmath at ``_DPS`` digits.

Input validation and exact conversion, the passive angles by circle intersection, the velocity
map ``S`` from ``A S = 0`` and its derivative from ``Adot S + A Sdot = 0``, and the reduced
dynamics ``I_red = S^T M_q S``, ``h_red = S^T (M_q Sdot thetadot + C_q qdot)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mpmath
import numpy as np
from numpy.typing import ArrayLike

from haptic_codegen.modeling.sympy_reference.pantograph.derivation import (
    _ACTIVE,
    _PASSIVE,
    _kernels,
)
from haptic_codegen.modeling.sympy_reference.pantograph.parameters import (
    PARAMETER_NAMES,
    FloatArray,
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
