"""Per-call time of the Pantograph's task_inertia and task_coriolis in four forms.

CasADi Function with numpy arguments, generated Python, the native form (the compiled
CPython extension), and the generated C in a plain C loop (``build/c/c_loop``, linked against
the static library of ``make lib``), measured in one run so the ratios are comparable.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

import haptic_codegen.generated.pantograph as generated_python
from bench.timing import per_call_ns
from haptic_codegen.generated.native import pantograph as native
from haptic_codegen.modeling.codegen.driver import REPOSITORY
from haptic_codegen.modeling.registry import casadi_functions

__all__ = ["c_loop_ns", "measure", "preallocated"]


def c_loop_ns() -> dict[str, float]:
    """Run bench/c_loop.c (``make build/c/c_loop``) and return ns per call of each kernel."""
    subprocess.run(["make", "--silent", "build/c/c_loop"], cwd=REPOSITORY, check=True)
    binary = Path(REPOSITORY) / "build" / "c" / "c_loop"
    output = subprocess.run([str(binary)], capture_output=True, text=True, check=True).stdout
    pairs = (line.split() for line in output.splitlines() if not line.startswith("checksum"))
    return {name: float(value) for name, value in pairs}


def preallocated(result: object) -> tuple[np.ndarray, ...]:
    """The out= of a native call: one array per output, shaped and ordered like the result."""
    values = result if isinstance(result, tuple) else (result,)
    return tuple(np.empty(np.shape(value), order="F") for value in values)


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
            "CasADi Function (numpy args)": per_call_ns(in_casadi, arguments, 5000),
            "generated Python": per_call_ns(in_python, arguments, 5000),
            "native (CPython extension)": per_call_ns(in_native, arguments, 100000),
            "native with out= (preallocated)": per_call_ns(
                in_native, arguments, 100000,
                keywords={"out": preallocated(in_native(*arguments))}),
            "generated C in a C loop": loop[quantity],
        }
        reference = times["CasADi Function (numpy args)"]
        for form, ns in times.items():
            rows.append({"function": quantity, "form": form, "ns_per_call": ns,
                         "speedup_vs_casadi": reference / ns})
    return rows
