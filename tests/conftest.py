"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_codegen.modeling.pantograph.parameters import PARAMETER_SETS


@pytest.fixture(params=sorted(PARAMETER_SETS))
def parameter_set(request: pytest.FixtureRequest) -> tuple[str, np.ndarray]:
    """Each named parameter set of docs/conventions.md#pantograph, as (name, (18,) vector)."""
    return request.param, PARAMETER_SETS[request.param].as_vector()
