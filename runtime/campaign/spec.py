"""A campaign's spec (what varies, seeds, durations, code version) and its keyed jobs.

The spec is plain JSON data: ``kind`` (e.g. ``"study"``), ``parameters`` (every input that
changes a result: sizes, seeds, durations, step sizes, the job function's name) and ``code``
(the installed package version and the SHA-256 of the generated ``MANIFEST.json``, so that
results of another build are not mixed in). What does not change a result (the number of
processes, the executor, the progress bar) is not in it. Its hash is the SHA-256 of its
canonical JSON (sorted keys, no spaces). Two specs are compared field by field
(:meth:`CampaignSpec.differences`), with dotted names such as ``parameters.seed``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import metadata, resources
from typing import Any

from haptic_codegen.runtime.core.errors import ConfigurationError

__all__ = ["CampaignSpec", "Job", "KeyValue", "code_version", "flatten"]

#: A key component: a job's key is a tuple of these (e.g. ("NF", 3, 7)).
KeyValue = str | int | float


@cache
def code_version() -> dict[str, str]:
    """The code a result comes from: package version and generated-manifest hash.

    Returns:
        ``{"package": "0.1.0", "manifest_sha256": "<64 hex digits>"}``; ``"unknown"`` for a
        part that cannot be read (a source tree that was never installed).
    """
    try:
        package = metadata.version("haptic-codegen")
    except metadata.PackageNotFoundError:
        package = "unknown"
    try:
        manifest = resources.files("haptic_codegen.generated").joinpath("MANIFEST.json")
        digest = hashlib.sha256(manifest.read_bytes()).hexdigest()
    except (FileNotFoundError, ModuleNotFoundError):
        digest = "unknown"
    return {"package": package, "manifest_sha256": digest}


def _canonical(value: object) -> Any:
    """``value`` as JSON data (tuples -> lists); refuses what JSON cannot hold."""
    try:
        return json.loads(json.dumps(value, sort_keys=True, allow_nan=False))
    except (TypeError, ValueError) as error:
        raise ConfigurationError("parameters", value, f"JSON data without NaN ({error})"
                                 ) from None


def flatten(value: object, prefix: str = "") -> dict[str, object]:
    """Nested dicts as ``{"a.b": leaf}`` (lists are leaves)."""
    if isinstance(value, dict) and value:
        flat: dict[str, object] = {}
        for name in sorted(value):
            flat |= flatten(value[name], f"{prefix}.{name}" if prefix else str(name))
        return flat
    return {prefix: value}


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign computes.

    Attributes:
        kind: The campaign's name (``"study"``, ``"pantograph-sweep"``).
        parameters: Every input that changes a result (JSON data).
        code: The code version (default: :func:`code_version` of this installation).

    Raises:
        ConfigurationError: an empty ``kind`` or parameters that are not JSON data.
    """

    kind: str
    parameters: Mapping[str, object]
    code: Mapping[str, str] = field(default_factory=code_version)

    def __post_init__(self) -> None:
        """Normalise the parameters to JSON data (tuples become lists)."""
        if not (isinstance(self.kind, str) and self.kind):
            raise ConfigurationError("kind", self.kind, "a non-empty campaign name")
        object.__setattr__(self, "parameters", _canonical(dict(self.parameters)))
        object.__setattr__(self, "code", _canonical(dict(self.code)))

    def as_dict(self) -> dict[str, object]:
        """The spec as JSON data: ``{"kind", "parameters", "code"}``."""
        return {"kind": self.kind, "parameters": dict(self.parameters), "code": dict(self.code)}

    @property
    def digest(self) -> str:
        """SHA-256 (hex) of the canonical JSON of :meth:`as_dict`."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def differences(self, stored: Mapping[str, object]) -> list[str]:
        """Fields where a stored spec differs from this one.

        Args:
            stored: A spec as written by :meth:`as_dict` (read back from ``campaign.json``).

        Returns:
            ``"parameters.seed: 0 -> 1"`` lines (stored -> this), sorted by field; empty when
            equal. A field missing on one side shows as ``(absent)``.
        """
        old, new = flatten(_canonical(dict(stored))), flatten(self.as_dict())
        lines = []
        for name in sorted(old.keys() | new.keys()):
            before, after = old.get(name, "(absent)"), new.get(name, "(absent)")
            if before != after:
                lines.append(f"{name}: {_shown(before)} -> {_shown(after)}")
        return lines


def _shown(value: object) -> str:
    text = value if isinstance(value, str) else json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


@dataclass(frozen=True)
class Job:
    """One unit of work: its key (the store's key columns, in order) and what it computes.

    Attributes:
        key: The job's identity, e.g. ``("NF", 3, 7)`` for group, subject, trial; a result
            depends only on it and the spec, never on the order or the executor.
        payload: The argument of the campaign's job function (picklable).
    """

    key: tuple[KeyValue, ...]
    payload: object
