"""The parameters of the reference Pantograph: TABLE II of paper P as exact decimals.

The 18-parameter vector in SI units (ordered as ``PARAMETER_NAMES``), in the default reading
(every I_i about the proximal joint) and in paper P's printed reading.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

PARAMETER_NAMES: tuple[str, ...] = (
    "l1", "l2", "l3", "l4", "l5",
    "m1", "m2", "m3", "m4",
    "c1", "c2", "c3", "c4",
    "Ic1", "Ic2", "Ic3", "Ic4",
    "I_motor",
)  # fmt: skip
# TABLE II of paper P, as exact decimals in the table's units.
_L_MM = ("63", "75", "75", "63", "25")
_M_G = ("30.47", "14.01", "15.09", "30.47")
_C_MM = ("21.65", "38.04", "36.57", "21.65")
_I_GMM2 = ("32469.88", "27660.59", "26780.93", "32469.88")
_I_MOTOR_GCM2 = "9.11"


# ----------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------
def _table_parameters(centre_links: Sequence[int]) -> FloatArray:
    """Build the 18-parameter vector from TABLE II with exact rational arithmetic.

    Args:
        centre_links: Zero-based link indices whose TABLE II inertia is already about the centre
            of mass; the others are about the proximal joint (``Ic = I - m c^2``).

    Returns:
        (18,) parameter vector in SI units, ordered as ``PARAMETER_NAMES``.
    """
    lengths = [Fraction(v) / 1000 for v in _L_MM]
    masses = [Fraction(v) / 1000 for v in _M_G]
    coms = [Fraction(v) / 1000 for v in _C_MM]
    inertias = [Fraction(v) / 10**9 for v in _I_GMM2]
    centre = []
    for k in range(4):
        if k in centre_links:
            centre.append(inertias[k])
        else:
            centre.append(inertias[k] - masses[k] * coms[k] ** 2)
    motor = Fraction(_I_MOTOR_GCM2) / 10**7
    values = [*lengths, *masses, *coms, *centre, motor]
    return np.array([float(v) for v in values], dtype=np.float64)


def default_parameters() -> FloatArray:
    """TABLE II parameters, default reading (all four I_i about the proximal joint).

    Returns:
        (18,) float64 vector ``l1 l2 l3 l4 l5 [m], m1..m4 [kg], c1..c4 [m], Ic1..Ic4 [kg m^2],
        I_motor [kg m^2]`` with ``Ic_i = I_i - m_i c_i^2`` for every link.
    """
    return _table_parameters(centre_links=())


def as_printed_parameters() -> FloatArray:
    """TABLE II parameters in paper P's reading (I1, I4 about the motor axis, I2, I3 about the COM).

    Returns:
        (18,) float64 vector in SI units, ordered as ``PARAMETER_NAMES``; ``Ic1``, ``Ic4`` are
        ``I - m c^2`` and ``Ic2 = 27660.59 g mm^2``, ``Ic3 = 26780.93 g mm^2`` as printed.
    """
    return _table_parameters(centre_links=(1, 2))
