"""Per-solve time and accuracy of the thimble-force allocator, in one run.

See docs/models.md#allocator.

Rows: the generated C backend (the default, runtime/team/haptics/qp_native.py), OSQP through
its Python API, and qpsolvers. Problem: 2 thimbles (6 variables, 10 constraint rows),
default weights (1, 10), f_max 6 N, tilt 30 deg. Two workloads:

* a smooth 1000-tick sequence at 1 kHz (hand moving, grip crossing f_max and 0, shear
  oscillating), split into binding ticks (F* outside the limits: the QP runs) and
  non-binding ticks; run with the geometry moving every tick (P updated, OSQP refactorises)
  and with the geometry of the first tick held (only q updated);
* 1000 independent random binding cases (random rotations, contact points and forces: the
  geometry changes every case and there is nothing to warm-start from), where OSQP's
  default tolerances show their error.

Every time is the whole ``Allocator.solve`` call (validation, QP, checks), median over the
ticks of a class, best of 3 runs on fresh allocators, except the row "update + solve only",
which times OSQP's ``update(q=...)`` + ``solve()`` alone. The error is the largest entry of
|F - F_ref| [N] against DAQP (exact active set; for the DAQP rows, against quadprog).
OSQP prints "Polishing not needed" for every polished solve with no active constraint (osqp
issue 785, unconditional ``c_print``); stdout is sent to /dev/null while those rows run.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import sys
import time
from collections.abc import Iterator

import numpy as np
import qpsolvers
from scipy.spatial.transform import Rotation

from haptic_codegen.runtime.team.haptics.allocator import (
    Allocator,
    AllocatorConfig,
    limit_violation,
)
from haptic_codegen.runtime.team.haptics.qp_backends import OSQPBackend

__all__ = ["measure"]

Case = tuple[np.ndarray, np.ndarray, np.ndarray]
#: The allocator's default: the whole solve in C on OSQP's generated embedded solver.
NATIVE = AllocatorConfig()
TIGHT = AllocatorConfig(backend="osqp", eps_abs=1e-9, eps_rel=1e-9, polishing=True)
DEFAULT = AllocatorConfig(backend="osqp", eps_abs=1e-3, eps_rel=1e-3, polishing=False)  # OSQP's


def _sequence(ticks: int = 1000, period_s: float = 1e-3) -> list[Case]:
    facing = Rotation.from_euler("x", [[-90.0], [90.0]], degrees=True)
    cases = []
    for k in range(ticks):
        t = k * period_s
        hand = Rotation.from_rotvec([0.3 * math.sin(math.pi * t),
                                     0.2 * math.sin(0.6 * math.pi * t), 0.1 * t])
        points = np.array([[0.0, -0.03, 0.0], [0.0, 0.03, 0.0]]) + 0.005 * math.sin(2 * math.pi * t)
        grip, shear = 4.0 + 4.0 * math.sin(math.pi * t), 3.0 * math.sin(2.6 * math.pi * t)
        desired = np.array([[shear, 1.0, grip], [-shear, 0.5, 0.9 * grip]])
        cases.append((desired, (hand * facing).as_matrix(), points))
    return cases


def _random_binding(count: int = 1000, seed: int = 0) -> list[Case]:
    rng, cases = np.random.default_rng(seed), list[Case]()
    config = AllocatorConfig()
    while len(cases) < count:
        desired = np.column_stack([rng.normal(0.0, 3.0, 2), rng.normal(0.0, 3.0, 2),
                                   rng.uniform(-2.0, 10.0, 2)])
        if limit_violation(desired, config.f_max_n, config.tan_tilt) > 0.0:
            rotations = Rotation.random(2, random_state=rng).as_matrix()
            cases.append((desired, rotations, rng.uniform(-0.05, 0.05, (2, 3))))
    return cases


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Send file descriptor 1 (where OSQP's C code prints) to /dev/null."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def _run(config: AllocatorConfig, cases: list[Case], repeats: int = 3
         ) -> tuple[list[float], np.ndarray]:
    """Per-case best-of-``repeats`` time [us] and the forces of the last run."""
    best = [math.inf] * len(cases)
    forces = np.empty((len(cases), 2, 3))
    for _ in range(repeats):
        allocator = Allocator(config)
        for k, (desired, rotations, points) in enumerate(cases):
            start = time.perf_counter()
            forces[k] = allocator.solve(desired, rotations, points).forces
            best[k] = min(best[k], (time.perf_counter() - start) * 1e6)
    return best, forces


def _reference(cases: list[Case], solver: str) -> np.ndarray:
    allocator = Allocator(AllocatorConfig(backend=f"qpsolvers:{solver}"))
    return np.array([allocator.solve(*case).forces for case in cases])


def _update_solve_only(cases: list[Case]) -> float:
    """OSQP's update(q) + solve() alone, geometry fixed, tight tolerances [us, median]."""
    allocator = Allocator(TIGHT)
    allocator.solve(*cases[0])
    backend = allocator.backend
    if not isinstance(backend, OSQPBackend):  # TIGHT names backend="osqp"
        raise TypeError(f"expected OSQP's Python backend, got {type(backend).__name__}")
    solver = backend._solver
    linears = [-allocator._hessian @ case[0].reshape(-1) for case in cases]
    times = []
    for _ in range(3):
        for q in linears:
            start = time.perf_counter()
            solver.update(q=q)
            solver.solve(raise_error=False)
            times.append((time.perf_counter() - start) * 1e6)
    return float(np.median(times))


