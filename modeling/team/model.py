"""Subtask model of a team of N >= 2 robots (docs/conventions.md#team; section III of paper T).

The team's stacked twist v = [v_1; ...; v_N] (6N,), v_i = [pdot_i; omega_i] in world components
[m/s; rad/s], splits into a cooperative twist v_c (6,) of the frame {c} and a relative twist
v_r (6(N-1),) of the consecutive robot pairs (paper T eq. 11):

    v = P_s v_s = [P_sc  P_sr] [v_c; v_r],      v_s = P_s^-1 v = [J_sc; J_sr] v.

Conventions of docs/conventions.md#team (several printed signs of the paper are wrong): S(a) b = a
x b;
r_i = p_i - p_c (frame {c} to robot i), r_{i,i+1} = p_i - p_{i+1}, all in world components [m].

* J_sr (6(N-1), 6N): block row i is [I S(r_{i,i+1}); 0 I] under robot i and -I_6 under robot
  i+1 (paper T eq. 7 generalised);
* P_sc (6N, 6): block i is [I S^T(r_i); 0 I], i.e. pdot_i = pdot_c + omega_c x r_i (paper T eq. 10);
* P_sr = M^-1 J_sr^T (J_sr M^-1 J_sr^T)^-1, the inertia-weighted right inverse of J_sr (paper T
  eq. 12), and its unweighted twin J_sr^T (J_sr J_sr^T)^-1 (M = I, Remark 3);
* J_sc = M_c^-1 P_sc^T M with M_c = P_sc^T M P_sc; M_r = (J_sr M^-1 J_sr^T)^-1 (paper T eq. 14);
* subtask wrenches [h_c; h_r] = P_s^T h of a stacked wrench h (6N,) [N; N m] (paper T eq. 14);
* dP_s/dt along the motion, the term of paper T eq. 13: vdot = P_s vdot_s + Pdot_s v_s.

With these, J_sr P_sc = 0, P_sc^T M P_sr = 0, J_sr P_sr = I and P_s^-1 P_s = I, so that
P_s^T M P_s = blockdiag(M_c, M_r) (the inertia decoupling of paper T eq. 14).

M is a general symmetric positive definite (6N, 6N) inertia (e.g. the stacked Cartesian
inertias blockdiag(Lambda_1, ..., Lambda_N)). Every linear solve is of an SPD matrix (M,
J_sr M^-1 J_sr^T, M_c, J_sr J_sr^T) and uses the Cholesky solve of
:mod:`haptic_codegen.modeling.mechanics.linalg`:
backward stable without pivoting, about half the instructions of the unpivoted symbolic QR of
``ca.solve`` and, measured on random SPD M for N = 4, a residual |J_sr P_sr - I| of 3e-14
against 3e-12 with ``ca.solve``. ``ca.inv`` of a symbolic matrix larger than 3 x 3 (a cofactor
expansion) is never used. An M that is not positive definite makes a Cholesky pivot NaN, so
the generated functions raise DomainError instead of returning a meaningless projection.

References:
    Paper T (docs/README.md#papers), eqs. 7 and 10-14 and Remark 3, with the signs corrected as in
    docs/conventions.md#team.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

import casadi as ca

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.modeling.mechanics.linalg import spd_solve

__all__ = [
    "check_robot_count",
    "cooperative_inertia",
    "cooperative_jacobian",
    "cooperative_projection",
    "relative_inertia",
    "relative_jacobian",
    "relative_offsets",
    "relative_projection",
    "relative_projection_unweighted",
    "skew",
    "subtask_projection",
    "subtask_projection_inverse",
    "subtask_projection_rate",
    "subtask_wrenches",
]


def check_robot_count(robots: object) -> int:
    """Validate a number of robots N.

    Args:
        robots: The candidate N.

    Returns:
        N as an int.

    Raises:
        ConfigurationError: N is not an integer >= 2 (one robot has no relative subtask).
    """
    if isinstance(robots, bool) or not isinstance(robots, int) or robots < 2:
        raise ConfigurationError(
            "robots", robots, "an integer >= 2 (a team needs two robots for a relative subtask)"
        )
    return robots


def _check_vectors(name: str, vectors: Sequence[ca.SX]) -> None:
    for index, vector in enumerate(vectors):
        if vector.shape != (3, 1):
            raise ConfigurationError(f"{name}[{index}]", vector.shape, "an SX of shape (3, 1)")


def _check_inertia(inertia: ca.SX, robots: int, name: str = "inertia") -> None:
    if inertia.shape != (6 * robots, 6 * robots):
        raise ConfigurationError(
            name, inertia.shape, f"an SX of shape {(6 * robots, 6 * robots)} for {robots} robots"
        )


def skew(a: ca.SX) -> ca.SX:
    """Cross-product matrix S(a), with S(a) b = a x b.

    Args:
        a: Vector, SX (3, 1).

    Returns:
        S(a), SX (3, 3), skew-symmetric.
    """
    return ca.vertcat(
        ca.horzcat(0.0, -a[2], a[1]),
        ca.horzcat(a[2], 0.0, -a[0]),
        ca.horzcat(-a[1], a[0], 0.0),
    )


def _twist_transform(top_right: ca.SX) -> ca.SX:
    """The 6 x 6 block [I B; 0 I] of a rigid twist transformation, B (3, 3)."""
    return ca.vertcat(
        ca.horzcat(ca.SX.eye(3), top_right), ca.horzcat(ca.SX.zeros(3, 3), ca.SX.eye(3))
    )


def relative_offsets(cooperative_offsets: Sequence[ca.SX]) -> list[ca.SX]:
    """Offsets r_{i,i+1} = p_i - p_{i+1} = r_i - r_{i+1} of consecutive robots.

    Args:
        cooperative_offsets: r_i = p_i - p_c, N SX (3, 1) in world components [m].

    Returns:
        The N - 1 offsets r_{i,i+1}, SX (3, 1) each [m].
    """
    check_robot_count(len(cooperative_offsets))
    _check_vectors("cooperative_offsets", cooperative_offsets)
    return [a - b for a, b in pairwise(cooperative_offsets)]


def relative_jacobian(offsets: Sequence[ca.SX], rate_only: bool = False) -> ca.SX:
    """Relative Jacobian J_sr of the consecutive robot pairs (paper T eq. 7, docs/conventions.md).

    v_r = J_sr v: the pair (i, i+1) contributes [pdot_i - pdot_{i+1} + S(r_{i,i+1}) omega_i;
    omega_i - omega_{i+1}]. The translational part is R_i d/dt(R_i^T r_{i,i+1}), the rate of the
    offset seen from robot i (not d/dt(p_i - p_{i+1}) unless omega_i = 0).

    Args:
        offsets: r_{i,i+1} = p_i - p_{i+1}, N - 1 SX (3, 1) in world components [m]; with
            ``rate_only`` their rates [m/s].
        rate_only: Return dJ_sr/dt for offset rates instead (the identity blocks drop out).

    Returns:
        J_sr, SX (6(N-1), 6N): [I S(r_{i,i+1}); 0 I] under robot i, -I_6 under robot i+1.
    """
    robots = check_robot_count(len(offsets) + 1)
    _check_vectors("offsets", offsets)
    jacobian = ca.SX.zeros(6 * (robots - 1), 6 * robots)
    for i, offset in enumerate(offsets):
        rows = slice(6 * i, 6 * i + 6)
        if rate_only:
            jacobian[6 * i : 6 * i + 3, 6 * i + 3 : 6 * i + 6] = skew(offset)
        else:
            jacobian[rows, 6 * i : 6 * i + 6] = _twist_transform(skew(offset))
            jacobian[rows, 6 * i + 6 : 6 * i + 12] = -ca.SX.eye(6)
    return jacobian


def cooperative_projection(offsets: Sequence[ca.SX], rate_only: bool = False) -> ca.SX:
    """Cooperative projection P_sc, v = P_sc v_c for a rigid team motion (paper T eq. 10).

    Args:
        offsets: r_i = p_i - p_c, N SX (3, 1) in world components [m]; with ``rate_only``
            their rates [m/s].
        rate_only: Return dP_sc/dt for offset rates instead (the identity blocks drop out).

    Returns:
        P_sc, SX (6N, 6): block i is [I S^T(r_i); 0 I] (pdot_i = pdot_c + omega_c x r_i).
    """
    check_robot_count(len(offsets))
    _check_vectors("offsets", offsets)
    blocks = []
    for offset in offsets:
        if rate_only:
            blocks.append(ca.vertcat(ca.horzcat(ca.SX.zeros(3, 3), skew(offset).T),
                                     ca.SX.zeros(3, 6)))
        else:
            blocks.append(_twist_transform(skew(offset).T))
    return ca.vertcat(*blocks)


def _relative_parts(inertia: ca.SX, jacobian: ca.SX) -> tuple[ca.SX, ca.SX]:
    """X = M^-1 J_sr^T (6N, 6(N-1)) and A = J_sr X = M_r^-1 (6(N-1), 6(N-1))."""
    weighted = spd_solve(inertia, jacobian.T)
    return weighted, ca.mtimes(jacobian, weighted)


def relative_projection(inertia: ca.SX, jacobian: ca.SX) -> ca.SX:
    """Inertia-weighted relative projection M^-1 J_sr^T (J_sr M^-1 J_sr^T)^-1 (paper T eq. 12).

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite [kg | kg m | kg m^2].
        jacobian: J_sr, SX (6(N-1), 6N).

    Returns:
        P_sr, SX (6N, 6(N-1)), with J_sr P_sr = I and P_sc^T M P_sr = 0.
    """
    _check_inertia(inertia, jacobian.shape[1] // 6)
    weighted, reduced = _relative_parts(inertia, jacobian)
    return spd_solve(reduced.T, weighted.T).T


def relative_projection_unweighted(jacobian: ca.SX) -> ca.SX:
    """Unweighted relative projection J_sr^T (J_sr J_sr^T)^-1 (paper T eq. 12 with M = I, Remark 3).

    It is a right inverse of J_sr (the kinematics hold) but P_sc^T M P_sr != 0: it couples
    the cooperative and relative inertias.

    Args:
        jacobian: J_sr, SX (6(N-1), 6N).

    Returns:
        SX (6N, 6(N-1)).
    """
    return spd_solve(ca.mtimes(jacobian, jacobian.T), jacobian).T


def cooperative_inertia(inertia: ca.SX, projection: ca.SX) -> ca.SX:
    """Cooperative subtask inertia M_c = P_sc^T M P_sc (paper T eq. 14), symmetrised.

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        projection: P_sc, SX (6N, 6).

    Returns:
        M_c, SX (6, 6) [kg | kg m | kg m^2].
    """
    _check_inertia(inertia, projection.shape[0] // 6)
    product = ca.mtimes([projection.T, inertia, projection])
    return 0.5 * (product + product.T)


def relative_inertia(inertia: ca.SX, jacobian: ca.SX) -> ca.SX:
    """Relative subtask inertia M_r = (J_sr M^-1 J_sr^T)^-1 (paper T eq. 14), symmetrised.

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        jacobian: J_sr, SX (6(N-1), 6N).

    Returns:
        M_r, SX (6(N-1), 6(N-1)) [kg | kg m | kg m^2].
    """
    _check_inertia(inertia, jacobian.shape[1] // 6)
    _, reduced = _relative_parts(inertia, jacobian)
    result = spd_solve(reduced, ca.SX.eye(reduced.shape[0]))
    return 0.5 * (result + result.T)


def cooperative_jacobian(inertia: ca.SX, projection: ca.SX) -> ca.SX:
    """Cooperative Jacobian J_sc = (P_sc^T M P_sc)^-1 P_sc^T M, v_c = J_sc v (docs/conventions.md).

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        projection: P_sc, SX (6N, 6).

    Returns:
        J_sc, SX (6, 6N), the inertia-weighted left inverse of P_sc.
    """
    return spd_solve(cooperative_inertia(inertia, projection),
                    ca.mtimes(projection.T, inertia))


def subtask_projection(inertia: ca.SX, offsets: Sequence[ca.SX]) -> ca.SX:
    """Subtask projection P_s = [P_sc P_sr], v = P_s [v_c; v_r] (paper T eq. 11).

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        offsets: r_i = p_i - p_c, N SX (3, 1) [m]; r_{i,i+1} = r_i - r_{i+1} is derived.

    Returns:
        P_s, SX (6N, 6N).
    """
    jacobian = relative_jacobian(relative_offsets(offsets))
    return ca.horzcat(cooperative_projection(offsets), relative_projection(inertia, jacobian))


def subtask_projection_inverse(inertia: ca.SX, offsets: Sequence[ca.SX]) -> ca.SX:
    """Inverse of the subtask projection, P_s^-1 = [J_sc; J_sr] (docs/conventions.md#team).

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        offsets: r_i = p_i - p_c, N SX (3, 1) [m].

    Returns:
        P_s^-1, SX (6N, 6N), [v_c; v_r] = P_s^-1 v.
    """
    jacobian = relative_jacobian(relative_offsets(offsets))
    return ca.vertcat(cooperative_jacobian(inertia, cooperative_projection(offsets)), jacobian)


def subtask_wrenches(
    inertia: ca.SX, offsets: Sequence[ca.SX], wrench: ca.SX
) -> tuple[ca.SX, ca.SX]:
    """Decoupled subtask wrenches [h_c; h_r] = P_s^T h (paper T eq. 14).

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        offsets: r_i = p_i - p_c, N SX (3, 1) [m].
        wrench: Stacked robot wrenches h = [f_1; t_1; ...; f_N; t_N], SX (6N, 1) [N | N m].

    Returns:
        h_c = P_sc^T h, SX (6, 1), the net wrench about p_c [N | N m], and
        h_r = P_sr^T h, SX (6(N-1), 1), the internal (grasp) wrenches [N | N m].
    """
    jacobian = relative_jacobian(relative_offsets(offsets))
    _check_inertia(inertia, len(offsets))
    weighted, reduced = _relative_parts(inertia, jacobian)
    cooperative = ca.mtimes(cooperative_projection(offsets).T, wrench)
    # P_sr^T h = A^-T X^T h: one right-hand side instead of the 6(N-1) columns of P_sr
    relative = spd_solve(reduced.T, ca.mtimes(weighted.T, wrench))
    return cooperative, relative


def subtask_projection_rate(
    inertia: ca.SX,
    offsets: Sequence[ca.SX],
    inertia_rate: ca.SX,
    offset_rates: Sequence[ca.SX],
) -> ca.SX:
    """Time derivative dP_s/dt = [dP_sc/dt dP_sr/dt], the term Pdot_s v_s of paper T eq. 13.

    With X = M^-1 J^T, A = J X (J = J_sr) and P_sr = X A^-1:
    Xdot = M^-1 (Jdot^T - Mdot X), Adot = Jdot X + J Xdot, Pdot_sr = (Xdot - P_sr Adot) A^-1,
    which reuses the factorisations of M and A (fewer instructions than forward AD of P_s).

    Args:
        inertia: M, SX (6N, 6N), symmetric positive definite.
        offsets: r_i = p_i - p_c, N SX (3, 1) [m].
        inertia_rate: dM/dt, SX (6N, 6N), symmetric.
        offset_rates: dr_i/dt = pdot_i - pdot_c, N SX (3, 1) [m/s].

    Returns:
        dP_s/dt, SX (6N, 6N) [1/s | m/s | 1/(m s) blocks].
    """
    robots = len(offsets)
    if len(offset_rates) != robots:
        raise ConfigurationError("offset_rates", len(offset_rates), f"{robots} rates, one a robot")
    _check_inertia(inertia_rate, robots, "inertia_rate")
    jacobian = relative_jacobian(relative_offsets(offsets))
    jacobian_rate = relative_jacobian(relative_offsets(offset_rates), rate_only=True)
    _check_inertia(inertia, robots)
    weighted, reduced = _relative_parts(inertia, jacobian)
    projection = spd_solve(reduced.T, weighted.T).T
    weighted_rate = spd_solve(inertia, jacobian_rate.T - ca.mtimes(inertia_rate, weighted))
    reduced_rate = ca.mtimes(jacobian_rate, weighted) + ca.mtimes(jacobian, weighted_rate)
    numerator = weighted_rate - ca.mtimes(projection, reduced_rate)
    projection_rate = spd_solve(reduced.T, numerator.T).T
    return ca.horzcat(cooperative_projection(offset_rates, rate_only=True), projection_rate)
