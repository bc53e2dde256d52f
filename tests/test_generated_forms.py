"""The three forms of every exported function agree, and the build is stamped and fresh
(SPEC 0 and 3; issue 2 items 5-6)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_close, workspace_configurations

import generated.pantograph as generated_python
from generated.native import pantograph as native
from generated.native.build import build_library
from modeling.codegen.check import stale_files
from modeling.codegen.driver import DEFAULT_OUTPUT, generated_files
from modeling.registry import system

PANTOGRAPH = system("pantograph")
CONFIGURATIONS = workspace_configurations(30, seed=5)
# Same IEEE operations in the same order (Python) or compiled by gcc -O2 without
# -ffast-math (C): agreement is at rounding level; 1e-12 is the requirement.
RTOL_FORMS = 1e-12


def _arguments(quantity: str, index: int, p: np.ndarray) -> list[np.ndarray]:
    rng = np.random.default_rng(index)
    theta = CONFIGURATIONS[index]
    values = {"theta": theta, "thetadot": rng.uniform(-5, 5, 2), "p": p,
              "position_in_base": native.forward_kinematics(theta, p)}
    return [values[port.name] for port in PANTOGRAPH.function(quantity).inputs]


@pytest.mark.parametrize("quantity", [f.quantity for f in PANTOGRAPH.functions])
def test_generated_python_and_native_equal_casadi(
    quantity: str, parameter_set: tuple[str, np.ndarray]
) -> None:
    _, p = parameter_set
    function = PANTOGRAPH.function(quantity).casadi_function()
    for index in range(len(CONFIGURATIONS)):
        arguments = _arguments(quantity, index, p)
        expected = np.asarray(function(*arguments).full())
        shape = PANTOGRAPH.function(quantity).outputs[0].shape
        expected = expected.reshape(shape, order="F") if shape else expected.reshape(())
        from_python = np.asarray(getattr(generated_python, quantity)(*arguments))
        from_native = np.asarray(getattr(native, quantity)(*arguments))
        assert_close(from_python, expected, RTOL_FORMS, f"python {quantity}")
        assert_close(from_native, expected, RTOL_FORMS, f"native {quantity}")


def test_constants_are_shared_by_both_forms() -> None:
    from modeling.pantograph_parameters import PARAMETER_NAMES, PARAMETER_SETS

    assert generated_python.PARAMETER_NAMES == native.PARAMETER_NAMES == PARAMETER_NAMES
    assert len(PARAMETER_NAMES) == 18 and PARAMETER_NAMES[-1] == "I_motor"
    np.testing.assert_array_equal(native.DEFAULT_PARAMETERS, PARAMETER_SETS["default"].as_vector())
    np.testing.assert_array_equal(generated_python.AS_PRINTED_PARAMETERS,
                                  PARAMETER_SETS["as_printed"].as_vector())
    with pytest.raises(ValueError, match="read-only"):
        native.DEFAULT_PARAMETERS[0] = 1.0


def test_generated_c_compiles_with_strict_flags(tmp_path: Path) -> None:
    """gcc -std=c99 -pedantic -Wall -Wextra -Werror (build_library's flags) succeeds."""
    library = build_library("pantograph", DEFAULT_OUTPUT / "c", tmp_path, compiler="gcc")
    assert library.stat().st_size > 0


def test_codegen_is_deterministic_and_committed_sources_are_fresh(tmp_path: Path) -> None:
    first = {path.relative_to(tmp_path): text for path, text in generated_files(tmp_path).items()}
    second = {path.relative_to(tmp_path): text for path, text in generated_files(tmp_path).items()}
    assert first == second
    assert stale_files() == []


def test_manifest_stamps_every_function() -> None:
    manifest = json.loads((DEFAULT_OUTPUT / "MANIFEST.json").read_text())
    import casadi

    assert manifest["casadi_version"] == casadi.__version__
    entry = manifest["systems"]["pantograph"]
    assert entry["stamp"] == native.STAMP
    task = entry["functions"]["task_coriolis"]
    assert [port["name"] for port in task["inputs"]] == ["theta", "thetadot", "p"]
    assert task["outputs"][0] == {"name": "task_coriolis", "shape": [2, 2], "unit": "kg/s",
                                  "description": "C_n, C_n xdot in N"}
    assert len(task["graph_hash"]) == 64
    assert set(entry["functions"]) == {f.quantity for f in PANTOGRAPH.functions}


def _run_python(code: str, **environment: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **environment}, check=False)


def test_native_import_leaves_casadi_unimported() -> None:
    result = _run_python(
        "import sys\nfrom generated.native import pantograph\nimport generated.pantograph\n"
        "print('casadi' in sys.modules)"
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


def test_native_loader_refuses_a_stale_build(tmp_path: Path) -> None:
    sources = tmp_path / "c"
    sources.mkdir()
    for name in ("pantograph.c", "pantograph.h", "pantograph_api.h"):
        (sources / name).write_text((DEFAULT_OUTPUT / "c" / name).read_text())
    api = (DEFAULT_OUTPUT / "c" / "pantograph_api.c").read_text()
    (sources / "pantograph_api.c").write_text(api.replace(native.STAMP, "0" * 32))
    build_library("pantograph", sources, tmp_path / "build")
    result = _run_python("from generated.native import pantograph",
                         HAPTIC_CODEGEN_BUILD_DIR=str(tmp_path / "build"))
    assert result.returncode != 0
    assert "StaleBuildError" in result.stderr and "make install" in result.stderr


def test_native_loader_explains_a_missing_build(tmp_path: Path) -> None:
    result = _run_python("from generated.native import pantograph",
                         HAPTIC_CODEGEN_BUILD_DIR=str(tmp_path))
    assert result.returncode != 0
    assert "NativeLibraryError" in result.stderr and "make install" in result.stderr
