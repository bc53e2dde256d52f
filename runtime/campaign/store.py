"""The results store of a campaign: one folder that never mixes runs and never lies.

Layout of the folder (``--out``):

* ``campaign.json``: the spec (:class:`~haptic_codegen.runtime.campaign.spec.CampaignSpec`,
  with the package version and the generated-manifest hash), its SHA-256, the results file's
  name and columns, and the outputs derived from the results (summary, figures);
* the results, a CSV file (UTF-8, LF line ends, a header, one row per job key) whose last
  column ``crc32`` is the CRC-32 of the row's other fields: a row cut short (``7.22`` ->
  ``7.2``) or edited fails it and is re-run, never read as a value;
* ``.campaign.lock``: held (``flock``) by the one process that writes; the kernel releases it
  when that process ends, even by SIGKILL, so a lock is never stale.

Opening refuses, naming the fix: a second process (:class:`StoreLockedError`), results of
another spec (:class:`SpecMismatchError`, listing the differing fields; ``fresh=True``, the
CLI's ``--new``, deletes this campaign's files and starts over), a file of the campaign's
names that it did not write (:class:`ForeignFileError`, also with ``fresh``). Rows that are
partial, corrupt or a repeated key are dropped on opening (the file is rewritten with the
valid rows; :attr:`ResultStore.discarded` says which), and :meth:`ResultStore.append` refuses
a key already stored. A complete campaign's file is rewritten in job order
(:meth:`ResultStore.compact`), so the same spec gives the same bytes on any executor.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import os
import socket
import time
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from haptic_codegen.runtime.campaign.errors import (
    DuplicateKeyError,
    ForeignFileError,
    SpecMismatchError,
    StoreLockedError,
)
from haptic_codegen.runtime.campaign.spec import CampaignSpec, KeyValue
from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = ["CHECKSUM", "FORMAT", "ResultStore", "Schema", "read_results"]

#: ``format`` of campaign.json; a file without it was not written here.
FORMAT = "haptic-codegen campaign store 1"
#: The results' last column: CRC-32 (8 hex digits) of the other fields joined by U+001F.
CHECKSUM = "crc32"
CAMPAIGN_FILE = "campaign.json"
LOCK_FILE = ".campaign.lock"
_COLUMN_TYPES: dict[str, type] = {"str": str, "int": int, "float": float, "bool": bool}


@dataclass(frozen=True)
class Schema:
    """The results' columns.

    Attributes:
        columns: ``(name, type)`` in file order; type is ``str``, ``int``, ``float`` or
            ``bool``. Floats are written with ``repr`` (exact round trip, ``nan``, ``inf``).
        key: The names of the key columns (a job's key, in order).

    Raises:
        ConfigurationError: a key column that is not a column, a repeated name, another type.
    """

    columns: tuple[tuple[str, type], ...]
    key: tuple[str, ...]

    def __post_init__(self) -> None:
        """Check names and types."""
        names = [name for name, _ in self.columns]
        if len(set(names)) != len(names) or CHECKSUM in names:
            raise ConfigurationError("columns", names, f"distinct names other than {CHECKSUM!r}")
        for name, kind in self.columns:
            if kind not in _COLUMN_TYPES.values():
                raise ConfigurationError(f"columns[{name!r}]", kind, "str, int, float or bool")
        if not self.key or not set(self.key) <= set(names):
            raise ConfigurationError("key", self.key, f"a non-empty subset of {names}")

    @property
    def header(self) -> list[str]:
        """The CSV header: the columns, then ``crc32``."""
        return [name for name, _ in self.columns] + [CHECKSUM]

    def describe(self) -> list[list[str]]:
        """``[[name, type name], ...]`` for campaign.json."""
        return [[name, kind.__name__] for name, kind in self.columns]

    def encode(self, row: Mapping[str, object]) -> list[str]:
        """The fields of a row, checksum last.

        Raises:
            ConfigurationError: a missing column or a value its type cannot hold.
        """
        fields = []
        for name, kind in self.columns:
            if name not in row:
                raise ConfigurationError(name, "(missing)", f"a value for column {name!r}")
            fields.append(_encode(name, kind, row[name]))
        return [*fields, _checksum(fields)]

    def decode(self, fields: Sequence[str]) -> dict[str, object] | None:
        """A row from its fields, or None when partial, corrupt or of another width."""
        if len(fields) != len(self.columns) + 1 or _checksum(fields[:-1]) != fields[-1]:
            return None
        try:
            return {name: _decode(kind, text) for (name, kind), text
                    in zip(self.columns, fields, strict=False)}
        except ValueError:
            return None

    def key_of(self, row: Mapping[str, object]) -> tuple[KeyValue, ...]:
        """A row's key, with the types the file gives back."""
        return tuple(row[name] for name in self.key)  # type: ignore[misc]


def _checksum(fields: Sequence[str]) -> str:
    return f"{zlib.crc32(chr(0x1F).join(fields).encode()):08x}"


def _encode(name: str, kind: type, value: object) -> str:
    try:
        if kind is bool:
            if not isinstance(value, bool | int) or value not in (0, 1):
                raise ValueError
            return "true" if value else "false"
        if kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ValueError
            return str(int(value))  # type: ignore[call-overload]
        if kind is float:
            return repr(float(value))  # type: ignore[arg-type]
        text = str(value)
        if "\n" in text or "\r" in text:
            raise ValueError
        return text
    except (TypeError, ValueError):
        raise ConfigurationError(name, value, f"a {kind.__name__} (one line)") from None


def _decode(kind: type, text: str) -> object:
    if kind is bool:
        return {"true": True, "false": False}[text] if text in ("true", "false") else _bad()
    if kind is int:
        return int(text)
    if kind is float:
        return float(text)
    return text


def _bad() -> object:
    raise ValueError("not a boolean")


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, fsync, then rename it over."""
    temporary = path.with_name(f".{path.name}.tmp")
    with temporary.open("w", newline="") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    temporary.replace(path)


def _csv_text(rows: Iterable[Sequence[str]]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    return buffer.getvalue()


class ResultStore:
    """An open campaign folder (use :meth:`open`; a context manager that releases the lock).

    Attributes:
        folder: The campaign folder.
        path: The results CSV.
        spec: The campaign's spec.
        schema: The results' columns.
        discarded: What opening dropped, one ``"line N: reason"`` per row (partial, corrupt,
            repeated key); their keys are missing, so the runner runs them again.
    """

    def __init__(self, folder: Path, path: Path, spec: CampaignSpec, schema: Schema,
                 lock: IO[str]) -> None:
        self.folder, self.path, self.spec, self.schema = folder, path, spec, schema
        self.discarded: list[str] = []
        self._lock: IO[str] | None = lock
        self._rows: dict[tuple[KeyValue, ...], list[str]] = {}
        self._values: dict[tuple[KeyValue, ...], dict[str, object]] = {}
        self._handle: IO[str] | None = None

    @classmethod
    def open(cls, folder: Path, spec: CampaignSpec, schema: Schema, results: str = "results.csv",
             outputs: Sequence[str] = (), fresh: bool = False) -> ResultStore:
        """Lock ``folder``, check or write its spec, read the valid rows.

        Args:
            folder: The campaign folder (created).
            spec: What this run computes.
            schema: The results' columns.
            results: The results file's name (e.g. ``"trials.csv"``).
            outputs: Files derived from the results (summary, figures): refused when foreign,
                deleted with the results by ``fresh``.
            fresh: Start over: delete this campaign's files (never a foreign file).

        Returns:
            The open store.

        Raises:
            StoreLockedError: another process holds the folder.
            SpecMismatchError: the folder holds another spec (and not ``fresh``).
            ForeignFileError: a file of the campaign's names that it did not write.
        """
        folder.mkdir(parents=True, exist_ok=True)
        lock = _lock(folder)
        try:
            store = cls(folder, folder / results, spec, schema, lock)
            store._prepare(outputs, fresh)
        except BaseException:
            lock.close()
            raise
        return store

    def _prepare(self, outputs: Sequence[str], fresh: bool) -> None:
        spec_path = self.folder / CAMPAIGN_FILE
        stored = _read_spec_file(spec_path) if spec_path.exists() else None
        if stored is not None:
            differences = self.spec.differences(stored["spec"])
            if stored.get("results") != self.path.name:
                differences.append(f"results: {stored.get('results')} -> {self.path.name}")
            if stored.get("columns") != self.schema.describe():
                differences.append("columns: (the stored results' columns differ)")
            if fresh:  # delete only what campaign.json names: never a foreign file
                owned = [stored.get("results"), *stored.get("outputs", [])]
                for name in {str(item) for item in owned if item}:
                    (self.folder / Path(name).name).unlink(missing_ok=True)
                spec_path.unlink()
            elif differences:
                raise SpecMismatchError(self.folder, differences)
            else:
                self._read()
                self._handle = self.path.open("a", newline="", encoding="utf-8")
                return
        for path in (self.path, *(self.folder / name for name in outputs)):
            if path.exists():
                raise ForeignFileError(path, f"exists without a {CAMPAIGN_FILE} beside it (it "
                                             f"was not written by a campaign)")
        description = {"format": FORMAT, "spec": self.spec.as_dict(),
                       "spec_sha256": self.spec.digest, "results": self.path.name,
                       "columns": self.schema.describe(), "outputs": list(outputs),
                       "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        _write_atomic(spec_path, json.dumps(description, indent=2, sort_keys=True) + "\n")
        self._read()
        self._handle = self.path.open("a", newline="", encoding="utf-8")

    def _read(self) -> None:
        """Load the valid rows; rewrite the file when anything had to be dropped."""
        if not self.path.exists() or self.path.stat().st_size == 0:
            _write_atomic(self.path, _csv_text([self.schema.header]))
            return
        text = self.path.read_text(encoding="utf-8", errors="replace")
        lines = list(csv.reader(io.StringIO(text, newline="")))
        if not lines or lines[0] != self.schema.header:
            raise ForeignFileError(self.path, f"has the header {lines[0] if lines else []}, "
                                              f"expected {self.schema.header}")
        for number, fields in enumerate(lines[1:], start=2):
            row = self.schema.decode(fields)
            if row is None:
                self.discarded.append(f"line {number}: partial or corrupt (checksum)")
                continue
            key = self.schema.key_of(row)
            if key in self._rows:
                self.discarded.append(f"line {number}: key {key} repeated")
                continue
            self._rows[key], self._values[key] = list(fields), row
        if self.discarded or not text.endswith("\n"):
            self._rewrite(list(self._rows))

    def _rewrite(self, order: Sequence[tuple[KeyValue, ...]]) -> None:
        rows = [self._rows[key] for key in order]
        _write_atomic(self.path, _csv_text([self.schema.header, *rows]))

    def __contains__(self, key: object) -> bool:
        """Whether a key is stored."""
        return key in self._rows

    def __len__(self) -> int:
        """Number of stored rows."""
        return len(self._rows)

    def keys(self) -> list[tuple[KeyValue, ...]]:
        """The stored keys, in file order."""
        return list(self._rows)

    def rows(self) -> list[dict[str, object]]:
        """The stored rows (typed values), in file order."""
        return list(self._values.values())

    def append(self, row: Mapping[str, object], expect: tuple[KeyValue, ...] | None = None
               ) -> tuple[KeyValue, ...]:
        """Store one row (flushed at once) and return its key.

        Args:
            row: Column name -> value (every column of the schema).
            expect: The key the row must have (its job's), or None.

        Raises:
            DuplicateKeyError: the key is already stored.
            ConfigurationError: a missing column, a value of the wrong type, another key.
        """
        if self._handle is None:
            raise ConfigurationError("store", str(self.folder), "an open store (it was closed)")
        fields = self.schema.encode(row)
        values = self.schema.decode(fields)
        if values is None:  # encode and decode disagree: a schema bug, not a user input
            raise ConfigurationError("row", dict(row), f"values the columns "
                                                       f"{self.schema.describe()} read back")
        key = self.schema.key_of(values)
        if expect is not None and key != expect:
            raise ConfigurationError("row key", key, f"the key of its job, {expect}")
        if key in self._rows:
            raise DuplicateKeyError(self.path, key)
        self._handle.write(_csv_text([fields]))
        self._handle.flush()
        self._rows[key], self._values[key] = fields, values
        return key

    def compact(self, order: Sequence[tuple[KeyValue, ...]]) -> None:
        """Rewrite the results in ``order`` (the campaign's job order), atomically.

        Args:
            order: Every stored key, in the order to write them.

        Raises:
            ConfigurationError: ``order`` is not exactly the stored keys.
        """
        if len(order) != len(self._rows) or set(order) != set(self._rows):
            raise ConfigurationError("order", f"{len(order)} keys", f"the {len(self._rows)} "
                                                                    f"stored keys")
        if self._handle is not None:
            self._handle.close()
        self._rows = {key: self._rows[key] for key in order}
        self._values = {key: self._values[key] for key in order}
        self._rewrite(order)
        self._handle = self.path.open("a", newline="", encoding="utf-8")

    def close(self) -> None:
        """Close the results and release the lock."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.close()


def _lock(folder: Path) -> IO[str]:
    """Hold ``folder/.campaign.lock`` (exclusive flock); write who holds it into it."""
    handle = (folder / LOCK_FILE).open("a+", encoding="utf-8")
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "a process that did not say which"
        handle.close()
        raise StoreLockedError(folder, holder) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"pid {os.getpid()} on {socket.gethostname()} since "
                 f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n")
    handle.flush()
    return handle


def _read_spec_file(path: Path) -> dict[str, Any]:
    """campaign.json as written by this module, or :class:`ForeignFileError`."""
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ForeignFileError(path, f"is not a campaign description ({error})") from None
    if not isinstance(stored, dict) or stored.get("format") != FORMAT:
        raise ForeignFileError(path, f"is not a campaign description (no format {FORMAT!r})")
    with contextlib.suppress(Exception):
        spec = CampaignSpec(stored["spec"]["kind"], stored["spec"]["parameters"],
                            stored["spec"]["code"])
        if spec.digest == stored.get("spec_sha256"):
            return stored
    raise ForeignFileError(path, "was edited: its spec does not match its spec_sha256")


def read_results(path: Path, schema: Schema) -> list[dict[str, object]]:
    """The valid rows of a results file, without locking it (for reading a finished campaign).

    Args:
        path: The results CSV.
        schema: Its columns.

    Returns:
        The rows that pass their checksum, first of each key, in file order; [] without a
        file.

    Raises:
        ForeignFileError: a file with another header.
    """
    if not path.exists():
        return []
    lines = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8", errors="replace"),
                                        newline="")))
    if lines and lines[0] != schema.header:
        raise ForeignFileError(path, f"has the header {lines[0]}, expected {schema.header}")
    rows: dict[tuple[KeyValue, ...], dict[str, object]] = {}
    for fields in lines[1:]:
        row = schema.decode(fields)
        if row is not None:
            rows.setdefault(schema.key_of(row), row)
    return list(rows.values())
