"""Safety supervision of the Pantograph: watchdog, workspace and singularity guards.

See docs/hardware.md#safety.

A haptic device pushes on a person, so every fault leaves it in the safe state (zero motor
current) and is counted:

* ``encoder_stale``: a reading older than ``stale_periods`` control periods (an unchanged
  sample), or invalid (dropout) for that long; latches;
* ``encoder_nonfinite``: a NaN or inf reading; latches;
* ``hand_force_limit``: the interaction force beyond ``hand_force_limit_n``; latches;
* ``workspace``: the measured E outside the configured rectangle, or a transmission angle
  below ``min_transmission_deg`` (singularity guard); zero force while outside, no latch;
* ``current_saturation``: the currents were scaled to the continuous limit (not a fault of
  the hardware, reported for the user).

A latched watchdog renders zero force until :meth:`Watchdog.reset`, after which the caller
re-initialises the observer (docs/hardware.md#safety: observer reset after a fault).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.runtime.core.faults import Sample

__all__ = ["FAULT_NAMES", "WORKSPACE_X_M", "WORKSPACE_Y_M", "SafetyConfig", "Watchdog"]

#: The rectangle where all three transmission angles stay >= 30 deg (docs/models.md#kinematics), x
#: and y [m].
WORKSPACE_X_M: tuple[float, float] = (-0.087, 0.062)
WORKSPACE_Y_M: tuple[float, float] = (0.039, 0.101)

FAULT_NAMES: tuple[str, ...] = ("encoder_stale", "encoder_nonfinite", "hand_force_limit",
                                "workspace", "current_saturation")


@dataclass(frozen=True)
class SafetyConfig:
    """Limits of the safety supervision (docs/models.md#kinematics, docs/hardware.md#safety).

    Attributes:
        stale_periods: Readings older than this many control periods are stale.
        hand_force_limit_n: Largest admissible interaction force magnitude [N].
        workspace_x_m: (min, max) of the workspace rectangle in x [m] (docs/models.md#kinematics).
        workspace_y_m: (min, max) in y [m].
        min_transmission_deg: Smallest admissible transmission angle [deg].
    """

    stale_periods: float = 2.0
    hand_force_limit_n: float = 5.0
    workspace_x_m: tuple[float, float] = WORKSPACE_X_M
    workspace_y_m: tuple[float, float] = WORKSPACE_Y_M
    min_transmission_deg: float = 20.0

    def __post_init__(self) -> None:
        """Reject inconsistent limits, naming the field."""
        if not self.stale_periods >= 1.0:
            raise ConfigurationError("stale_periods", self.stale_periods, ">= 1")
        if not self.hand_force_limit_n > 0.0:
            raise ConfigurationError("hand_force_limit_n", self.hand_force_limit_n, "> 0 N")
        for name in ("workspace_x_m", "workspace_y_m"):
            low, high = getattr(self, name)
            if not low < high:
                raise ConfigurationError(name, (low, high), "(min, max) with min < max, in m")
        if not 0.0 <= self.min_transmission_deg < 90.0:
            raise ConfigurationError("min_transmission_deg", self.min_transmission_deg,
                                     "in [0, 90) deg")


@dataclass
class Watchdog:
    """Counts faults and decides, each tick, whether force may be rendered.

    Attributes:
        config: The limits.
        period_s: Control period [s].
        counts: Fault name -> number of events (a latched fault counts once).
        latched: The latching fault, or None.
    """

    config: SafetyConfig
    period_s: float
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FAULT_NAMES, 0))
    latched: str | None = None
    _outside: bool = False

    def _latch(self, name: str) -> None:
        if self.latched is None:
            self.latched = name
            self.counts[name] += 1

    def check_encoders(self, samples: tuple[Sample[float], ...], time_s: float) -> bool:
        """Check the encoder samples of this tick; return True when they may be used."""
        limit = self.config.stale_periods * self.period_s * (1 + 1e-9)
        for sample in samples:
            if not math.isfinite(sample.value) and sample.valid:
                self._latch("encoder_nonfinite")
            elif time_s - sample.time_s > limit:  # unchanged (stale) or missing (dropout)
                self._latch("encoder_stale")
        return self.latched is None and all(s.valid and math.isfinite(s.value) for s in samples)

    def check_workspace(self, position: np.ndarray | None, transmission: np.ndarray | None
                        ) -> bool:
        """True when E (2,) [m] is in the rectangle and no transmission angle is too small.

        ``None`` arguments (the kinematics had no finite solution) count as outside.
        """
        (x0, x1), (y0, y1) = self.config.workspace_x_m, self.config.workspace_y_m
        inside = (position is not None and transmission is not None
                  and x0 <= position[0] <= x1 and y0 <= position[1] <= y1
                  and float(np.rad2deg(transmission.min())) >= self.config.min_transmission_deg)
        if not inside and not self._outside:
            self.counts["workspace"] += 1
        self._outside = not inside
        return inside

    def check_hand_force(self, force: np.ndarray) -> None:
        """Latch when the interaction force (2,) [N] exceeds the limit."""
        if not float(np.hypot(force[0], force[1])) <= self.config.hand_force_limit_n:
            self._latch("hand_force_limit")

    def note_saturation(self, scale: float) -> None:
        """Count a tick whose currents were scaled to the limit."""
        if scale < 1.0:
            self.counts["current_saturation"] += 1

    def reset(self) -> None:
        """Clear the latch (the caller then re-initialises the observer)."""
        self.latched = None
