"""The thimbles' force limits and the allocator's safe fallback (docs/models.md#allocator).

Each thimble renders one force F = (F_x, F_y, F_z) in its own frame, z into the pad, within
0 <= F_z <= f_max and |F_x|, |F_y| <= tan(tilt_max) F_z (a linearised friction-cone-like
bound of the device's tilt). These functions clip to those limits, scale into them without
changing the directions (the fallback of a failed QP) and measure a violation.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["limit_violation", "naive_clipping", "scaled_fallback"]


def naive_clipping(desired: np.ndarray, f_max_n: float, tan_tilt: float) -> np.ndarray:
    """Clip F_z to [0, f_max], then each shear component to [-t F_z, t F_z].

    The baseline the QP must beat on net-wrench error (docs/models.md#allocator). Plain Python
    floats: for
    a few thimbles this is several times faster than numpy's ``clip``.

    Args:
        desired: F* (n_t, 3) [N], thimble frames.
        f_max_n: Pad force limit [N].
        tan_tilt: tan(tilt_max) [dimensionless].

    Returns:
        F (n_t, 3) [N] within the limits (a new array).
    """
    rows = []
    for fx, fy, fz in np.asarray(desired, dtype=float).reshape(-1, 3).tolist():
        fz = min(max(fz, 0.0), f_max_n)
        bound = tan_tilt * fz
        rows.append((min(max(fx, -bound), bound), min(max(fy, -bound), bound), fz))
    return np.array(rows, dtype=float).reshape(-1, 3)


def scaled_fallback(desired: np.ndarray, f_max_n: float, tan_tilt: float) -> np.ndarray:
    """The safe fallback: clip to the cone, then scale all forces down uniformly to f_max.

    F_z < 0 becomes 0 and each shear is clipped to +-t F_z (naive clipping without the upper
    bound); then every force of every thimble is multiplied by one factor
    s = min(1, f_max / max_i F_z,i), which keeps the directions and the ratios between the
    fingers (what the operator reads as the grip) and stays inside the cone (it is a cone).

    Args:
        desired: F* (n_t, 3) [N], finite.
        f_max_n: Pad force limit [N].
        tan_tilt: tan(tilt_max) [dimensionless].

    Returns:
        F (n_t, 3) [N] within all limits.
    """
    in_cone = naive_clipping(desired, math.inf, tan_tilt)
    largest = float(in_cone[:, 2].max())
    if largest <= f_max_n:
        return in_cone
    # Clipping the scaled forces again only removes the product's rounding (<= 1 ulp).
    return naive_clipping(in_cone * (f_max_n / largest), f_max_n, tan_tilt)


def limit_violation(forces: np.ndarray, f_max_n: float, tan_tilt: float) -> float:
    """Largest violation of the limits [N] (0 when within them; +inf if non-finite).

    Args:
        forces: F (n_t, 3) [N].
        f_max_n: Pad force limit [N].
        tan_tilt: tan(tilt_max) [dimensionless].

    Returns:
        max(-F_z, F_z - f_max, |F_x| - t F_z, |F_y| - t F_z, 0) over the thimbles [N].
    """
    worst = 0.0
    for fx, fy, fz in np.asarray(forces, dtype=float).reshape(-1, 3).tolist():
        if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)):
            return math.inf
        bound = tan_tilt * fz
        worst = max(worst, -fz, fz - f_max_n, abs(fx) - bound, abs(fy) - bound)
    return worst
