"""Test helpers: seeded configurations over the Pantograph's workspace.

See docs/models.md#kinematics.
"""

from __future__ import annotations

import numpy as np

from haptic_codegen.generated import pantograph
from haptic_codegen.runtime.device.hardware.safety import WORKSPACE_X_M as WORKSPACE_X
from haptic_codegen.runtime.device.hardware.safety import WORKSPACE_Y_M as WORKSPACE_Y


def workspace_positions(count: int, seed: int) -> np.ndarray:
    """``count`` uniformly drawn end-effector positions in the workspace, shape (count, 2) [m]."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(*WORKSPACE_X, count), rng.uniform(*WORKSPACE_Y, count)])


def workspace_configurations(count: int, seed: int) -> np.ndarray:
    """Motor angles of ``count`` random workspace positions, shape (count, 2) [rad]."""
    p = pantograph.DEFAULT_PARAMETERS
    return np.array([pantograph.inverse_kinematics(e, p) for e in workspace_positions(count, seed)])


def assert_close(actual: np.ndarray, expected: np.ndarray, rtol: float, label: str = "") -> None:
    """Assert ||actual - expected|| <= rtol ||expected|| (Frobenius), a scale-aware check.

    Entry-wise relative tolerances are meaningless for entries that are near zero only by
    cancellation (off-diagonals of M_n are 50x smaller than its diagonal); the norm check is
    the standard backward-error form.
    """
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, (label, actual.shape, expected.shape)
    error = np.linalg.norm(actual - expected)
    scale = np.linalg.norm(expected)
    assert error <= rtol * scale, f"{label}: |error| = {error:.3e} > {rtol:.0e} x {scale:.3e}"


def assert_forms_agree(system_name: str, quantity: str, arguments: list[np.ndarray],
                       rtol: float = 1e-12) -> None:
    """Generated Python and native C of ``system.quantity`` equal the CasADi Function.

    Args:
        system_name: Registered system, e.g. ``"lwr4"``.
        quantity: Exported function name in the module.
        arguments: Its inputs, in order.
        rtol: Norm-relative tolerance (rounding-level agreement; see assert_close).
    """
    import importlib

    from haptic_codegen.modeling.registry import system

    exported = system(system_name).function(quantity)
    values = exported.casadi_function()(*arguments)
    values = values if isinstance(values, tuple | list) else [values]
    in_python = importlib.import_module(f"haptic_codegen.generated.{system_name}")
    in_native = importlib.import_module(f"haptic_codegen.generated.native.{system_name}")
    results_python = getattr(in_python, quantity)(*arguments)
    results_native = getattr(in_native, quantity)(*arguments)
    if len(exported.outputs) == 1:
        results_python, results_native = [results_python], [results_native]
    for port, value, from_python, from_native in zip(
        exported.outputs, values, results_python, results_native, strict=True
    ):
        expected = np.asarray(value.full()).reshape(port.shape or (), order="F")
        assert_close(np.asarray(from_python), expected, rtol, f"python {quantity}.{port.name}")
        assert_close(np.asarray(from_native), expected, rtol, f"native {quantity}.{port.name}")
