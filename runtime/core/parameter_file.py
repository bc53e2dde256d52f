"""Parameter files: a model's parameter vector by name, in JSON (docs/identification.md).

The file ``haptic-codegen identify`` writes and the ``--parameters`` flags read::

    {"system": "pantograph", "parameters": {"l1": 0.063, ..., "I_motor": 9.11e-07}, ...}

``parameters`` maps every field of the model's parameter layout to its value in SI units;
other keys (the identification's report) are kept for the reader and ignored here.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from haptic_codegen.generated._layout import Layout
from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = ["read_parameter_file", "write_parameter_file"]


def write_parameter_file(path: Path, system: str, layout: Layout, vector: np.ndarray,
                         report: Mapping[str, object] | None = None) -> Path:
    """Write ``vector`` (validated against ``layout``) by name, with an optional report.

    Args:
        path: The JSON file to write.
        system: The system the parameters are for (``"pantograph"``).
        layout: Its parameter layout (names, ranges).
        vector: The parameter vector, (layout.size,) SI units.
        report: Extra JSON-serialisable entries (residual, standard errors, ...).

    Returns:
        ``path``.
    """
    values = np.asarray(vector, dtype=np.float64)
    layout.validate(values)
    document = {"system": system,
                "parameters": {name: float(value) for name, value in
                               zip(layout.names, values, strict=True)},
                **(dict(report) if report else {})}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document, indent=2) + "\n")
    return path


def read_parameter_file(path: Path, system: str, layout: Layout) -> np.ndarray:
    """The parameter vector of a file written by :func:`write_parameter_file`.

    Args:
        path: The JSON file.
        system: The system expected in it.
        layout: Its parameter layout: every name must be present, every value in range.

    Returns:
        The vector, (layout.size,) SI units, in the layout's order.

    Raises:
        ConfigurationError: the file is missing, not JSON, for another system, lacks a
            parameter, or a value is outside its physical range (the field is named).
    """
    try:
        document = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise ConfigurationError("parameters", str(path), f"a readable JSON parameter file "
                                 f"({error.__class__.__name__}); write one with haptic-codegen "
                                 "identify") from error
    if not isinstance(document, dict) or document.get("system") != system:
        found = document.get("system") if isinstance(document, dict) else None
        raise ConfigurationError("parameters", str(path),
                                 f"a parameter file for system '{system}' (it is for {found!r})")
    values = document.get("parameters")
    if not isinstance(values, dict):
        values = {}
    missing = [name for name in layout.names if name not in values]
    if missing:
        raise ConfigurationError("parameters", str(path),
                                 f"a value for every parameter; missing {missing}")
    try:
        vector = np.array([float(values[name]) for name in layout.names])
    except (TypeError, ValueError) as error:
        raise ConfigurationError("parameters", str(path), "numbers for every parameter"
                                 ) from error
    layout.validate(vector)
    return vector
