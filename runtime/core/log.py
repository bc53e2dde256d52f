"""The one run-log format of the runtime: named columns with units, saved as NPZ and CSV.

Every experiment (Pantograph and robot team) records a :class:`RunLog`: float64 columns
of equal length, each with an SI unit, plus run metadata. ``save`` writes ``log.npz``
(numpy arrays, with the units and metadata as a JSON string under ``__meta__``) and
``log.csv`` (a header of ``name [unit]``); :func:`load` reads the NPZ back.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.core.errors import InputShapeError

__all__ = ["RunLog", "load"]


@dataclass
class RunLog:
    """A preallocated table of named columns with units.

    Attributes:
        rows: Number of rows (samples).
        units: Column name -> SI unit.
        metadata: Free-form JSON-serialisable run description.
    """

    rows: int
    units: dict[str, str] = field(default_factory=dict)
    metadata: dict[str, object] = field(default_factory=dict)
    _columns: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def add(self, name: str, unit: str, width: int = 1) -> np.ndarray:
        """Allocate a column (or ``width`` columns ``name_0 ...``); return its storage.

        Args:
            name: Column name (a vector quantity gets ``_x``/``_y`` or ``_0..`` suffixes).
            unit: SI unit.
            width: Number of components.

        Returns:
            The (rows,) or (rows, width) float64 array to write into.
        """
        storage = np.full((self.rows, width) if width > 1 else self.rows, np.nan)
        self._columns[name] = storage
        self.units[name] = unit
        return storage

    def __getitem__(self, name: str) -> np.ndarray:
        """The storage of column ``name``."""
        return self._columns[name]

    def names(self) -> list[str]:
        """Column names in insertion order."""
        return list(self._columns)

    def truncate(self, rows: int) -> None:
        """Keep the first ``rows`` rows (a run that stopped early)."""
        self._columns = {name: array[:rows] for name, array in self._columns.items()}
        self.rows = rows

    def save(self, folder: Path) -> tuple[Path, Path]:
        """Write ``folder/log.npz`` and ``folder/log.csv``; return their paths."""
        folder.mkdir(parents=True, exist_ok=True)
        meta = json.dumps({"units": self.units, "metadata": self.metadata}, sort_keys=True)
        npz = folder / "log.npz"
        np.savez_compressed(npz, __meta__=np.array(meta), **self._columns)  # type: ignore[arg-type]
        headers, blocks = [], []
        for name, array in self._columns.items():
            matrix = array.reshape(self.rows, -1)
            suffixes = [""] if matrix.shape[1] == 1 else [
                f"_{'xy'[k]}" if matrix.shape[1] == 2 else f"_{k}" for k in range(matrix.shape[1])]
            headers += [f"{name}{suffix} [{self.units[name]}]" for suffix in suffixes]
            blocks.append(matrix)
        csv = folder / "log.csv"
        np.savetxt(csv, np.hstack(blocks) if blocks else np.zeros((0, 0)), delimiter=",",
                   header=",".join(headers), comments="", fmt="%.9g")
        return npz, csv


def load(path: Path) -> RunLog:
    """Read a ``log.npz`` written by :meth:`RunLog.save`."""
    with np.load(path) as archive:
        meta = json.loads(str(archive["__meta__"]))
        columns = {name: archive[name] for name in archive.files if name != "__meta__"}
    rows = {len(array) for array in columns.values()}
    if len(rows) > 1:
        raise InputShapeError("haptic_codegen.runtime.core.log.load", str(path),
                              tuple(sorted(rows)), (max(rows),))
    log = RunLog(rows.pop() if rows else 0, dict(meta["units"]), dict(meta["metadata"]))
    log._columns = columns
    return log
