"""Panda and UR5 from their URDFs (example-robot-data): our generated C beside Pinocchio.

The device packages are written and compiled once into ``build/devices/`` by
``haptic-codegen codegen`` (the first run compiles for about a minute; later runs reuse them).
Timed as called: Pinocchio's ``crba`` returns its internal buffer with the upper triangle
filled, the generated ``mass_matrix`` a new full array; ``rnea`` with qddot = 0 is the bias.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import casadi as ca
import numpy as np

from bench.timing import per_call_ns
from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = ["measure"]

ROBOTS = {"panda": "panda_hand_tcp", "ur5": "tool0"}
OUT = Path(__file__).resolve().parents[1] / "build" / "devices"


def measure() -> list[dict[str, object]]:
    """Rows of (robot, operation, implementation, ns per call); empty without the extras."""
    try:
        import pinocchio as pin

        from haptic_codegen.modeling.codegen.package import write_package
        from haptic_codegen.modeling.devices.model import device_from_urdf
        from haptic_codegen.modeling.devices.urdf import example_robot_urdf
        paths = {robot: example_robot_urdf(robot) for robot in ROBOTS}  # type: ignore[arg-type]
    except (ImportError, ConfigurationError):  # no pinocchio or example-robot-data
        return []
    rows: list[dict[str, object]] = []
    sys.path.insert(0, str(OUT))
    for robot, tip in ROBOTS.items():
        model = device_from_urdf(robot, paths[robot], tip, mimic="independent")
        write_package(model, OUT)
        native = importlib.import_module(f"{robot}.native")
        reference = pin.buildModelFromUrdf(str(paths[robot]))
        data = reference.createData()
        rng = np.random.default_rng(0)
        q, qdot = rng.uniform(-1, 1, model.dof), rng.uniform(-1, 1, model.dof)
        zeros = np.zeros(model.dof)
        mass = ca.Function("M", [model.q], [model.mass_matrix])
        bias = ca.Function("b", [model.q, model.qdot], [model.bias_forces])

        def add(operation: str, implementation: str, ns: float, name: str = robot) -> None:
            rows.append({"robot": name, "operation": operation, "implementation": implementation,
                         "ns_per_call": ns})

        add("mass matrix", "native generated C", per_call_ns(native.mass_matrix, (q,), 20000))
        add("mass matrix", "CasADi Function", per_call_ns(mass, (q,), 2000))
        add("mass matrix", "pinocchio.crba (upper triangle, internal buffer)",
            per_call_ns(pin.crba, (reference, data, q), 20000))
        add("bias forces", "native generated C",
            per_call_ns(native.bias_forces, (q, qdot), 20000))
        add("bias forces", "CasADi Function", per_call_ns(bias, (q, qdot), 2000))
        add("bias forces", "pinocchio.rnea (qddot = 0)",
            per_call_ns(pin.rnea, (reference, data, q, qdot, zeros), 20000))
        add("task inertia", "native generated C", per_call_ns(native.task_inertia, (q,), 20000))
    return rows
