"""The refusals of a campaign, each naming the command-line flag that fixes it.

All derive from :class:`haptic_codegen.runtime.core.errors.HapticCodegenError`. ``flag`` is the
option a command-line user changes (``--out``, ``--new``, ``--scheduler``, ``--workers``); the
CLI prints ``{flag}: {message}`` and exits 2 (:mod:`haptic_codegen.runtime.campaign.cli`).
"""

from __future__ import annotations

from pathlib import Path

from haptic_codegen.runtime.core.errors import HapticCodegenError

__all__ = [
    "CampaignError",
    "CampaignInterruptedError",
    "DuplicateKeyError",
    "ExecutorError",
    "ForeignFileError",
    "JobFailedError",
    "SpecMismatchError",
    "StoreLockedError",
]


class CampaignError(HapticCodegenError, RuntimeError):
    """A campaign cannot start or go on.

    Attributes:
        flag: The command-line option whose value is refused (e.g. ``"--out"``).
    """

    def __init__(self, flag: str, message: str) -> None:
        self.flag = flag
        super().__init__(message)


class SpecMismatchError(CampaignError):
    """The folder holds results of another spec (resuming would mix two campaigns).

    Attributes:
        differences: One ``"field: stored -> requested"`` line per differing field.
    """

    def __init__(self, folder: Path, differences: list[str]) -> None:
        self.differences = differences
        shown = "; ".join(differences)
        super().__init__("--out", f"{folder} holds results of another campaign spec ({shown}); "
                                  f"rerun with the stored values to resume, pass --new to "
                                  f"delete those results and start over, or choose another "
                                  f"--out")


class StoreLockedError(CampaignError):
    """Another process writes into the same folder."""

    def __init__(self, folder: Path, holder: str) -> None:
        super().__init__("--out", f"{folder} is in use by another campaign process ({holder}); "
                                  f"wait for it to finish or stop it, or choose another --out")


class ForeignFileError(CampaignError):
    """A file the campaign would write exists and was not written by this campaign layer."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        super().__init__("--out", f"{path} {reason}; it is never overwritten: move it away or "
                                  f"choose another --out")


class DuplicateKeyError(CampaignError):
    """A job's key is already stored (a store holds every key at most once)."""

    def __init__(self, path: Path, key: tuple[object, ...]) -> None:
        self.key = key
        super().__init__("--out", f"{path}: key {key} is already stored; a key is stored once "
                                  f"(report this: two runs wrote into one store)")


class ExecutorError(CampaignError):
    """The executor cannot be set up (a bad --workers, an unreachable --scheduler)."""


class JobFailedError(CampaignError):
    """A job raised; the finished jobs are kept, the next run retries the failed one."""

    def __init__(self, key: tuple[object, ...], error: BaseException) -> None:
        self.key = key
        super().__init__("--out", f"job {key} failed with {type(error).__name__}: {error}; "
                                  f"the finished jobs are stored, fix the cause and rerun to "
                                  f"resume")


class CampaignInterruptedError(CampaignError):
    """Ctrl-C: the executor stopped, every finished job is stored, the next run resumes."""

    def __init__(self, path: Path, stored: int, total: int) -> None:
        self.stored, self.total = stored, total
        super().__init__("--out", f"interrupted: {stored} of {total} jobs stored in {path}; "
                                  f"run the same command again to resume")
