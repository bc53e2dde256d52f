"""Read-only snapshots of arrays, for results that must not change after they are returned."""

from __future__ import annotations

import numpy as np

__all__ = ["snapshot"]


def snapshot(array: np.ndarray) -> np.ndarray:
    """A read-only float64 copy of ``array`` (the state it came from moves on; it must not)."""
    copy = np.array(array, dtype=np.float64)
    copy.flags.writeable = False
    return copy
