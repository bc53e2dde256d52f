"""The FSR 400 contact sensor under the thimble's platform (paper T Fig. 6, point H).

See docs/models.md#operator.

Open below ~0.2 N, conductance proportional to F^0.9 above (R ~ F^-0.9), +-10 % hysteresis
between loading and unloading. ASSUMED (no values in the paper): the reference resistance and
the width of the hysteresis transition.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from haptic_codegen.runtime.core.errors import NonFiniteInputError
from haptic_codegen.runtime.core.validation import require

__all__ = ["ForceSensingResistor", "FsrConfig", "FsrReading"]


@dataclass(frozen=True)
class FsrConfig:
    """The FSR 400 contact sensor at point H (paper T Fig. 6; docs/models.md#operator).

    Raises:
        ConfigurationError: a bad field (named in the message).
    """

    # [N] actuation force: open circuit below (docs/models.md#operator: ~0.2 N)
    threshold_n: float = 0.2
    exponent: float = 0.9  # [1] conductance ~ F^exponent, R ~ F^-0.9 (FSR 400 curve)
    reference_force_n: float = 1.0  # [N] F_ref of the power law
    reference_resistance_ohm: float = 10e3  # [ohm] R at F_ref (ASSUMED, datasheet order)
    # [1] loading reads (1 - h), unloading (1 + h) x nominal (docs/models.md#operator)
    hysteresis: float = 0.10
    hysteresis_width_n: float = 0.2  # [N] force reversal that switches branch fully (ASSUMED)

    def __post_init__(self) -> None:
        """Validate the fields, naming the offending one."""
        require("threshold_n", self.threshold_n, self.threshold_n >= 0.0, ">= 0 N")
        require("exponent", self.exponent, self.exponent > 0.0, "> 0")
        require("reference_force_n", self.reference_force_n, self.reference_force_n > 0.0,
                 "> 0 N")
        require("reference_resistance_ohm", self.reference_resistance_ohm,
                 self.reference_resistance_ohm > 0.0, "> 0 ohm")
        require("hysteresis", self.hysteresis, 0.0 <= self.hysteresis < 1.0, "in [0, 1)")
        require("hysteresis_width_n", self.hysteresis_width_n, self.hysteresis_width_n > 0.0,
                 "> 0 N")


@dataclass(frozen=True)
class FsrReading:
    """One FSR reading.

    Attributes:
        resistance_ohm: Sensor resistance [ohm] (inf when open, below the threshold).
        conductance_s: 1 / resistance [S] (0 when open).
        force_estimate_n: Force from the nominal (hysteresis-free) calibration [N].
        in_contact: Whether the sensor conducts (force above the threshold).
    """

    resistance_ohm: float
    conductance_s: float
    force_estimate_n: float
    in_contact: bool


class ForceSensingResistor:
    """FSR 400: dead band, power law, rate-independent hysteresis.

    G(F) = (1 + h s) G_ref (F / F_ref)^exponent for F >= threshold, else 0, with the branch
    state s in [-1, 1] moved by the force path: s <- clip(s - dF / width, -1, 1), so that a
    loading ramp reads (1 - h) and an unloading ramp (1 + h) times the nominal conductance,
    with a continuous transition over ``hysteresis_width_n`` after each reversal. The force
    estimate inverts the nominal law (what a calibrated driver reports).

    Args:
        config: The sensor; default FSR 400 figures of docs/models.md#operator.
    """

    def __init__(self, config: FsrConfig | None = None) -> None:
        self.config = config if config is not None else FsrConfig()
        self.reset()

    def reset(self) -> None:
        """Unloaded sensor on the loading branch."""
        self._force = 0.0
        self._branch = -1.0

    def read(self, force_n: float) -> FsrReading:
        """Reading for the true normal force ``force_n`` [N] on the sensor (>= 0; < 0 -> 0).

        Raises:
            NonFiniteInputError: ``force_n`` is NaN or infinite.
        """
        force = float(force_n)
        if not math.isfinite(force):
            raise NonFiniteInputError("ForceSensingResistor.read", "force_n", force_n)
        force = max(force, 0.0)
        config = self.config
        self._branch = min(max(self._branch - (force - self._force) / config.hysteresis_width_n,
                               -1.0), 1.0)
        self._force = force
        if force < config.threshold_n or force == 0.0:
            return FsrReading(math.inf, 0.0, 0.0, False)
        nominal = (force / config.reference_force_n) ** config.exponent / (
            config.reference_resistance_ohm)
        conductance = (1.0 + config.hysteresis * self._branch) * nominal
        estimate = config.reference_force_n * (
            conductance * config.reference_resistance_ohm) ** (1.0 / config.exponent)
        return FsrReading(1.0 / conductance, conductance, estimate, True)
