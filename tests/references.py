"""Stored reference runs, and the spread of their rounding across CPUs and BLAS kernels.

A closed-loop run stored on one machine is not reproduced bit for bit on another: the BLAS
kernel OpenBLAS picks for the CPU (``OPENBLAS_CORETYPE`` overrides it) and numpy's SIMD loops
(``NPY_DISABLE_CPU_FEATURES`` limits them) round differently, and the closed loop carries the
difference along. The tests therefore compare each stored column with a tolerance derived from
a measured spread: this module re-runs every reference in one fresh process per kernel
(:data:`KERNELS`), compares each with the stored data and records, per column, the largest
absolute difference seen (``tests/data/reference_spread.json``). A column's tolerance is
:data:`SPREAD_FACTOR` times the larger of its own spread and a floor: the largest relative
spread of that run times the column's scale, at least :data:`SMALLEST_SCALE`. So a column
that happened to round identically on every kernel measured still gets the run's rounding
sensitivity, and a quantity that is zero by construction (its values rounding noise of
order 1e-17) gets the floor of a small physical value, not of its noise.

Record the references (in this process) and then the spread (one subprocess per kernel)::

    .venv/bin/python tests/references.py record
    .venv/bin/python tests/references.py spread

Re-record only on a deliberate change of the model, saying so in the commit; ``spread``
alone re-measures the tolerances of the stored data.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data"
SPREAD_FILE = DATA / "reference_spread.json"

#: A column's tolerance is this multiple of its measured spread (or of the run's floor).
SPREAD_FACTOR = 10.0
#: The smallest scale a column's floor is taken at, in its SI unit (a millimetre, a mN, a
#: mrad/s): quantities that are zero by construction hold only rounding noise below it, and
#: they are left out of the run's largest relative spread.
SMALLEST_SCALE = 1e-3



def _dispatched_cpu_features() -> str:
    """numpy's dispatched SIMD targets this CPU has: what ``NPY_DISABLE_CPU_FEATURES`` can
    turn off, leaving numpy's build baseline."""
    from numpy._core import _multiarray_umath as umath

    found = umath.__cpu_features__
    return " ".join(name for name in umath.__cpu_dispatch__ if found.get(name, False))


_BASELINE_SIMD = _dispatched_cpu_features()
#: The environments every reference is re-run in, one fresh process each: OpenBLAS's
#: kernels for four CPU families (read once, when OpenBLAS loads), and numpy's SIMD
#: dispatch limited to its build baseline (alone and with the oldest kernel).
KERNELS: dict[str, dict[str, str]] = {
    "default": {},
    "Haswell": {"OPENBLAS_CORETYPE": "Haswell"},
    "SkylakeX": {"OPENBLAS_CORETYPE": "SkylakeX"},
    "Zen": {"OPENBLAS_CORETYPE": "Zen"},
    "Prescott": {"OPENBLAS_CORETYPE": "Prescott"},
    "baseline-simd": {"NPY_DISABLE_CPU_FEATURES": _BASELINE_SIMD},
    "Prescott-baseline-simd": {"OPENBLAS_CORETYPE": "Prescott",
                               "NPY_DISABLE_CPU_FEATURES": _BASELINE_SIMD},
}


def _team_command(time: float) -> tuple[np.ndarray, np.ndarray]:
    """Cooperative translation and rotation and a relative oscillation [m/s | rad/s]."""
    v_c = np.zeros(6)
    v_c[1] = 0.05 * math.sin(2.0 * math.pi * time)
    v_c[5] = -0.07 * math.sin(2.0 * math.pi * time / 0.6)
    v_r = np.zeros(6)
    v_r[1] = 0.01 * math.sin(2.0 * math.pi * time / 0.3)
    return v_c, v_r


def held_box_run(box_mass_kg: float = 1.0) -> dict[str, np.ndarray]:
    """0.3 s of the held box (24 N grip) under a cooperative and relative command, seed 3.

    The numpy reference backend of the two-arm team simulation (paper T eqs. 11-15), 50 ms
    settling; every column of its log.

    Args:
        box_mass_kg: Mass of the box [kg] (1 kg in paper T section V-A); the perturbation
            test changes it.
    """
    from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig
    from haptic_codegen.runtime.team.simulation import TeamSimulationConfig, simulate

    config = TeamSimulationConfig(duration_s=0.3, command=_team_command,
                                  box_position_m=(0.0, 0.0, 0.305), pad_gap_m=-24.0 / 2.0e4,
                                  grip_force_n=24.0, held=True, settle_s=0.05, seed=3,
                                  box=BoxConfig(mass_kg=box_mass_kg), backend="numpy")
    log = simulate(config).log
    return {name: np.asarray(log[name]) for name in log.names()}


#: Columns of the pick-and-place log that are stored (every 10th row).
PICK_AND_PLACE_COLUMNS = ("coop_velocity", "coop_velocity_desired",
                          "coop_angular_velocity_desired", "box_position", "grip_force",
                          "thimble_force_index", "joint_positions", "fingertips")


def pick_and_place_run() -> dict[str, np.ndarray]:
    """Experiment (iv) of paper T with DF feedback, the default two-arm team, every 10th row.

    The numpy reference backend (``backend="numpy"``, chosen explicitly).
    """
    from haptic_codegen.runtime.team.experiments.pick_and_place import pick_and_place
    from haptic_codegen.runtime.team.simulation import TeamSimulationConfig

    base = TeamSimulationConfig(duration_s=1.0, backend="numpy")
    log = pick_and_place(base, feedback="DF").logs["pick_and_place"]
    stored = {name: np.asarray(log[name])[::10] for name in PICK_AND_PLACE_COLUMNS}
    stored["rows"] = np.asarray(len(log["time"]))
    return stored


