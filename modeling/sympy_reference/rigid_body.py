"""Independent sympy derivation of a device from its description (the check's second engine).

From the same description as the CasADi model, but by another route and another engine:

* a tree (``source["kind"] == "tree"``): body poses as products of sympy matrices (Rodrigues
  for revolute joints), the angular Jacobian from the rotation, vee(dR/dq_k R^T), the linear
  Jacobians by symbolic differentiation of positions, M = sum m J_c^T J_c + J_w^T I_w J_w,
  g = dV/dq, and the bias by Kane's method: c = sum m J_c^T (dJ_c/dt qdot) +
  J_w^T (I_w dJ_w/dt qdot + w x I_w w) (Siciliano et al., "Robotics: Modelling, Planning and
  Control", sections 3.1 and 7.2), with no recursion, no spatial algebra, no CasADi;
* a Lagrangian device: T, V and the tip pose translated from the SX graph into sympy, then
  M = d^2T/dqdot^2, g = dV/dq and c = dM/dt qdot - dT/dq by sympy differentiation.

:func:`derive` returns a numeric function (sympy ``lambdify`` with common subexpressions).
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
import sympy as sp

__all__ = ["SympyDevice", "derive", "derive_lagrangian", "sx_to_sympy"]

SympyDevice = Callable[[np.ndarray, np.ndarray], dict[str, np.ndarray]]


def _rotation(axis: sp.Matrix, angle: sp.Symbol) -> sp.Matrix:
    skew = sp.Matrix([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return sp.eye(3) + sp.sin(angle) * skew + (1 - sp.cos(angle)) * skew * skew


def _vee(matrix: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([matrix[2, 1], matrix[0, 2], matrix[1, 0]])


def _lambdify(q: sp.Matrix, qdot: sp.Matrix, outputs: dict[str, sp.Matrix]) -> SympyDevice:
    names = list(outputs)
    function = sp.lambdify([list(q), list(qdot)], [outputs[name] for name in names], "numpy",
                           cse=True)

    def evaluate(q_value: np.ndarray, qdot_value: np.ndarray) -> dict[str, np.ndarray]:
        values = function(list(np.asarray(q_value, float)), list(np.asarray(qdot_value, float)))
        return {name: np.array(value, dtype=np.float64) for name, value in zip(names, values,
                                                                               strict=True)}

    return evaluate


def derive(source: dict[str, object]) -> SympyDevice:
    """Numeric pose, J, M, bias, gravity of a tree description, derived with sympy.

    Args:
        source: ``{"kind": "tree", "tree": {"bodies": [...], "gravity": [...]}, "tip": {...}}``
            as written into a device package's ``MANIFEST.json``.

    Returns:
        ``evaluate(q, qdot) -> {"pose", "jacobian", "mass_matrix", "bias_forces",
        "gravity_torques"}``.
    """
    if source.get("kind") != "tree":
        raise ValueError(f"derive takes a tree description, got kind {source.get('kind')!r}")
    tree = source["tree"]
    bodies = tree["bodies"]  # type: ignore[index]
    gravity = sp.Matrix([sp.Float(v) for v in tree["gravity"]])  # type: ignore[index]
    n = len(bodies)
    q = sp.Matrix(sp.symbols(f"q0:{n}"))
    qdot = sp.Matrix(sp.symbols(f"qdot0:{n}"))
    rotations: list[sp.Matrix] = []
    origins: list[sp.Matrix] = []
    for index, body in enumerate(bodies):
        parent = body["parent"]
        rotation = sp.eye(3) if parent < 0 else rotations[parent]
        origin = sp.zeros(3, 1) if parent < 0 else origins[parent]
        joint_rotation = rotation * sp.Matrix(body["origin_rotation"])
        joint_origin = origin + rotation * sp.Matrix(body["origin_translation"])
        axis = sp.Matrix(body["axis"])
        if body["kind"] == "revolute":
            rotations.append(joint_rotation * _rotation(axis, q[index]))
            origins.append(joint_origin)
        else:
            rotations.append(joint_rotation)
            origins.append(joint_origin + joint_rotation * axis * q[index])
    mass_matrix, kane, potential = sp.zeros(n, n), sp.zeros(n, 1), sp.Integer(0)
    for index, body in enumerate(bodies):
        rotation = rotations[index]
        centre = origins[index] + rotation * sp.Matrix(body["com"])
        linear = centre.jacobian(q)
        angular = sp.Matrix.hstack(*[_vee(sp.diff(rotation, q[k]) * rotation.T)
                                     for k in range(n)])
        inertia = rotation * sp.Matrix(body["inertia"]) * rotation.T
        mass = sp.Float(body["mass"])
        mass_matrix += mass * linear.T * linear + angular.T * inertia * angular
        omega = angular * qdot
        centre_acceleration = (linear * qdot).jacobian(q) * qdot
        angular_acceleration = omega.jacobian(q) * qdot
        kane += (mass * linear.T * centre_acceleration + angular.T * (
            inertia * angular_acceleration + omega.cross(inertia * omega)))
        potential -= mass * (gravity.T * centre)[0, 0]
    gravity_torques = sp.Matrix([potential]).jacobian(q).T
    tip = source["tip"]
    body_index = tip["body"]  # type: ignore[index]
    rotation = sp.eye(3) if body_index < 0 else rotations[body_index]
    origin = sp.zeros(3, 1) if body_index < 0 else origins[body_index]
    tip_rotation = rotation * sp.Matrix(tip["rotation"])  # type: ignore[index]
    tip_origin = origin + rotation * sp.Matrix(tip["translation"])  # type: ignore[index]
    angular = sp.Matrix.hstack(*[_vee(sp.diff(tip_rotation, q[k]) * tip_rotation.T)
                                 for k in range(n)])
    pose = sp.Matrix.vstack(sp.Matrix.hstack(tip_rotation, tip_origin),
                            sp.Matrix([[0, 0, 0, 1]]))
    return _lambdify(q, qdot, {
        "pose": pose, "jacobian": sp.Matrix.vstack(tip_origin.jacobian(q), angular),
        "mass_matrix": mass_matrix, "bias_forces": kane + gravity_torques,
        "gravity_torques": gravity_torques})


_SYMPY_UNARY: dict[int, Callable[[sp.Expr], sp.Expr]] = {
    ca.OP_NEG: lambda x: -x, ca.OP_SQ: lambda x: x**2, ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_INV: lambda x: 1 / x, ca.OP_SQRT: sp.sqrt, ca.OP_EXP: sp.exp, ca.OP_LOG: sp.log,
    ca.OP_SIN: sp.sin, ca.OP_COS: sp.cos, ca.OP_TAN: sp.tan, ca.OP_ASIN: sp.asin,
    ca.OP_ACOS: sp.acos, ca.OP_ATAN: sp.atan, ca.OP_FABS: sp.Abs, ca.OP_ASSIGN: lambda x: x,
}
_SYMPY_BINARY: dict[int, Callable[[sp.Expr, sp.Expr], sp.Expr]] = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b, ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b, ca.OP_POW: lambda a, b: a**b,
    ca.OP_CONSTPOW: lambda a, b: a**b, ca.OP_ATAN2: sp.atan2,
}


def sx_to_sympy(function: ca.Function, inputs: list[list[sp.Symbol]]) -> list[sp.Matrix]:
    """The outputs of an SX Function as sympy matrices of the given input symbols."""
    work: dict[int, sp.Expr] = {}
    outputs = [sp.zeros(*function.size_out(k)) for k in range(function.n_out())]
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        arguments, results = function.instruction_input(k), function.instruction_output(k)
        if op == ca.OP_CONST:
            work[results[0]] = sp.Float(function.instruction_constant(k))
        elif op == ca.OP_INPUT:
            work[results[0]] = inputs[arguments[0]][arguments[1]]
        elif op == ca.OP_OUTPUT:
            rows = function.size_out(results[0])[0]
            outputs[results[0]][results[1] % rows, results[1] // rows] = work[arguments[0]]
        elif op in _SYMPY_UNARY:
            work[results[0]] = _SYMPY_UNARY[op](work[arguments[0]])
        elif op in _SYMPY_BINARY:
            work[results[0]] = _SYMPY_BINARY[op](work[arguments[0]], work[arguments[1]])
        else:
            raise ValueError(f"{function.name()}: SX operation {op} has no sympy translation")
    return outputs


def derive_lagrangian(q: ca.SX, qdot: ca.SX, kinetic_energy: ca.SX, potential_energy: ca.SX,
                      pose: ca.SX) -> SympyDevice:
    """Numeric pose, J, M, bias, gravity of a Lagrangian device, differentiated by sympy."""
    n = q.numel()
    function = ca.Function("energies", [q, qdot], [kinetic_energy, potential_energy, pose])
    qs = sp.Matrix(sp.symbols(f"q0:{n}"))
    qdots = sp.Matrix(sp.symbols(f"qdot0:{n}"))
    kinetic, potential, tip = sx_to_sympy(function, [list(qs), list(qdots)])
    kinetic, potential = kinetic[0, 0], potential[0, 0]
    momentum = sp.Matrix([kinetic]).jacobian(qdots).T
    mass_matrix = momentum.jacobian(qdots)
    gravity_torques = sp.Matrix([potential]).jacobian(qs).T
    # d/dt (dT/dqdot) - dT/dq at qddot = 0
    coriolis = momentum.jacobian(qs) * qdots - sp.Matrix([kinetic]).jacobian(qs).T
    rotation = tip[:3, :3]
    angular = sp.Matrix.hstack(*[_vee(sp.diff(rotation, qs[k]) * rotation.T) for k in range(n)])
    return _lambdify(qs, qdots, {
        "pose": tip, "jacobian": sp.Matrix.vstack(tip[:3, 3].jacobian(qs), angular),
        "mass_matrix": mass_matrix, "bias_forces": coriolis + gravity_torques,
        "gravity_torques": gravity_torques})
