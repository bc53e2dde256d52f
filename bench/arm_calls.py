"""The LWR 4+ dynamics from Python: native generated C against Pinocchio in the same run.

Pinocchio's ``crba`` returns a reference to its internal buffer with only the upper triangle
filled; the generated ``mass_matrix`` returns a new, full symmetric array. Both are timed
as called, and Pinocchio also with the copy-and-symmetrise a caller needs for a full M.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from bench.timing import per_call_ns
from haptic_codegen.generated.native import lwr4
from haptic_codegen.modeling.registry import casadi_functions

__all__ = ["measure"]


def measure() -> list[dict[str, object]]:
    """Rows of (operation, implementation, ns per call)."""
    q = np.array([0.3, 0.5, -0.2, 1.2, 0.4, -0.6, 0.1])
    qdot = np.full(7, 0.5)
    zeros = np.zeros(7)
    functions = casadi_functions("lwr4")
    rows: list[dict[str, object]] = []

    def add(operation: str, implementation: str, ns: float) -> None:
        rows.append({"operation": operation, "implementation": implementation, "ns_per_call": ns})

    add("mass matrix", "CasADi Function", per_call_ns(functions["mass_matrix"], (q,), 5000))
    add("mass matrix", "native generated C", per_call_ns(lwr4.mass_matrix, (q,), 50000))
    add("bias forces", "CasADi Function", per_call_ns(functions["bias_forces"], (q, qdot), 5000))
    add("bias forces", "native generated C", per_call_ns(lwr4.bias_forces, (q, qdot), 50000))
    add("Cartesian inertia", "native generated C", per_call_ns(lwr4.cartesian_inertia, (q,), 50000))
    from haptic_codegen.generated.native import team

    rng = np.random.default_rng(0)
    blocks = [rng.normal(size=(6, 6)) for _ in range(2)]
    inertia = np.zeros((12, 12))
    for index, block in enumerate(blocks):
        inertia[6 * index:6 * index + 6, 6 * index:6 * index + 6] = block @ block.T + 6 * np.eye(6)
    r1, r2 = np.array([0.0, 0.2, 0.0]), np.array([0.0, -0.2, 0.0])
    add("team N=2 relative Jacobian J_sr", "native generated C",
        per_call_ns(team.n2_relative_jacobian, (r1 - r2,), 50000))
    add("team N=2 cooperative projection P_sc", "native generated C",
        per_call_ns(team.n2_cooperative_projection, (r1, r2), 50000))
    add("team N=2 relative projection P_sr (paper T eq. 12)", "native generated C",
        per_call_ns(team.n2_relative_projection, (inertia, r1 - r2), 50000))
    relative_projection = casadi_functions("team")["n2_relative_projection"]
    add("team N=2 relative projection P_sr (paper T eq. 12)", "CasADi Function",
        per_call_ns(relative_projection, (inertia, r1 - r2), 2000))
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
        per_call_ns(pin.crba, (model, data, q), 50000))
    add("mass matrix", "pinocchio.crba + symmetrised copy",
        per_call_ns(full_mass_matrix, (), 50000))
    add("bias forces", "pinocchio.nonLinearEffects",
        per_call_ns(pin.nonLinearEffects, (model, data, q, qdot), 50000))
    add("bias forces", "pinocchio.rnea (qddot = 0)",
        per_call_ns(pin.rnea, (model, data, q, qdot, zeros), 50000))
    return rows
