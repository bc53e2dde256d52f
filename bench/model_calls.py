"""Per-call time of the Pantograph's task_inertia and task_coriolis in four forms.

CasADi Function with numpy arguments, generated Python, native binding (ctypes), and the
generated C in a plain C loop, measured in one run so the ratios are comparable.
"""

from __future__ import annotations

import subprocess
import tempfile
import timeit
from pathlib import Path

import numpy as np

import generated.pantograph as generated_python
from generated.native import pantograph as native
from generated.native.build import OPTIMISATION_FLAGS, STRICT_FLAGS
from modeling.codegen.driver import DEFAULT_OUTPUT
from modeling.registry import casadi_functions

__all__ = ["c_loop_ns", "measure"]


def _per_call_ns(call: object, number: int) -> float:
    best = min(timeit.repeat(call, number=number, repeat=5))  # type: ignore[arg-type]
    return best / number * 1e9


def c_loop_ns() -> dict[str, float]:
    """Compile bench/c_loop.c against the generated C and return ns per call."""
    with tempfile.TemporaryDirectory() as folder:
        binary = Path(folder) / "c_loop"
        sources = [Path(__file__).with_name("c_loop.c"), DEFAULT_OUTPUT / "c" / "pantograph.c",
                   DEFAULT_OUTPUT / "c" / "pantograph_api.c"]
        subprocess.run(["cc", *STRICT_FLAGS, OPTIMISATION_FLAGS[0], f"-I{DEFAULT_OUTPUT / 'c'}",
                        *map(str, sources), "-o", str(binary), "-lm"], check=True)
        output = subprocess.run([str(binary)], capture_output=True, text=True, check=True).stdout
    pairs = (line.split() for line in output.splitlines() if not line.startswith("checksum"))
    return {name: float(value) for name, value in pairs}


def measure() -> list[dict[str, object]]:
    """Rows of (function, form, ns per call, ratio to the CasADi call)."""
    functions = casadi_functions("pantograph")
    p = native.DEFAULT_PARAMETERS.copy()
    theta, thetadot = np.deg2rad([37.59, 142.41]), np.array([1.0, -2.0])
    calls = {
        "task_inertia": (theta, p),
        "task_coriolis": (theta, thetadot, p),
    }
    loop = c_loop_ns()
    rows: list[dict[str, object]] = []
    for quantity, arguments in calls.items():
        in_casadi = functions[quantity]
        in_python = getattr(generated_python, quantity)
        in_native = getattr(native, quantity)
        times = {
            "CasADi Function (numpy args)": _per_call_ns(
                lambda f=in_casadi, a=arguments: f(*a), 5000),
            "generated Python": _per_call_ns(lambda f=in_python, a=arguments: f(*a), 5000),
            "native (ctypes)": _per_call_ns(lambda f=in_native, a=arguments: f(*a), 100000),
            "generated C in a C loop": loop[quantity],
        }
        reference = times["CasADi Function (numpy args)"]
        for form, ns in times.items():
            rows.append({"function": quantity, "form": form, "ns_per_call": ns,
                         "speedup_vs_casadi": reference / ns})
    return rows
