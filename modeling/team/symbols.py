"""An N-robot team as symbols: every subtask quantity of the team model built for one N.

The quantities are those of :mod:`haptic_codegen.modeling.team.model`.

See docs/conventions.md#team (paper T eqs. 7 and 10-14). :func:`build_team` creates the SX
inputs (flange offsets, inertia, twists, wrenches) of a team of N >= 2 robots and the
expressions the code generator exports for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.modeling.team.model import (
    check_robot_count,
    cooperative_inertia,
    cooperative_jacobian,
    cooperative_projection,
    relative_inertia,
    relative_jacobian,
    relative_projection,
    relative_projection_unweighted,
    subtask_projection,
    subtask_projection_inverse,
    subtask_projection_rate,
    subtask_wrenches,
)

__all__ = ["TeamSymbols", "build_team"]


@dataclass(frozen=True)
class TeamSymbols:
    """The symbols of an N-robot team and every subtask quantity built from them.

    Attributes:
        robots: N >= 2.
        inertia: M, purely symbolic SX (6N, 6N), the stacked team inertia.
        inertia_rate: dM/dt, purely symbolic SX (6N, 6N).
        cooperative_offsets: r_i = p_i - p_c, N purely symbolic SX (3, 1) [m].
        cooperative_offset_rates: dr_i/dt, N purely symbolic SX (3, 1) [m/s].
        pair_offsets: r_{i,i+1}, N - 1 purely symbolic SX (3, 1) [m] (inputs of the
            functions of J_sr alone; the functions of both projections derive them from r_i).
        wrench: h, purely symbolic SX (6N, 1) [N | N m].
    """

    robots: int
    inertia: ca.SX
    inertia_rate: ca.SX
    cooperative_offsets: tuple[ca.SX, ...]
    cooperative_offset_rates: tuple[ca.SX, ...]
    pair_offsets: tuple[ca.SX, ...]
    wrench: ca.SX

    @property
    def relative_jacobian(self) -> ca.SX:
        """J_sr of :attr:`pair_offsets`, SX (6(N-1), 6N)."""
        return relative_jacobian(self.pair_offsets)

    @property
    def cooperative_projection(self) -> ca.SX:
        """P_sc of :attr:`cooperative_offsets`, SX (6N, 6)."""
        return cooperative_projection(self.cooperative_offsets)

    @property
    def relative_projection(self) -> ca.SX:
        """P_sr of :attr:`inertia` and :attr:`pair_offsets`, SX (6N, 6(N-1))."""
        return relative_projection(self.inertia, self.relative_jacobian)

    @property
    def relative_projection_unweighted(self) -> ca.SX:
        """J_sr^T (J_sr J_sr^T)^-1 of :attr:`pair_offsets`, SX (6N, 6(N-1))."""
        return relative_projection_unweighted(self.relative_jacobian)

    @property
    def cooperative_jacobian(self) -> ca.SX:
        """J_sc of :attr:`inertia` and :attr:`cooperative_offsets`, SX (6, 6N)."""
        return cooperative_jacobian(self.inertia, self.cooperative_projection)

    @property
    def cooperative_inertia(self) -> ca.SX:
        """M_c of :attr:`inertia` and :attr:`cooperative_offsets`, SX (6, 6)."""
        return cooperative_inertia(self.inertia, self.cooperative_projection)

    @property
    def relative_inertia(self) -> ca.SX:
        """M_r of :attr:`inertia` and :attr:`pair_offsets`, SX (6(N-1), 6(N-1))."""
        return relative_inertia(self.inertia, self.relative_jacobian)

    @property
    def subtask_projection(self) -> ca.SX:
        """P_s of :attr:`inertia` and :attr:`cooperative_offsets`, SX (6N, 6N)."""
        return subtask_projection(self.inertia, self.cooperative_offsets)

    @property
    def subtask_projection_inverse(self) -> ca.SX:
        """[J_sc; J_sr] of :attr:`inertia` and :attr:`cooperative_offsets`, SX (6N, 6N)."""
        return subtask_projection_inverse(self.inertia, self.cooperative_offsets)

    @property
    def subtask_wrenches(self) -> tuple[ca.SX, ca.SX]:
        """(h_c, h_r) of :attr:`wrench`, SX (6, 1) and (6(N-1), 1)."""
        return subtask_wrenches(self.inertia, self.cooperative_offsets, self.wrench)

    @property
    def subtask_projection_rate(self) -> ca.SX:
        """dP_s/dt along (:attr:`inertia_rate`, :attr:`cooperative_offset_rates`), (6N, 6N)."""
        return subtask_projection_rate(self.inertia, self.cooperative_offsets,
                                       self.inertia_rate, self.cooperative_offset_rates)


def build_team(robots: int) -> TeamSymbols:
    """Create the symbols of a team of ``robots`` robots (docs/conventions.md#team).

    Args:
        robots: N >= 2.

    Returns:
        The symbols; the subtask quantities are properties of the result.

    Raises:
        ConfigurationError: N is not an integer >= 2.
    """
    robots = check_robot_count(robots)
    n = 6 * robots
    return TeamSymbols(
        robots=robots,
        inertia=ca.SX.sym("M", n, n),
        inertia_rate=ca.SX.sym("Mdot", n, n),
        cooperative_offsets=tuple(ca.SX.sym(f"r{i}", 3) for i in range(1, robots + 1)),
        cooperative_offset_rates=tuple(ca.SX.sym(f"r{i}dot", 3) for i in range(1, robots + 1)),
        pair_offsets=tuple(ca.SX.sym(f"r{i}{i + 1}", 3) for i in range(1, robots)),
        wrench=ca.SX.sym("h", n),
    )
