"""The configuration of a team run and its shared names (the simulation's inputs).

See docs/conventions.md#team and docs/models.md#arms.

:class:`TeamSimulationConfig` describes one closed-loop run of
:class:`~haptic_codegen.runtime.team.simulation.TeamSimulation` (N = 2 or 3 arms, their
grasps, the box, contacts, gains, periods, and the backend that computes it: :data:`Backend`,
one of :data:`BACKENDS`); :data:`CommandProfile` is the type of its command,
:func:`hold_still` the zero command, :data:`FAULTS` the fault kinds the run counts
and :class:`SafeStopError` the fault that ends a run in the safe state. All are re-exported
by :mod:`haptic_codegen.runtime.team.simulation`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from haptic_codegen.generated.native import team, team_loop
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.faults import FaultSchedule
from haptic_codegen.runtime.team.control.arms import ArmConfig, facing_pair
from haptic_codegen.runtime.team.control.impedance import (
    COOPERATIVE_GAINS,
    RELATIVE_GAINS,
    ImpedanceGains,
)
from haptic_codegen.runtime.team.plant.grasped_object import BoxConfig, ContactConfig, TableConfig

__all__ = ["BACKENDS", "FAULTS", "Backend", "CommandProfile", "SafeStopError",
           "TeamSimulationConfig", "hold_still"]

#: t [s] -> (v_c^d (6,) [m/s | rad/s], v_r^d (6(N-1),)), world components.
CommandProfile = Callable[[float], tuple[np.ndarray, np.ndarray]]
#: How a team run is computed (``TeamSimulationConfig.backend``): "generated" (the default,
#: the fused C closed loop) or "numpy" (the reference).
Backend = Literal["generated", "numpy"]
BACKENDS: tuple[Backend, ...] = ("generated", "numpy")
FAULTS = ("torque_limit", "joint_limit", "object_drop", "pad_slip_ticks", "diverged",
          "joint_encoder_nonfinite", "servo_divergence")


class SafeStopError(Exception):
    """A fault that ends the run in the safe state (the arms' brakes), with its kind.

    Raised by :meth:`TeamSimulation.tick`; the loops catch it, count ``kind`` and keep
    the log up to the tick before.
    """

    def __init__(self, kind: str) -> None:
        super().__init__(kind)
        self.kind = kind


def hold_still(_: float) -> tuple[np.ndarray, np.ndarray]:
    """The zero command (as written for N = 2; the simulation sizes it for any N)."""
    return np.zeros(6), np.zeros(6)


@dataclass(frozen=True)
class TeamSimulationConfig:
    """One closed-loop run (SI units).

    Attributes:
        duration_s: Logged simulated time [s].
        command: Desired subtask twists v_c^d, v_r^d of time (world components).
        arms: The arms and their grasps (default :func:`facing_pair`), N in
            ``team.ROBOT_COUNTS`` (2 or 3).
        box: The object, or None for a run without it.
        pads: Pad contact of the end-effectors.
        table: The table, or None.
        box_position_m: Initial box centre (world) [m]; the box starts at rest, level.
        pad_gap_m: Initial gap between each pad and its box face [m] (negative: the pads
            start pressed in by -pad_gap_m, e.g. -grip / k_n for a held grasp).
        grip_force_n: Grip force at which the relative impedance starts at equilibrium [N].
        held: The cooperative impedance starts at the equilibrium of the box's weight.
        cooperative, relative: Impedance gains (TABLE I of paper T).
        control_period_s: Controller period [s] (1 kHz, paper T section V-A).
        plant_step_s: Integration step [s], a divisor of the period.
        settle_s: Unlogged time before t = 0 with zero commands [s].
        seed: Seed of the joint-torque noise.
        wrench_feedback: Feed the measured wrenches to the impedance (False: pure motion).
        acceleration_compensation: Include M qddot in the wrench estimate, qddot the backward
            difference of the joint rates over the last period (False: neglect it; the
            arms' own inertia then reads as an external wrench, Lambda a, that the
            admittance yields to).
        joint_encoder_faults: Faults injected into the joint angles arm 1's controller
            measures (channel = joint index), or None.
        max_joint_speed_radps: Joint rate beyond which the servo is diverging [rad/s]: the
            LWR 4+ moves its joints at up to 1.9-3.6 rad/s, a violent 3 m/s command reaches
            6 rad/s, a diverging 1 MHz servo over 1000 rad/s; the run then stops safely.
        backend: How the run is computed (:data:`BACKENDS`). ``"generated"`` (the
            default): the control tick (paper T eqs. 11-15, IK, servo) and two plant steps
            of the arms, box, pads and table as one generated C call a period
            (``team_loop.n{N}_closed_loop_tick``, :mod:`haptic_codegen.runtime.team.fused_loop`,
            docs/models.md#team-loop); :func:`~haptic_codegen.runtime.team.simulation.simulate`
            calls it in a lean loop that keeps the state in the kernel's vector. It runs
            the ``pd`` servo law, ``plant_step_s = control_period_s / 2`` and N in
            ``team_loop.ROBOT_COUNTS``; any other configuration is refused with a
            ConfigurationError that names the field and asks for ``backend="numpy"``.
            ``"numpy"``: the step-by-step numpy tick and object plant of
            :class:`~haptic_codegen.runtime.team.simulation.TeamSimulation`, the
            reference (tests/test_team_regression.py holds its logs), any servo law and step.
    """

    duration_s: float
    command: CommandProfile = hold_still
    arms: tuple[ArmConfig, ...] = field(default_factory=facing_pair)
    box: BoxConfig | None = field(default_factory=BoxConfig)
    pads: ContactConfig = field(default_factory=ContactConfig)
    table: TableConfig | None = field(default_factory=TableConfig)
    box_position_m: tuple[float, float, float] = (0.0, 0.0, 0.30)
    pad_gap_m: float = 0.0
    grip_force_n: float = 0.0
    held: bool = False
    cooperative: ImpedanceGains = COOPERATIVE_GAINS
    relative: ImpedanceGains = RELATIVE_GAINS
    control_period_s: float = 1e-3
    plant_step_s: float = 5e-4
    settle_s: float = 0.0
    seed: int = 0
    wrench_feedback: bool = True
    acceleration_compensation: bool = True
    joint_encoder_faults: FaultSchedule | None = None
    max_joint_speed_radps: float = 20.0
    backend: Backend = "generated"

    def __post_init__(self) -> None:
        """Reject a duration, period, step, team size or backend that cannot run, naming the field.

        Raises:
            ConfigurationError: the field, its value and what it accepts; for what the
                generated backend cannot run, the message asks for ``backend="numpy"``.
        """
        if not (math.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise ConfigurationError("duration_s", self.duration_s, "a finite time > 0 s")
        if not (math.isfinite(self.settle_s) and self.settle_s >= 0.0):
            raise ConfigurationError("settle_s", self.settle_s, "a finite time >= 0 s")
        if not (math.isfinite(self.control_period_s) and self.control_period_s > 0.0):
            raise ConfigurationError("control_period_s", self.control_period_s, "> 0 s")
        ratio = self.control_period_s / self.plant_step_s if self.plant_step_s > 0 else 0.0
        if not (ratio >= 1.0 and abs(ratio - round(ratio)) < 1e-9):
            raise ConfigurationError("plant_step_s", self.plant_step_s,
                                     f"a divisor of the control period {self.control_period_s} s")
        if len(self.arms) not in team.ROBOT_COUNTS:
            counts = tuple(int(n) for n in team.ROBOT_COUNTS)
            raise ConfigurationError("arms", len(self.arms),
                                     f"N in {counts} arms (the generated team "
                                     "functions are exported for these N; add N to "
                                     "modeling/team/export.py for another team)")
        if self.backend not in BACKENDS:
            raise ConfigurationError("backend", self.backend, f"one of {BACKENDS}")
        if self.backend == "generated":
            self._check_generated()

    def _check_generated(self) -> None:
        """Refuse what the generated closed loop cannot run, naming the field (backend doc)."""
        choose = "; choose backend='numpy' (CLI: --backend numpy) for it"
        robots = tuple(int(n) for n in team_loop.ROBOT_COUNTS)
        if len(self.arms) not in robots:
            raise ConfigurationError("arms", len(self.arms),
                                     f"N in {robots} arms with backend='generated' (the sizes "
                                     f"of the generated team_loop functions){choose}")
        for i, arm in enumerate(self.arms):
            if arm.servo.law != "pd":
                raise ConfigurationError(
                    f"arms[{i}].servo.law", arm.servo.law,
                    f"the 'pd' servo law with backend='generated' (the generated tick fuses the "
                    f"joint PD, not {arm.servo.law!r}){choose}")
        substeps = int(team_loop.PLANT_SUBSTEPS[0])
        step = self.control_period_s / substeps
        if abs(self.plant_step_s - step) > 1e-12 * step:
            raise ConfigurationError(
                "plant_step_s", self.plant_step_s,
                f"control_period_s / {substeps} = {step:g} s with backend='generated' (the "
                f"generated closed loop runs {substeps} plant steps a period){choose}")

    @property
    def substeps(self) -> int:
        """Plant steps per control period."""
        return round(self.control_period_s / self.plant_step_s)
