"""Call overhead of the native functions with and without ``out=`` beside the C loop (issue 22).

``python -m bench.call_overhead`` (also part of ``make bench``) times, in one run, the
Pantograph's task_inertia and the fused DOBC tick ``control_tick``: the same generated C
kernel in a plain C loop (``build/c/c_loop``), called from Python through the extension
allocating its result arrays, and called with ``out=`` (preallocated arrays, checked once).
"""

from __future__ import annotations

import numpy as np

from bench.model_calls import c_loop_ns, preallocated
from bench.timing import per_call_ns
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.pantograph.controller import ControllerConfig, initial_state

__all__ = ["main", "measure"]


def measure() -> list[dict[str, object]]:
    """Rows of (function, C loop ns, native ns, native with out= ns), one run."""
    p = pantograph.DEFAULT_PARAMETERS.copy()
    theta = pantograph.inverse_kinematics(np.array([-0.0125, 0.080]), p)
    tick = (theta, initial_state(theta), np.array([0.05, 0.0]), ControllerConfig().gains(), p)
    calls = {"task_inertia": (pantograph.task_inertia, (theta, p)),
             "control_tick": (pantograph.control_tick, tick)}
    loop = c_loop_ns()
    rows: list[dict[str, object]] = []
    for name, (function, arguments) in calls.items():
        out = preallocated(function(*arguments))
        native = per_call_ns(function, arguments, 100000)
        into = per_call_ns(function, arguments, 100000, keywords={"out": out})
        rows.append({"function": name, "c_loop_ns": loop[name], "native_ns": native,
                     "native_out_ns": into, "out_minus_c_loop_ns": into - loop[name]})
    return rows


def main() -> list[dict[str, object]]:
    """Print the table; return its rows."""
    rows = measure()
    print("| function | C loop | native | native with out= | out= minus C loop |")
    print("|---|---:|---:|---:|---:|")
    for row in rows:
        cells = [f"{float(row[key]):.0f} ns"  # type: ignore[arg-type]
                 for key in ("c_loop_ns", "native_ns", "native_out_ns", "out_minus_c_loop_ns")]
        print(f"| {row['function']} | {' | '.join(cells)} |")
    return rows


if __name__ == "__main__":
    main()