def measure() -> list[dict[str, object]]:
    """Rows of (solver, setting, us per solve, max error vs the exact reference [N])."""
    moving = _sequence()
    fixed = [(desired, moving[0][1], moving[0][2]) for desired, _, _ in moving]
    config = AllocatorConfig()
    binding = np.array([limit_violation(case[0], config.f_max_n, config.tan_tilt) > 0.0
                        for case in moving])
    randoms = _random_binding()
    workloads = {"moving geometry": moving, "fixed geometry": fixed, "random": randoms}
    references = {name: _reference(cases, "daqp") for name, cases in workloads.items()}
    rows: list[dict[str, object]] = []

    def add(solver: str, setting: str, workload: str, config: AllocatorConfig,
            reference: np.ndarray | None = None) -> None:
        cases = workloads[workload]
        with _quiet_stdout():
            times, forces = _run(config, cases)
        expected = references[workload] if reference is None else reference
        classes = ([("binding", np.ones(len(cases), dtype=bool))] if workload == "random"
                   else [("binding", binding), ("non-binding", ~binding)])
        for label, mask in classes:
            rows.append({
                "solver": solver,
                "setting": f"{setting}; {label}, {workload} ({int(mask.sum())} ticks)",
                "us_per_solve": float(np.median(np.asarray(times)[mask])),
                "max_error_vs_reference_N": float(np.abs(forces[mask] - expected[mask]).max()),
            })

    native = "generated C (OSQP embedded codegen + exact polishing; the default)"
    for workload in ("fixed geometry", "moving geometry", "random"):
        add(native, "eps 1e-9, polishing", workload, NATIVE)
    add(native, "eps 1e-9, polishing, closed-form shortcut off", "fixed geometry",
        dataclasses.replace(NATIVE, exact_when_within_limits=False))
    direct = "OSQP direct (Allocator, warm start)"
    for workload in ("fixed geometry", "moving geometry", "random"):
        add(direct, "eps 1e-9 + polishing (default)", workload, TIGHT)
        add(direct, "OSQP default eps 1e-3, no polishing", workload, DEFAULT)
    add(direct, "eps 1e-9 + polishing, closed-form shortcut off", "fixed geometry",
        dataclasses.replace(TIGHT, exact_when_within_limits=False))
    add(direct, "OSQP default eps, closed-form shortcut off", "fixed geometry",
        dataclasses.replace(DEFAULT, exact_when_within_limits=False))
    with _quiet_stdout():
        raw = _update_solve_only([fixed[k] for k in np.flatnonzero(binding)])
    rows.append({"solver": "OSQP update(q) + solve() only", "setting":
                 "eps 1e-9 + polishing; binding, fixed geometry, no allocator overhead",
                 "us_per_solve": raw, "max_error_vs_reference_N": float("nan")})
    # qpsolvers rows call the solver on every tick (shortcut off) to time it when slack too
    naive, every = "qpsolvers + OSQP (new problem each call)", "solver on every tick"
    add(naive, f"eps 1e-9 + polishing, {every}", "fixed geometry",
        dataclasses.replace(TIGHT, backend="qpsolvers:osqp", exact_when_within_limits=False))
    add(naive, f"OSQP default eps, {every}", "fixed geometry",
        dataclasses.replace(DEFAULT, backend="qpsolvers:osqp", exact_when_within_limits=False))
    for solver in ("daqp", "quadprog"):
        if solver not in qpsolvers.available_solvers:
            continue
        versus = " (error vs quadprog)" if solver == "daqp" else ""
        for workload in ("fixed geometry", "random"):
            cross = _reference(workloads[workload], "quadprog") if versus else None
            add(f"qpsolvers + {solver}", f"active set, {every}{versus}", workload,
                AllocatorConfig(backend=f"qpsolvers:{solver}", exact_when_within_limits=False),
                cross)
    return rows


if __name__ == "__main__":
    print("| solver | setting | us per solve | max error vs reference [N] |")
    print("|---|---|---:|---:|")
    for row in measure():
        print(f"| {row['solver']} | {row['setting']} | {float(row['us_per_solve']):.1f} | "  # type: ignore[arg-type]
              f"{float(row['max_error_vs_reference_N']):.1e} |")  # type: ignore[arg-type]
