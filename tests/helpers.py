"""Test helpers: seeded configurations over the Pantograph's workspace (SPEC 1.2)."""

from __future__ import annotations

import numpy as np

from generated import pantograph

#: The 30-degree transmission-angle rectangle of SPEC 1.2 [m].
WORKSPACE_X = (-0.087, 0.062)
WORKSPACE_Y = (0.039, 0.101)


def workspace_positions(count: int, seed: int) -> np.ndarray:
    """``count`` uniformly drawn end-effector positions in the workspace, shape (count, 2) [m]."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(*WORKSPACE_X, count), rng.uniform(*WORKSPACE_Y, count)])


def workspace_configurations(count: int, seed: int) -> np.ndarray:
    """Motor angles of ``count`` random workspace positions, shape (count, 2) [rad]."""
    p = pantograph.DEFAULT_PARAMETERS
    return np.array([pantograph.inverse_kinematics(e, p) for e in workspace_positions(count, seed)])


def workspace_grid(nx: int = 30, ny: int = 20) -> np.ndarray:
    """Motor angles on a regular grid over the workspace rectangle, shape (nx ny, 2) [rad]."""
    p = pantograph.DEFAULT_PARAMETERS
    xs, ys = np.linspace(*WORKSPACE_X, nx), np.linspace(*WORKSPACE_Y, ny)
    return np.array([pantograph.inverse_kinematics(np.array([x, y]), p) for x in xs for y in ys])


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
