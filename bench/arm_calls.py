"""The LWR 4+ dynamics from Python: native generated C against Pinocchio in the same run.

Pinocchio's ``crba`` returns a reference to its internal buffer with only the upper triangle
filled; the generated ``mass_matrix`` returns a new, full symmetric array. Both are timed
as called, and Pinocchio also with the copy-and-symmetrise a caller needs for a full M.
"""

from __future__ import annotations

import sys
import timeit
from pathlib import Path

import numpy as np

from generated.native import lwr4
from modeling.registry import casadi_functions

__all__ = ["measure"]


def _ns(call: object, number: int = 50000) -> float:
    return min(timeit.repeat(call, number=number, repeat=5)) / number * 1e9  # type: ignore[arg-type]


def measure() -> list[dict[str, object]]:
    """Rows of (operation, implementation, ns per call)."""
    q = np.array([0.3, 0.5, -0.2, 1.2, 0.4, -0.6, 0.1])
    qdot = np.full(7, 0.5)
    zeros = np.zeros(7)
    functions = casadi_functions("lwr4")
    rows: list[dict[str, object]] = []

    def add(operation: str, implementation: str, ns: float) -> None:
        rows.append({"operation": operation, "implementation": implementation, "ns_per_call": ns})

    add("mass matrix", "CasADi Function", _ns(lambda: functions["mass_matrix"](q), 5000))
    add("mass matrix", "native generated C", _ns(lambda: lwr4.mass_matrix(q)))
    add("bias forces", "CasADi Function", _ns(lambda: functions["bias_forces"](q, qdot), 5000))
    add("bias forces", "native generated C", _ns(lambda: lwr4.bias_forces(q, qdot)))
    add("Cartesian inertia", "native generated C", _ns(lambda: lwr4.cartesian_inertia(q)))
    from generated.native import team

    rng = np.random.default_rng(0)
    blocks = [rng.normal(size=(6, 6)) for _ in range(2)]
    inertia = np.zeros((12, 12))
    for index, block in enumerate(blocks):
        inertia[6 * index:6 * index + 6, 6 * index:6 * index + 6] = block @ block.T + 6 * np.eye(6)
    r1, r2 = np.array([0.0, 0.2, 0.0]), np.array([0.0, -0.2, 0.0])
    add("team N=2 relative Jacobian J_sr", "native generated C",
        _ns(lambda: team.n2_relative_jacobian(r1 - r2)))
    add("team N=2 cooperative projection P_sc", "native generated C",
        _ns(lambda: team.n2_cooperative_projection(r1, r2)))
    add("team N=2 relative projection P_sr (eq. 12)", "native generated C",
        _ns(lambda: team.n2_relative_projection(inertia, r1 - r2)))
    relative_projection = casadi_functions("team")["n2_relative_projection"]
    add("team N=2 relative projection P_sr (eq. 12)", "CasADi Function", _ns(
        lambda: relative_projection(inertia, r1 - r2), 2000))
    try:
        import pinocchio as pin
    except ImportError:
        return rows
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from pinocchio_model import build_pinocchio_arm

    model, data = build_pinocchio_arm(np.array(lwr4.DH_A), np.array(lwr4.DH_D),
                                      np.array(lwr4.DH_ALPHA), lwr4.DEFAULT_INERTIAL_PARAMETERS)

    lower = np.tril_indices(7, -1)

    def full_mass_matrix() -> np.ndarray:
        inertia = pin.crba(model, data, q).copy()
        inertia[lower] = inertia.T[lower]
        return inertia

    add("mass matrix", "pinocchio.crba (upper triangle, internal buffer)",
        _ns(lambda: pin.crba(model, data, q)))
    add("mass matrix", "pinocchio.crba + symmetrised copy", _ns(full_mass_matrix))
    add("bias forces", "pinocchio.nonLinearEffects", _ns(lambda: pin.nonLinearEffects(
        model, data, q, qdot)))
    add("bias forces", "pinocchio.rnea (qddot = 0)", _ns(lambda: pin.rnea(
        model, data, q, qdot, zeros)))
    return rows