def scale(column: np.ndarray) -> float:
    """A stored column's scale: its largest magnitude (0 for an empty column)."""
    return float(np.max(np.abs(column), initial=0.0))


@dataclass(frozen=True)
class Reference:
    """A stored run: the file in ``tests/data`` and the function that produces it."""

    file: str
    run: Callable[[], dict[str, np.ndarray]]

    def stored(self) -> dict[str, np.ndarray]:
        """The stored columns."""
        with np.load(DATA / self.file) as data:
            return {name: data[name] for name in data.files}


REFERENCES: dict[str, Reference] = {
    "held_box": Reference("team_n2_reference.npz", held_box_run),
    "pick_and_place": Reference("pick_and_place_df_reference.npz", pick_and_place_run),
}


@dataclass(frozen=True)
class Tolerances:
    """Per-column absolute tolerances of one reference, from the measured spread."""

    absolute: Mapping[str, float]
    measured: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, name: str) -> Tolerances:
        """The tolerances of reference ``name`` from ``tests/data/reference_spread.json``."""
        spread = json.loads(SPREAD_FILE.read_text())["references"][name]
        floor = spread["largest_relative_spread"]
        absolute = {column: SPREAD_FACTOR * max(entry["spread"],
                                                floor * max(entry["scale"], SMALLEST_SCALE))
                    for column, entry in spread["columns"].items()}
        measured = {column: entry["spread"] for column, entry in spread["columns"].items()}
        return cls(absolute, measured)


def differences(produced: Mapping[str, np.ndarray],
                stored: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Largest absolute difference per column (inf for a column missing or of another shape)."""
    result = {}
    for name, expected in stored.items():
        value = produced.get(name)
        if value is None or np.shape(value) != np.shape(expected):
            result[name] = math.inf
        else:
            difference = np.abs(np.asarray(value, float) - np.asarray(expected, float))
            result[name] = float(difference.max()) if difference.size else 0.0
    return result


def violations(produced: Mapping[str, np.ndarray], stored: Mapping[str, np.ndarray],
               tolerances: Tolerances) -> dict[str, tuple[float, float]]:
    """Columns whose difference exceeds their tolerance: {column: (difference, tolerance)}."""
    return {name: (difference, tolerances.absolute[name])
            for name, difference in differences(produced, stored).items()
            if not difference <= tolerances.absolute[name]}


def _run_in_process(name: str, out: Path) -> None:
    """Produce reference ``name`` in this process and save it to ``out`` (npz)."""
    np.savez_compressed(out, **REFERENCES[name].run())


def _blas_kernel() -> str:
    """The OpenBLAS kernel this process uses, as threadpoolctl reports it."""
    from threadpoolctl import threadpool_info

    return ", ".join(f"{info.get('internal_api')} {info.get('architecture')}"
                     for info in threadpool_info() if info.get("user_api") == "blas")


def measure_spread(names: list[str]) -> dict[str, object]:
    """Re-run each reference under every kernel of :data:`KERNELS`; per-column spread."""
    references: dict[str, object] = {}
    kernels_seen: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as folder:
        for name in names:
            stored = REFERENCES[name].stored()
            spread = {column: 0.0 for column in stored}
            for label, variables in KERNELS.items():
                out = Path(folder) / f"{name}-{label}.npz"
                environment = {**os.environ, **variables}
                for variable in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES"):
                    if variable not in variables:
                        environment.pop(variable, None)
                code = ("import sys; sys.path.insert(0, sys.argv[1]); import references; "
                        "references._run_in_process(sys.argv[2], references.Path(sys.argv[3])); "
                        "print(references._blas_kernel())")
                done = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent),
                                       name, str(out)], env=environment, check=True,
                                      capture_output=True, text=True)
                kernels_seen[label] = done.stdout.strip()
                with np.load(out) as produced:
                    seen = differences({key: produced[key] for key in produced.files}, stored)
                print(f"{name} {label:>16} ({kernels_seen[label]}): largest difference "
                      f"{max(seen.values()):.3g}", flush=True)
                spread = {column: max(spread[column], seen[column]) for column in spread}
            columns = {column: {"spread": spread[column], "scale": scale(expected)}
                       for column, expected in stored.items()}
            relative = max((entry["spread"] / entry["scale"] for entry in columns.values()
                            if entry["scale"] >= SMALLEST_SCALE), default=0.0)
            references[name] = {"file": REFERENCES[name].file,
                                "largest_relative_spread": relative, "columns": columns}
    return {"command": "python tests/references.py spread",
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
            "numpy": np.__version__, "kernels": {label: {"environment": KERNELS[label],
                                                         "blas": kernels_seen.get(label, "")}
                                                 for label in KERNELS},
            "spread_factor": SPREAD_FACTOR, "references": references}


def main() -> None:
    """Record the references or measure their spread (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=["record", "spread"])
    parser.add_argument("names", nargs="*", choices=[[], *REFERENCES], default=[])
    arguments = parser.parse_args()
    names = arguments.names or list(REFERENCES)
    if arguments.action == "record":
        for name in names:
            _run_in_process(name, DATA / REFERENCES[name].file)
        return
    measured = measure_spread(names)
    if SPREAD_FILE.exists():
        previous = json.loads(SPREAD_FILE.read_text())["references"]
        measured["references"] = {**previous, **measured["references"]}  # type: ignore[dict-item]
    SPREAD_FILE.write_text(json.dumps(measured, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
