"""Physical parameters of the 5-bar Pantograph (TABLE II of paper P).

See docs/conventions.md#pantograph.

The generated functions take the parameters as an (18,) vector, so that one build serves any
Pantograph; this module names its entries, holds the two published readings of TABLE II, and
rejects physically meaningless values with a message naming the field.

This module imports no CasADi: ``make codegen`` copies the names and the default vector into
the generated modules, and the runtime uses :class:`PantographParameters` directly.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields
from typing import Literal

import numpy as np

from haptic_codegen.generated.exceptions import ParameterError
from haptic_codegen.modeling.pantograph.layouts import PARAMETERS

__all__ = [
    "PARAMETER_NAMES",
    "PARAMETER_SETS",
    "PantographParameters",
    "ParameterSetName",
]

ParameterSetName = Literal["default", "as_printed"]

_GRAM = 1e-3  # kg
_MM = 1e-3  # m
_G_MM2 = 1e-9  # kg m^2 per g mm^2
_G_CM2 = 1e-7  # kg m^2 per g cm^2


@dataclass(frozen=True)
class PantographParameters:
    """Geometry and inertia of a Pantograph, SI units (docs/conventions.md#pantograph).

    Links: 1 = motor 1 to P2, 2 = P2 to E, 3 = P4 to E, 4 = motor 2 to P4, 5 = the base
    (motor 1 to motor 2). c_i is the distance from the proximal joint of link i to its centre
    of mass along the link; Ic_i is the inertia about that centre of mass.
    """

    l1: float  # [m] link 1
    l2: float  # [m] link 2
    l3: float  # [m] link 3
    l4: float  # [m] link 4
    l5: float  # [m] base, motor 2 at (-l5, 0)
    m1: float  # [kg]
    m2: float  # [kg]
    m3: float  # [kg]
    m4: float  # [kg]
    c1: float  # [m]
    c2: float  # [m]
    c3: float  # [m]
    c4: float  # [m]
    Ic1: float  # [kg m^2] about the centre of mass
    Ic2: float  # [kg m^2]
    Ic3: float  # [kg m^2]
    Ic4: float  # [kg m^2]
    I_motor: float  # [kg m^2] rotor inertia of each motor (Maxon RE 25)

    def __post_init__(self) -> None:
        """Reject non-finite, non-positive or inconsistent values, naming the field.

        The ranges are those of the layout ``pantograph.parameters`` (positive lengths,
        masses and centroidal inertias, each centre of mass on its link), the same checks
        the runtime applies to a parameter vector.
        """
        PARAMETERS.validate(self.as_vector())

    def as_vector(self) -> np.ndarray:
        """The (18,) parameter vector of the generated functions, order of PARAMETER_NAMES."""
        return np.array(astuple(self), dtype=np.float64)

    @classmethod
    def from_vector(cls, vector: np.ndarray) -> PantographParameters:
        """Build from an (18,) vector in the order of PARAMETER_NAMES (validated)."""
        values = np.asarray(vector, dtype=np.float64)
        if values.shape != (len(PARAMETER_NAMES),):
            raise ParameterError(
                "PantographParameters.from_vector", "vector", values.shape,
                (len(PARAMETER_NAMES),),
            )
        return cls(*(float(v) for v in values))

    @classmethod
    def from_table_ii(cls, reading: ParameterSetName = "default") -> PantographParameters:
        """TABLE II of paper P, in one of its two readings (docs/conventions.md#pantograph).

        Args:
            reading: ``"default"``: every TABLE II inertia I_i is about the proximal joint,
                Ic_i = I_i - m_i c_i^2 (27660 g mm^2 exceeds what a 14 g, 75 mm link can have
                about its centre). ``"as_printed"``: the paper's own reading, I_1 and I_4 about
                the motor axis, I_2 and I_3 about the centre of mass.

        Returns:
            The parameters in SI units.
        """
        lengths = [63.0 * _MM, 75.0 * _MM, 75.0 * _MM, 63.0 * _MM, 25.0 * _MM]
        masses = [30.47 * _GRAM, 14.01 * _GRAM, 15.09 * _GRAM, 30.47 * _GRAM]
        centres = [21.65 * _MM, 38.04 * _MM, 36.57 * _MM, 21.65 * _MM]
        table_inertias = [32469.88 * _G_MM2, 27660.59 * _G_MM2, 26780.93 * _G_MM2,
                          32469.88 * _G_MM2]
        about_joint = {"default": (True, True, True, True),
                       "as_printed": (True, False, False, True)}[reading]
        centroidal = [
            inertia - mass * centre**2 if shifted else inertia
            for inertia, mass, centre, shifted in zip(
                table_inertias, masses, centres, about_joint, strict=True
            )
        ]
        return cls(*lengths, *masses, *centres, *centroidal, 9.11 * _G_CM2)  # type: ignore[call-arg]


PARAMETER_NAMES: tuple[str, ...] = tuple(field.name for field in fields(PantographParameters))

PARAMETER_SETS: dict[str, PantographParameters] = {
    "default": PantographParameters.from_table_ii("default"),
    "as_printed": PantographParameters.from_table_ii("as_printed"),
}
