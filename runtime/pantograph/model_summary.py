"""Figures of the Pantograph model over its workspace, computed with the native binding.

Used by ``make demo`` to print the expected reference magnitudes (docs/models.md#pantograph) beside
the
values the generated C computes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.device.hardware.safety import WORKSPACE_X_M, WORKSPACE_Y_M

__all__ = ["SummaryRow", "format_table", "pantograph_summary", "workspace_grid",
           "worst_direction_underestimate"]

HOME_THETA = np.deg2rad([37.59, 142.41])  # [rad], docs/conventions.md#pantograph


@dataclass(frozen=True)
class SummaryRow:
    """One line of the demo table: the quantity, the expected figure, the computed one."""

    quantity: str
    expected: str
    computed: str


def workspace_grid(nx: int = 60, ny: int = 40) -> np.ndarray:
    """Motor angles on a regular grid of the workspace rectangle, shape (nx ny, 2) [rad]."""
    p = pantograph.DEFAULT_PARAMETERS
    (x0, x1), (y0, y1) = WORKSPACE_X_M, WORKSPACE_Y_M
    return np.array([pantograph.inverse_kinematics(np.array([x, y]), p)
                     for x in np.linspace(x0, x1, nx) for y in np.linspace(y0, y1, ny)])


def worst_direction_underestimate(theta: np.ndarray, p: np.ndarray) -> float:
    """Worst-direction underestimate 1 - min_u (u^T M_paper u)/(u^T M_n u) of paper P eqs. 16-17.

    Args:
        theta: Motor angles, (2,) [rad].
        p: Parameter vector, (18,).

    Returns:
        The fraction [-] (0.3 = the paper's M_n is 30 % too small in some direction).
    """
    exact, paper = pantograph.task_inertia(theta, p), pantograph.task_inertia_paper(theta, p)
    cholesky = np.linalg.cholesky(exact)
    ratio = np.linalg.solve(cholesky, np.linalg.solve(cholesky, paper).T)
    return float(1.0 - np.linalg.eigvalsh(ratio)[0])


def pantograph_summary() -> list[SummaryRow]:
    """The expected reference magnitudes (docs/models.md) beside the computed values."""
    p, printed = pantograph.DEFAULT_PARAMETERS, pantograph.AS_PRINTED_PARAMETERS
    grid = workspace_grid()
    home_position = pantograph.forward_kinematics(HOME_THETA, p) * 1e3
    home_inertia = pantograph.task_inertia(HOME_THETA, p) * 1e3
    eigen = np.array([np.linalg.eigvalsh(pantograph.task_inertia(t, p)) for t in grid]) * 1e3
    condition = [np.linalg.cond(pantograph.jacobian(t, p)) for t in grid]
    transmission = [np.rad2deg(pantograph.transmission_angles(t, p).min()) for t in grid]
    under = [worst_direction_underestimate(t, printed) * 100 for t in grid]
    under_default = [worst_direction_underestimate(t, p) * 100 for t in grid]
    return [
        SummaryRow("E at home [mm]", "(-12.5, 80.0)",
                   f"({home_position[0]:.2f}, {home_position[1]:.2f})"),
        SummaryRow("M_n at home [g]", "~diag(35, 23)",
                   f"[[{home_inertia[0, 0]:.1f}, {home_inertia[0, 1]:.2f}], "
                   f"[{home_inertia[1, 0]:.2f}, {home_inertia[1, 1]:.1f}]]"),
        SummaryRow("lambda_min(M_n) over workspace [g]", "20-28",
                   f"{eigen[:, 0].min():.1f}-{eigen[:, 0].max():.1f}"),
        SummaryRow("lambda_max(M_n) over workspace [g]", "28-98",
                   f"{eigen[:, 1].min():.1f}-{eigen[:, 1].max():.1f}"),
        SummaryRow("cond(J) over workspace", "1.0-3.7",
                   f"{min(condition):.2f}-{max(condition):.2f}"),
        SummaryRow("min transmission angle [deg]", ">= 30", f"{min(transmission):.1f}"),
        SummaryRow("paper P eqs. 16-17 underestimate of M_n, paper's reading [%]", "25-53",
                   f"{min(under):.1f}-{max(under):.1f}"),
        SummaryRow("paper P eqs. 16-17 underestimate of M_n, default reading [%]", "-",
                   f"{min(under_default):.1f}-{max(under_default):.1f}"),
    ]


def format_table(rows: list[SummaryRow]) -> str:
    """A plain-text table of the rows."""
    width = max(len(row.quantity) for row in rows)
    lines = [f"{'quantity'.ljust(width)}  {'expected':>16}  computed", "-" * (width + 40)]
    lines += [f"{row.quantity.ljust(width)}  {row.expected:>16}  {row.computed}" for row in rows]
    return "\n".join(lines)
